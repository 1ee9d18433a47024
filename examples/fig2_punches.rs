//! The paper's Fig. 2: the three punches indented 0.07 mm in 40 increments
//! (`examples/scenes/fig2_punch{1,2,3}.toml`), results and plots in `out/fig2_punchN`.
//!
//!     cargo run --release --example fig2_punches [-- --quick]
//!
//! (`--quick` is the same here: the scene has no cycles.) Punches 2 and 3 share punch 1's
//! condensation (`Run::from_file`'s `like`): their scenes differ only in the profile.
use fretting_examples as common;

use fretting::run::Run;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    println!("punch | force (N) | max pressure (MPa) | contact area (m^2) | stick area (m^2) | Newton it/inc | line-search red./it | ms/increment");
    let t0 = std::time::Instant::now();
    let mut first: Option<Run> = None;
    for k in 1..=3 {
        let scene = format!("examples/scenes/fig2_punch{k}.toml");
        let mut run = Run::from_file(Path::new(&scene), quick, first.as_ref())?;
        common::execute(&mut run, &format!("out/fig2_punch{k}"), |_, _| {})?;
        let (s, t) = (&run.solver, &run.totals);
        println!(
            "{k} | {:.4e} | {:.1} | {:.3e} | {:.3e} | {:.2} | {:.2} | {:.2}",
            s.summary().force[0],
            s.summary().max_pressure * 1e-6,
            s.summary().contact_area,
            s.summary().stick_area,
            t.iterations as f64 / t.increments as f64,
            t.line_search_reductions as f64 / t.iterations as f64,
            1e3 * t.seconds / t.increments as f64
        );
        first.get_or_insert(run);
    }
    println!(
        "the three punches: {:.2} s in all (one condensation, outputs and plots included)",
        t0.elapsed().as_secs_f64()
    );
    println!("paper (Sect. 5): 5 Newton iterations per increment, 3 line searches per iteration, about 1 minute per increment");
    Ok(())
}

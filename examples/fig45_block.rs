//! The paper's Fig. 4-5: the block held only by the rigid foundation (K semi-definite),
//! Q1 = 100 MPa, Q2 alternating +-100 MPa, 300 cycles of 8 increments
//! (`examples/scenes/fig45_block.toml`), results in `out/fig45_block`. Prints the state
//! when Q2 passes -100 MPa in cycles 1, 100, 200, 300 and the dissipation per cycle.
//!
//!     cargo run --release --example fig45_block [-- --quick]   (--quick: 5 cycles)
use fretting_examples as common;

use fretting::run::Run;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let mut run = Run::from_file(Path::new("examples/scenes/fig45_block.toml"), quick, None)?;
    let cycles = run.scene.program.cycles();
    let mut rows = Vec::new();
    let mut dissipation = vec![0.0f64; cycles + 1];
    let mut worn = vec![0.0f64; cycles + 1];
    let mut balance = 0.0f64;
    let dir = if quick { "out/fig45_block_quick" } else { "out/fig45_block" };
    let summary = common::execute(&mut run, dir, |r, step| {
        let s = &r.solver;
        let st = s.state();
        dissipation[step.cycle] += st.last.dissipation;
        worn[step.cycle] += st.last.worn_volume;
        let q1 = step.to.amplitudes[0] * 0.1 * 0.1;
        if q1 > 0.0 {
            balance = balance.max((s.summary().force[0] - q1).abs() / q1);
        }
        if step.ramp == 1 && step.ramp_end && [1, 100, 200, 300, cycles].contains(&step.cycle) {
            rows.push(format!(
                "{} | {:.1} | {:.1} | {:.3e} | {:.3e} | {:.3e}",
                step.cycle,
                s.summary().max_pressure * 1e-6,
                s.pressure()[0] * 1e-6,
                s.summary().stick_area,
                s.summary().worn_volume,
                st.wear.iter().fold(0.0f64, |a, b| a.max(*b))
            ));
        }
    })?;
    print!("{summary}");
    println!("largest |sum P_n - Q1 A| / (Q1 A) over the run: {balance:.2e}");
    println!("at Q2 = -100 MPa: cycle | max pressure (MPa) | pressure at s = t = 0 (MPa) | stick area (m^2) | worn volume (m^3) | max wear gap (m)");
    rows.dedup();
    rows.iter().for_each(|r| println!("{r}"));
    println!("cycle | friction work in the cycle (J) | volume worn in the cycle (m^3)");
    for c in [1, 2, 10, 100, 200, 300].into_iter().filter(|&c| c <= cycles) {
        println!("{c} | {:.4} | {:.3e}", dissipation[c], worn[c]);
    }
    println!("paper: a plateau in the stick area dropping to zero in the slip zone; wear rate and dissipation almost zero after 300 cycles; 10 Newton iterations per increment and 13 line searches per iteration, about 3 minutes per increment");
    Ok(())
}

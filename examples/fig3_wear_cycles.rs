//! The paper's Fig. 3: punch 3 indented 0.07 mm for 500 cycles of 20 increments with
//! k = 1e-8 1/Pa (`examples/scenes/fig3_paper.toml`), results in `out/fig3_wear_cycles`.
//! Prints the ratio of each cycle's maximum pressure (at full indentation) to the first
//! cycle's: the paper reports almost four after 500 cycles, and zero pressure in the slip zone.
//!
//!     cargo run --release --example fig3_wear_cycles [-- --quick]   (--quick: 5 cycles)
use fretting_examples as common;

use fretting::run::Run;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let mut run = Run::from_file(Path::new("examples/scenes/fig3_paper.toml"), quick, None)?;
    let mut peak = vec![0.0f64; run.scene.program.cycles() + 1];
    // At full indentation: the pressure where the wear gap is largest (the slip zone).
    let mut worn_zone = vec![0.0f64; peak.len()];
    let dir = if quick { "out/fig3_wear_cycles_quick" } else { "out/fig3_wear_cycles" };
    let summary = common::execute(&mut run, dir, |r, step| {
        peak[step.cycle] = peak[step.cycle].max(r.solver.summary().max_pressure);
        if step.ramp == 0 && step.ramp_end {
            let st = r.solver.state();
            let wmax = st.wear.iter().fold(0.0f64, |a, b| a.max(*b));
            let p = r.solver.pressure();
            worn_zone[step.cycle] = (0..p.len())
                .filter(|&i| st.wear[i] >= 0.5 * wmax && wmax > 0.0)
                .map(|i| p[i])
                .fold(0.0, f64::max);
        }
    })?;
    print!("{summary}");
    println!("cycle | max pressure (MPa) | ratio to cycle 1 | max pressure where wear >= half its max (MPa)");
    let n = peak.len() - 1;
    for c in [1, 2, 5, 10, 50, 100, 200, 300, 400, 500].into_iter().filter(|&c| c <= n) {
        println!(
            "{c} | {:.1} | {:.3} | {:.1}",
            peak[c] * 1e-6,
            peak[c] / peak[1],
            worn_zone[c] * 1e-6
        );
    }
    if n >= 10 {
        let k = n - n / 10;
        println!(
            "change of the ratio over the last 10 % of cycles: {:.3} -> {:.3}",
            peak[k] / peak[1],
            peak[n] / peak[1]
        );
    }
    println!("paper: hump in the stick zone almost 4 times the first cycle's maximum after 500 cycles, pressure in the slip zone near zero");
    Ok(())
}

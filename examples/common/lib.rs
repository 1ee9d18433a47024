//! Shared by the examples (each `use fretting_examples as common;`) and the stability
//! tests: the numerical study's methods and measured runs, the `fretting` program's
//! plots and charts, and running a scene with its plots.
pub use fretting_cli::plot;
pub mod study;

use fretting::program::Step;
use fretting::run::{Event, Run, RunOptions};
use std::path::Path;

/// Runs `run`'s program with outputs in `dir` (no progress line, replacing an older run), calling `observe`
/// after each increment, then draws the run's plots; returns the summary.
pub fn execute(
    run: &mut Run,
    dir: &str,
    mut observe: impl FnMut(&Run, &Step),
) -> Result<String, fretting::Error> {
    // The examples own their folders under out/: each run replaces the last.
    let summary = run.execute(
        Path::new(dir),
        &RunOptions { replace: true, ..Default::default() },
        &mut |r, e| {
            if let Event::Increment(step) = e {
                observe(r, step)
            }
        },
    )?;
    plot::render(Path::new(dir), run.scene.file.output.plot_ramp)?;
    Ok(summary)
}

//! Issue 16, item 1: is the wear evolution of Fig. 3 converged in time? The paper's
//! scene (`examples/scenes/fig3_wear_cycles.toml`: punch 3, mu = 0.3, k = 1e-8 1/Pa)
//! with N increments per cycle (N/2 indenting to 0.07 mm, N/2 withdrawing) for C cycles;
//! per cycle the hump ratio, the cycle's largest pressure over cycle 1's. Writes the
//! ratios per cycle and per N (`wear_convergence.csv`, `wear_convergence_runs.csv`), a
//! chart of the ratio against the cycle for every N and one of the last cycle's ratio
//! against 1/N with the Richardson extrapolation of the three finest N
//! (`wear_convergence.png`, `wear_convergence_limit.png`), in `docs/` (`out/` with --quick).
//!
//!     cargo run --release --example wear_convergence [-- --quick] [--cycles C] [--steps 10,20,40,80,160] [--patch P]
//!
//! `--patch P`: P x P elements on the contact patch (the paper's 10), files tagged `_pP`;
//! `--half-space`: an elastic half-space under the patch instead of the block (`_hsP`).
//!
//! `--quick`: 20 cycles of N = 10, 20, 40.
mod common;

use fretting::run::{Event, Run, RunOptions};
use fretting::scene::Scene;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The scene's text with `n` increments per cycle, `cycles` cycles and `patch` x
/// `patch` elements on the contact patch (the grading outside starts at the patch's
/// element size, as the paper's mesh does at 10).
fn scene_text(base: &str, n: usize, cycles: usize, patch: usize) -> Result<String, String> {
    let (load, unload) = ("{ increments = 10, indentation = 7e-5 }", "{ increments = 10, indentation = 0.0 }");
    let (fine, first, last) = ("{ to = 0.1, elements = 10 }", "first = 0.01 }", "last = 0.01 }");
    if [load, unload, "repeat = 500", fine, first, last].iter().any(|k| !base.contains(k)) {
        return Err("examples/scenes/fig3_wear_cycles.toml no longer has the ramps and mesh keys this study edits".into());
    }
    let (half, h) = (n / 2, 0.1 / patch as f64);
    let text = base
        .replace(load, &format!("{{ increments = {half}, indentation = 7e-5 }}"))
        .replace(unload, &format!("{{ increments = {half}, indentation = 0.0 }}"))
        .replace("repeat = 500", &format!("repeat = {cycles}"));
    // The paper's mesh stays the file's, to the bit.
    Ok(if patch == 10 { text } else { text.replace(fine, &format!("{{ to = 0.1, elements = {patch} }}")).replace(first, &format!("first = {h:e} }}")).replace(last, &format!("last = {h:e} }}")) })
}

/// The same study on an elastic half-space instead of the 1 m block: the scene's
/// contact, solver and program on a `patch` x `patch` grid of the 0.1 m patch, quarter
/// model.
fn half_space_text(fe: &str, patch: usize) -> Result<String, String> {
    let (Some(contact), Some(body)) = (fe.find("[solver]"), fe.find("[body]")) else { return Err("fig3_wear_cycles.toml: no [body] or [solver]".into()) };
    let (head, rest) = (&fe[..body], &fe[contact..]);
    let rest = rest.replace("face = \"zmax\"\n", "").replace("region = [[0.0, 0.1], [0.0, 0.1]]   # m", &format!("region = [[0.0, 0.1], [0.0, 0.1]]   # m\nelements = [{patch}, {patch}]"));
    if !rest.contains("elements = [") {
        return Err("fig3_wear_cycles.toml: the contact region this study edits is gone".into());
    }
    Ok(format!("{head}[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\nsymmetry = [\"xmin\", \"ymin\"]\n\n{rest}"))
}

/// One run: the largest pressure of each cycle (index 0 unused), seconds, Newton iterations.
fn run(text: &str, dir: &Path) -> Result<(Vec<f64>, f64, usize), Box<dyn std::error::Error>> {
    let t0 = Instant::now();
    let mut run = Run::new(Scene::parse_in(text, Path::new("examples/scenes"))?, text)?;
    let mut peak = vec![0.0f64; run.scene.program.cycles() + 1];
    run.execute(dir, &RunOptions { replace: true, ..Default::default() }, &mut |r, e| {
        if let Event::Increment(step) = e {
            peak[step.cycle] = peak[step.cycle].max(r.solver.summary().max_pressure);
        }
    })?;
    Ok((peak, t0.elapsed().as_secs_f64(), run.totals.iterations))
}

/// Richardson's extrapolation of values at steps h, h/2, h/4: the observed order and
/// the limit, when the differences shrink monotonically.
fn richardson(r: [f64; 3]) -> Option<(f64, f64)> {
    let (d1, d2) = (r[1] - r[0], r[2] - r[1]);
    if d1 == 0.0 || d2 == 0.0 || d1.signum() != d2.signum() || d2.abs() >= d1.abs() {
        return None;
    }
    let p = (d1 / d2).log2();
    Some((p, r[2] + d2 / (2f64.powf(p) - 1.0)))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let value = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let cycles: usize = value("--cycles").map(|v| v.parse()).transpose()?.unwrap_or(if quick { 20 } else { 500 });
    let steps: Vec<usize> = match value("--steps") {
        Some(v) => v.split(',').map(|s| s.trim().parse()).collect::<Result<_, _>>()?,
        None if quick => vec![10, 20, 40],
        None => vec![10, 20, 40, 80, 160],
    };
    let patch: usize = value("--patch").map(|v| v.parse()).transpose()?.unwrap_or(10);
    if patch == 0 {
        return Err("--patch: at least one element on the patch".into());
    }
    let half_space = args.iter().any(|a| a == "--half-space");
    // Files of another patch than the paper's carry its size; of the half-space, "hs".
    let tag = match (half_space, patch) {
        (true, p) => format!("_hs{p}"),
        (false, 10) => String::new(),
        (false, p) => format!("_p{p}"),
    };
    if let Some(n) = steps.iter().find(|&&n| n < 2 || n % 2 != 0) {
        return Err(format!("--steps: {n} increments per cycle cannot be split into two equal ramps").into());
    }
    let base = std::fs::read_to_string("examples/scenes/fig3_wear_cycles.toml")?;
    let dir = if quick { "out" } else { "docs" };
    std::fs::create_dir_all(dir)?;
    let mut ratios: Vec<Vec<f64>> = vec![];
    let mut runs = String::from("increments_per_cycle,cycles,ratio_last_cycle,ratio_cycle_100,seconds,newton_iterations\n");
    for &n in &steps {
        let text = scene_text(&base, n, cycles, patch)?;
        let text = if half_space { half_space_text(&text, patch)? } else { text };
        let (peak, seconds, iterations) = run(&text, &Path::new("out/wear_convergence").join(format!("n{n}{tag}")))?;
        let ratio: Vec<f64> = peak.iter().map(|p| p / peak[1]).collect();
        let at100 = ratio.get(100).copied().unwrap_or(f64::NAN);
        println!("{n} increments per cycle: ratio {:.4} after {cycles} cycles ({at100:.4} at cycle 100), {seconds:.1} s, {iterations} Newton iterations", ratio[cycles]);
        writeln!(runs, "{n},{cycles},{:.6},{at100:.6},{seconds:.2},{iterations}", ratio[cycles])?;
        ratios.push(ratio);
    }
    let mut csv = String::from("cycle");
    steps.iter().for_each(|n| write!(csv, ",ratio_n{n}").unwrap());
    csv.push('\n');
    for c in 1..=cycles {
        write!(csv, "{c}")?;
        ratios.iter().for_each(|r| write!(csv, ",{:.6}", r[c]).unwrap());
        csv.push('\n');
    }
    std::fs::write(format!("{dir}/wear_convergence{tag}.csv"), csv)?;
    std::fs::write(format!("{dir}/wear_convergence_runs{tag}.csv"), &runs)?;
    let last: Vec<f64> = ratios.iter().map(|r| r[cycles]).collect();
    let extrapolated = (steps.len() >= 3).then(|| richardson([last[last.len() - 3], last[last.len() - 2], last[last.len() - 1]])).flatten();
    match extrapolated {
        Some((p, limit)) => println!("Richardson over N = {:?}: observed order {p:.2}, limit of the ratio after {cycles} cycles {limit:.4}", &steps[steps.len() - 3..]),
        None if steps.len() < 3 => println!("Richardson needs three step counts"),
        None => println!("Richardson: the last three ratios do not converge monotonically ({:?})", &last[last.len() - 3..]),
    }
    let stamp = common::study::machine_and_commit();
    let series: Vec<(String, Vec<(f64, f64)>)> = steps.iter().zip(&ratios).map(|(n, r)| (format!("{n} increments per cycle"), (1..=cycles).map(|c| (c as f64, r[c])).collect())).collect();
    common::plot::chart(
        Path::new(&format!("{dir}/wear_convergence{tag}.png")),
        &common::plot::Chart {
            title: "Fig. 3: hump ratio (largest pressure of the cycle / cycle 1's) against the cycle",
            caption: &format!("punch 3, mu = 0.3, k = 1e-8 1/Pa, {}, {patch} x {patch} elements on the patch (the paper: the block, 10); {stamp}", if half_space { "half-space" } else { "1 m block" }),
            x: "cycle",
            y: "ratio to cycle 1",
            lines: true,
            ..Default::default()
        },
        &series,
    )?;
    let mut limit_series = vec![(format!("after {cycles} cycles"), steps.iter().zip(&last).map(|(n, r)| (1.0 / *n as f64, *r)).collect::<Vec<_>>())];
    if let Some((p, limit)) = extrapolated {
        limit_series.push((format!("Richardson limit (order {p:.2})"), vec![(0.0, limit)]));
    }
    common::plot::chart(
        Path::new(&format!("{dir}/wear_convergence_limit{tag}.png")),
        &common::plot::Chart {
            title: &format!("Fig. 3: hump ratio after {cycles} cycles against the time step"),
            caption: &format!("x = 1 / increments per cycle; {stamp}"),
            x: "1 / increments per cycle",
            y: "ratio to cycle 1",
            lines: true,
            points: true,
            ..Default::default()
        },
        &limit_series,
    )?;
    println!("wrote {dir}/wear_convergence{tag}.csv, {dir}/wear_convergence_runs{tag}.csv, {dir}/wear_convergence{tag}.png, {dir}/wear_convergence_limit{tag}.png");
    Ok(())
}

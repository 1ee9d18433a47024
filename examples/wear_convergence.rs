//! Issue 16, item 1: is the wear evolution of Fig. 3 converged in time? The paper's
//! scene (`examples/scenes/fig3_paper.toml`: punch 3, mu = 0.3, k = 1e-8 1/Pa)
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
//! `--half-space`: an elastic half-space under the patch instead of the block (`_hsP`),
//! with `--compliance dense|fft` its W (default: the scene's automatic choice).
//!
//! Every run also reports, at the last cycle's full indentation against cycle 1's, the
//! largest pressure averaged over 10 mm cells (the paper's element: each node's force
//! shared among the cells its trapezoidal area overlaps) and the normal force, and the
//! worn volume, scar depth and stick area, and the share of the worn volume that nodes
//! wore in the increment they came into contact (`wear_convergence_runs*.csv`).
//! `--mesh P1,P2,..`: the mesh study instead, every P x P patch at every N of `--steps`
//! (`wear_convergence_mesh[_hs].csv` and `.png`), with the worn volume's Richardson limit
//! in time on every patch and of those in the element size (`wear_convergence_mesh_worn*`);
//! with `--reuse` the rows of that CSV already computed with the same settings (patch, N,
//! cycles, the file's tag) are taken instead of run again (a finer patch added to a study).
//! `--entry interpolated`: the scene's `[solver] contact-entry` (files tagged `_interpolated`),
//! `--wear-rule trapezoidal` its `wear-rule` (`_trapezoidal`);
//! `--cycles C` other than the default tags the files `_cC`; `--tolerance "relative = 1e-10"`
//! replaces the scene's Newton tolerance (the paper's absolute theta), files `_tol...`.
//! `--block`: the same studies of Fig. 4-5 (`examples/scenes/fig45_block.toml`, 300
//! cycles; N = 8, 16, 32, 64 increments per cycle split 1:2:1 as the scene's; measured
//! at Q2 = -100 MPa; `--mesh E` gives E^3 elements), files tagged `_block`.
//!
//! `--quick`: 20 cycles of N = 10, 20, 40 (the block: 5 cycles of 8, 16).
use fretting_examples as common;

use fretting::convergence::extrapolate;
use fretting::run::{Event, Run, RunOptions};
use fretting::scene::Scene;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The scene's text with `n` increments per cycle, `cycles` cycles and `patch` x
/// `patch` elements on the contact patch (the grading outside starts at the patch's
/// element size, as the paper's mesh does at 10).
fn scene_text(base: &str, n: usize, cycles: usize, patch: usize) -> Result<String, String> {
    let (load, unload) =
        ("{ increments = 10, indentation = 7e-5 }", "{ increments = 10, indentation = 0.0 }");
    let (fine, first, last) = ("{ to = 0.1, elements = 10 }", "first = 0.01 }", "last = 0.01 }");
    if [load, unload, "repeat = 500", fine, first, last].iter().any(|k| !base.contains(k)) {
        return Err("examples/scenes/fig3_paper.toml no longer has the ramps and mesh keys this study edits".into());
    }
    let (half, h) = (n / 2, 0.1 / patch as f64);
    let text = base
        .replace(load, &format!("{{ increments = {half}, indentation = 7e-5 }}"))
        .replace(unload, &format!("{{ increments = {half}, indentation = 0.0 }}"))
        .replace("repeat = 500", &format!("repeat = {cycles}"));
    // The paper's mesh stays the file's, to the bit.
    Ok(if patch == 10 {
        text
    } else {
        text.replace(fine, &format!("{{ to = 0.1, elements = {patch} }}"))
            .replace(first, &format!("first = {h:e} }}"))
            .replace(last, &format!("last = {h:e} }}"))
    })
}

/// Fig. 4-5's scene with `n` increments per cycle (a quarter to +100 MPa, a half to
/// -100 MPa, a quarter back, as the scene's 2, 4, 2), `cycles` cycles and `e`^3 elements.
fn block_text(base: &str, n: usize, cycles: usize, e: usize) -> Result<String, String> {
    let ramps = [
        "{ increments = 2, loads = { Q2 = 1e8 } }",
        "{ increments = 4, loads = { Q2 = -1e8 } }",
        "{ increments = 2, loads = { Q2 = 0.0 } }",
    ];
    let mesh = "segments = [{ to = 0.1, elements = 10 }]";
    if ramps.iter().chain([&mesh, &"repeat = 300"]).any(|k| !base.contains(k))
        || base.matches(mesh).count() != 3
    {
        return Err("examples/scenes/fig45_block.toml no longer has the ramps and mesh keys this study edits".into());
    }
    let mut text = base
        .replace("repeat = 300", &format!("repeat = {cycles}"))
        .replace(mesh, &format!("segments = [{{ to = 0.1, elements = {e} }}]"));
    for (r, k) in ramps.iter().zip([n / 4, n / 2, n / 4]) {
        text = text.replace(
            r,
            &r.replacen(
                &format!("increments = {}", if r.contains("-1e8") { 4 } else { 2 }),
                &format!("increments = {k}"),
                1,
            ),
        );
    }
    Ok(text)
}

/// The same study on an elastic half-space instead of the 1 m block: the scene's
/// contact, solver and program on a `patch` x `patch` grid of the 0.1 m patch, quarter
/// model.
fn half_space_text(fe: &str, patch: usize, compliance: Option<&str>) -> Result<String, String> {
    let (Some(contact), Some(body)) = (fe.find("[solver]"), fe.find("[body]")) else {
        return Err("fig3_wear_cycles.toml: no [body] or [solver]".into());
    };
    let (head, rest) = (&fe[..body], &fe[contact..]);
    let rest = rest.replace("face = \"zmax\"\n", "").replace(
        "region = [[0.0, 0.1], [0.0, 0.1]]   # m",
        &format!("region = [[0.0, 0.1], [0.0, 0.1]]   # m\nelements = [{patch}, {patch}]"),
    );
    if !rest.contains("elements = [") {
        return Err("fig3_wear_cycles.toml: the contact region this study edits is gone".into());
    }
    let compliance = compliance.map(|c| format!("compliance = \"{c}\"\n")).unwrap_or_default();
    Ok(format!("{head}[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\nsymmetry = [\"xmin\", \"ymin\"]\n{compliance}\n{rest}"))
}

/// The side (m) of the cells over which `Full::cell` averages the pressure: the paper's
/// element on the patch, so that every mesh studied resolves it.
const CELL: f64 = 0.01;

/// Measures at the cycle's measuring point (Fig. 3: full indentation, the end of the
/// first ramp; Fig. 4-5: Q2 = -100 MPa, the end of the second).
#[derive(Clone, Copy, Default)]
struct Full {
    /// Largest nodal pressure `P_n / I_i` (Pa).
    node: f64,
    /// Largest pressure averaged over the `CELL` x `CELL` squares of the patch (Pa):
    /// each node's force shared among the cells its trapezoidal area overlaps.
    cell: f64,
    /// Normal force of the modelled quarter (N).
    force: f64,
    stick_area: f64,
    worn_volume: f64,
    max_wear: f64,
    /// The share of the volume worn up to this cycle that nodes wore in the increment
    /// they came into contact (open at its start): their slip ū counts the whole
    /// increment's tangential motion, also the part before they touched.
    entry: f64,
}

/// For every contact node, the `CELL` squares its trapezoidal area `I_i` overlaps and
/// the fraction of `I_i` in each; and the number of cells.
fn cell_shares(st: &[[f64; 2]]) -> (Vec<Vec<(usize, f64)>>, usize) {
    // The node lines along each axis and each node's share of them (its trapezoid).
    let axis = |k: usize| {
        let mut c: Vec<f64> = st.iter().map(|p| p[k]).collect();
        c.sort_by(f64::total_cmp);
        c.dedup();
        c
    };
    let (s, t) = (axis(0), axis(1));
    let span = |c: &[f64], a: usize| {
        (
            (if a == 0 { c[0] } else { 0.5 * (c[a - 1] + c[a]) }),
            (if a + 1 == c.len() { c[a] } else { 0.5 * (c[a] + c[a + 1]) }),
        )
    };
    let cells = |c: &[f64]| (((c[c.len() - 1] - c[0]) / CELL).round() as usize).max(1);
    let (ns, nt) = (cells(&s), cells(&t));
    // The cells along one axis an interval overlaps, with the fraction of the interval.
    let overlaps = |(lo, hi): (f64, f64), origin: f64, n: usize| -> Vec<(usize, f64)> {
        (0..n)
            .filter_map(|k| {
                let (a, b) = (origin + k as f64 * CELL, origin + (k + 1) as f64 * CELL);
                let o = hi.min(b) - lo.max(a);
                (o > 1e-12 * CELL).then(|| (k, o / (hi - lo)))
            })
            .collect()
    };
    let shares = st
        .iter()
        .map(|p| {
            let a = s.partition_point(|&x| x < p[0]);
            let b = t.partition_point(|&x| x < p[1]);
            let (os, ot) = (overlaps(span(&s, a), s[0], ns), overlaps(span(&t, b), t[0], nt));
            os.iter()
                .flat_map(|&(i, fi)| ot.iter().map(move |&(j, fj)| (i + ns * j, fi * fj)))
                .collect()
        })
        .collect();
    (shares, ns * nt)
}

/// A run's largest pressure per cycle, measures per cycle, seconds, Newton iterations.
type Measured = (Vec<f64>, Vec<Full>, f64, usize);

/// One run: the largest pressure of each cycle and the measures at the end of each
/// cycle's ramp `ramp` (index 0 unused), seconds, Newton iterations.
fn run(text: &str, dir: &Path, ramp: usize) -> Result<Measured, Box<dyn std::error::Error>> {
    let t0 = Instant::now();
    let mut run = Run::new(Scene::parse_in(text, Path::new("examples/scenes"))?, text)?;
    let cycles = run.scene.program.cycles();
    let (mut peak, mut full) = (vec![0.0f64; cycles + 1], vec![Full::default(); cycles + 1]);
    let surface = &run.scene.model.surface;
    let ((shares, n_cells), weights) = (cell_shares(&surface.st), surface.weights.clone());
    run.execute(dir, &RunOptions { replace: true, ..Default::default() }, &mut |r, e| {
        if let Event::Increment(step) = e {
            let summary = r.solver.summary();
            peak[step.cycle] = peak[step.cycle].max(summary.max_pressure);
            if step.ramp == ramp && step.ramp_end {
                let p = &r.solver.state().p;
                let mut force = vec![0.0; n_cells];
                for (i, node) in shares.iter().enumerate() {
                    node.iter().for_each(|&(c, f)| force[c] += f * p[3 * i]);
                }
                full[step.cycle] = Full {
                    node: (0..weights.len()).map(|i| p[3 * i] / weights[i]).fold(0.0, f64::max),
                    cell: force.iter().fold(0.0f64, |a, f| a.max(f / (CELL * CELL))),
                    force: summary.force[0],
                    stick_area: summary.stick_area,
                    worn_volume: summary.worn_volume,
                    max_wear: summary.max_wear,
                    entry: r.totals.entry_worn_volume / r.totals.worn_volume.max(f64::MIN_POSITIVE),
                };
            }
        }
    })?;
    Ok((peak, full, t0.elapsed().as_secs_f64(), run.totals.iterations))
}

/// The scene a study edits.
struct Case {
    name: &'static str,
    /// Prefix of the files' tag.
    tag: &'static str,
    /// The ramp of each cycle at whose end the measures are taken, and what it is.
    ramp: usize,
    at: &'static str,
}

impl Case {
    fn setting(&self, half_space: bool) -> String {
        match (self.tag, half_space) {
            ("", false) => "punch 3, mu = 0.3, k = 1e-8 1/Pa, the 1 m block".into(),
            ("", true) => "punch 3, mu = 0.3, k = 1e-8 1/Pa, a half-space".into(),
            _ => "the block held by the foundation, mu = 0.4, k = 1e-10 1/Pa, at Q2 = -100 MPa"
                .into(),
        }
    }
}

/// The columns `measures` writes.
const MEASURES_HEADER: &str = "cell_ratio_last_cycle,force_ratio_last_cycle,node_at_full_MPa,cell_at_full_MPa,force_at_full_N,stick_area_m2,worn_volume_m3,max_wear_m,entry_share";

/// The last cycle's measures at full indentation, the ratios to cycle 1's: CSV fields.
fn measures(full: &[Full], cycles: usize) -> String {
    let (f, f1) = (full[cycles], full[1]);
    format!(
        "{:.6},{:.6},{:.3},{:.3},{:.6e},{:.6e},{:.6e},{:.6e},{:.4}",
        f.cell / f1.cell,
        f.force / f1.force,
        f.node * 1e-6,
        f.cell * 1e-6,
        f.force,
        f.stick_area,
        f.worn_volume,
        f.max_wear,
        f.entry
    )
}

/// A row of an earlier mesh study's CSV: the hump ratios (nodal, cells), the force
/// ratio and the worn volume, and the row as written.
struct Row {
    ratios: [f64; 3],
    worn_volume: f64,
    line: String,
}

/// A mesh study's row key: patch, increments per cycle, cycles.
type RowKey = (usize, usize, usize);

/// The rows of `path` (a mesh study's CSV) by (patch, increments per cycle, cycles);
/// none when it does not exist.
fn earlier_rows(path: &str) -> Result<HashMap<RowKey, Row>, Box<dyn std::error::Error>> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(Default::default()) };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let column = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| format!("{path}: no column {name}"))
    };
    let [patch, n, cycles, node, cell, force, worn] = [
        "patch",
        "increments_per_cycle",
        "cycles",
        "ratio_last_cycle",
        "cell_ratio_last_cycle",
        "force_ratio_last_cycle",
        "worn_volume_m3",
    ]
    .map(column);
    let (patch, n, cycles, node, cell, force, worn) =
        (patch?, n?, cycles?, node?, cell?, force?, worn?);
    let mut rows = std::collections::HashMap::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| {
            f.get(k)
                .ok_or_else(|| format!("{path}: short row {line}"))
                .and_then(|v| v.parse::<f64>().map_err(|e| format!("{path}: {v}: {e}")))
        };
        let key = (num(patch)? as usize, num(n)? as usize, num(cycles)? as usize);
        rows.insert(
            key,
            Row {
                ratios: [num(node)?, num(cell)?, num(force)?],
                worn_volume: num(worn)?,
                line: line.to_string(),
            },
        );
    }
    Ok(rows)
}

/// The mesh study: every patch size at every step count, the last cycle's measures
/// against the element size (`wear_convergence_mesh[_hs].csv` and `.png`). With `reuse`
/// the rows of the existing CSV (same settings: the file's tag) are taken instead of
/// computed again.
// The study's grid and switches, as its command line gives them.
#[allow(clippy::too_many_arguments)]
fn mesh_study(
    case: &Case,
    tag: &str,
    patches: &[usize],
    steps: &[usize],
    cycles: usize,
    half_space: bool,
    dir: &str,
    reuse: bool,
    text_of: &dyn Fn(usize, usize) -> Result<String, String>,
) -> Result<(), Box<dyn std::error::Error>> {
    let path = format!("{dir}/wear_convergence_mesh{tag}.csv");
    let earlier = if reuse { earlier_rows(&path)? } else { Default::default() };
    let mut csv = format!("patch,element_mm,increments_per_cycle,cycles,ratio_last_cycle,{MEASURES_HEADER},seconds,newton_iterations\n");
    let (at, element_mm) = (case.at, |patch: usize| 100.0 / patch as f64);
    let mut series: Vec<(String, Vec<(f64, f64)>)> = vec![];
    // The worn volume at the last cycle's measuring point, by step count and patch.
    let mut worn: Vec<Vec<f64>> = vec![];
    for &n in steps {
        let mut curves = [vec![], vec![], vec![]];
        worn.push(vec![]);
        for &patch in patches {
            let h = element_mm(patch);
            let (ratios, worn_volume) = match earlier.get(&(patch, n, cycles)) {
                Some(row) => {
                    println!("{patch} x {patch} elements, {n} increments per cycle, {cycles} cycles: taken from {path}");
                    writeln!(csv, "{}", row.line)?;
                    (row.ratios, row.worn_volume)
                }
                None => {
                    let (peak, full, seconds, iterations) = run(
                        &text_of(n, patch)?,
                        &Path::new("out/wear_convergence").join(format!("mesh_n{n}_p{patch}{tag}")),
                        case.ramp,
                    )?;
                    let (node, cell, force) = (
                        peak[cycles] / peak[1],
                        full[cycles].cell / full[1].cell,
                        full[cycles].force / full[1].force,
                    );
                    println!(
                        "{patch} x {patch} elements ({h:.2} mm), {n} increments per cycle, at {at} of cycle {cycles}: nodal hump ratio {node:.4}, cell-averaged {cell:.4}, normal force {force:.4}, worn volume {:.6e} m^3 ({:.1} % in contact-entry increments), max wear {:.6e} m; {seconds:.1} s",
                        full[cycles].worn_volume, 100.0 * full[cycles].entry, full[cycles].max_wear
                    );
                    writeln!(
                        csv,
                        "{patch},{h:.4},{n},{cycles},{node:.6},{},{seconds:.2},{iterations}",
                        measures(&full, cycles)
                    )?;
                    ([node, cell, force], full[cycles].worn_volume)
                }
            };
            for (c, v) in curves.iter_mut().zip(ratios) {
                c.push((h, v));
            }
            worn.last_mut().unwrap().push(worn_volume);
        }
        for (name, c) in [
            "largest nodal pressure",
            &format!("pressure over {} mm cells", CELL * 1e3),
            "normal force",
        ]
        .iter()
        .zip(curves)
        {
            series.push((format!("{name}, N = {n}"), c));
        }
    }
    std::fs::write(&path, csv)?;
    let stamp = common::study::machine_and_commit();
    common::plot::chart(
        Path::new(&format!("{dir}/wear_convergence_mesh{tag}.png")),
        &common::plot::Chart {
            title: &format!(
                "{} at {at} of cycle {cycles} against the element size on the patch",
                case.name
            ),
            caption: &format!(
                "ratios to cycle 1 at {at}, {}; N increments per cycle; {stamp}",
                if half_space { "half-space" } else { "FE body" }
            ),
            x: "element size on the patch (mm)",
            y: "ratio to cycle 1",
            lines: true,
            points: true,
            ..Default::default()
        },
        &series,
    )?;
    // The worn volume's limit in time on every patch, then that limit's in space.
    let mut worn_series: Vec<(String, Vec<(f64, f64)>)> = steps
        .iter()
        .zip(&worn)
        .map(|(n, w)| {
            (format!("N = {n}"), patches.iter().zip(w).map(|(&p, &v)| (element_mm(p), v)).collect())
        })
        .collect();
    let mut limits_csv = String::from("patch,element_mm,worn_volume_limit_m3,observed_order\n");
    let in_time: Vec<Option<(f64, f64)>> = (0..patches.len())
        .map(|j| extrapolate(steps, &worn.iter().map(|w| w[j]).collect::<Vec<_>>()))
        .collect();
    if steps.len() < 3 {
        println!("the worn volume's limits in time need three step counts");
    }
    for (&patch, e) in patches.iter().zip(&in_time) {
        match e {
            Some((p, limit)) => {
                println!("{patch} x {patch}: worn volume at {at} of cycle {cycles}, limit in time {limit:.6e} m^3 (observed order {p:.2} over N = {:?})", &steps[steps.len() - 3..]);
                writeln!(limits_csv, "{patch},{:.4},{limit:.6e},{p:.3}", element_mm(patch))?;
            }
            None if steps.len() < 3 => {}
            None => println!("{patch} x {patch}: the worn volume does not converge monotonically over the last three N in a constant ratio"),
        }
    }
    // At each N the limit in space alone (the time error left in it).
    for (n, w) in steps.iter().zip(&worn) {
        match extrapolate(patches, w) {
            Some((p, limit)) => {
                println!("worn volume at {at} of cycle {cycles}, N = {n}: limit in space {limit:.6e} m^3 (observed order in the element size {p:.2} over {:?})", &patches[patches.len() - 3..]);
                writeln!(limits_csv, "limit in space at N = {n},0,{limit:.6e},{p:.3}")?;
                worn_series.push((format!("limit in space, N = {n} (order {p:.2})"), vec![(0.0, limit)]));
            }
            None if patches.len() >= 3 => println!("worn volume at N = {n}: no monotonic convergence over the last three patches in a constant ratio"),
            None => {}
        }
    }
    if let Some(limits) = in_time.iter().map(|e| e.map(|(_, l)| l)).collect::<Option<Vec<f64>>>() {
        worn_series.push((
            "limit in time".into(),
            patches.iter().zip(&limits).map(|(&p, &l)| (element_mm(p), l)).collect(),
        ));
        match extrapolate(patches, &limits) {
            Some((p, limit)) => {
                println!("worn volume at {at} of cycle {cycles}, limit in time and space: {limit:.6e} m^3 (observed order in the element size {p:.2} over {:?})", &patches[patches.len() - 3..]);
                writeln!(limits_csv, "limit,0,{limit:.6e},{p:.3}")?;
                worn_series.push((format!("limit in time and space (order {p:.2})"), vec![(0.0, limit)]));
            }
            None => println!("the time limits of the worn volume do not converge monotonically over the last three patches in a constant ratio"),
        }
    }
    std::fs::write(format!("{dir}/wear_convergence_mesh_worn{tag}.csv"), limits_csv)?;
    common::plot::chart(
        Path::new(&format!("{dir}/wear_convergence_mesh_worn{tag}.png")),
        &common::plot::Chart {
            title: &format!("{}: worn volume at {at} of cycle {cycles} against the element size on the patch", case.name),
            caption: &format!("the modelled quarter, {}; N increments per cycle, limits by Richardson's extrapolation; {stamp}", if half_space { "half-space" } else { "FE body" }),
            x: "element size on the patch (mm)",
            y: "worn volume (m^3)",
            lines: true,
            points: true,
            ..Default::default()
        },
        &worn_series,
    )?;
    println!("wrote {dir}/wear_convergence_mesh{tag}.csv, {dir}/wear_convergence_mesh{tag}.png, {dir}/wear_convergence_mesh_worn{tag}.csv, {dir}/wear_convergence_mesh_worn{tag}.png");
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let value =
        |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let block = args.iter().any(|a| a == "--block");
    let case = match block {
        false => Case { name: "Fig. 3", tag: "", ramp: 0, at: "full indentation" },
        true => Case { name: "Fig. 4-5", tag: "_block", ramp: 1, at: "Q2 = -100 MPa" },
    };
    let cycles: usize =
        value("--cycles").map(|v| v.parse()).transpose()?.unwrap_or(match (block, quick) {
            (false, false) => 500,
            (false, true) => 20,
            (true, false) => 300,
            (true, true) => 5,
        });
    let steps: Vec<usize> = match value("--steps") {
        Some(v) => v.split(',').map(|s| s.trim().parse()).collect::<Result<_, _>>()?,
        None => match (block, quick) {
            (false, false) => vec![10, 20, 40, 80, 160],
            (false, true) => vec![10, 20, 40],
            (true, false) => vec![8, 16, 32, 64],
            (true, true) => vec![8, 16],
        },
    };
    let patch: usize = value("--patch").map(|v| v.parse()).transpose()?.unwrap_or(10);
    if patch == 0 {
        return Err("--patch: at least one element on the patch".into());
    }
    let half_space = args.iter().any(|a| a == "--half-space");
    if block && half_space {
        return Err("--block studies the FE block of Fig. 4-5; --half-space is Fig. 3's".into());
    }
    let compliance = value("--compliance");
    if compliance.is_some() && !half_space {
        return Err(
            "--compliance chooses the half-space's W (dense, fft): give --half-space too".into()
        );
    }
    let mesh: Option<Vec<usize>> = value("--mesh")
        .map(|v| v.split(',').map(|s| s.trim().parse()).collect::<Result<_, _>>())
        .transpose()?;
    if mesh.as_ref().is_some_and(|m| m.contains(&0)) {
        return Err("--mesh: at least one element on the patch".into());
    }
    // Files carry what differs from the paper's scene: the entry rule, the tolerance,
    // the cycle count, the patch (the half-space: "hs").
    let entry = value("--entry");
    let rule = value("--wear-rule");
    let tolerance = value("--tolerance");
    let varied = case.tag.to_string()
        + &entry.as_ref().map(|e| format!("_{e}")).unwrap_or_default()
        + &rule.as_ref().map(|r| format!("_{r}")).unwrap_or_default()
        + &tolerance
            .as_ref()
            .map(|t| format!("_tol{}", t.replace([' ', '='], "")))
            .unwrap_or_default()
        + &value("--cycles").filter(|_| !quick).map(|c| format!("_c{c}")).unwrap_or_default();
    let tag = varied.clone()
        + &match (half_space, patch) {
            (true, p) => format!("_hs{p}"),
            (false, 10) => String::new(),
            (false, p) => format!("_p{p}"),
        };
    let parts = if block { 4 } else { 2 };
    if let Some(n) = steps.iter().find(|&&n| n < parts || n % parts != 0) {
        return Err(format!("--steps: {n} increments per cycle cannot be split into the cycle's ramps ({parts} equal parts)").into());
    }
    let base = std::fs::read_to_string(if block {
        "examples/scenes/fig45_block.toml"
    } else {
        "examples/scenes/fig3_paper.toml"
    })?;
    let dir = if quick { "out" } else { "docs" };
    std::fs::create_dir_all(dir)?;
    let text_of = |n: usize, patch: usize| -> Result<String, String> {
        let text = if block {
            block_text(&base, n, cycles, patch)?
        } else {
            scene_text(&base, n, cycles, patch)?
        };
        let text =
            if half_space { half_space_text(&text, patch, compliance.as_deref())? } else { text };
        let paper = "tolerance = { paper-theta = 1e-2 }";
        let text = match &tolerance {
            Some(t) if text.contains(paper) => {
                text.replace(paper, &format!("tolerance = {{ {t} }}"))
            }
            Some(_) => {
                return Err(
                    "the scene's tolerance is not the paper's, which --tolerance replaces".into()
                )
            }
            None => text,
        };
        let keys: String = [("contact-entry", &entry), ("wear-rule", &rule)]
            .iter()
            .filter_map(|(k, v)| v.as_ref().map(|v| format!("{k} = \"{v}\"\n")))
            .collect();
        if keys.is_empty() {
            Ok(text)
        } else if text.contains("[solver]\n") {
            Ok(text.replacen("[solver]\n", &format!("[solver]\n{keys}"), 1))
        } else {
            Err("the scene has no [solver] table for --entry or --wear-rule".into())
        }
    };
    if let Some(patches) = mesh {
        let tag = varied + if half_space { "_hs" } else { "" };
        return mesh_study(
            &case,
            &tag,
            &patches,
            &steps,
            cycles,
            half_space,
            dir,
            args.iter().any(|a| a == "--reuse"),
            &text_of,
        );
    }
    let mut ratios: Vec<Vec<f64>> = vec![];
    let mut runs = format!("increments_per_cycle,cycles,ratio_last_cycle,ratio_cycle_100,{MEASURES_HEADER},seconds,newton_iterations\n");
    for &n in &steps {
        let (peak, full, seconds, iterations) = run(
            &text_of(n, patch)?,
            &Path::new("out/wear_convergence").join(format!("n{n}{tag}")),
            case.ramp,
        )?;
        let ratio: Vec<f64> = peak.iter().map(|p| p / peak[1]).collect();
        let at100 = ratio.get(100).copied().unwrap_or(f64::NAN);
        println!(
            "{n} increments per cycle: ratio {:.4} after {cycles} cycles ({at100:.4} at cycle 100), worn volume {:.6e} m^3 ({:.1} % in contact-entry increments), {seconds:.1} s, {iterations} Newton iterations",
            ratio[cycles],
            full[cycles].worn_volume,
            100.0 * full[cycles].entry
        );
        writeln!(
            runs,
            "{n},{cycles},{:.6},{at100:.6},{},{seconds:.2},{iterations}",
            ratio[cycles],
            measures(&full, cycles)
        )?;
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
    let extrapolated = extrapolate(&steps, &last);
    match extrapolated {
        Some((p, limit)) => println!("Richardson over N = {:?}: observed order {p:.2}, limit of the ratio after {cycles} cycles {limit:.4}", &steps[steps.len() - 3..]),
        None if steps.len() < 3 => println!("Richardson needs three step counts"),
        None => println!("Richardson: the last three ratios do not converge monotonically in a constant refinement ratio ({:?})", &last[last.len() - 3..]),
    }
    let stamp = common::study::machine_and_commit();
    let series: Vec<(String, Vec<(f64, f64)>)> = steps
        .iter()
        .zip(&ratios)
        .map(|(n, r)| {
            (format!("{n} increments per cycle"), (1..=cycles).map(|c| (c as f64, r[c])).collect())
        })
        .collect();
    common::plot::chart(
        Path::new(&format!("{dir}/wear_convergence{tag}.png")),
        &common::plot::Chart {
            title: &format!(
                "{}: hump ratio (largest pressure of the cycle / cycle 1's) against the cycle",
                case.name
            ),
            caption: &format!(
                "{}, {patch} x {patch} elements on the patch (the paper's: 10); {stamp}",
                case.setting(half_space)
            ),
            x: "cycle",
            y: "ratio to cycle 1",
            lines: true,
            ..Default::default()
        },
        &series,
    )?;
    let mut limit_series = vec![(
        format!("after {cycles} cycles"),
        steps.iter().zip(&last).map(|(n, r)| (1.0 / *n as f64, *r)).collect::<Vec<_>>(),
    )];
    if let Some((p, limit)) = extrapolated {
        limit_series.push((format!("Richardson limit (order {p:.2})"), vec![(0.0, limit)]));
    }
    common::plot::chart(
        Path::new(&format!("{dir}/wear_convergence_limit{tag}.png")),
        &common::plot::Chart {
            title: &format!(
                "{}: hump ratio after {cycles} cycles against the time step",
                case.name
            ),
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

//! Error against cost in time (issue 46, item 8): the worn volume at the end of a cyclic
//! scene against the wall time of its run, for fixed steps (10 increments per cycle and
//! up, doubling, every cycle computed), adaptive steps (`stepping = "adaptive"` at
//! accuracies 1e-1 to 1e-2 from the scene's increments) and cycle jumps (`--jump` 1e-2 to
//! 1e-4 at 40 increments per cycle), on Fig. 3 (`fig3_wear_cycles.toml`, 500 cycles), the
//! half-space fretting-wear scene (200) and ball-on-flat (50). Errors are against the
//! scene's finest fixed run (Fig. 3: 320 increments per cycle; the others: 160); the next
//! coarser run's distance from it is printed as the reference's own uncertainty. Contact
//! entry and wear rule are the scenes' defaults (interpolated, trapezoidal). Writes
//! `docs/time_study.csv` and `docs/time_study.png` (`--quick`: 10 cycles, references at
//! 160 and 80, into `out/`). Runs one at a time: read the times on an idle machine.
//!
//!     cargo run --release --example time_study [-- --quick]
//!     cargo run --release --example time_study -- --chart   # redraw the PNG from the CSV
use fretting_examples as common;

use common::plot::{chart, Chart};
use common::study::machine_and_commit;
use fretting::run::{JumpChoice, Run, RunOptions};
use fretting::scene::Scene;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// How one run steps in time.
#[derive(Clone, Copy)]
enum Method {
    /// This many increments per cycle, every cycle computed.
    Fixed(usize),
    /// Adaptive steps at this accuracy from the scene's increments, every cycle computed.
    Adaptive(f64),
    /// Jumps of this tolerance at `JUMP_INCREMENTS` per cycle.
    Jumps(f64),
}

const JUMP_INCREMENTS: usize = 40;

impl Method {
    fn name(self) -> &'static str {
        match self {
            Method::Fixed(_) => "fixed",
            Method::Adaptive(_) => "adaptive",
            Method::Jumps(_) => "jumps",
        }
    }
    fn setting(self) -> String {
        match self {
            Method::Fixed(n) => format!("{n} per cycle"),
            Method::Adaptive(a) => format!("accuracy {a:e}"),
            Method::Jumps(t) => format!("jump {t:e} at {JUMP_INCREMENTS} per cycle"),
        }
    }
}

/// One measured run.
struct Point {
    scene: &'static str,
    method: Method,
    seconds: f64,
    increments: usize,
    worn_volume: f64,
    max_wear: f64,
}

/// The scene's text with its cycles' ramps rescaled to `per_cycle` increments (None:
/// as written), `repeat` capped at `cycles`, and `[solver]` keys set.
fn variant(
    text: &str,
    per_cycle: Option<usize>,
    cycles: Option<usize>,
    solver: &[(&str, toml::Value)],
) -> String {
    let mut t: toml::Table = text.parse().expect("an example scene is TOML");
    for seg in t["program"].as_array_mut().expect("a program").iter_mut() {
        let seg = seg.as_table_mut().expect("a segment");
        if seg["kind"].as_str() != Some("cycles") {
            continue;
        }
        if let (Some(c), Some(r)) = (cycles, seg.get_mut("repeat")) {
            *r = toml::Value::Integer(r.as_integer().unwrap().min(c as i64));
        }
        let ramps = seg["ramps"].as_array_mut().expect("ramps");
        let base: i64 = ramps.iter().map(|r| r["increments"].as_integer().unwrap()).sum();
        if let Some(n) = per_cycle {
            for r in ramps.iter_mut() {
                let inc = &mut r.as_table_mut().unwrap()["increments"];
                let scaled = (inc.as_integer().unwrap() as f64 * n as f64 / base as f64).round();
                *inc = toml::Value::Integer((scaled as i64).max(1));
            }
        }
    }
    let s = t.entry("solver").or_insert(toml::Value::Table(Default::default()));
    for (k, v) in solver {
        s.as_table_mut().unwrap().insert(k.to_string(), v.clone());
    }
    // One snapshot at the end keeps the outputs small.
    let o = t.entry("output").or_insert(toml::Value::Table(Default::default()));
    o.as_table_mut().unwrap().insert("every".into(), toml::Value::Integer(1_000_000_000));
    toml::to_string(&t).expect("TOML out")
}

fn measure(scene: &'static str, method: Method, cycles: Option<usize>, dir: &Path) -> Point {
    let text = std::fs::read_to_string(format!("examples/scenes/{scene}.toml")).expect("scene");
    let (text, jump) = match method {
        Method::Fixed(n) => {
            (variant(&text, Some(n), cycles, &[("stepping", "fixed".into())]), JumpChoice::Off)
        }
        Method::Adaptive(a) => {
            let keys = [("stepping", "adaptive".into()), ("accuracy", a.into())];
            (variant(&text, None, cycles, &keys), JumpChoice::Off)
        }
        Method::Jumps(t) => {
            let keys = [("stepping", "fixed".into())];
            (variant(&text, Some(JUMP_INCREMENTS), cycles, &keys), JumpChoice::Tolerance(t))
        }
    };
    let t0 = Instant::now();
    let mut run =
        Run::new(Scene::parse(&text).expect("the variant parses"), &text).expect("builds");
    let options = RunOptions { replace: true, jump, ..Default::default() };
    run.execute(dir, &options, &mut |_, _| {})
        .unwrap_or_else(|e| panic!("{scene} {}: {e}", method.setting()));
    let seconds = t0.elapsed().as_secs_f64();
    let s = run.solver.state();
    Point {
        scene,
        method,
        seconds,
        increments: run.totals.increments,
        worn_volume: run.solver.summary().worn_volume,
        max_wear: s.wear.iter().fold(0.0, |m: f64, w| m.max(*w)),
    }
}

/// The chart's series from a study's CSV: per scene and method, (seconds, |error|).
fn series_from_csv(text: &str, labels: &[(&str, &str)]) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut series: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for row in text.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        if f[1] == "reference" {
            continue;
        }
        let label = labels.iter().find(|l| l.0 == f[0]).map_or(f[0], |l| l.1);
        let name = format!("{label}, {}", f[1]);
        let point = (f[3].parse().unwrap(), f[7].parse::<f64>().unwrap().abs().max(1e-6));
        match series.iter_mut().find(|s| s.0 == name) {
            Some(s) => s.1.push(point),
            None => series.push((name, vec![point])),
        }
    }
    series
}

const LABELS: [(&str, &str); 3] = [
    ("fig3_wear_cycles", "Fig. 3"),
    ("halfspace_fretting_wear", "half-space wear"),
    ("ball_on_flat", "ball-on-flat"),
];

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    if std::env::args().any(|a| a == "--chart") {
        // Redraw docs/time_study.png from docs/time_study.csv without running.
        let text = std::fs::read_to_string("docs/time_study.csv").expect("docs/time_study.csv");
        draw("docs", &series_from_csv(&text, &LABELS));
        return;
    }
    let (cycles, accuracies, jumps): (_, &[f64], &[f64]) = if quick {
        (Some(10), &[1e-1, 1e-2], &[1e-2, 1e-3])
    } else {
        (None, &[1e-1, 3e-2, 1e-2], &[1e-2, 1e-3, 1e-4])
    };
    let dir = if quick { "out" } else { "docs" };
    let work = Path::new("out/time_study");
    // (scene, label, the reference's increments per cycle)
    let references = if quick { [160, 80, 80] } else { [320, 160, 160] };
    let scenes = LABELS.iter().zip(references).map(|(&(s, l), r)| (s, l, r));
    let mut csv = String::from("scene,method,setting,seconds,increments,worn_volume_m3,max_wear_m,worn_volume_error,max_wear_error\n");
    for (scene, label, reference) in scenes {
        let refp = measure(scene, Method::Fixed(reference), cycles, work);
        let mut points = vec![];
        let fixed = std::iter::successors(Some(10), |n| Some(2 * n)).take_while(|&n| n < reference);
        for n in fixed {
            points.push(measure(scene, Method::Fixed(n), cycles, work));
        }
        for &a in accuracies {
            points.push(measure(scene, Method::Adaptive(a), cycles, work));
        }
        for &t in jumps {
            points.push(measure(scene, Method::Jumps(t), cycles, work));
        }
        let coarser = points.iter().rev().find(|p| matches!(p.method, Method::Fixed(_))).unwrap();
        println!(
            "{label}: reference {} per cycle, worn volume {:.6e} m^3 in {:.1} s; the next coarser ({}) is {:+.3} % from it",
            reference,
            refp.worn_volume,
            refp.seconds,
            coarser.method.setting(),
            100.0 * (coarser.worn_volume / refp.worn_volume - 1.0)
        );
        // Fixed, adaptive, then jumps, as measured.
        for p in &points {
            let m = p.method.name();
            let (ev, ew) =
                (p.worn_volume / refp.worn_volume - 1.0, p.max_wear / refp.max_wear - 1.0);
            println!("  {m:8} {:32} {:8.2} s {:8} increments: worn volume {:+.3} %, max wear gap {:+.3} %", p.method.setting(), p.seconds, p.increments, 100.0 * ev, 100.0 * ew);
            writeln!(
                csv,
                "{},{m},{},{:.3},{},{:.8e},{:.8e},{:.6e},{:.6e}",
                p.scene,
                p.method.setting(),
                p.seconds,
                p.increments,
                p.worn_volume,
                p.max_wear,
                ev,
                ew
            )
            .unwrap();
        }
        writeln!(
            csv,
            "{scene},reference,{reference} per cycle,{:.3},{},{:.8e},{:.8e},0,0",
            refp.seconds, refp.increments, refp.worn_volume, refp.max_wear
        )
        .unwrap();
    }
    std::fs::write(format!("{dir}/time_study.csv"), &csv).expect("csv");
    println!("wrote {dir}/time_study.csv");
    draw(dir, &series_from_csv(&csv, &LABELS));
}

/// The chart of `series` into `dir/time_study.png`.
fn draw(dir: &str, series: &[(String, Vec<(f64, f64)>)]) {
    let caption =
        format!("errors against the finest fixed run (floored at 1e-6); {}", machine_and_commit());
    let c = Chart {
        title: "Worn volume's time error against the run's wall time",
        caption: &caption,
        x: "wall time (s)",
        y: "|worn volume / reference - 1|",
        log: true,
        lines: true,
        points: true,
    };
    chart(Path::new(&format!("{dir}/time_study.png")), &c, series).expect("png");
    println!("wrote {dir}/time_study.png");
}

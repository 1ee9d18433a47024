//! `fretting`: run a scene file, resume it, redraw its plots, or compare runs. A shell
//! over the library: it parses the command line, shows progress and draws the plots.
use fretting::run::{JumpChoice, Run, RunOptions};
use fretting::scene::Scene;
use fretting_cli::{compare, plot, progress};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

/// Set by SIGINT or SIGTERM: the run stops after the current increment.
static INTERRUPT: AtomicBool = AtomicBool::new(false);
/// The signal that set it.
static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(signal: libc::c_int) {
    // Only atomics here (async-signal-safe); a second signal kills as usual.
    SIGNAL.store(signal, Ordering::Relaxed);
    INTERRUPT.store(true, Ordering::Relaxed);
    unsafe { libc::signal(signal, libc::SIG_DFL) };
}

/// SIGINT and SIGTERM stop the run after its current increment, with a checkpoint.
fn catch_signals() {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

const RUN: &str = "  fretting run SCENE.toml --out DIR [--resume | --force] [--quick] [--stop-after N] [--until-steady TOL] [--jump TOL|off] [--quiet]
      solve the scene's load program; results, plots and checkpoint.bin go to DIR
      (a new or empty folder: an older run there is kept unless --force);
      --resume continues from DIR/checkpoint.bin after an interruption,
      --force replaces whatever run DIR holds (files no run wrote are kept),
      --quick runs at most 5 cycles of each cycles segment,
      --stop-after N stops (with a checkpoint) after N increments,
      --until-steady TOL stops a cyclic program when, over each of its last 10
        cycles, the pressure at the end of the first ramp changed by less than TOL
        (relative, max norm) and the wear per cycle by less than TOL of itself,
      --jump TOL jumps over cycles, extrapolating the wear gap at the last computed
        cycle's rate, checking with the next and settling with one more before the
        next jump (error per jump below TOL of the largest wear gap, none while
        running-in changes the rate faster; output cycles and each segment's last
        are computed); the scene's [solver] jump = TOL is the default, --jump off
        computes every cycle,
      --quiet shows no progress";
const CHECK: &str = "  fretting check SCENE.toml
      parse the scene and print the model's size, what is modelled and how it is solved,
      warnings on implausible input, and the run time from a probe of its first increments";
const INIT: &str = "  fretting init TEMPLATE DIR
      write a commented starter scene DIR/TEMPLATE.toml (an existing file is kept);
      templates: ball-on-flat, cylinder-on-flat, partial-slip, force-control,
      rough-sphere, punch";
const HELP: &str = "  fretting help [COMMAND | scene | outputs]
      a command's usage, the scene file reference (every key, unit and default), or
      what a run writes (every file, column and sign convention)";
const PLOT: &str = "  fretting plot DIR [--ramp N]
      redraw the PNG plots of a run directory (profiles at ramp N of each cycle)";

const COMPARE: &str = "  fretting compare DIR DIR... --out DIR [--ramp N] [--refinement Q]
      cyclic runs of one scene side by side, per cycle at the end of its ramp N
      (default 1): worn volume, largest pressure, normal force and stick area in
      compare.csv, with charts of the first two and of the worn volume's distance
      from the limit (or the last run); --refinement Q (three runs or more,
      coarse to fine, each refined Q times: elements per side, increments per cycle)
      adds the observed order and Richardson limit of the finest three";

fn usage() -> String {
    format!("usage:\n{RUN}\n{CHECK}\n{INIT}\n{PLOT}\n{COMPARE}\n{HELP}\n  fretting --version")
}

/// Writes a line to stdout; a closed pipe (`fretting --help | head -1`) ends the output
/// quietly instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// The scene file reference (`fretting help scene`), the page docs/scene-reference.md.
const SCENE_REFERENCE: &str = include_str!("../../docs/scene-reference.md");

/// The outputs reference (`fretting help outputs`), the page docs/outputs.md.
const OUTPUTS_REFERENCE: &str = include_str!("../../docs/outputs.md");

/// `fretting init`'s templates: name, the example scene it copies, what it is.
const TEMPLATES: [(&str, &str, &str); 6] = [
    (
        "ball-on-flat",
        include_str!("../../examples/scenes/ball_on_flat.toml"),
        "a steel ball on an aluminium flat, +-10 um, gross slip and wear (half-space)",
    ),
    (
        "cylinder-on-flat",
        include_str!("../../examples/scenes/cylinder_on_flat.toml"),
        "a steel cylinder pad on a steel flat, +-5 um, gross slip and wear (half-space)",
    ),
    (
        "partial-slip",
        include_str!("../../examples/scenes/halfspace_fretting_wear.toml"),
        "a sphere on a steel half-space in partial slip, with wear, 200 cycles",
    ),
    (
        "force-control",
        include_str!("../../examples/scenes/force_controlled_fretting.toml"),
        "a constant normal force, the foundation oscillating, with wear",
    ),
    (
        "rough-sphere",
        include_str!("../../examples/scenes/running_in.toml"),
        "running-in of a rough sphere by fretting wear",
    ),
    (
        "punch",
        include_str!("../../examples/scenes/fig3_wear_cycles.toml"),
        "the paper's Fig. 3: a punch on an FE block, 500 wear cycles",
    ),
];

/// `fretting init TEMPLATE DIR`: writes the template's scene as DIR/TEMPLATE.toml.
fn init(args: &[String]) -> Result<(), String> {
    let [name, dir] = args else {
        return Err(format!("init takes a template and a folder\nusage:\n{INIT}"));
    };
    let list = || TEMPLATES.map(|(n, _, what)| format!("  {n}: {what}")).join("\n");
    let Some((_, text, _)) = TEMPLATES.iter().find(|(n, _, _)| n == name) else {
        return Err(format!("no template \"{name}\"; the templates:\n{}", list()));
    };
    let file = Path::new(dir).join(format!("{name}.toml"));
    if file.exists() {
        return Err(format!(
            "{} exists: it is kept (remove it, or give another folder)",
            file.display()
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("{dir}: {e}"))?;
    std::fs::write(&file, text).map_err(|e| format!("{}: {e}", file.display()))?;
    let f = file.display();
    say!("wrote {f}\nnext: fretting check {f}\n      fretting run {f} --out {}\n(the keys: fretting help scene)", Path::new(dir).join("out").display());
    Ok(())
}

/// The help of one command, or of all.
fn help(command: Option<&str>) -> Result<(), String> {
    match command {
        None => say!("{}", usage()),
        Some("run") => say!("usage:\n{RUN}"),
        Some("check") => say!("usage:\n{CHECK}"),
        Some("plot") => say!("usage:\n{PLOT}"),
        Some("compare") => say!("usage:\n{COMPARE}"),
        Some("init") => say!("usage:\n{INIT}"),
        Some("scene") => say!("{}", SCENE_REFERENCE.trim_end()),
        Some("outputs") => say!("{}", OUTPUTS_REFERENCE.trim_end()),
        Some(other) => {
            return Err(format!(
                "no command \"{other}\" (run, check, init, plot, compare; or scene, outputs)"
            ))
        }
    }
    Ok(())
}

/// Whether the arguments ask for help.
fn wants_help(args: &[String]) -> bool {
    args.iter().any(|a| a == "--help" || a == "-h")
}

/// What `run` ended with: done (or stopped as asked), or interrupted by a signal.
enum Outcome {
    Done,
    Interrupted(i32),
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let command = args.first().map(String::as_str);
    let result = match command {
        Some(c @ ("run" | "check" | "init" | "plot" | "compare")) if wants_help(&args[1..]) => {
            help(Some(c))
        }
        Some("run") => match run(&args[1..]) {
            Ok(Outcome::Done) => Ok(()),
            Ok(Outcome::Interrupted(signal)) => {
                return ExitCode::from((128 + signal).clamp(0, 255) as u8)
            }
            Err(e) => Err(e),
        },
        Some("check") => check(&args[1..]),
        Some("init") => init(&args[1..]),
        Some("plot") => plot(&args[1..]),
        Some("compare") => compare(&args[1..]),
        Some("-h" | "--help") => help(None),
        Some("help") => help(args.get(1).map(String::as_str)),
        Some("-V" | "--version") => {
            say!("fretting {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        Some(other) => Err(format!("unknown command \"{other}\"\n{}", usage())),
        None => Err(format!("no command given\n{}", usage())),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), "fretting: {e}");
            ExitCode::FAILURE
        }
    }
}

fn load(path: &str) -> Result<(Scene, String), String> {
    Scene::load(Path::new(path)).map_err(|e| e.to_string())
}

/// A probe of the run's cost: the setup and the first increments for up to
/// `PROBE_SECONDS`, extrapolated to the whole program.
const PROBE_SECONDS: f64 = 2.0;

/// `check`'s run-time estimate (and a warning above an hour).
fn estimate(scene: Scene, text: &str) -> Result<(), String> {
    let mut run = Run::new(scene, text).map_err(|e| e.to_string())?;
    let t0 = std::time::Instant::now();
    let total = run.schedule.len();
    while !run.is_done() && (run.next < 3 || t0.elapsed().as_secs_f64() < PROBE_SECONDS) {
        if let Err(e) = run.step() {
            say!(
                "run time: the probe's increment {} fails ({e}); the run would stop there",
                run.next + 1
            );
            return Ok(());
        }
    }
    let per = t0.elapsed().as_secs_f64() / run.next.max(1) as f64;
    let seconds = |n: usize| run.setup_seconds + per * n as f64;
    let clock = |t: f64| {
        format!("{}:{:02}:{:02}", (t / 3600.0) as u64, (t / 60.0) as u64 % 60, t as u64 % 60)
    };
    say!(
        "run time: about {} (h:mm:ss) for {total} increments if every cycle is computed: setup {:.2} s, {:.3} ms per increment over the first {} (later ones are often cheaper)",
        clock(seconds(total)),
        run.setup_seconds,
        1e3 * per,
        run.next
    );
    let fewest = run.scene.program.fewest_increments(run.scene.file.output.every);
    let least = match run.scene.jump {
        Some(tol) => {
            say!("run time with the scene's cycle jumps (jump = {tol:e}): at least {} for the {fewest} increments of the fewest cycles jumps compute (more while the wear rate changes)", clock(seconds(fewest)));
            seconds(fewest)
        }
        None => seconds(total),
    };
    if least > 3600.0 {
        say!("warning: the run would take about {:.1} h: cycle jumps (--jump 1e-2, or [solver] jump) or a coarser grid shorten it", least / 3600.0);
    }
    Ok(())
}

fn check(args: &[String]) -> Result<(), String> {
    let [path] = args else { return Err(format!("check takes one scene file\nusage:\n{CHECK}")) };
    let (scene, text) = load(path)?;
    let m = &scene.model;
    say!("{}", scene.file.title);
    match m.body.fe() {
        Some(b) => say!(
            "body: {} nodes, {} elements, {} free DOFs, {} rigid mode(s)",
            b.mesh.n_nodes(),
            b.mesh.n_elements(),
            b.n_free,
            b.rigid_modes().len()
        ),
        None => say!(
            "body: elastic half-space (E = {} Pa, nu = {})",
            m.body.material().young,
            m.body.material().poisson
        ),
    }
    say!("contact surface: {} nodes, area {:.6e} m^2", m.surface.len(), m.surface.area());
    let spacing = |a: usize| {
        let mut v: Vec<f64> = m.surface.st.iter().map(|p| p[a]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        let gaps = v.windows(2).map(|w| w[1] - w[0]);
        let (lo, hi) = gaps.fold((f64::INFINITY, 0.0f64), |(lo, hi), g| (lo.min(g), hi.max(g)));
        (
            v.len(),
            if hi - lo <= 1e-9 * hi {
                format!("{lo:.3e} m")
            } else {
                format!("{lo:.3e} to {hi:.3e} m")
            },
        )
    };
    let ((ns, hs), (nt, ht)) = (spacing(0), spacing(1));
    say!("contact grid: {ns} x {nt} nodes, spacing {hs} along s and {ht} along t");
    say!("load patterns: {:?}", m.patterns.iter().map(|p| &p.name).collect::<Vec<_>>());
    say!("program: {} increments, {} cycles", scene.program.len(), scene.program.cycles());
    say!(
        "counter-body: {}",
        match m.counter {
            None => "rigid".to_string(),
            Some(c) => format!("elastic half-space (E = {} Pa, nu = {})", c.young, c.poisson),
        }
    );
    say!("modelled part: {}", match m.modelled_part() {
        None => "the whole body".to_string(),
        Some(part) => format!(
            "a {part} of the body (symmetry planes {}): forces, areas, volumes and work in the outputs are the {part}'s, {} of the full body's; the summary adds the full body's",
            m.symmetry_planes().join(", "),
            m.modelled_fraction()
        ),
    });
    let o = scene.options;
    let word = |d: String| d.to_lowercase();
    say!(
        "stepping: {} increments, contact entry {}, wear rule {}, statuses {}, {}",
        match o.stepping {
            fretting::stepping::Stepping::Fixed => "fixed".to_string(),
            fretting::stepping::Stepping::Adaptive { accuracy } =>
                format!("adaptive (accuracy {accuracy:e})"),
        },
        word(format!("{:?}", o.entry)),
        word(format!("{:?}", o.wear_rule)),
        word(format!("{:?}", o.statuses)),
        scene.jump.map_or("every cycle computed".to_string(), |t| format!(
            "cycle jumps of tolerance {t:e}"
        ))
    );
    for w in fretting::plausibility::warnings(&scene) {
        say!("warning: {w}");
    }
    say!(
        "memory: about {} at the peak (estimated; {} available)",
        fretting::sizes::human(m.memory_estimate()),
        fretting::sizes::human(fretting::sizes::available_memory())
    );
    estimate(scene, &text)
}

fn plot(args: &[String]) -> Result<(), String> {
    let (dir, ramp) = match args {
        [d] => (d, None),
        [d, flag, n] if flag == "--ramp" => {
            (d, Some(n.parse::<usize>().map_err(|_| format!("--ramp needs a number, got {n}"))?))
        }
        _ => return Err(format!("plot takes a directory\nusage:\n{PLOT}")),
    };
    for f in plot::render(Path::new(dir), ramp).map_err(|e| e.to_string())? {
        say!("wrote {}", f.display());
    }
    Ok(())
}

fn compare(args: &[String]) -> Result<(), String> {
    let mut o =
        compare::Options { dirs: Vec::new(), out: PathBuf::new(), ramp: 0, refinement: None };
    let mut out = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => {
                out = Some(PathBuf::from(
                    it.next().filter(|d| !d.trim().is_empty()).ok_or("--out needs a directory")?,
                ))
            }
            "--ramp" => {
                let v = it.next().ok_or("--ramp needs a number")?;
                o.ramp = v
                    .parse::<usize>()
                    .ok()
                    .and_then(|r| r.checked_sub(1))
                    .ok_or(format!("--ramp {v}: a ramp of the cycle, from 1"))?;
            }
            "--refinement" => {
                let v = it.next().ok_or("--refinement needs a ratio")?;
                o.refinement =
                    Some(v.parse().map_err(|_| format!("--refinement needs a number, got {v}"))?);
            }
            s if !s.starts_with("--") => o.dirs.push(PathBuf::from(s)),
            other => return Err(format!("unknown argument {other}\nusage:\n{COMPARE}")),
        }
    }
    o.out = out.ok_or(format!("compare needs --out DIR\nusage:\n{COMPARE}"))?;
    say!("{}", compare::compare(&o).map_err(|e| e.to_string())?);
    Ok(())
}

fn run(args: &[String]) -> Result<Outcome, String> {
    let mut scene_path = None;
    let mut out = None;
    let mut opts = RunOptions::default();
    let (mut quick, mut quiet) = (false, false);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => {
                let dir = it.next().ok_or("--out needs a directory")?;
                if dir.trim().is_empty() {
                    return Err("--out: the directory name is empty (it would write into the current folder)".into());
                }
                out = Some(PathBuf::from(dir));
            }
            "--resume" => opts.resume = true,
            "--force" => opts.replace = true,
            "--quiet" => quiet = true,
            "--quick" => quick = true,
            "--jump" if it.clone().next().is_some_and(|v| v == "off") => {
                it.next();
                opts.jump = JumpChoice::Off;
            }
            flag @ ("--until-steady" | "--jump") => {
                let v = it.next().ok_or(format!("{flag} needs a tolerance"))?;
                let tol: f64 = v.parse().map_err(|_| format!("{flag} needs a number, got {v}"))?;
                if !(tol > 0.0 && tol.is_finite()) {
                    return Err(format!("{flag} {v}: the tolerance must be positive"));
                }
                if flag == "--jump" {
                    opts.jump = JumpChoice::Tolerance(tol);
                } else {
                    opts.until_steady = Some(tol);
                }
            }
            "--stop-after" => {
                let n = it.next().ok_or("--stop-after needs a number")?;
                opts.stop_after =
                    Some(n.parse().map_err(|_| format!("--stop-after needs a number, got {n}"))?);
            }
            s if !s.starts_with("--") && scene_path.is_none() => scene_path = Some(s.to_string()),
            other => return Err(format!("unknown argument {other}\nusage:\n{RUN}")),
        }
    }
    if opts.resume && opts.replace {
        return Err("--resume continues the run in DIR, --force replaces it: give one".into());
    }
    let (Some(scene_path), Some(out)) = (scene_path, out) else {
        return Err(format!("run needs SCENE and --out DIR\nusage:\n{RUN}"));
    };
    let mut run = Run::from_file(Path::new(&scene_path), quick, None).map_err(|e| e.to_string())?;
    for w in fretting::plausibility::warnings(&run.scene) {
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), "fretting: warning: {w}");
    }
    let mut progress = progress::Progress::new(quiet, opts.resume);
    // From here on an interruption loses at most the increment under way.
    catch_signals();
    opts.interrupt = Some(&INTERRUPT);
    let summary = run
        .execute(&out, &opts, &mut |run, event| progress.event(run, event))
        .map_err(|e| e.to_string())?;
    say!("{}", summary.trim_end());
    if run.interrupted {
        let signal = SIGNAL.load(Ordering::Relaxed);
        let name = if signal == libc::SIGTERM { "SIGTERM" } else { "SIGINT" };
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "fretting: interrupted by {name} after increment {} of {}; the state is in {}; continue with: fretting run {scene_path}{} --out {} --resume",
            run.next,
            run.schedule.len(),
            out.join("checkpoint.bin").display(),
            if quick { " --quick" } else { "" },
            out.display()
        );
        return Ok(Outcome::Interrupted(signal));
    }
    if run.is_done() || run.steady.is_some() {
        let plots =
            plot::render(&out, run.scene.file.output.plot_ramp).map_err(|e| e.to_string())?;
        say!("plots: {} PNG files in {}", plots.len(), out.display());
    }
    Ok(Outcome::Done)
}

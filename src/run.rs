//! Running a scene: its load program increment by increment on the step solver, with
//! run totals and checkpoints that record the place in the program.
use crate::error::{invalid, Error, Result};
use crate::output::Output;
use crate::program::Step;
use crate::scene::Scene;
use crate::stepping::{Load, Solver, StepReport};
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::time::Instant;

/// How `Run::execute` runs.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Continue from the directory's checkpoint.
    pub resume: bool,
    /// A progress line on stderr.
    pub progress: bool,
    /// Stop (with a checkpoint) after this many increments in this call.
    pub stop_after: Option<usize>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { resume: false, progress: true, stop_after: None }
    }
}

/// Totals over a run (kept across resumes).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Totals {
    pub increments: usize,
    pub iterations: usize,
    pub line_search_reductions: usize,
    /// Wall time of the increments (s).
    pub seconds: f64,
    pub max_iterations: usize,
}

pub struct Run {
    pub scene: Scene,
    pub solver: Solver,
    pub steps: Vec<Step>,
    /// Index of the next step to solve.
    pub next: usize,
    pub totals: Totals,
    /// Wall time of building the model and condensing it (s).
    pub setup_seconds: f64,
    /// FNV-1a hash of the scene text: a checkpoint only resumes the scene it came from.
    scene_hash: u64,
}

fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf29ce484222325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3))
}

impl Run {
    /// Builds the solver of a scene (`text` is the scene file's content, for checkpoints).
    pub fn new(scene: Scene, text: &str) -> Result<Run> {
        let t0 = Instant::now();
        let solver = scene.model.solver(scene.tribology, scene.options)?;
        let steps = scene.program.steps();
        Ok(Run { scene, solver, steps, next: 0, totals: Totals::default(), setup_seconds: t0.elapsed().as_secs_f64(), scene_hash: fnv1a(text) })
    }

    /// The run of a scene file, or of its quick variant (`Scene::quick`).
    pub fn from_file(path: &Path, quick: bool) -> Result<Run> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::InvalidInput(format!("cannot read scene file {}: {e}", path.display())))?;
        let scene = Scene::parse(&text).map_err(|e| Error::InvalidInput(format!("{}: {e}", path.display())))?;
        let scene = if quick { scene.quick()? } else { scene };
        // The quick variant is another program: its checkpoints must not resume the full one.
        Run::new(scene, &if quick { format!("{text}\n# --quick") } else { text })
    }

    pub fn is_done(&self) -> bool {
        self.next >= self.steps.len()
    }

    /// Solves the next increment of the program. On error the state is the last converged one.
    pub fn step(&mut self) -> Result<(&Step, &StepReport)> {
        let Some(step) = self.steps.get(self.next) else { return invalid!("the load program is finished") };
        let t0 = Instant::now();
        let report = self.solver.step(step.dt, Load::Patterns(&step.to.amplitudes), step.to.foundation).map_err(|e| match e {
            Error::NotConverged(m) => Error::NotConverged(format!("increment {} (cycle {}): {m}", step.number, step.cycle)),
            e => e,
        })?;
        let t = &mut self.totals;
        t.seconds += t0.elapsed().as_secs_f64();
        t.increments += 1;
        t.iterations += report.newton.iterations;
        t.line_search_reductions += report.newton.line_search_reductions;
        t.max_iterations = t.max_iterations.max(report.newton.iterations);
        self.next += 1;
        Ok((&self.steps[self.next - 1], report))
    }

    /// Runs the program (or the rest of it) with outputs, checkpoints and plots in
    /// `dir`, calling `observe` after each increment; returns the summary (also written
    /// to `dir/summary.txt`). A failed increment leaves the last converged state in
    /// `dir/checkpoint.bin`.
    pub fn execute(&mut self, dir: &Path, opts: &RunOptions, observe: &mut dyn FnMut(&Run, &Step)) -> Result<String> {
        let wall = Instant::now();
        if opts.progress {
            let m = &self.scene.model;
            eprintln!("{}: {} condensed to {} contact nodes in {:.2} s; {} increments", self.scene.file.title, m.describe_body(), m.surface.len(), self.setup_seconds, self.steps.len());
        }
        if opts.resume {
            let path = dir.join("checkpoint.bin");
            let bytes = std::fs::read(&path).map_err(|e| Error::InvalidInput(format!("resume: cannot read {}: {e}", path.display())))?;
            self.resume(&bytes).map_err(|e| Error::InvalidInput(format!("resume from {}: {e}", path.display())))?;
            if opts.progress {
                eprintln!("resumed at increment {} of {}", self.next, self.steps.len());
            }
        }
        let first = self.next;
        let mut output = Output::open(dir, self, opts.resume)?;
        let mut progress = Progress { start: Instant::now(), last: Instant::now(), tty: std::io::stderr().is_terminal(), decile: 0, quiet: !opts.progress, shown: None };
        let mut last_checkpoint = Instant::now();
        while !self.is_done() && opts.stop_after.is_none_or(|n| self.next - first < n) {
            let step = match self.step() {
                Ok((step, _)) => step.clone(),
                Err(e) => {
                    progress.show(self, true);
                    output.checkpoint(self)?;
                    return Err(match e {
                        Error::NotConverged(m) => Error::NotConverged(format!("{m}; the last converged state is in {}", dir.join("checkpoint.bin").display())),
                        e => e,
                    });
                }
            };
            output.record(self, &step)?;
            observe(self, &step);
            let out_point = self.scene.is_output(&step);
            if out_point {
                output.snapshot(self, &step)?;
            }
            if step.cycle_end && (out_point || last_checkpoint.elapsed().as_secs() >= 30) {
                output.checkpoint(self)?;
                last_checkpoint = Instant::now();
            }
            progress.show(self, false);
        }
        progress.show(self, true);
        output.checkpoint(self)?;
        let plots = if self.is_done() { crate::plot::render(dir, self.scene.file.output.plot_ramp)? } else { vec![] };
        let summary = self.summary(self.setup_seconds + wall.elapsed().as_secs_f64(), self.next - first, output.snapshots.len(), plots.len(), dir);
        std::fs::write(dir.join("summary.txt"), &summary).map_err(|e| Error::InvalidInput(format!("{}: {e}", dir.display())))?;
        Ok(summary)
    }

    fn summary(&self, wall: f64, this_call: usize, snapshots: usize, plots: usize, dir: &Path) -> String {
        let s = &self.solver;
        let t = &self.totals;
        let st = s.state();
        let done = if self.is_done() { "finished".to_string() } else { format!("stopped at increment {} of {} (resume with --resume)", self.next, self.steps.len()) };
        format!(
            "scene: {}\nstatus: {done}\n\
             wall time: {wall:.2} s in this process (setup {:.2} s; increments {:.2} s over the whole run, {:.3} ms per increment)\n\
             increments: {} ({this_call} in this process)\n\
             Newton iterations: {} ({:.2} per increment, at most {})\n\
             line-search reductions: {} ({:.2} per iteration)\n\
             normal force: {:.6e} N, max pressure {:.6e} Pa, contact area {:.6e} m^2, stick area {:.6e} m^2\n\
             worn volume: {:.6e} m^3, max wear gap {:.6e} m, friction work {:.6e} J\n\
             outputs: {snapshots} snapshots, {plots} plots in {}\n",
            self.scene.file.title,
            self.setup_seconds,
            t.seconds,
            1e3 * t.seconds / t.increments.max(1) as f64,
            t.increments,
            t.iterations,
            t.iterations as f64 / t.increments.max(1) as f64,
            t.max_iterations,
            t.line_search_reductions,
            t.line_search_reductions as f64 / t.iterations.max(1) as f64,
            s.resultant()[0],
            s.max_pressure(),
            s.contact_area(),
            s.stick_area(),
            s.worn_volume(),
            st.wear.iter().fold(0.0f64, |a, b| a.max(*b)),
            st.dissipation,
            dir.display()
        )
    }

    const MAGIC: &'static [u8; 8] = b"FRTRUN01";

    /// A checkpoint: scene hash, place in the program, totals and the solver state.
    pub fn checkpoint(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(Self::MAGIC);
        out.extend_from_slice(&self.scene_hash.to_le_bytes());
        let t = &self.totals;
        for x in [self.next as u64, t.increments as u64, t.iterations as u64, t.line_search_reductions as u64, t.max_iterations as u64, t.seconds.to_bits()] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(&self.solver.state().to_bytes());
        out
    }

    /// Resumes from `checkpoint`'s bytes; the run is untouched if they do not fit.
    pub fn resume(&mut self, bytes: &[u8]) -> Result<()> {
        let head = 8 + 8 + 6 * 8;
        if bytes.len() < head || &bytes[..8] != Self::MAGIC {
            return invalid!("not a fretting run checkpoint");
        }
        let word = |k: usize| u64::from_le_bytes(bytes[8 + 8 * k..16 + 8 * k].try_into().unwrap());
        if word(0) != self.scene_hash {
            return invalid!("the checkpoint belongs to a different scene file (edited since?)");
        }
        let next = word(1) as usize;
        if next > self.steps.len() {
            return invalid!("checkpoint is at increment {next}, the program has {}", self.steps.len());
        }
        self.solver.restore(&bytes[head..])?;
        self.next = next;
        self.totals = Totals {
            increments: word(2) as usize,
            iterations: word(3) as usize,
            line_search_reductions: word(4) as usize,
            max_iterations: word(5) as usize,
            seconds: f64::from_bits(word(6)),
        };
        Ok(())
    }
}

/// A progress line on stderr: redrawn in place on a terminal, every 10 % otherwise.
struct Progress {
    start: Instant,
    last: Instant,
    tty: bool,
    decile: usize,
    quiet: bool,
    /// Increments at the last line shown.
    shown: Option<usize>,
}


impl Progress {
    fn show(&mut self, run: &Run, force: bool) {
        if self.quiet {
            return;
        }
        let (done, total) = (run.next, run.steps.len());
        let decile = 10 * done / total.max(1);
        let due = if self.tty { self.last.elapsed().as_secs_f64() > 0.2 } else { decile > self.decile };
        if !(due || force) || (force && !self.tty && self.shown == Some(done)) {
            return;
        }
        self.shown = Some(done);
        self.last = Instant::now();
        self.decile = decile;
        let frac = done as f64 / total.max(1) as f64;
        let bar: String = (0..30).map(|k| if (k as f64) < 30.0 * frac { '#' } else { '.' }).collect();
        let cycles = run.scene.program.cycles();
        let cycle = run.steps.get(done.saturating_sub(1)).map_or(0, |s| s.cycle);
        let t = &run.totals;
        let per = if t.increments > 0 { t.iterations as f64 / t.increments as f64 } else { 0.0 };
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = if done > 0 { elapsed / frac.max(1e-9) * (1.0 - frac) } else { 0.0 };
        let cyc = if cycles > 0 { format!(" cycle {cycle}/{cycles}") } else { String::new() };
        let line = format!("[{bar}] {:5.1}%{cyc} increment {done}/{total} | Newton {per:.2} it/inc | {elapsed:.1} s, ETA {eta:.0} s", 100.0 * frac);
        let mut err = std::io::stderr();
        if self.tty {
            let _ = write!(err, "\r{line}\x1b[K");
            if force {
                let _ = writeln!(err);
            }
        } else {
            let _ = writeln!(err, "{line}");
        }
    }
}


//! Running a scene: its load program increment by increment on the step solver, with
//! run totals, outputs and checkpoints that record the place in the program. Nothing
//! here prints: a caller that shows progress listens to the `Event`s.
use crate::checkpoint::{Hasher, Kind, Model, Reader, Writer};
use crate::error::{invalid, Error, Result};
use crate::newton::Frozen;
use crate::output::Output;
use crate::program::{Schedule, Step};
use crate::scene::Scene;
use crate::state::StepReport;
use crate::stepping::{Load, Plan, Solver, Start};
use std::path::Path;
use std::time::Instant;

/// How `Run::execute` runs.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Continue from the directory's checkpoint.
    pub resume: bool,
    /// Stop (with a checkpoint) after this many increments of the program in this call
    /// (cycles jumped over count).
    pub stop_after: Option<usize>,
    /// Stop a cyclic program at its steady state: when over the last `STEADY_WINDOW`
    /// cycles the pressure at the end of each cycle's first ramp changed from the
    /// previous cycle's by less than this fraction of its largest value (max norm), and
    /// the wear per cycle by less than this fraction of itself.
    pub until_steady: Option<f64>,
    /// Start afresh in a directory that holds something else than a finished run of
    /// this scene (an unfinished run, another scene's, other files): the older run's
    /// files are removed, other files kept.
    pub replace: bool,
    /// Set (by a signal handler, another thread) to stop after the current increment,
    /// with a checkpoint; `Run::interrupted` then says so.
    pub interrupt: Option<&'static std::sync::atomic::AtomicBool>,
    /// Cycle jumping: as the scene says (`[solver] jump`), off, or with a tolerance.
    pub jump: JumpChoice,
}

/// Whether a run jumps over cycles of a cyclic segment (`crate::jump`), and with which
/// tolerance on the wear gap's error per jump, relative to the largest wear gap. A jump
/// is followed by a check cycle and a settle cycle, whose rate the next jump takes.
/// Output cycles and each segment's last cycle are computed; a resumed run goes on with
/// the control's jump size and counts (from before the jump of a check cycle it stopped
/// in, `Run::checkpoint`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum JumpChoice {
    /// The scene's `[solver] jump` (none: every cycle computed).
    #[default]
    Scene,
    /// Every cycle computed, whatever the scene says.
    Off,
    /// This tolerance, whatever the scene says.
    Tolerance(f64),
}

/// What a later increment at the same phase of the next cycle takes from this one: its
/// converged forces (Newton's start) and its adaptive sub-steps.
#[derive(Debug, Clone, PartialEq)]
struct Phase {
    forces: Vec<f64>,
    plan: Plan,
}

/// Adaptive stepping checks the sub-steps of a cycle's increments by step doubling in
/// every `CHECK_EVERY`-th cycle (the first included) and in every cycle after a check
/// that changed them; the other cycles take them as the last check found them.
const CHECK_EVERY: usize = 8;

/// A jump taken, and what it takes to take it back.
#[derive(Debug, Clone)]
struct Jump {
    size: usize,
    /// The rates it extrapolated (the last computed cycle's).
    rates: crate::jump::Rates,
    /// The state, the next step and the kept Newton starts before it.
    state: crate::state::State,
    next: usize,
    recent: std::collections::BTreeMap<usize, Phase>,
    /// The totals before it: a check cycle taken back leaves no trace in them.
    totals: Totals,
}

/// A computed cycle's end as judged (`Run::judge_jump`): the state to jump from, the
/// rates to jump at, and whether the last jump was taken back.
struct Judged {
    state: crate::state::State,
    rates: crate::jump::Rates,
    taken_back: bool,
    /// Whether to jump from `state` (not after a jump of one cycle taken back).
    jump: bool,
}

/// Cycles over which `RunOptions::until_steady` judges the trend: one cycle's change
/// under the tolerance is not a steady state (Fig. 3's dipped under 1e-3 at cycle 370
/// while it changed by 1.0-1.3e-3 per cycle on either side, and by 8 % in pressure and
/// 26 % in wear per cycle to cycle 500).
pub const STEADY_WINDOW: usize = 10;

/// A steady state: its cycle and the largest per-cycle changes over the window, of the
/// pressure at the end of the first ramp (of its maximum) and of the wear per cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steady {
    pub cycle: usize,
    pub pressure: f64,
    pub wear_rate: f64,
}

/// `RunOptions::until_steady`'s record over the cycles: the pressure and worn volume at
/// the end of the last cycle's first ramp, that cycle's wear, and the window's changes.
#[derive(Debug, Default)]
struct Trend {
    last: Option<(Vec<f64>, f64)>,
    rate: Option<f64>,
    changes: std::collections::VecDeque<(f64, f64)>,
}

impl Trend {
    /// Records the end of a cycle's first ramp (pressure `p`, worn volume `worn`);
    /// returns the steady state when the window's changes are all below `tol`.
    fn record(&mut self, p: Vec<f64>, worn: f64, cycle: usize, tol: f64) -> Option<Steady> {
        if let Some((q, worn_before)) = self.last.take() {
            let top = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let change = p.iter().zip(&q).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / top.max(f64::MIN_POSITIVE);
            let rate = worn - worn_before;
            if let Some(before) = self.rate.replace(rate) {
                let rate_change = match rate.abs().max(before.abs()) {
                    0.0 => 0.0,
                    scale => (rate - before).abs() / scale,
                };
                self.changes.push_back((change, rate_change));
                if self.changes.len() > STEADY_WINDOW {
                    self.changes.pop_front();
                }
            }
        }
        self.last = Some((p, worn));
        let (pressure, wear_rate) =
            self.changes.iter().fold((0.0f64, 0.0f64), |(a, b), (c, d)| (a.max(*c), b.max(*d)));
        (self.changes.len() == STEADY_WINDOW && pressure < tol && wear_rate < tol)
            .then_some(Steady { cycle, pressure, wear_rate })
    }
}

/// Cycle jumping's record of a run.
#[derive(Debug, Clone, Default)]
pub struct Jumping {
    /// The state at the start of the cycle under way.
    start: Option<crate::state::State>,
    /// The last jump, until its check cycle is done.
    pending: Option<Jump>,
    /// The size of the next jump (cycles).
    size: usize,
    /// The rate of the last cycle computed in sequence, which the next one's must agree
    /// with for a jump (`jump::may_jump`); not checkpointed: a resumed run computes one
    /// cycle more before it jumps.
    previous: Option<crate::jump::Rates>,
    /// Cycles jumped over, jumps taken, jumps taken back, the largest jump.
    pub jumped: usize,
    pub jumps: usize,
    pub rejected: usize,
    pub largest: usize,
}

/// The share of the volume worn in contact-entry increments above which the summary
/// warns (what the share was against the worn volume's distance from its limit:
/// `docs/solver-measurements.md`).
const ENTRY_WARNING: f64 = 0.1;

/// The share of the volume worn increment by increment that the paper's wear rule wears
/// beyond the trapezoidal rule at the same solutions (`StepReport::rule_excess`), above
/// which the summary warns.
const RULE_WARNING: f64 = 0.05;

/// Memory for the factored Newton systems kept for chord steps (`Run::jacobians`): a
/// cycle's worth on the paper's scenes (Fig. 4-5: 8 of about 0.5 MB).
const JACOBIAN_BYTES: usize = 64 << 20;

/// Totals over a run (kept across resumes).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Totals {
    pub increments: usize,
    pub iterations: usize,
    pub line_search_reductions: usize,
    /// Krylov iterations (matrix-free directions) over the run.
    pub krylov_iterations: usize,
    /// Chord steps (`newton::solve`) over the run.
    pub chord_steps: usize,
    /// Wall time of the increments (s).
    pub seconds: f64,
    pub max_iterations: usize,
    /// Increments that ended with contact on the patch's edge, and the first of them
    /// (its number in the program, 0 for none).
    pub edge_increments: usize,
    pub first_edge_increment: usize,
    /// The largest normal force (N) and maximum pressure (Pa) of the run, with the
    /// increment (its number, 0 for none) and, for the pressure, the contact node.
    pub peak_force: (f64, usize),
    pub peak_pressure: (f64, usize, usize),
    /// In the latest cycle, the increment of the largest normal force: its cycle and
    /// number (0 for none), normal force (N), maximum pressure (Pa), contact and stick
    /// areas (m^2): the full-load state of a cycle (a cyclic run ends withdrawn).
    pub cycle_peak: (usize, usize, [f64; 4]),
    /// Sums over the increments of `StepReport`'s `worn_volume`, `entry_worn_volume`
    /// and `rule_excess` (m^3).
    pub worn_volume: f64,
    pub entry_worn_volume: f64,
    pub rule_excess: f64,
    /// Backward-Euler steps solved and kept (sub-steps and halvings included).
    pub substeps: usize,
    /// Adaptive stepping's estimate of the worn volume's time error, summed over the
    /// increments (`StepReport::worn_volume_error`, m^3).
    pub time_error: f64,
}

impl Totals {
    /// Back to `before` (the start of a check cycle taken back) in all that describes
    /// the solution (volumes, peaks, edge contact), keeping the work done.
    fn take_back(&mut self, before: &Totals) {
        let t = *self;
        *self = Totals {
            increments: t.increments,
            iterations: t.iterations,
            line_search_reductions: t.line_search_reductions,
            krylov_iterations: t.krylov_iterations,
            chord_steps: t.chord_steps,
            seconds: t.seconds,
            max_iterations: t.max_iterations,
            ..*before
        };
    }
}

/// What `Run::execute` tells its observer.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// The run is set up (and resumed, if asked) and about to solve.
    Start,
    /// An increment converged and its outputs are written.
    Increment(&'a Step),
    /// The run stops: finished, stopped after the asked increments, or failed.
    Stop,
}

pub struct Run {
    pub scene: Scene,
    pub solver: Solver,
    /// The program's increments, made as the run reaches them.
    pub schedule: Schedule,
    /// Index of the next step to solve.
    pub next: usize,
    pub totals: Totals,
    /// Wall time of building the model and condensing it (s).
    pub setup_seconds: f64,
    /// Where `RunOptions::until_steady` found the steady state.
    pub steady: Option<Steady>,
    /// Whether the last `execute` stopped on `RunOptions::interrupt`.
    pub interrupted: bool,
    /// Hash of the scene text: a checkpoint only resumes the scene it came from.
    scene_hash: u64,
    /// The converged forces (P, α) of the steps a later step starts from.
    recent: std::collections::BTreeMap<usize, Phase>,
    /// The factored Newton systems of some of those steps, for chord steps
    /// (`newton::solve`), up to `JACOBIAN_BYTES` in all.
    jacobians: std::collections::BTreeMap<usize, Frozen>,
    /// Cycle jumping (`RunOptions::jump`).
    pub jumping: Jumping,
    /// What the run folder held at the last checkpoint (or holds, resumed from it).
    folder: crate::output::Folder,
    /// The stress history of the cycle `[output.fatigue]` evaluates now.
    criteria: crate::fatigue::CycleHistory,
}

/// A failed increment's error, naming where the run saved its last converged state.
fn with_checkpoint(e: Error, dir: &Path) -> Error {
    match e {
        Error::NotConverged(mut f) => {
            f.checkpoint = Some(dir.join("checkpoint.bin"));
            Error::NotConverged(f)
        }
        e => e,
    }
}

impl Run {
    /// Builds the solver of a scene (`text` is the scene file's content, for checkpoints).
    pub fn new(scene: Scene, text: &str) -> Result<Run> {
        Run::sharing(scene, text, None)
    }

    /// As `new`, with the condensed bulk of `like`'s solver when this scene's model
    /// condenses to the same one (`Model::solver_sharing`).
    pub fn sharing(scene: Scene, text: &str, like: Option<&Run>) -> Result<Run> {
        let t0 = Instant::now();
        let solver = match like {
            Some(like) => scene.model.solver_sharing(
                scene.tribology,
                scene.options,
                &like.scene.model,
                &like.solver,
            )?,
            None => scene.model.solver(scene.tribology, scene.options)?,
        };
        let schedule = scene.program.schedule();
        let scene_hash = Hasher::default().bytes(text.as_bytes()).finish();
        Ok(Run {
            scene,
            solver,
            schedule,
            next: 0,
            totals: Totals::default(),
            setup_seconds: t0.elapsed().as_secs_f64(),
            steady: None,
            interrupted: false,
            scene_hash,
            recent: Default::default(),
            jacobians: Default::default(),
            jumping: Default::default(),
            folder: Default::default(),
            criteria: Default::default(),
        })
    }

    /// The run of a scene file, or of its quick variant (`Scene::quick`), sharing the
    /// condensed bulk of `like` where it can (`Run::sharing`).
    pub fn from_file(path: &Path, quick: bool, like: Option<&Run>) -> Result<Run> {
        let (scene, text) = Scene::load(path)?;
        let scene = if quick { scene.quick()? } else { scene };
        // The quick variant is another program: its checkpoints must not resume the full one.
        Run::sharing(scene, &if quick { format!("{text}\n# --quick") } else { text }, like)
    }

    /// The cycle of increment `k` (from 0; 0 outside cycles and beyond the program).
    pub fn cycle_of(&self, k: usize) -> usize {
        self.schedule.get(k).map_or(0, |s| s.cycle)
    }

    pub fn is_done(&self) -> bool {
        self.next >= self.schedule.len()
    }

    /// Solves the next increment of the program. On error the state is the last converged one.
    pub fn step(&mut self) -> Result<(Step, &StepReport)> {
        let Some(step) = self.schedule.get(self.next) else {
            return invalid!("program", "the load program is finished");
        };
        let t0 = Instant::now();
        let before = self.schedule.same_phase(self.next);
        let phase = before.and_then(|k| self.recent.get(&k));
        let start = phase.map(|p| Start {
            forces: &p.forces,
            jacobian: before.and_then(|k| self.jacobians.get(&k)),
        });
        let mut plan = phase.map_or(Plan::default(), |p| Plan {
            check: !p.plan.settled || (step.cycle - 1) % CHECK_EVERY == 0,
            ..p.plan
        });
        let report = self
            .solver
            .step_planned(
                step.dt,
                Load::Patterns(&step.to.amplitudes),
                step.to.drive(),
                start,
                &mut plan,
            )
            .cloned()
            .map_err(|e| match e {
                Error::NotConverged(mut f) => {
                    (f.increment, f.cycle) = (Some(step.number), Some(step.cycle));
                    Error::NotConverged(f)
                }
                e => e,
            })?;
        let t = &mut self.totals;
        t.seconds += t0.elapsed().as_secs_f64();
        t.increments += 1;
        t.iterations += report.newton.iterations;
        t.line_search_reductions += report.newton.line_search_reductions;
        t.krylov_iterations += report.newton.krylov_iterations;
        t.chord_steps += report.newton.chord_steps;
        t.max_iterations = t.max_iterations.max(report.newton.iterations);
        t.worn_volume += report.worn_volume;
        t.entry_worn_volume += report.entry_worn_volume;
        t.rule_excess += report.rule_excess;
        t.substeps += report.substeps;
        t.time_error += report.worn_volume_error;
        let sum = self.solver.summary();
        // A peak moves only when exceeded beyond round-off (1e-9): of a constant force
        // (the block's), the first increment stays, whatever the last digits do.
        let exceeds = |a: f64, b: f64| a > b + 1e-9 * b.abs();
        if exceeds(sum.force[0], t.peak_force.0) {
            t.peak_force = (sum.force[0], step.number);
        }
        if sum.max_pressure > t.peak_pressure.0 {
            t.peak_pressure = (sum.max_pressure, step.number, sum.max_pressure_node);
        }
        if step.cycle > 0
            && (step.cycle != t.cycle_peak.0 || exceeds(sum.force[0], t.cycle_peak.2[0]))
        {
            t.cycle_peak = (
                step.cycle,
                step.number,
                [sum.force[0], sum.max_pressure, sum.contact_area, sum.stick_area],
            );
        }
        if sum.edge_contact > 0 {
            t.edge_increments += 1;
            if t.first_edge_increment == 0 {
                t.first_edge_increment = step.number;
            }
        }
        // Keep this step's forces while a later step starts from them, and its last
        // factored system (or the one its chord steps used, if it factored none).
        let now = self.next;
        let used = before.and_then(|k| self.jacobians.remove(&k));
        let factored = self.solver.take_jacobian().or(used);
        if self.schedule.is_referenced(now) {
            let st = self.solver.state();
            let forces = [st.p.as_slice(), st.alpha.as_slice()].concat();
            self.recent.insert(now, Phase { forces, plan });
            let held: usize = self.jacobians.values().map(Frozen::bytes).sum();
            if let Some(f) = factored.filter(|f| held + f.bytes() <= JACOBIAN_BYTES) {
                self.jacobians.insert(now, f);
            }
        }
        if let Some(k) = before {
            self.recent.remove(&k);
        }
        self.next += 1;
        Ok((step, &self.solver.state().last))
    }

    /// Runs the program (or the rest of it) with outputs and checkpoints in `dir`,
    /// telling `observe` what happens; returns the summary (also written to
    /// `dir/summary.txt`). A failed increment leaves the last converged state in
    /// `dir/checkpoint.bin`.
    pub fn execute(
        &mut self,
        dir: &Path,
        opts: &RunOptions,
        observe: &mut dyn FnMut(&Run, Event),
    ) -> Result<String> {
        let wall = Instant::now();
        let mut output = self.open(dir, opts)?;
        if opts.resume && self.cycle_of(self.next) > 0 {
            // The criteria of the cycle resumed in and after it are evaluated again.
            crate::output::keep_fatigue_before(dir, self.cycle_of(self.next))?;
        }
        let (first, computed) = (self.next, self.totals.increments);
        observe(self, Event::Start);
        let mut last_checkpoint = Instant::now();
        // Whether the run has moved on since its last checkpoint (a fresh run has none yet).
        let mut unsaved = !opts.resume;
        let mut trend = Trend::default();
        let mut check_mark = None;
        let jump = match opts.jump {
            JumpChoice::Scene => self.scene.jump,
            JumpChoice::Off => None,
            JumpChoice::Tolerance(tol) => Some(tol),
        };
        self.interrupted = false;
        while !self.is_done()
            && self.steady.is_none()
            && opts.stop_after.is_none_or(|n| self.next - first < n)
        {
            if opts.interrupt.is_some_and(|flag| flag.load(std::sync::atomic::Ordering::Relaxed)) {
                self.interrupted = true;
                break;
            }
            let cycle = self.cycle_of(self.next);
            if jump.is_some()
                && cycle > 0
                && (self.next == 0 || self.cycle_of(self.next - 1) != cycle)
            {
                self.jumping.start = Some(self.solver.state().clone());
                // A check cycle's rows and snapshots go if it takes its jump back.
                check_mark =
                    if self.jumping.pending.is_some() { Some(output.mark()?) } else { None };
            }
            let step = match self.step() {
                Ok((step, _)) => step,
                Err(e) => {
                    observe(self, Event::Stop);
                    self.save(&mut output, check_mark)?;
                    return Err(with_checkpoint(e, dir));
                }
            };
            unsaved = true;
            // A cycle's end is judged before it is recorded: its row and snapshot are of
            // the corrected state, and none is written for a check cycle taken back.
            let judged = match jump.filter(|_| step.cycle > 0 && step.cycle_end) {
                Some(tol) => self.judge_jump(tol)?,
                None => None,
            };
            let taken_back = judged.as_ref().is_some_and(|j| j.taken_back);
            if taken_back {
                if let Some(mark) = check_mark.take() {
                    output.take_back(mark)?;
                }
                trend = Trend::default();
            }
            let out_point = match taken_back {
                true => {
                    self.criteria.discard();
                    false
                }
                false => {
                    let (out_point, stresses) = self.record(&mut output, &step)?;
                    self.gather_criteria(&step, dir, stresses)?;
                    out_point
                }
            };
            if let (Some(tol), true) = (
                opts.until_steady,
                !taken_back && step.cycle > 0 && step.ramp == 0 && step.ramp_end,
            ) {
                let (p, worn) = (self.solver.pressure(), self.solver.summary().worn_volume);
                self.steady = trend.record(p, worn, step.cycle, tol);
            }
            observe(self, Event::Increment(&step));
            // Checkpointed after a jump's judgement, before the next jump.
            if step.cycle_end && (out_point || last_checkpoint.elapsed().as_secs() >= 30) {
                self.save(&mut output, check_mark)?;
                (last_checkpoint, unsaved) = (Instant::now(), false);
            }
            if let Some(j) = judged.filter(|j| j.jump) {
                self.jump(j.state, j.rates)?;
                unsaved = true;
            }
        }
        observe(self, Event::Stop);
        if unsaved {
            self.save(&mut output, check_mark)?;
        }
        let cycles = self.cycles(dir)?;
        let fatigue = crate::output::fatigue_rows(dir)?;
        let summary = self.summary(
            self.setup_seconds + wall.elapsed().as_secs_f64(),
            self.totals.increments - computed,
            output.snapshots.len(),
            dir,
            (&cycles, &fatigue),
        );
        let path = dir.join("summary.txt");
        std::fs::write(&path, &summary).map_err(|e| Error::io(&path, e))?;
        Ok(summary)
    }

    /// The run folder's outputs: resumed from `dir/checkpoint.bin`, or `dir` claimed for a
    /// new run.
    fn open(&mut self, dir: &Path, opts: &RunOptions) -> Result<Output> {
        // Locked first: nothing of the folder is read or removed while another run writes it.
        let lock = crate::output::lock(dir)?;
        if opts.resume {
            let path = dir.join("checkpoint.bin");
            let limit = crate::sizes::run_file_limit();
            let bytes = crate::sizes::read_bounded(&path, limit, "checkpoint", "a run checkpoint")?;
            self.resume(&bytes).map_err(|e| e.in_file(&path))?;
        } else {
            self.claim(dir, opts.replace)?;
        }
        let names: Vec<String> = self.scene.model.patterns.iter().map(|p| p.name.clone()).collect();
        Output::open(
            dir,
            &names,
            self.scene.model.modelled_fraction(),
            opts.resume.then_some((self.next, self.folder)),
            lock,
        )
    }

    /// Writes the checkpoint, with what the folder holds: in a check cycle, what it held
    /// before the cycle (`mark`), as the checkpoint is of the state before its jump.
    fn save(&mut self, output: &mut Output, mark: Option<crate::output::Mark>) -> Result<()> {
        self.folder = match (&self.jumping.pending, mark) {
            (Some(_), Some(mark)) => mark.folder(),
            _ => output.folder(),
        };
        output.checkpoint(&self.checkpoint())
    }

    /// Writes the increment's row and, at an output point, its snapshot (with the body's
    /// displacement field and the stresses below the surface when the scene asks for
    /// them); returns whether it was one, and the stresses it computed.
    fn record(
        &self,
        output: &mut Output,
        step: &Step,
    ) -> Result<(bool, Option<crate::halfspace::stress::StressField>)> {
        let state = self.solver.state();
        let surface = &self.scene.model.surface;
        let resultants = (&self.solver.summary(), self.solver.force_global());
        output.record(step, surface, state, resultants, self.totals.seconds)?;
        if !self.scene.is_output(step) {
            return Ok((false, None));
        }
        let body = match self.scene.file.output.body {
            true => Some((self.scene.model.fe_body("output.body")?, self.displacement(step)?)),
            false => None,
        };
        let stresses = self.stresses(step)?;
        output.snapshot(
            step,
            surface,
            state,
            body.as_ref().map(|(b, u)| (*b, u.as_slice())),
            stresses.as_ref(),
        )?;
        Ok((true, stresses))
    }

    /// The crack-initiation criteria (`[output.fatigue]`): the stresses of every increment
    /// of an evaluated cycle gathered, and at the cycle's end its row of fatigue.csv
    /// (none for a cycle the run was resumed in); `stresses`: the increment's, if its
    /// snapshot computed them.
    fn gather_criteria(
        &mut self,
        step: &Step,
        dir: &Path,
        stresses: Option<crate::halfspace::stress::StressField>,
    ) -> Result<()> {
        let Some(spec) = self.scene.file.output.fatigue.clone() else { return Ok(()) };
        if !spec.evaluates(step.cycle) {
            return Ok(());
        }
        // `step` is increment `next - 1`; a cycle begins where the one before differs.
        if self.next < 2 || self.cycle_of(self.next - 2) != step.cycle {
            self.criteria.start();
        }
        let stresses = match stresses {
            Some(field) => Some(field),
            None => self.stresses(step)?,
        };
        if let Some(field) = stresses {
            // Each surface point's slip: its node's position relative to the counter-face.
            let slip = &self.solver.state().slip_ref;
            let slips = field
                .surface_nodes(&self.scene.model.surface)?
                .into_iter()
                .map(|(j, [sx, sy])| [sx * slip[j][0], sy * slip[j][1]])
                .collect();
            self.criteria.push(field, slips);
        }
        if step.cycle_end {
            let constants = spec.fatemi_socie.map(|f| (f.k, f.yield_stress));
            let m = self.scene.model.body.material();
            if let Some(c) = self.criteria.finish(m, &spec.planes()?, constants)? {
                crate::output::append_fatigue(dir, &crate::output::FatigueRow::of(step.cycle, &c))?;
            }
        }
        Ok(())
    }

    /// The stresses below the surface on the box of `[output.stresses]` under the loads
    /// of `step`, if it is there (`subsurface::on_box`).
    fn stresses(&self, step: &Step) -> Result<Option<crate::halfspace::stress::StressField>> {
        let Some(spec) = &self.scene.file.output.stresses else { return Ok(None) };
        let (model, amplitudes) = (&self.scene.model, &step.to.amplitudes);
        crate::subsurface::on_box(model, &self.solver, spec, amplitudes).map(Some)
    }

    /// The stresses below the surface on the box of `[output.stresses]` at the current
    /// state (those of the last snapshot when the run has finished), if it is there.
    pub fn stresses_now(&self) -> Result<Option<crate::halfspace::stress::StressField>> {
        match self.next.checked_sub(1).and_then(|k| self.schedule.get(k)) {
            Some(step) => self.stresses(&step),
            None => Ok(None),
        }
    }

    /// Cycle jumping at the end of a computed cycle (`crate::jump`), first part: judges
    /// the last jump by this cycle and corrects it (then no jump: the next cycle settles),
    /// or takes it back (the state is the one before the jump again) to be retried
    /// smaller by `jump`; after a cycle that began at a computed state, jumps from it.
    fn judge_jump(&mut self, tolerance: f64) -> Result<Option<Judged>> {
        let Some(start) = self.jumping.start.take() else { return Ok(None) };
        let end = self.solver.state().clone();
        let rate = crate::jump::Rates::between(&start, &end);
        let Some(Jump { size, rates: before, state, next, recent, totals }) =
            self.jumping.pending.take()
        else {
            let previous = self.jumping.previous.replace(rate.clone());
            let steady =
                previous.is_some_and(|p| crate::jump::may_jump(&p, &rate, &end.wear, tolerance));
            return Ok(steady.then_some(Judged {
                state: end,
                rates: rate,
                taken_back: false,
                jump: true,
            }));
        };
        let check = crate::jump::check(size, &before, &rate, &end.wear, tolerance);
        self.jumping.size = check.next;
        if check.accepted {
            self.jumping.previous = Some(rate.clone());
            // The next jump waits for the settle cycle, whose rate carries less of an
            // excess wear of check cycles (160 x 160 Fig. 3: it grew by about 0.35 % a
            // jump when jumps took the check cycles' rates).
            self.solver.set_state(crate::jump::correct(&end, size, &before, &rate))?;
            return Ok(None);
        }
        // Back to before the jump, which is retried smaller with the same rate.
        self.jumping.rejected += 1;
        self.jumping.jumps -= 1;
        self.jumping.jumped -= size;
        self.solver.set_state(state.clone())?;
        (self.next, self.recent) = (next, recent);
        self.jacobians.clear();
        self.totals.take_back(&totals);
        // A jump of one cycle taken back: the cycles go on in sequence from its start.
        let jump = check.next > 0;
        if !jump {
            (self.jumping.size, self.jumping.previous) = (1, Some(before.clone()));
        }
        Ok(Some(Judged { state, rates: before, taken_back: true, jump }))
    }

    /// Cycle jumping, second part: jumps from the judged state over as many cycles as
    /// the control allows, short of the next output cycle and of the segment's last cycle.
    fn jump(&mut self, end: crate::state::State, rate: crate::jump::Rates) -> Result<()> {
        let cycle = self.cycle_of(self.next - 1);
        let size = self.jumping.size.max(1).min(self.jump_room(cycle));
        if size > 0 {
            // Steps per cycle: the next step starts from its phase in the cycle just done.
            let Some(first) = self.schedule.same_phase(self.next) else {
                return Ok(());
            };
            let shift = size * (self.next - first);
            let mut jumped = rate.advance(&end, size as f64);
            // The jumped cycles' increments count as taken (adaptive stepping's mean wear
            // per increment, `Solver::disagreement`, divides the jumped wear by them).
            jumped.increments += shift;
            self.solver.set_state(jumped)?;
            self.jumping.pending = Some(Jump {
                size,
                rates: rate,
                state: end,
                next: self.next,
                recent: self.recent.clone(),
                totals: self.totals,
            });
            self.next += shift;
            self.recent =
                std::mem::take(&mut self.recent).into_iter().map(|(k, v)| (k + shift, v)).collect();
            self.jacobians = std::mem::take(&mut self.jacobians)
                .into_iter()
                .map(|(k, v)| (k + shift, v))
                .collect();
            self.jumping.jumps += 1;
            self.jumping.jumped += size;
            self.jumping.largest = self.jumping.largest.max(size);
        }
        Ok(())
    }

    /// How many cycles after `cycle` may be jumped over: none of them an output cycle
    /// or its segment's last, so that the check cycle after them is at most that one.
    fn jump_room(&self, cycle: usize) -> usize {
        let mut base = 0;
        for s in &self.scene.program.segments {
            if let crate::program::Segment::Cycles { repeat, .. } = s {
                if cycle > base && cycle <= base + repeat {
                    let last = base + repeat;
                    let every = self.scene.file.output.every;
                    let next_output = ((cycle / every + 1) * every).min(last);
                    return next_output.saturating_sub(cycle + 1);
                }
                base += repeat;
            }
        }
        0
    }

    /// Readies `dir` for a fresh run: a missing or empty folder, or one holding a finished
    /// run of this scene (whose files go), or anything with `replace` (the older run's
    /// files go, other files stay). Otherwise refused, so that two runs never mix and no
    /// unfinished run is lost.
    fn claim(&self, dir: &Path, replace: bool) -> Result<()> {
        let (ours, others) = crate::output::survey(dir)?;
        if !(replace || ours.is_empty() && others.is_empty()) {
            let older =
                std::fs::read(dir.join("checkpoint.bin")).ok().and_then(|b| self.progress_of(&b));
            let what = match older {
                _ if !others.is_empty() => format!(
                    "files that no run wrote ({}{})",
                    others.iter().take(3).cloned().collect::<Vec<_>>().join(", "),
                    if others.len() > 3 { ", ..." } else { "" }
                ),
                Some(next) if next == self.schedule.len() => {
                    "the finished run of this scene (a rerun would replace its results)".into()
                }
                Some(next) => format!(
                    "an unfinished run of this scene (at increment {next} of {})",
                    self.schedule.len()
                ),
                None => "the results of another scene or of an older run".into(),
            };
            return invalid!("--out", "--out {}: the folder holds {what}; continue a run with --resume, replace it with --force (other files are kept), or choose another folder", dir.display());
        }
        for path in ours {
            std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
        }
        Ok(())
    }

    /// The next increment recorded in a run checkpoint of this scene and model, or None.
    fn progress_of(&self, bytes: &[u8]) -> Option<usize> {
        let mut r = Reader::open(bytes, Kind::Run, Model::Same(self.solver.fingerprint())).ok()?;
        (r.u64().ok()? == self.scene_hash)
            .then(|| r.count("the next increment", self.schedule.len()).ok())
            .flatten()
    }

    /// The body's displacement on its free DOFs at the current state under the loads of `step`.
    fn displacement(&self, step: &Step) -> Result<Vec<f64>> {
        crate::subsurface::displacement(&self.scene.model, &self.solver, &step.to.amplitudes)
    }

    fn summary(
        &self,
        wall: f64,
        this_call: usize,
        snapshots: usize,
        dir: &Path,
        (cycles, fatigue): (&[crate::regime::Cycle], &[crate::output::FatigueRow]),
    ) -> String {
        let t = &self.totals;
        let s = self.solver.summary();
        let done = match self.steady {
            Some(st) => {
                let left = self.scene.program.cycles().saturating_sub(st.cycle);
                format!("steady at cycle {}: over its last {STEADY_WINDOW} cycles the pressure at the end of the first ramp changed by at most {:.2e} of its maximum per cycle and the wear per cycle by at most {:.2e} of itself; at these rates the remaining {left} cycles could move them by up to {:.1} % and {:.1} % (stopped at increment {} of {})", st.cycle, st.pressure, st.wear_rate, 100.0 * left as f64 * st.pressure, 100.0 * left as f64 * st.wear_rate, self.next, self.schedule.len())
            }
            None if self.is_done() => "finished".to_string(),
            None if self.interrupted => format!(
                "interrupted at increment {} of {} (resume with --resume)",
                self.next,
                self.schedule.len()
            ),
            None => format!(
                "stopped at increment {} of {} (resume with --resume)",
                self.next,
                self.schedule.len()
            ),
        };
        format!(
            "scene: {}\nstatus: {done}\n\
             wall time: {wall:.2} s in this process (setup {:.2} s; increments {:.2} s over the whole run, {:.3} ms per increment)\n\
             increments: {} ({this_call} in this process); {}\n\
             Newton iterations: {} ({:.2} per increment, at most {}); chord steps: {} ({:.2} per increment)\n\
             line-search reductions: {} ({:.2} per iteration); Krylov iterations: {} ({:.1} per Newton iteration)\n\
             at the end: normal force {:.6e} N, max pressure {:.6e} Pa, contact area {:.6e} m^2, stick area {:.6e} m^2\n\
             at the end: worn volume {:.6e} m^3, max wear gap {:.6e} m, friction work {:.6e} J\n\
             {}{}{}{}{}{}{}{}{}outputs: {snapshots} snapshots in {}\n",
            self.scene.file.title,
            self.setup_seconds,
            t.seconds,
            1e3 * t.seconds / t.increments.max(1) as f64,
            t.increments,
            self.stepping(),
            t.iterations,
            t.iterations as f64 / t.increments.max(1) as f64,
            t.max_iterations,
            t.chord_steps,
            t.chord_steps as f64 / t.increments.max(1) as f64,
            t.line_search_reductions,
            t.line_search_reductions as f64 / t.iterations.max(1) as f64,
            t.krylov_iterations,
            t.krylov_iterations as f64 / t.iterations.max(1) as f64,
            s.force[0],
            s.max_pressure,
            s.contact_area,
            s.stick_area,
            s.worn_volume,
            s.max_wear,
            s.dissipation_total,
            self.peaks(),
            self.fretting(cycles),
            crack_initiation(fatigue),
            self.jumps(),
            self.full_body(),
            self.edge_warning(),
            self.entry_warning(),
            self.rule_warning(),
            self.time_error_warning(),
            dir.display()
        )
    }

    /// The summary's line on wear in contact-entry increments (empty below 10 % of the
    /// volume worn increment by increment, or with `contact-entry = "interpolated"`).
    fn entry_warning(&self) -> String {
        let t = &self.totals;
        let share = t.entry_worn_volume / t.worn_volume;
        if self.solver.options().entry != crate::stepping::Entry::Increment
            || !(share > ENTRY_WARNING)
        {
            return String::new();
        }
        format!(
            "warning: {:.0} % of the volume worn increment by increment ({:.3e} of {:.3e} m³) was worn by nodes in the increment they came into contact, \
             whose slip the paper's rule counts over the whole increment: up to that much of this run's wear depends on the time step; \
             use more increments or [solver] contact-entry = \"interpolated\"\n",
            100.0 * share,
            t.entry_worn_volume,
            t.worn_volume
        )
    }

    /// The summary's line on adaptive stepping's estimated time error (empty under fixed
    /// stepping or below twice the accuracy). Each checked increment's estimate is at
    /// most the accuracy times the larger of its own wear and the run's mean per
    /// increment (`Solver::disagreement`), so a run whose every increment met it stays
    /// below twice the accuracy; above it, increments reached the 64 sub-steps
    /// unresolved or the cycles between checks strayed from the sub-steps found.
    fn time_error_warning(&self) -> String {
        let t = &self.totals;
        let crate::stepping::Stepping::Adaptive { accuracy } = self.solver.options().stepping
        else {
            return String::new();
        };
        let share = t.time_error / t.worn_volume;
        if !(share > 2.0 * accuracy) {
            return String::new();
        }
        format!(
            "warning: adaptive stepping estimates the worn volume's time error at {:.1} % ({:.3e} of {:.3e} m³ worn increment by increment), \
             more than twice the accuracy {accuracy:e}: some increments were not resolved within it; \
             give the program more increments to start from or check the answer against a run with twice as many\n",
            100.0 * share,
            t.time_error,
            t.worn_volume
        )
    }

    /// The summary's line on the paper's wear rule (empty under the trapezoidal rule or
    /// when its estimated excess is below 5 % of the volume worn increment by increment).
    fn rule_warning(&self) -> String {
        let t = &self.totals;
        let share = t.rule_excess / t.worn_volume;
        if self.solver.options().wear_rule != crate::stepping::WearRule::Implicit
            || !(share.abs() > RULE_WARNING)
        {
            return String::new();
        }
        format!(
            "warning: the paper's wear rule wears each increment's slip with the increment's end P_n; the trapezoidal rule (the mean of start and end) \
             at the same solutions wears {:.0} % {} ({:.3e} m³ of the {:.3e} m³ worn increment by increment): a first-order error of this run's time step; \
             use more increments or [solver] wear-rule = \"trapezoidal\"\n",
            100.0 * share.abs(),
            if share > 0.0 { "less" } else { "more" },
            t.rule_excess.abs(),
            t.worn_volume
        )
    }

    /// How the increments were taken, and adaptive stepping's error estimate.
    fn stepping(&self) -> String {
        let t = &self.totals;
        match self.solver.options().stepping {
            crate::stepping::Stepping::Fixed => format!(
                "stepping: fixed ({} backward-Euler steps; no estimate of the time error: [solver] stepping = \"adaptive\" estimates and controls it)",
                t.substeps
            ),
            crate::stepping::Stepping::Adaptive { accuracy } => format!(
                "stepping: adaptive (accuracy {accuracy:e}): {} backward-Euler steps kept; estimated time error of the worn volume {:.3e} m^3 ({:.2} % of the volume worn increment by increment)",
                t.substeps,
                t.time_error,
                100.0 * t.time_error / t.worn_volume.max(f64::MIN_POSITIVE)
            ),
        }
    }

    /// The summary's line on cycle jumping, when it jumped.
    fn jumps(&self) -> String {
        let j = &self.jumping;
        if j.jumps == 0 && j.rejected == 0 {
            return String::new();
        }
        format!(
            "cycle jumping: {} jumps over {} cycles (the largest {}), {} taken back and retried smaller; {} of {} cycles computed\n",
            j.jumps,
            j.jumped,
            j.largest,
            j.rejected,
            self.scene.program.cycles().saturating_sub(j.jumped),
            self.scene.program.cycles()
        )
    }

    /// The summary's line on the largest force and pressure of the run.
    fn peaks(&self) -> String {
        let t = &self.totals;
        if t.peak_force.1 == 0 && t.peak_pressure.1 == 0 {
            return String::new();
        }
        let x = self.scene.model.surface.xyz[t.peak_pressure.2];
        let mut out = format!(
            "largest over the run (the modelled part's): normal force {:.6e} N (increment {}), pressure {:.6e} Pa (increment {}, contact node {} at x = {:.4e}, y = {:.4e}, z = {:.4e} m)\n",
            t.peak_force.0, t.peak_force.1, t.peak_pressure.0, t.peak_pressure.1, t.peak_pressure.2, x[0], x[1], x[2]
        );
        let (c, k, v) = t.cycle_peak;
        if c > 0 {
            out += &format!(
                "at the largest normal force of cycle {c} (increment {k}; the modelled part's): normal force {:.6e} N, max pressure {:.6e} Pa, contact area {:.6e} m^2, stick area {:.6e} m^2\n",
                v[0], v[1], v[2], v[3]
            );
        }
        out
    }

    /// The computed cycles of the run in `dir` (`regime::cycles`, from its history),
    /// written to cycles.csv.
    fn cycles(&self, dir: &Path) -> Result<Vec<crate::regime::Cycle>> {
        let rows = crate::output::history_columns(dir, &crate::regime::COLUMNS)?;
        let complete =
            self.next == 0 || self.schedule.get(self.next - 1).is_some_and(|s| s.cycle_end);
        let cycles = crate::regime::cycles(&rows, self.scene.tribology.mu, complete);
        if !cycles.is_empty() {
            crate::output::write_cycles(dir, &cycles, self.scene.model.modelled_fraction())?;
        }
        Ok(cycles)
    }

    /// The summary's lines for a fretting engineer (`regime`): the regime, the first and
    /// last computed cycles' amplitudes and energy, the scar, Hertz's contact of a
    /// sphere or a cylinder; the full body's figures.
    fn fretting(&self, cycles: &[crate::regime::Cycle]) -> String {
        use crate::regime::{run_regime, scar, Regime, SCAR_SHARE};
        let (model, k) = (&self.scene.model, 1.0 / self.scene.model.modelled_fraction());
        let mut out = String::new();
        if let (Some(a), Some(b)) = (cycles.first(), cycles.last()) {
            out += &format!("fretting regime: {}\n", run_regime(cycles));
            if a.regime != Regime::Normal || b.regime != Regime::Normal {
                out += &format!(
                    "cycles {} and {} (full body; every computed cycle in cycles.csv): Q* {:.4e} and {:.4e} N, Q*/(mu P) {:.3} and {:.3}, delta* {:.4e} and {:.4e} m, energy {:.4e} and {:.4e} J per cycle\n",
                    a.cycle, b.cycle, k * a.q_star, k * b.q_star, a.q_ratio, b.q_ratio,
                    a.delta_star, b.delta_star, k * a.energy, k * b.energy
                );
            }
        }
        let wear = &self.solver.state().wear;
        if let Some([x, y, depth]) = scar(&model.surface.xyz, wear, &model.symmetry_axes()) {
            out += &format!(
                "scar (wear gap above {:.0} % of its largest; full body): {x:.4e} m along x, {y:.4e} m along y, {depth:.4e} m deep\n",
                100.0 * SCAR_SHARE
            );
        }
        out + &self.hertz()
    }

    /// Hertz's unworn contact for a sphere, paraboloid or cylinder profile at the run's
    /// largest normal force, beside the largest pressure computed (empty for others).
    fn hertz(&self) -> String {
        use crate::regime::Curvature;
        let Some((curvature, e_star)) = crate::regime::hertzian(&self.scene) else {
            return String::new();
        };
        let t = &self.totals;
        let force = t.peak_force.0 / self.scene.model.modelled_fraction();
        if !(force > 0.0) {
            return String::new();
        }
        let (a, p0) = curvature.loaded(e_star, force);
        let (what, size, note) = match curvature {
            Curvature::Sphere { radius } => (format!("R = {radius:.4e} m"), "a", ""),
            Curvature::Cylinder { radius, length } => (
                format!(
                    "line contact, R = {radius:.4e} m, L = {length:.4e} m, P / L per unit length"
                ),
                "half-width a",
                " (a cylinder's sharp ends raise it above the line contact's p0)",
            ),
        };
        format!(
            "Hertz, unworn ({what}, E* = {e_star:.4e} Pa, P = {force:.4e} N, the largest normal force on the full body): {size} = {a:.4e} m, p0 = {p0:.4e} Pa; computed: the largest pressure {:.4e} Pa ({:+.1} %){note}\n",
            t.peak_pressure.0,
            100.0 * (t.peak_pressure.0 / p0 - 1.0)
        )
    }

    /// The summary's line on symmetry: what the figures are of, and the full body's.
    fn full_body(&self) -> String {
        let Some(part) = self.scene.model.modelled_part() else { return String::new() };
        let planes = self.scene.model.symmetry_planes();
        let k = 1.0 / self.scene.model.modelled_fraction();
        let s = self.solver.summary();
        format!(
            "modelled part: a {part} of the body (symmetry planes {}); the figures above are the {part}'s. \
             The full body at the end: normal force {:.6e} N, contact area {:.6e} m^2, worn volume {:.6e} m^3, friction work {:.6e} J\n",
            planes.join(", "),
            k * s.force[0],
            k * s.contact_area,
            k * s.worn_volume,
            k * s.dissipation_total
        )
    }

    /// The summary's line on contact at the patch's edge (empty when there was none).
    fn edge_warning(&self) -> String {
        let t = &self.totals;
        if t.edge_increments == 0 {
            return String::new();
        }
        let now = self.solver.summary().edge_contact;
        format!(
            "warning: contact reached the edge of the contact patch in {} increments (first at increment {}; {now} edge nodes in contact now): \
             the patch may cut the contact off and the forces be too small; enlarge contact.region (contact.edge = \"error\" makes it an error)\n",
            t.edge_increments, t.first_edge_increment
        )
    }

    /// A checkpoint (`checkpoint::Kind::Run`): scene hash, place in the program, totals,
    /// the solver state, cycle jumping's size and counts, and what the folder holds. In a check cycle (stopped
    /// or failed before the cycle's end), those from before its jump, as if taken back:
    /// the resumed run jumps afresh under the error control instead of keeping a jump
    /// nothing checked.
    pub fn checkpoint(&self) -> Vec<u8> {
        let (mut t, j) = (self.totals, &self.jumping);
        let (next, state, recent, jumps, jumped) = match &j.pending {
            Some(p) => {
                t.take_back(&p.totals);
                (p.next, &p.state, &p.recent, j.jumps - 1, j.jumped - p.size)
            }
            None => (self.next, self.solver.state(), &self.recent, j.jumps, j.jumped),
        };
        let mut w = Writer::new(Kind::Run, self.solver.fingerprint());
        w.u64(self.scene_hash)
            .usize(next)
            .usize(t.increments)
            .usize(t.iterations)
            .usize(t.line_search_reductions)
            .usize(t.krylov_iterations)
            .usize(t.chord_steps)
            .usize(t.max_iterations)
            .f64(t.seconds);
        w.usize(t.edge_increments).usize(t.first_edge_increment);
        w.f64(t.peak_force.0)
            .usize(t.peak_force.1)
            .f64(t.peak_pressure.0)
            .usize(t.peak_pressure.1)
            .usize(t.peak_pressure.2);
        w.usize(t.cycle_peak.0).usize(t.cycle_peak.1).f64s(&t.cycle_peak.2);
        w.f64(t.worn_volume).f64(t.entry_worn_volume).f64(t.rule_excess);
        w.usize(t.substeps).f64(t.time_error);
        state.write(&mut w);
        w.usize(recent.len());
        for (k, v) in recent {
            let p = &v.plan;
            w.usize(*k).f64s(&v.forces).usize(p.substeps).usize(p.settled as usize);
            w.f64(p.worn_volume_error);
        }
        // The factored systems, so that a resumed run takes the same chord steps (none
        // before a pending jump: the run resumes from before it).
        let jacobians = if j.pending.is_some() {
            Default::default()
        } else {
            self.jacobians.iter().collect::<Vec<_>>()
        };
        w.usize(jacobians.len());
        for (k, f) in jacobians {
            w.usize(*k);
            f.write(&mut w);
        }
        w.usize(j.size).usize(jumped).usize(jumps).usize(j.rejected).usize(j.largest);
        w.usize(self.folder.rows).usize(self.folder.snapshots);
        w.finish()
    }

    /// Resumes from `checkpoint`'s bytes; the run is untouched if they do not fit.
    pub fn resume(&mut self, bytes: &[u8]) -> Result<()> {
        let mut r = Reader::open(bytes, Kind::Run, Model::Same(self.solver.fingerprint()))?;
        if r.u64()? != self.scene_hash {
            return invalid!(
                "checkpoint",
                "the checkpoint belongs to a different scene file (edited since?)"
            );
        }
        let next = r.count("the next increment", self.schedule.len())?;
        let count = |r: &mut Reader, what: &str| r.count(what, usize::MAX);
        let totals = Totals {
            increments: count(&mut r, "increments")?,
            iterations: count(&mut r, "iterations")?,
            line_search_reductions: count(&mut r, "line-search reductions")?,
            krylov_iterations: count(&mut r, "Krylov iterations")?,
            chord_steps: count(&mut r, "chord steps")?,
            max_iterations: count(&mut r, "max iterations")?,
            seconds: r.f64("seconds")?,
            edge_increments: count(&mut r, "increments with contact on the patch edge")?,
            first_edge_increment: r
                .count("the first increment with contact on the patch edge", self.schedule.len())?,
            peak_force: (
                r.f64("the largest normal force")?,
                r.count("its increment", self.schedule.len())?,
            ),
            peak_pressure: (
                r.f64("the largest pressure")?,
                r.count("its increment", self.schedule.len())?,
                r.count("its node", self.solver.n_nodes().saturating_sub(1))?,
            ),
            cycle_peak: (
                r.count("the latest cycle", self.schedule.len())?,
                r.count("its peak increment", self.schedule.len())?,
                {
                    let v = r.f64s("its peak state", 4)?;
                    [v[0], v[1], v[2], v[3]]
                },
            ),
            worn_volume: r.f64("the volume worn increment by increment")?,
            entry_worn_volume: r.f64("the volume worn in contact-entry increments")?,
            rule_excess: r.f64("the wear rule's excess over the trapezoidal rule")?,
            substeps: count(&mut r, "sub-steps")?,
            time_error: r.f64("the estimated time error")?,
        };
        let state =
            crate::state::State::read(&mut r, self.solver.n_nodes(), self.solver.bulk().n_rigid())?;
        let len = 3 * self.solver.n_nodes() + self.solver.bulk().n_rigid();
        let mut recent = std::collections::BTreeMap::new();
        for _ in 0..r.count("stored cycle starts", self.schedule.len())? {
            let k = r.count("a stored step", self.schedule.len())?;
            let forces = r.f64s("a cycle start", len)?;
            let substeps = r.count("its sub-steps", usize::MAX)?;
            let settled = r.count("whether they are settled", 1)? == 1;
            let worn_volume_error = r.f64("its estimated time error")?;
            let plan = Plan { substeps, check: false, settled, worn_volume_error };
            recent.insert(k, Phase { forces, plan });
        }
        let mut jacobians = std::collections::BTreeMap::new();
        for _ in 0..r.count("stored Newton systems", self.schedule.len())? {
            let k = r.count("a stored step", self.schedule.len())?;
            // Balance rows: one per rigid mode and per force-driven foundation direction.
            jacobians.insert(
                k,
                Frozen::read(&mut r, self.solver.n_nodes(), self.solver.bulk().n_rigid() + 3)?,
            );
        }
        let cycles = self.scene.program.cycles();
        let jumping = Jumping {
            size: r.count("the next jump's size", usize::MAX)?,
            jumped: r.count("the cycles jumped over", cycles)?,
            jumps: r.count("the jumps", cycles)?,
            rejected: r.count("the jumps taken back", usize::MAX)?,
            largest: r.count("the largest jump", cycles)?,
            ..Default::default()
        };
        let folder = crate::output::Folder {
            rows: r.count("the history's rows", self.schedule.len())?,
            snapshots: r.count("the snapshots", self.schedule.len())?,
        };
        r.end()?;
        self.solver.set_state(state)?;
        self.next = next;
        self.totals = totals;
        self.recent = recent;
        self.jacobians = jacobians;
        self.jumping = jumping;
        self.folder = folder;
        Ok(())
    }
}

/// The summary's lines on crack initiation (`[output.fatigue]`): the first and the
/// last evaluated cycle's largest criteria and where (empty without rows).
fn crack_initiation(rows: &[crate::output::FatigueRow]) -> String {
    let (Some(a), Some(b)) = (rows.first(), rows.last()) else { return String::new() };
    let at = |(v, [x, y, z]): (f64, [f64; 3]), unit: &str| {
        format!("{v:.4e}{unit} at x = {x:.4e}, y = {y:.4e} m, {z:.4e} m deep")
    };
    let mut out = format!(
        "crack initiation (fatigue.csv, {} cycles evaluated): the largest Smith–Watson–Topper parameter in cycle {}: {}; in cycle {}: {}\n",
        rows.len(),
        a.cycle,
        at(a.swt, " Pa"),
        b.cycle,
        at(b.swt, " Pa")
    );
    let criteria = [
        ("Fatemi–Socie parameter", "", a.fatemi_socie.zip(b.fatemi_socie)),
        ("Ruiz fretting damage parameter", " Pa² m", a.ruiz.zip(b.ruiz)),
    ];
    for (name, unit, values) in criteria {
        if let Some((va, vb)) = values {
            out += &format!(
                "crack initiation: the largest {name} in cycle {}: {}; in cycle {}: {}\n",
                a.cycle,
                at(va, unit),
                b.cycle,
                at(vb, unit)
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pressures changing by `changes[k]` (relative) and a wear per cycle changing by
    /// `changes[k]` of itself from cycle to cycle: the cycle declared steady at `tol`.
    fn steady_at(changes: &[f64], tol: f64) -> Option<usize> {
        let mut trend = Trend::default();
        let (mut p, mut worn, mut rate) = (1.0, 0.0, 1e-9);
        for (k, c) in std::iter::once(&0.0).chain(changes).enumerate() {
            p *= 1.0 + c;
            rate *= 1.0 + c;
            worn += rate;
            if let Some(s) = trend.record(vec![p, 0.5 * p], worn, k + 1, tol) {
                return Some(s.cycle);
            }
        }
        None
    }

    /// One cycle's change under the tolerance is not a steady state; a window of them is.
    #[test]
    fn a_steady_state_is_a_window_of_small_changes() {
        let mut changes = vec![1.2e-3; 40];
        changes[20] = 0.9e-3;
        assert_eq!(steady_at(&changes, 1e-3), None);
        changes[25..].iter_mut().for_each(|c| *c = 0.5e-3);
        // Cycle 27 is the first whose pressure and wear per cycle changed by 0.5e-3
        // (cycle k + 1 changes by changes[k - 1]): the tenth such cycle is 36.
        assert_eq!(steady_at(&changes, 1e-3), Some(36));
        assert_eq!(steady_at(&[0.0; 5], 1e-3), None, "fewer cycles than the window");
    }
}

//! The numerical study: the methods compared in the same code, one measured run of an
//! indentation scene, and the facts a chart must carry.
use fretting::error::Result;
use fretting::laws::Formulation;
use fretting::model::Model;
use fretting::state::{Foundation, StepReport};
use fretting::stepping::{Load, Penalty, Solver, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};
use std::time::Instant;

/// A solution method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// The paper's: augmented Lagrangian, B-differentiable Newton with Armijo line search.
    Paper,
    /// The same Newton with full steps (no line search).
    FullSteps,
    /// Pure penalty regularisation of contact and friction, solved by the same Newton.
    Penalty,
    /// The paper's predecessor (Strömberg 1997): projections in the equilibrium
    /// equations, displacements and forces both Newton unknowns.
    Predecessor,
}

impl Method {
    pub const ALL: [Method; 4] =
        [Method::Paper, Method::FullSteps, Method::Penalty, Method::Predecessor];

    pub fn name(&self) -> &'static str {
        match self {
            Method::Paper => "augmented Lagrangian + line search (paper)",
            Method::FullSteps => "augmented Lagrangian, full Newton steps",
            Method::Penalty => "pure penalty",
            Method::Predecessor => "projections in equilibrium (Stromberg 1997)",
        }
    }
    pub fn short(&self) -> &'static str {
        match self {
            Method::Paper => "paper",
            Method::FullSteps => "full-steps",
            Method::Penalty => "penalty",
            Method::Predecessor => "predecessor",
        }
    }

    /// `base` with this method's formulation and line-search setting.
    pub fn options(&self, base: SolverOptions) -> SolverOptions {
        let mut o = base;
        o.newton.full_steps = *self == Method::FullSteps;
        o.formulation = match self {
            Method::Penalty => Formulation::Penalty,
            Method::Predecessor => Formulation::ProjectedEquilibrium,
            _ => Formulation::AugmentedLagrangian,
        };
        o
    }
}

/// The paper's first punch (R = 100 m) on the quarter half-space, patch 0.12 m with
/// `n` x `n` intervals (E = 210 GPa, nu = 0.3).
pub fn half_space_punch(n: usize) -> Result<Model> {
    let surface = ContactSurface::half_space(
        [[0.0, 0.12], [0.0, 0.12]],
        [n, n],
        Profile::Paraboloid { c: 0.005 },
        [true, true],
    )?;
    Ok(Model::half_space(
        surface,
        fretting::fe::Material::steel(),
        [true, true],
        fretting::halfspace::Choice::Auto,
    ))
}

/// What one run measured.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Measured {
    pub converged: bool,
    /// The error of the failed increment, if any.
    pub failure: String,
    pub increments: usize,
    pub iterations: usize,
    pub line_search_reductions: usize,
    /// Setup (condensation or forming W) and stepping wall times (s).
    pub setup_seconds: f64,
    pub solve_seconds: f64,
    /// Worst over increments of the KKT violations, forces relative to the largest
    /// P_n, penetration relative to the indentation.
    pub kkt_force: f64,
    pub kkt_penetration: f64,
    /// Final resultant normal force of the model (N) and maximum pressure (Pa).
    pub force: f64,
    pub max_pressure: f64,
    /// Any non-finite number seen in the state (must never happen).
    pub non_finite: bool,
    /// Largest P_n seen over the run (N): the scale of `kkt_force`.
    pub force_scale: f64,
}

impl Measured {
    /// Counts a solved increment, or records the failure; false when the run must stop.
    pub fn record_step(&mut self, step: Result<&StepReport>) -> bool {
        match step {
            Ok(r) => {
                self.increments += 1;
                self.iterations += r.newton.iterations;
                self.line_search_reductions += r.newton.line_search_reductions;
                true
            }
            Err(e) => {
                self.converged = false;
                self.failure = e.to_string();
                false
            }
        }
    }
}

/// Indents `model` to `depth` in `increments` increments, then runs `cycles` cycles of
/// unloading to zero and reloading (20 increments each) like the paper's Fig. 3;
/// `start` (if given) replaces the first increment's starting contact forces by a
/// multiple of the Hertz-like guess (a start far from the solution).
pub fn indentation(
    model: &Model,
    tribology: Tribology,
    options: SolverOptions,
    depth: f64,
    increments: usize,
    cycles: usize,
    far_start: Option<f64>,
) -> Result<Measured> {
    let t0 = Instant::now();
    let mut s = model.solver(tribology, options)?;
    let mut m = Measured { setup_seconds: t0.elapsed().as_secs_f64(), ..Default::default() };
    if let Some(factor) = far_start {
        let mut st = s.state().clone();
        for i in 0..s.n_nodes() {
            st.p[3 * i] = factor * 1e4;
            st.p[3 * i + 1] = -0.5 * factor * 1e4;
        }
        s.set_state(st)?;
    }
    let mut path: Vec<f64> =
        (1..=increments).map(|k| depth * (k as f64 / increments as f64)).collect();
    for _ in 0..cycles {
        path.extend((1..=10).map(|k| depth * (1.0 - k as f64 / 10.0)));
        path.extend((1..=10).map(|k| depth * (k as f64 / 10.0)));
    }
    let t1 = Instant::now();
    m.converged = true;
    for d in path {
        if !m.record_step(s.step(
            1.0,
            Load::Patterns(&[]),
            Foundation { d_n: d, ..Default::default() },
        )) {
            break;
        }
        record_kkt(&s, depth, &mut m);
    }
    m.solve_seconds = t1.elapsed().as_secs_f64();
    m.force = s.summary().force[0];
    m.max_pressure = s.summary().max_pressure;
    m.non_finite |= !m.force.is_finite() || !m.max_pressure.is_finite();
    Ok(m)
}

/// Updates the worst KKT violations and the non-finite flag from the solver's state.
pub fn record_kkt(s: &Solver, depth: f64, m: &mut Measured) {
    let k = s.kkt();
    m.force_scale = s.state().p.iter().step_by(3).fold(m.force_scale, |a, b| a.max(*b));
    m.kkt_force = m
        .kkt_force
        .max(k.negative_pressure.max(k.friction_excess) / m.force_scale.max(f64::MIN_POSITIVE));
    m.kkt_penetration = m.kkt_penetration.max(k.penetration / depth);
    m.non_finite |= s.state().p.iter().chain(&s.state().u).any(|x| !x.is_finite());
}

/// `r_i = factor I_i`, the paper's way of choosing the augmentation (or penalty) parameter.
pub fn per_weight(base: SolverOptions, factor: f64) -> SolverOptions {
    SolverOptions { penalty: Penalty::PerWeight(factor), ..base }
}

/// "CPU model, N cores; commit abc1234" for chart captions.
pub fn machine_and_commit() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    format!("{cpu}, {cores} cores; commit {commit}")
}

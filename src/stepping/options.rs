//! What the user chooses for the step solver: friction and wear, the augmentation
//! parameters, Newton, the increment's rules; their one validation; the node laws.
use crate::bulk::Bulk;
use crate::error::{invalid, Result};
use crate::laws::{Formulation, NodeLaw};
use crate::newton::{NewtonOptions, Tolerance};

/// Coulomb friction and Archard wear of the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tribology {
    /// Friction coefficient mu (-).
    pub mu: f64,
    /// Archard's wear coefficient k of eq. (4) (1/Pa); `k = k_a / (3 p_s)`.
    pub wear: f64,
}

impl Tribology {
    /// NaN and infinity are `NonFinite`, negative values `InvalidInput`.
    pub fn validate(&self) -> Result<()> {
        if crate::error::finite("mu", self.mu)? < 0.0 {
            return invalid!("mu", "friction coefficient mu = {} must be >= 0", self.mu);
        }
        if crate::error::finite("wear", self.wear)? < 0.0 {
            return invalid!("wear", "wear coefficient k = {} must be >= 0 (1/Pa)", self.wear);
        }
        Ok(())
    }
}

/// Choice of the augmentation parameters `r_i` of eqs (9)-(10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Penalty {
    /// `r_i = c I_i` (N/m with I_i in m^2): the paper uses c = 1e12 with E = 210 GPa.
    PerWeight(f64),
    /// `r_i = rho / W_ii` with `W_ii` the node's normal self-compliance: independent
    /// of units and material; rho of order one.
    ScaleFree(f64),
    /// The default: `ScaleFree(rho)` with `rho = min(1, sqrt(1000 / n_c))` for `n_c`
    /// contact nodes: `rho = 1` on coarse surfaces slows and then stalls Newton in
    /// stick–slip increments on fine half-space grids (`docs/solver-measurements.md`).
    Automatic,
}

impl Penalty {
    /// The augmentation parameter of a node with normal self-compliance `w_nn` and
    /// weight `weight` on a surface of `n` contact nodes.
    pub fn r(&self, w_nn: f64, weight: f64, n: usize) -> f64 {
        match *self {
            Penalty::PerWeight(c) => c * weight,
            Penalty::ScaleFree(rho) => rho / w_nn,
            Penalty::Automatic => (1000.0 / n as f64).sqrt().min(1.0) / w_nn,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    pub penalty: Penalty,
    pub newton: NewtonOptions,
    /// How many times a failed increment may be halved before the step fails (0 = never).
    pub max_cuts: usize,
    /// The paper's augmented Lagrangian (default) or a pure penalty regularisation.
    pub formulation: Formulation,
    /// What an increment whose contact reaches the patch's edge does.
    pub patch_edge: EdgePolicy,
    /// The increments as given, or adaptive ones controlled by an accuracy.
    pub stepping: Stepping,
    /// How a node that comes into contact during an increment slips and wears in it.
    pub entry: Entry,
    /// Which normal force an increment's slip wears with.
    pub wear_rule: WearRule,
    /// Which statuses (stick, slip) a converged increment reports.
    pub statuses: Statuses,
    /// The load program's mean tangential travel of the foundation per increment (m;
    /// `Program::travel_per_increment`, set by the scene; 0 for a host's own steps):
    /// the scale of the worn volume an increment can make before the run has worn
    /// (`Solver::disagreement`).
    pub travel_per_increment: f64,
}

/// The stick and slip statuses a converged increment reports (`stepping::probe`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Statuses {
    /// Those of an instant after its end, from a probe increment (the default): the
    /// stick zone does not lag by an increment's growth.
    #[default]
    After,
    /// The paper's: those of the increment itself (a node sticks only if it stuck over
    /// the whole increment), one solve fewer per increment.
    Increment,
}

/// How the increments are taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stepping {
    /// Each increment as given, in one backward-Euler step (the paper's).
    Fixed,
    /// Each increment in as many equal sub-steps as step doubling finds the worn volume,
    /// the normal force and the tangential forces of two sub-divisions to agree within
    /// `accuracy` (relative, `Solver::disagreement`);
    /// `Solver::advance_planned`, with a load program's same phases remembering their
    /// sub-steps (`Plan`).
    Adaptive { accuracy: f64 },
}

impl Stepping {
    /// The stepping of an accuracy as the shells take it (the C ABI's
    /// `FrettingOptions::accuracy`, the FMU's parameter): 0 for fixed increments, else
    /// adaptive (checked by `SolverOptions::validate`).
    pub fn of_accuracy(accuracy: f64) -> Stepping {
        if accuracy == 0.0 {
            Stepping::Fixed
        } else {
            Stepping::Adaptive { accuracy }
        }
    }

    /// The accuracy of `of_accuracy`: 0 for fixed increments.
    pub fn accuracy(self) -> f64 {
        match self {
            Stepping::Fixed => 0.0,
            Stepping::Adaptive { accuracy } => accuracy,
        }
    }
}

/// The normal force of Archard's law (eq. 4) over an increment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WearRule {
    /// The paper's: the end's `P_n` (backward Euler, first order in the increment).
    /// The default of the library (C ABI, FMU: the host's increments).
    #[default]
    Implicit,
    /// The mean of the start's and the end's `P_n` (second order where `P_n` and the
    /// slip are smooth; a node that closes in the increment wears with half its end force,
    /// one that opens with half its start force over the share before it opens,
    /// `Solver::exit_shares`). The default of a scene (`[solver] wear-rule`).
    Trapezoidal,
}

/// The slip of a node that is open at an increment's start and closed at its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Entry {
    /// The paper's: `ū` from its position at the start, so it wears and dissipates over
    /// the whole increment, also the part before it touched (first order in the
    /// increment, and large when most nodes enter in a few increments: a third of Fig.
    /// 3's wear at 20 increments per cycle). The default of the library (C ABI, FMU).
    #[default]
    Increment,
    /// Wear, friction work and slip path only over the share of the increment after it
    /// touches, `W_ii P_n / (g_0 + W_ii P_n)` (`Solver::entry_shares`); an increment
    /// with entering nodes is solved twice, the second time from the first's solution
    /// with the scaled wear. The friction laws are the paper's: stick (`ū = 0`) and the
    /// slip direction do not depend on the share. The default of a scene
    /// (`[solver] contact-entry`).
    Interpolated,
}

/// Contact on a node of the patch's edge (`Solver::set_patch_edge`): the patch may cut
/// the contact off, so the forces may be too small (a 1 mm indentation of a 100 m
/// sphere on a 0.12 m half-space patch carries 62 % of Hertz's force).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EdgePolicy {
    /// Accept the increment; `SurfaceSummary::edge_contact` counts the nodes.
    #[default]
    Warn,
    /// Fail the increment (`FailureKind::PatchEdge`), the state left as it was.
    Refuse,
}

/// The most halvings of a failed increment (`SolverOptions::max_cuts`): 2^-20 of an
/// increment is a millionth, below which a load change that Newton cannot follow is not
/// one that smaller steps resolve; a step that keeps failing costs one failed solve per
/// halving (the halvings are a stack of targets, not recursion: `Solver::advance`).
pub const MAX_CUTS: usize = 20;

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            penalty: Penalty::Automatic,
            newton: NewtonOptions::default(),
            max_cuts: 0,
            formulation: Formulation::AugmentedLagrangian,
            patch_edge: EdgePolicy::Warn,
            stepping: Stepping::Fixed,
            entry: Entry::Increment,
            wear_rule: WearRule::Implicit,
            statuses: Statuses::After,
            travel_per_increment: 0.0,
        }
    }
}

impl SolverOptions {
    /// The paper's settings (Sect. 4.3): r_i = 1e12 I_i, θ <= 1e-2.
    pub fn paper() -> Self {
        let mut o = SolverOptions { penalty: Penalty::PerWeight(1e12), ..Default::default() };
        o.newton.tolerance = Tolerance::PaperTheta(1e-2);
        o
    }

    /// The one check of the options, used by the solver, the scene parser, the C ABI
    /// and the FMU: NaN and infinity are `NonFinite`, the rest `InvalidInput`.
    pub fn validate(&self) -> Result<()> {
        let (name, v) = match self.penalty {
            Penalty::PerWeight(v) => ("penalty.per-weight", v),
            Penalty::ScaleFree(v) => ("penalty.scale-free", v),
            Penalty::Automatic => ("penalty", 1.0),
        };
        if !(crate::error::finite(name, v)? > 0.0) {
            return invalid!(name, "{v} must be > 0");
        }
        match self.newton.tolerance {
            Tolerance::Relative(t) => {
                if !(crate::error::finite("tolerance.relative", t)? > 0.0 && t < 1.0) {
                    return invalid!(
                        "tolerance.relative",
                        "relative tolerance = {t} must lie strictly between 0 and 1"
                    );
                }
            }
            Tolerance::PaperTheta(t) => {
                if !(crate::error::finite("tolerance.paper-theta", t)? > 0.0) {
                    return invalid!(
                        "tolerance.paper-theta",
                        "paper theta = {t} must be > 0 (N^2)"
                    );
                }
            }
        }
        if let Stepping::Adaptive { accuracy: a } = self.stepping {
            if !(crate::error::finite("accuracy", a)? > 0.0 && a < 1.0) {
                return invalid!("accuracy", "accuracy = {a} must lie strictly between 0 and 1");
            }
        }
        let travel = crate::error::finite("travel per increment", self.travel_per_increment)?;
        if travel < 0.0 {
            return invalid!("travel per increment", "{travel} m must be >= 0");
        }
        if self.newton.max_iterations == 0 {
            return invalid!("max-iterations", "max iterations = 0: Newton needs at least 1");
        }
        if self.max_cuts > MAX_CUTS {
            return invalid!("max-cuts", "max cuts = {} is more than {MAX_CUTS}: an increment halved {MAX_CUTS} times is a millionth of itself, and each halving costs up to one more failed solve", self.max_cuts);
        }
        let (b, g) = (
            crate::error::finite("line-search.beta", self.newton.beta)?,
            crate::error::finite("line-search.gamma", self.newton.gamma)?,
        );
        if !(b > 0.0 && b < 1.0 && g > 0.0 && g < 0.5) {
            return invalid!(
                "line-search",
                "line search beta = {b} must lie in (0, 1) and gamma = {g} in (0, 0.5)"
            );
        }
        Ok(())
    }
}

/// The laws of every node from the bulk, the weights, the tribology and the options.
pub(super) fn make_laws(
    bulk: &Bulk,
    weights: &[f64],
    t: &Tribology,
    o: &SolverOptions,
) -> Result<Vec<NodeLaw>> {
    if bulk.periodic() && t.mu > 0.0 {
        return invalid!("mu", "a periodic half-space is frictionless here (mu = {} given): its mean mode leaves uniform shear without compliance", t.mu);
    }
    (0..weights.len())
        .map(|i| {
            let r = o.penalty.r(bulk.w().block(i)[0][0], weights[i], weights.len());
            let free = [bulk.free()[3 * i], bulk.free()[3 * i + 1], bulk.free()[3 * i + 2]];
            if !free[0] {
                return invalid!(
                    format!("nodes[{i}]"),
                    "contact node {i} cannot move in its normal direction (constrained DOF)"
                );
            }
            Ok(NodeLaw {
                r,
                mu: t.mu,
                kappa: t.wear / weights[i],
                wear_per_slip: 0.0,
                free,
                formulation: o.formulation,
            })
        })
        .collect()
}

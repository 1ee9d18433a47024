//! The state of the contact surface at a converged increment `t_k` (what eqs 5-7
//! carry from one increment to the next) and what the last increment did.
use crate::condense::LoadResponse;
use crate::laws::Status;
use crate::newton::NewtonReport;

/// Position of the rigid foundation at the end of an increment (m): `d_n` towards the
/// body (indentation), `d_t`, `d_o` along the nodes' tangential directions.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Foundation {
    pub d_n: f64,
    pub d_t: f64,
    pub d_o: f64,
}

/// How one of the foundation's directions (n, t, o) is driven to the end of an
/// increment: to a position (m, as `Foundation`), or by a force (N) the rig applies to
/// the foundation, its position then an unknown of the increment. The normal force
/// pushes the foundation towards the body (the contact balances it: `sum P_n = F`); a
/// tangential force pulls it along t or o (`sum P_t = -Q`: a positive Q moves the
/// foundation along +t, as a positive `d_t` does).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    Position(f64),
    Force(f64),
}

impl Foundation {
    /// Every direction driven to this position.
    pub fn drive(self) -> [Drive; 3] {
        [Drive::Position(self.d_n), Drive::Position(self.d_t), Drive::Position(self.d_o)]
    }
}

/// What one increment did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepReport {
    pub newton: NewtonReport,
    /// Increments actually solved (1 unless the step was cut).
    pub substeps: usize,
    pub open: usize,
    pub stick: usize,
    pub slip: usize,
    /// Friction work of the increment, `sum P_T . ū` over the slipping nodes (J).
    pub dissipation: f64,
    /// Volume worn in the increment, `sum I_i Δw_i = k sum P_n |ū|` (m^3).
    pub worn_volume: f64,
    /// Of `worn_volume`, the part worn by nodes open at the increment's start (m^3): the
    /// paper's contact entry (`stepping::Entry::Increment`) wears their slip over the
    /// whole increment, an error of the time step.
    pub entry_worn_volume: f64,
    /// The paper's wear rule (`stepping::WearRule::Implicit`, eq. 4 at the end's `P_n`)
    /// against the trapezoidal rule at the same solutions (m^3): the leading term of its
    /// time error, `k |ū_i| (P_n,1 - P_n,0) / 2` per node (a node opening in the
    /// increment: `-k |ū_i| P_n,0 / 2`, as if it opened at the end; a cut or refined
    /// increment counts as one). 0 under the trapezoidal rule.
    pub rule_excess: f64,
}

impl StepReport {
    /// The open, stick and slip counts of the increment's statuses.
    pub fn count_statuses(&mut self, status: &[Status]) {
        self.open = status.iter().filter(|x| **x == Status::Open).count();
        self.stick = status.iter().filter(|x| **x == Status::Stick).count();
        self.slip = status.iter().filter(|x| **x == Status::Slip).count();
    }

    /// Adds the later increment `r` to these (a step of several increments): counts,
    /// work and volumes summed, the residual and the statuses `r`'s.
    pub fn add(&mut self, r: &StepReport) {
        self.newton.add(&r.newton);
        self.substeps += r.substeps;
        (self.open, self.stick, self.slip) = (r.open, r.stick, r.slip);
        self.dissipation += r.dissipation;
        self.worn_volume += r.worn_volume;
        self.entry_worn_volume += r.entry_worn_volume;
        self.rule_excess += r.rule_excess;
    }
}

/// The converged state at `t_k`.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub time: f64,
    pub increments: usize,
    /// Contact forces (P_n, P_t, P_o) per node (N).
    pub p: Vec<f64>,
    /// Rigid-mode amplitudes α of a body held only by the contact (m; empty otherwise).
    pub alpha: Vec<f64>,
    /// Frame displacements (u_n, u_t, u_o) per node (m).
    pub u: Vec<f64>,
    /// Tangential displacement relative to the foundation, `u_T - d_T` (m).
    pub slip_ref: Vec<[f64; 2]>,
    /// Wear gap w_i (m).
    pub wear: Vec<f64>,
    /// Slip increment ū of the last increment per node (m).
    pub last_slip: Vec<[f64; 2]>,
    /// Accumulated slip path `sum |ū|` per node (m).
    pub slip_path: Vec<f64>,
    /// Total friction work (J).
    pub dissipation: f64,
    pub status: Vec<Status>,
    pub foundation: Foundation,
    /// What the last increment's external load did at the surface.
    pub external: LoadResponse,
    pub last: StepReport,
}


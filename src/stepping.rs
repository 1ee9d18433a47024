//! Time stepping (backward Euler, eqs 5-7): the solver that owns the condensed
//! surface, the internal state (slip reference, wear gap) and the load history.
use crate::bulk::Bulk;
use crate::bulk::LoadResponse;
use crate::error::{check_finite, invalid, Error, Failure, FailureKind, Result};
use crate::laws::{length, Formulation, NodeLaw, Status};
use crate::newton::{self, Compliance, Frozen, Increment, NewtonOptions, Tolerance};
use crate::state::{Drive, Foundation, State, StepReport};
use crate::summary::SurfaceSummary;
use faer::Mat;
use std::sync::Arc;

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
        if crate::error::finite("friction coefficient mu", self.mu)? < 0.0 {
            return invalid!("friction coefficient mu = {} must be >= 0", self.mu);
        }
        if crate::error::finite("wear coefficient k", self.wear)? < 0.0 {
            return invalid!("wear coefficient k = {} must be >= 0 (1/Pa)", self.wear);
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
    /// contact nodes. Scale-free `rho = 1` served every grid up to a thousand nodes (the
    /// paper's punch, the FE scenes); on finer half-space grids it slowed and then
    /// stalled Newton in stick–slip increments (Spence 128^2: 13 Newton iterations per
    /// increment at rho = 1, 10 at 0.3; Cattaneo–Mindlin on 192 x 96: no convergence at
    /// 1 or 10, 10.8 iterations at 0.2; `docs/method.md`).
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
    /// Adaptive increments: each increment is checked by its two halves and refined
    /// where their wear gaps differ by more than this fraction of the increment's
    /// largest wear (`Solver::refine`; None: the program's increments as they are).
    pub wear_tolerance: Option<f64>,
    /// How a node that comes into contact during an increment slips and wears in it.
    pub entry: Entry,
    /// Which normal force an increment's slip wears with.
    pub wear_rule: WearRule,
}

/// The normal force of Archard's law (eq. 4) over an increment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WearRule {
    /// The paper's: the end's `P_n` (backward Euler, first order in the increment).
    #[default]
    Implicit,
    /// The mean of the start's and the end's `P_n` (second order where `P_n` and the
    /// slip are smooth; a node that closes in the increment wears with half its end force,
    /// one that opens with half its start force over the share before it opens,
    /// `Solver::exit_shares`).
    Trapezoidal,
}

/// The slip of a node that is open at an increment's start and closed at its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Entry {
    /// The paper's: `ū` from its position at the start, so it wears and dissipates over
    /// the whole increment, also the part before it touched (first order in the
    /// increment, and large when most nodes enter in a few increments: a third of Fig.
    /// 3's wear at 20 increments per cycle).
    #[default]
    Increment,
    /// Wear, friction work and slip path only over the share of the increment after it
    /// touches, `W_ii P_n / (g_0 + W_ii P_n)` (`Solver::entry_shares`); an increment
    /// with entering nodes is solved twice, the second time from the first's solution
    /// with the scaled wear. The friction laws are the paper's: stick (`ū = 0`) and the
    /// slip direction do not depend on the share.
    Interpolated,
}

/// Halvings of one increment the wear-error control may make (64 sub-increments).
const ADAPTIVE_DEPTH: usize = 6;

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

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            penalty: Penalty::Automatic,
            newton: NewtonOptions::default(),
            max_cuts: 0,
            formulation: Formulation::AugmentedLagrangian,
            patch_edge: EdgePolicy::Warn,
            wear_tolerance: None,
            entry: Entry::Increment,
            wear_rule: WearRule::Implicit,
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
            Penalty::PerWeight(v) => ("penalty per weight", v),
            Penalty::ScaleFree(v) => ("scale-free penalty", v),
            Penalty::Automatic => ("automatic penalty", 1.0),
        };
        if !(crate::error::finite(name, v)? > 0.0) {
            return invalid!("{name} = {v} must be > 0");
        }
        match self.newton.tolerance {
            Tolerance::Relative(t) => {
                if !(crate::error::finite("relative tolerance", t)? > 0.0 && t < 1.0) {
                    return invalid!("relative tolerance = {t} must lie strictly between 0 and 1");
                }
            }
            Tolerance::PaperTheta(t) => {
                if !(crate::error::finite("paper theta", t)? > 0.0) {
                    return invalid!("paper theta = {t} must be > 0 (N^2)");
                }
            }
        }
        if let Some(t) = self.wear_tolerance {
            if !(crate::error::finite("wear tolerance", t)? > 0.0) {
                return invalid!("wear tolerance = {t} must be > 0");
            }
        }
        if self.newton.max_iterations == 0 {
            return invalid!("max iterations = 0: Newton needs at least 1");
        }
        let (b, g) = (
            crate::error::finite("line-search beta", self.newton.beta)?,
            crate::error::finite("line-search gamma", self.newton.gamma)?,
        );
        if !(b > 0.0 && b < 1.0 && g > 0.0 && g < 0.5) {
            return invalid!(
                "line search beta = {b} must lie in (0, 1) and gamma = {g} in (0, 0.5)"
            );
        }
        Ok(())
    }
}

/// The external load of an increment, at its end.
#[derive(Debug, Clone, Copy)]
pub enum Load<'a> {
    /// One amplitude per load pattern.
    Patterns(&'a [f64]),
    /// The full external force vector F on K's DOFs.
    Force(&'a [f64]),
}

/// The step solver: condensed bulk, surface data, laws and state.
pub struct Solver {
    /// Shared by the solvers of models with the same body and contact surface
    /// (`Model::solver_sharing`): it is only read.
    bulk: Arc<Bulk>,
    gaps: Vec<f64>,
    weights: Vec<f64>,
    tribology: Tribology,
    options: SolverOptions,
    laws: Vec<NodeLaw>,
    /// Per node the turn of the bulk's tangent basis against the caller's frame.
    turns: Vec<[f64; 2]>,
    /// Response of the surface to each unit load pattern.
    patterns: Vec<LoadResponse>,
    /// Cache of the last full force vector and its response.
    force_cache: Option<(Vec<f64>, LoadResponse)>,
    /// Nodes on the patch's edge (`ContactSurface::edge`; none unless set).
    patch_edge: Vec<bool>,
    /// `W^-1` on the free rows, for a small dense W (`Bulk::dense_inverse`).
    w_inverse: Option<Mat<f64>>,
    state: State,
    /// The last system Newton factored in the last step (`take_jacobian`).
    jacobian: Option<Frozen>,
}

/// Where Newton starts an increment (`Solver::step_driven`).
#[derive(Clone, Copy)]
pub struct Start<'a> {
    /// P per node in the caller's frames, then α per rigid mode.
    pub forces: &'a [f64],
    /// A factored Newton system of an earlier increment (`Solver::take_jacobian`) for
    /// chord steps (`newton::solve`): the same phase of the previous load cycle.
    pub jacobian: Option<&'a Frozen>,
}

impl Solver {
    /// `gaps` are the initial gaps g_i (m), `weights` the I_i (m^2), one per contact node of `bulk`.
    pub fn new(
        bulk: impl Into<Arc<Bulk>>,
        gaps: Vec<f64>,
        weights: Vec<f64>,
        tribology: Tribology,
        options: SolverOptions,
    ) -> Result<Self> {
        let bulk = bulk.into();
        let nc = bulk.n_nodes();
        if gaps.len() != nc || weights.len() != nc {
            return invalid!(
                "{nc} contact nodes but {} gaps and {} weights",
                gaps.len(),
                weights.len()
            );
        }
        check_finite("gaps", &gaps)?;
        check_finite("weights", &weights)?;
        if let Some(i) = weights.iter().position(|w| !(*w > 0.0)) {
            return invalid!("weight I_{i} = {} must be positive", weights[i]);
        }
        tribology.validate()?;
        options.validate()?;
        let laws = make_laws(&bulk, &weights, &tribology, &options)?;
        let state = State {
            time: 0.0,
            increments: 0,
            p: vec![0.0; 3 * nc],
            alpha: vec![0.0; bulk.n_rigid()],
            u: vec![0.0; 3 * nc],
            slip_ref: vec![[0.0; 2]; nc],
            wear: vec![0.0; nc],
            last_slip: vec![[0.0; 2]; nc],
            slip_path: vec![0.0; nc],
            dissipation: 0.0,
            status: vec![Status::Open; nc],
            foundation: Foundation::default(),
            external: LoadResponse::zeros(nc, bulk.n_rigid()),
            last: StepReport::default(),
        };
        let turns = bulk.tangent_turns();
        let w_inverse = bulk.dense_inverse();
        Ok(Solver {
            bulk,
            gaps,
            weights,
            tribology,
            options,
            laws,
            turns,
            patterns: vec![],
            force_cache: None,
            patch_edge: vec![false; nc],
            w_inverse,
            state,
            jacobian: None,
        })
    }

    /// The last system Newton factored in the last step (None if it factored none), once.
    pub fn take_jacobian(&mut self) -> Option<Frozen> {
        self.jacobian.take()
    }

    pub fn n_nodes(&self) -> usize {
        self.weights.len()
    }
    pub fn state(&self) -> &State {
        &self.state
    }
    /// The condensed bulk (W, rigid modes, load and field recovery).
    pub fn bulk(&self) -> &Bulk {
        &self.bulk
    }
    /// The condensed bulk, for another solver of the same body and surface.
    pub fn shared_bulk(&self) -> Arc<Bulk> {
        Arc::clone(&self.bulk)
    }
    /// Initial gaps g_i (m) and weights I_i (m^2) of the contact nodes.
    pub fn gaps(&self) -> &[f64] {
        &self.gaps
    }
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    pub fn tribology(&self) -> Tribology {
        self.tribology
    }
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }
    /// The laws of each node (augmentation `r_i`, `mu`, `k / I_i`, free directions).
    pub fn laws(&self) -> &[NodeLaw] {
        &self.laws
    }
    /// Changes the options (validated; the laws follow a new penalty); keeps the state.
    pub fn set_options(&mut self, options: SolverOptions) -> Result<()> {
        options.validate()?;
        self.laws = make_laws(&self.bulk, &self.weights, &self.tribology, &options)?;
        self.options = options;
        Ok(())
    }
    /// Marks the nodes on the patch's edge, one flag per contact node (see `EdgePolicy`).
    pub fn set_patch_edge(&mut self, edge: &[bool]) -> Result<()> {
        if edge.len() != self.n_nodes() {
            return invalid!(
                "{} patch-edge flags for {} contact nodes",
                edge.len(),
                self.n_nodes()
            );
        }
        self.patch_edge = edge.to_vec();
        Ok(())
    }
    pub fn patch_edge(&self) -> &[bool] {
        &self.patch_edge
    }
    /// Replaces the state (a restored checkpoint); its sizes must match.
    pub fn set_state(&mut self, state: State) -> Result<()> {
        let nc = self.n_nodes();
        let m = self.bulk.n_rigid();
        let s = &state;
        let sizes = [
            s.p.len(),
            s.u.len(),
            s.external.u.len(),
            s.wear.len(),
            s.slip_ref.len(),
            s.last_slip.len(),
            s.slip_path.len(),
            s.status.len(),
            s.alpha.len(),
            s.external.balance.len(),
        ];
        if sizes != [3 * nc, 3 * nc, 3 * nc, nc, nc, nc, nc, nc, m, m] {
            return invalid!(
                "state does not match a surface of {nc} contact nodes and {m} rigid modes"
            );
        }
        self.state = state;
        Ok(())
    }

    /// Identifies the model a checkpoint belongs to: the bulk's compliance, the gaps,
    /// weights and free directions of the surface, mu and k.
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::checkpoint::Hasher::default();
        h.word(self.bulk.fingerprint())
            .reals(&self.gaps)
            .reals(&self.weights)
            .reals(&[self.tribology.mu, self.tribology.wear]);
        h.finish()
    }

    /// A checkpoint of the state (`checkpoint::Kind::Solver`), with `extra` reals after it
    /// (the C ABI's foundation position).
    pub fn save(&self, extra: &[f64]) -> Vec<u8> {
        let mut w =
            crate::checkpoint::Writer::new(crate::checkpoint::Kind::Solver, self.fingerprint());
        self.state.write(&mut w);
        w.f64s(extra);
        w.finish()
    }

    /// Restores a checkpoint of `save` taken on this model; returns its `n_extra` reals.
    /// The state is untouched when the checkpoint is refused.
    pub fn restore(&mut self, bytes: &[u8], n_extra: usize) -> Result<Vec<f64>> {
        let mut r = crate::checkpoint::Reader::open(
            bytes,
            crate::checkpoint::Kind::Solver,
            self.fingerprint(),
        )?;
        let state = State::read(&mut r, self.n_nodes(), self.bulk.n_rigid())?;
        let extra = r.f64s("extra values", n_extra)?;
        r.end()?;
        self.set_state(state)?;
        Ok(extra)
    }

    /// Adds a load pattern (a force vector on K's DOFs); amplitudes scale it in `Load::Patterns`.
    pub fn add_load_pattern(&mut self, force: &[f64]) -> Result<()> {
        self.patterns.push(self.bulk.load_response(force)?);
        Ok(())
    }
    /// A load pattern given as the displacements of a condensed host's retained DOFs
    /// under it (`Condensation::of_condensed`).
    pub fn add_displacement_pattern(&mut self, u: &[f64]) -> Result<()> {
        let Some(c) = self.bulk.fe() else {
            return invalid!("a half-space takes no load patterns: drive it with the foundation");
        };
        self.patterns.push(c.load_response_of_displacement(u)?);
        Ok(())
    }
    pub fn n_patterns(&self) -> usize {
        self.patterns.len()
    }

    /// Changes friction and wear coefficients (keeps the state).
    pub fn set_tribology(&mut self, tribology: Tribology) -> Result<()> {
        tribology.validate()?;
        self.laws = make_laws(&self.bulk, &self.weights, &tribology, &self.options)?;
        self.tribology = tribology;
        Ok(())
    }

    fn external_response(&mut self, load: Load) -> Result<LoadResponse> {
        match load {
            Load::Patterns(a) => {
                if a.len() != self.patterns.len() {
                    return invalid!(
                        "{} load amplitudes given, the model has {} load patterns",
                        a.len(),
                        self.patterns.len()
                    );
                }
                check_finite("load amplitudes", a)?;
                let mut r = LoadResponse::zeros(self.n_nodes(), self.bulk.n_rigid());
                for (amp, pat) in a.iter().zip(&self.patterns) {
                    r.add_scaled(*amp, pat);
                }
                Ok(r)
            }
            Load::Force(f) => {
                if let Some((cf, cu)) = &self.force_cache {
                    if cf.as_slice() == f {
                        return Ok(cu.clone());
                    }
                }
                let r = self.bulk.load_response(f)?;
                self.force_cache = Some((f.to_vec(), r.clone()));
                Ok(r)
            }
        }
    }

    /// One increment of length `dt` (s) to the load and foundation position at its end.
    /// On error the state is exactly the last converged one.
    pub fn step(&mut self, dt: f64, load: Load, foundation: Foundation) -> Result<&StepReport> {
        self.step_from(dt, load, foundation, None)
    }

    /// `step`, with Newton started from the forces `start` (P per node in the caller's
    /// frames, then α per rigid mode) instead of the last converged ones: a better
    /// guess (the same phase of the previous load cycle) saves iterations; the solution
    /// and its acceptance are the same.
    pub fn step_from(
        &mut self,
        dt: f64,
        load: Load,
        foundation: Foundation,
        start: Option<&[f64]>,
    ) -> Result<&StepReport> {
        self.step_driven(
            dt,
            load,
            foundation.drive(),
            start.map(|forces| Start { forces, jacobian: None }),
        )
    }

    /// `step_from` with each of the foundation's directions (n, t, o) driven to a
    /// position or to a resultant contact force (`Drive`). A force-driven direction's
    /// position is an unknown of the increment with one balance row, like a rigid mode's
    /// amplitude: the foundation moves rigidly along each node's direction, so the column
    /// of `G` is 1 on every node's row of that direction. A tangential force beyond what
    /// friction can carry (|Q| > mu P) has no solution: the increment fails.
    pub fn step_driven(
        &mut self,
        dt: f64,
        load: Load,
        drive: [Drive; 3],
        start: Option<Start>,
    ) -> Result<&StepReport> {
        if !crate::error::finite("time increment dt", dt)?.is_sign_positive() || dt == 0.0 {
            return invalid!(
                "time increment dt = {dt} must be > 0 (every step is an increment of the history)"
            );
        }
        self.jacobian = None;
        let values = drive.map(|d| match d {
            Drive::Position(v) | Drive::Force(v) => v,
        });
        check_finite("foundation drive (positions and forces)", &values)?;
        if self.bulk.periodic() && !matches!(drive[0], Drive::Force(_)) {
            return invalid!("a periodic half-space has no compliance for a uniform pressure: prescribe the normal force (normal-force) instead of the indentation");
        }
        if let Some(Start { forces: x, .. }) = start {
            if x.len() != 3 * self.n_nodes() + self.bulk.n_rigid() {
                return invalid!(
                    "a Newton start of {} values for {} contact nodes and {} rigid modes",
                    x.len(),
                    self.n_nodes(),
                    self.bulk.n_rigid()
                );
            }
            check_finite("Newton start", x)?;
        }
        let external = self.external_response(load)?;
        let mut next = self.state.clone();
        let mut report = StepReport::default();
        let mut jacobian = None;
        self.advance(
            &mut next,
            &external,
            drive,
            self.options.max_cuts,
            start,
            &mut report,
            &mut jacobian,
        )?;
        if self.options.patch_edge == EdgePolicy::Refuse {
            let sum = SurfaceSummary::of(&next, &self.weights, &self.patch_edge);
            if sum.edge_contact > 0 {
                let nodes: Vec<usize> = (0..self.n_nodes())
                    .filter(|&i| {
                        self.patch_edge[i] && sum.in_contact(next.p[3 * i], self.weights[i])
                    })
                    .take(5)
                    .collect();
                let edge = sum.edge_contact;
                return Err(Error::NotConverged(Box::new(Failure {
                    iterations: report.newton.iterations,
                    line_search_reductions: report.newton.line_search_reductions,
                    residual: report.newton.residual,
                    worst_nodes: nodes,
                    detail: format!("{edge} nodes of the patch's edge carry pressure, so the patch may cut the contact off; enlarge the patch"),
                    ..Failure::new(FailureKind::PatchEdge)
                })));
            }
        }
        self.wear_time_errors(&next, &mut report);
        next.time = self.state.time + dt;
        next.increments = self.state.increments + 1;
        next.last = report;
        self.state = next;
        self.jacobian = jacobian;
        Ok(&self.state.last)
    }

    /// Solves to (`external`, `drive`) from `s`, halving the increment up to `cuts` times
    /// (the halves start from the converged forces, not from `start`).
    /// `jacobian` receives the last system Newton factored, if any.
    #[allow(clippy::too_many_arguments)]
    fn advance(
        &self,
        s: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        cuts: usize,
        start: Option<Start>,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        let adaptive = self.options.wear_tolerance.filter(|_| self.wears());
        let Some(tol) = adaptive else {
            return match self.solve_increment(s, external, drive, start, report, jacobian) {
                Ok(()) => Ok(()),
                Err(e) if cuts == 0 => Err(e),
                Err(_) => self.cut(s, external, drive, cuts, report, jacobian),
            };
        };
        // Adaptive increments keep `s` as the start of their checks. The checks solve
        // more than they keep: the increment's wear, work and statuses are those of the
        // accepted path, added to what the report held before (Newton's counts are all of it).
        let (before, volume, work) = (s.clone(), report.worn_volume, report.dissipation);
        let mut one = s.clone();
        match self.solve_increment(&mut one, external, drive, start, report, jacobian) {
            Ok(()) => {
                self.refine(s, one, external, drive, tol, ADAPTIVE_DEPTH, report, jacobian)?;
                report.worn_volume = volume
                    + s.wear
                        .iter()
                        .zip(&before.wear)
                        .zip(&self.weights)
                        .map(|((a, b), w)| w * (a - b))
                        .sum::<f64>();
                report.dissipation = work + s.dissipation - before.dissipation;
                report.count_statuses(&s.status);
                Ok(())
            }
            Err(e) if cuts == 0 => Err(e),
            Err(_) => self.cut(s, external, drive, cuts, report, jacobian),
        }
    }

    /// The increment from `s` to the target as two halves, each allowed `cuts - 1` more halvings.
    fn cut(
        &self,
        s: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        cuts: usize,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        let (mid, mid_drive) = self.midpoint(s, external, drive);
        self.advance(s, &mid, mid_drive, cuts - 1, None, report, jacobian)?;
        self.advance(s, external, drive, cuts - 1, None, report, jacobian)
    }

    /// The load half-way from `s` (its last converged position or resultant) to the target.
    fn midpoint(
        &self,
        s: &State,
        external: &LoadResponse,
        drive: [Drive; 3],
    ) -> (LoadResponse, [Drive; 3]) {
        let mid = s.external.midpoint(external);
        let (f0, sum) = (s.foundation, SurfaceSummary::of(s, &self.weights, &self.patch_edge));
        let position = [f0.d_n, f0.d_t, f0.d_o];
        let mid_drive: [Drive; 3] = std::array::from_fn(|k| match drive[k] {
            Drive::Position(v) => Drive::Position(0.5 * (position[k] + v)),
            // The rig's force balances the contact's resultant (`SHIFT_SIGN`).
            Drive::Force(v) => Drive::Force(0.5 * (SHIFT_SIGN[k] * sum.force[k] + v)),
        });
        (mid, mid_drive)
    }

    /// Adaptive increments (`SolverOptions::wear_tolerance`): `one` is `s` taken to the
    /// target in one step; two half steps check it. Where their wear gaps differ by
    /// more than `tol` of the largest wear-gap increment, each half is refined the same
    /// way (at most `depth` more halvings); otherwise the two halves are taken. Halves
    /// that do not converge leave the single step, which did.
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        s: &mut State,
        one: State,
        external: &LoadResponse,
        drive: [Drive; 3],
        tol: f64,
        depth: usize,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        let (mid, mid_drive) = self.midpoint(s, external, drive);
        let mut half = s.clone();
        let halves = self
            .solve_increment(&mut half, &mid, mid_drive, None, report, jacobian)
            .and_then(|()| {
                let mut two = half.clone();
                self.solve_increment(&mut two, external, drive, None, report, jacobian)
                    .map(|()| two)
            });
        let Ok(two) = halves else {
            *s = one;
            return Ok(());
        };
        let scale = two.wear.iter().zip(&s.wear).fold(0.0f64, |m, (a, b)| m.max(a - b));
        let error = one.wear.iter().zip(&two.wear).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        if error <= tol * scale || depth == 0 {
            *s = two;
            return Ok(());
        }
        self.refine(s, half, &mid, mid_drive, tol, depth - 1, report, jacobian)?;
        let mut rest = s.clone();
        self.solve_increment(&mut rest, external, drive, None, report, jacobian)?;
        self.refine(s, rest, external, drive, tol, depth - 1, report, jacobian)
    }

    /// One backward-Euler increment from `s` (updated on success only). The state is in
    /// the caller's frames; Newton works in the bulk's (tangent bases turned where a
    /// constrained component lies in the tangent plane).
    fn solve_increment(
        &self,
        s: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        start: Option<Start>,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        let nc = self.n_nodes();
        let turn = &self.turns;
        // A force-driven direction's position is unknown: the gap and the slip reference
        // take 0 for it, and the foundation's motion enters as a column of G.
        let position = drive.map(|d| match d {
            Drive::Position(v) => v,
            Drive::Force(_) => 0.0,
        });
        let forced: Vec<(usize, f64)> = drive
            .iter()
            .enumerate()
            .filter_map(|(k, d)| if let Drive::Force(f) = d { Some((k, *f)) } else { None })
            .collect();
        let gap: Vec<f64> = (0..nc).map(|i| self.gaps[i] - position[0] + s.wear[i]).collect();
        let slip_ref: Vec<[f64; 2]> = (0..nc)
            .map(|i| {
                turned(turn[i], [position[1] + s.slip_ref[i][0], position[2] + s.slip_ref[i][1]])
            })
            .collect();
        let trial_t: Vec<[f64; 2]> =
            (0..nc).map(|i| turned(turn[i], [s.p[3 * i + 1], s.p[3 * i + 2]])).collect();
        let free = self.bulk.free();
        let (g, balance) = if forced.is_empty() {
            (None, external.balance.clone())
        } else {
            // Body-side shift β_k = SHIFT_SIGN[k] d_k along each node's direction k.
            let rigid = self.bulk.g();
            let mut g = Mat::<f64>::zeros(3 * nc, rigid.ncols() + forced.len());
            g.as_mut().submatrix_mut(0, 0, 3 * nc, rigid.ncols()).copy_from(rigid);
            for (col, &(k, _)) in forced.iter().enumerate() {
                for i in 0..nc {
                    let v = match k {
                        0 => [1.0, 0.0, 0.0],
                        1 => {
                            let t = turned(turn[i], [1.0, 0.0]);
                            [0.0, t[0], t[1]]
                        }
                        _ => {
                            let t = turned(turn[i], [0.0, 1.0]);
                            [0.0, t[0], t[1]]
                        }
                    };
                    for a in 0..3 {
                        if free[3 * i + a] {
                            g[(3 * i + a, rigid.ncols() + col)] = v[a];
                        }
                    }
                }
            }
            (
                Some(g),
                external
                    .balance
                    .iter()
                    .copied()
                    .chain(forced.iter().map(|&(k, f)| SHIFT_SIGN[k] * f))
                    .collect(),
            )
        };
        let inc = Increment {
            u_ext: &external.u,
            balance: &balance,
            gap: &gap,
            slip_ref: &slip_ref,
            trial_t: &trial_t,
        };
        let (p0, alpha0) = match start {
            Some(Start { forces: x, .. }) => x.split_at(3 * nc),
            None => (s.p.as_slice(), s.alpha.as_slice()),
        };
        let was = [s.foundation.d_n, s.foundation.d_t, s.foundation.d_o];
        let mut x: Vec<f64> = (0..nc)
            .flat_map(|i| {
                let t = turned(turn[i], [p0[3 * i + 1], p0[3 * i + 2]]);
                [p0[3 * i], t[0], t[1]]
            })
            .chain(alpha0.iter().copied())
            .chain(forced.iter().map(|&(k, _)| SHIFT_SIGN[k] * was[k]))
            .collect();
        let c = Compliance {
            w: self.bulk.w(),
            g: g.as_ref().unwrap_or(self.bulk.g()),
            w_inverse: self.w_inverse.as_ref(),
        };
        let solve = if self.options.formulation == Formulation::ProjectedEquilibrium {
            newton::solve_projected
        } else {
            newton::solve
        };
        // The start, kept for the continuation on the wear term (only wear needs it).
        let start_x = self.wears().then(|| x.clone());
        // The increment's laws: the trapezoidal rule's share of the start's P_n (eq. 4).
        let trapezoid: Vec<NodeLaw>;
        let base: &[NodeLaw] = match self.options.wear_rule {
            WearRule::Implicit => &self.laws,
            WearRule::Trapezoidal => {
                trapezoid = self
                    .laws
                    .iter()
                    .enumerate()
                    .map(|(i, l)| NodeLaw {
                        kappa: 0.5 * l.kappa,
                        wear_per_slip: 0.5 * l.kappa * s.p[3 * i].max(0.0),
                        ..*l
                    })
                    .collect();
                &trapezoid
            }
        };
        let first =
            solve(c, base, &inc, &mut x, &self.options.newton, start.and_then(|s| s.jacobian));
        let mut converged = match (first, start_x) {
            (Ok(done), _) => done,
            // Continuation on the wear term: the increment without wear (whose Newton
            // is the paper's contact-friction one) starts the full one.
            (Err(f), Some(start_x)) => {
                let unworn: Vec<NodeLaw> =
                    base.iter().map(|l| NodeLaw { kappa: 0.0, wear_per_slip: 0.0, ..*l }).collect();
                x.copy_from_slice(&start_x);
                match solve(c, &unworn, &inc, &mut x, &self.options.newton, None) {
                    Ok(_) => solve(c, base, &inc, &mut x, &self.options.newton, None)
                        .map_err(|f| Error::NotConverged(Box::new(f)))?,
                    Err(_) => return Err(Error::NotConverged(Box::new(f))),
                }
            }
            (Err(f), None) => return Err(Error::NotConverged(Box::new(f))),
        };
        // `Entry::Interpolated`: the increment again (from its solution) with each
        // entering node's wear scaled to its share in contact.
        let share = self.entry_shares(s, c, &x);
        let scaled: Vec<NodeLaw>;
        let laws = match &share {
            Some(share) => {
                scaled = base
                    .iter()
                    .zip(share)
                    .map(|(l, f)| NodeLaw {
                        kappa: f * l.kappa,
                        wear_per_slip: f * l.wear_per_slip,
                        ..*l
                    })
                    .collect();
                let first = std::mem::replace(
                    &mut converged,
                    solve(c, &scaled, &inc, &mut x, &self.options.newton, None)
                        .map_err(|f| Error::NotConverged(Box::new(f)))?,
                );
                // The increment's counts are both solves', its residual the second's.
                let mut both = first.report;
                both.add(&converged.report);
                converged.report = both;
                converged.jacobian = converged.jacobian.or(first.jacobian);
                &scaled
            }
            None => base,
        };
        let newton::Converged { report: nr, u, status, threshold, jacobian: factored } = converged;
        if factored.is_some() {
            *jacobian = factored;
        }
        self.accept(c, laws, &inc, &x, &u, threshold, &nr)?;
        let mut alpha = x.split_off(3 * nc);
        let shifts = alpha.split_off(self.bulk.n_rigid());
        let mut d = position;
        // Newton's u_c includes the shifts (the slips are taken from it); the body's own
        // displacement, stored, does not.
        let u_c = u;
        let mut u = u_c.clone();
        for (col, &(k, _)) in forced.iter().enumerate() {
            let gcol = c.g.col_as_slice(self.bulk.n_rigid() + col);
            u.iter_mut().zip(gcol).for_each(|(v, gk)| *v -= gk * shifts[col]);
            d[k] = SHIFT_SIGN[k] * shifts[col];
        }
        let foundation = Foundation { d_n: d[0], d_t: d[1], d_o: d[2] };
        let exits = self.exit_shares(s, c, &inc, &x, &u_c);
        let mut p = x;
        // Eq. (7) and the internal-variable updates after convergence; back to the caller's frames.
        for i in 0..nc {
            let slip = laws[i].free_slip(inc.slip(&u_c, i));
            let sn = length(slip[0], slip[1]);
            let dw = (laws[i].kappa * p[3 * i].max(0.0)
                + exits.as_ref().map_or(1.0, |e| e[i]) * laws[i].wear_per_slip)
                * sn;
            // The share of the increment in contact (`Entry`).
            let f = share.as_ref().map_or(1.0, |f| f[i]);
            s.wear[i] += dw;
            s.slip_path[i] += f * sn;
            report.worn_volume += self.weights[i] * dw;
            // Friction work, eq. (3): only slipping nodes dissipate (at sticking ones ū
            // is zero up to round-off, which would give work of either sign).
            // The trapezoidal rule's: `mu` times the mean `P_n` along the slip, as the wear is
            // `k` times it (the start's `P_T` may point against a slip reversed in the increment).
            let work = match self.options.wear_rule {
                WearRule::Trapezoidal if self.laws[i].kappa > 0.0 => {
                    laws[i].mu * dw / self.laws[i].kappa
                }
                _ if status[i] == Status::Slip => {
                    f * (p[3 * i + 1] * slip[0] + p[3 * i + 2] * slip[1])
                }
                _ => 0.0,
            };
            report.dissipation += work;
            s.dissipation += work;
            s.last_slip[i] = unturned(turn[i], slip);
            for v in [&mut p, &mut u] {
                [v[3 * i + 1], v[3 * i + 2]] = unturned(turn[i], [v[3 * i + 1], v[3 * i + 2]]);
            }
            s.slip_ref[i] = [u[3 * i + 1] - foundation.d_t, u[3 * i + 2] - foundation.d_o];
        }
        report.substeps += 1;
        report.newton.add(&nr);
        report.count_statuses(&status);
        s.p = p;
        s.alpha = alpha;
        s.u = u;
        s.status = status;
        s.foundation = foundation;
        s.external = external.clone();
        Ok(())
    }

    /// The increment's `entry_worn_volume` and `rule_excess` (`StepReport`) from the
    /// converged state to `end`, the whole step (cut or refined) as one increment.
    fn wear_time_errors(&self, end: &State, report: &mut StepReport) {
        let implicit = self.options.wear_rule == WearRule::Implicit;
        let start = &self.state;
        for i in 0..self.n_nodes() {
            let (p0, p1, dw, w) =
                (start.p[3 * i], end.p[3 * i], end.wear[i] - start.wear[i], self.weights[i]);
            if p0 <= 0.0 {
                report.entry_worn_volume += w * dw;
            }
            if implicit && p1 > 0.0 {
                report.rule_excess += w * dw * (p1 - p0.max(0.0)) / (2.0 * p1);
            } else if implicit && p0 > 0.0 {
                let slip = end.last_slip[i];
                report.rule_excess -= w * 0.5 * self.laws[i].kappa * p0 * slip[0].hypot(slip[1]);
            }
        }
    }

    /// Whether any node wears (`k > 0`).
    fn wears(&self) -> bool {
        self.laws.iter().any(|l| l.kappa > 0.0)
    }

    /// `Entry::Interpolated`: per node the share of the increment after it touches, at
    /// the increment's solution `x` (1 for nodes loaded at the start), or None
    /// (`Entry::Increment`, no wear, or no node entering). A node open at the start by
    /// `g_0` and loaded by `P_n` at the end would, without its own force, penetrate by
    /// `W_ii P_n` there; along a straight path from the one to the other it touches after
    /// `g_0 / (g_0 + W_ii P_n)` of the increment.
    fn entry_shares(&self, s: &State, c: Compliance, x: &[f64]) -> Option<Vec<f64>> {
        let g0 = |i: usize| self.gaps[i] - s.foundation.d_n + s.wear[i] - s.u[3 * i];
        let entering = |i: usize| {
            (s.p[3 * i] <= 0.0 && g0(i) > 0.0 && x[3 * i] > 0.0).then(|| (x[3 * i], g0(i)))
        };
        if self.options.entry == Entry::Increment {
            None
        } else {
            self.path_shares(c, entering)
        }
    }

    /// `WearRule::Trapezoidal`: per node the share of the increment before it opens, at the
    /// solution `x` with the contact displacement `u` (1 for nodes loaded at the end), or
    /// None (the paper's rule, no wear, or no node opening): loaded by `P_n` at the start
    /// and open by `g_1` at the end (before this increment's wear), it opens after
    /// `W_ii P_n / (W_ii P_n + g_1)` of the increment (`entry_shares`' path reversed). Its
    /// wear needs no second solve: it is open at the end whatever its wear gap.
    fn exit_shares(
        &self,
        s: &State,
        c: Compliance,
        inc: &Increment,
        x: &[f64],
        u: &[f64],
    ) -> Option<Vec<f64>> {
        let g1 = |i: usize| inc.gap[i] - u[3 * i];
        let opening = |i: usize| {
            (s.p[3 * i] > 0.0 && x[3 * i] <= 0.0 && g1(i) > 0.0).then(|| (s.p[3 * i], g1(i)))
        };
        if self.options.wear_rule == WearRule::Implicit {
            None
        } else {
            self.path_shares(c, opening)
        }
    }

    /// The shares of the increment a node spends in contact when `crossing(i)` gives the
    /// force `P_n` it carries at one end and its gap `g` at the other: along the straight
    /// path from the penetration `W_ii P_n` its own force holds off to the gap, in contact
    /// for `W_ii P_n / (W_ii P_n + g)`; 1 for the other nodes. None when nothing wears or
    /// no node crosses.
    fn path_shares(
        &self,
        c: Compliance,
        crossing: impl Fn(usize) -> Option<(f64, f64)>,
    ) -> Option<Vec<f64>> {
        let nc = self.n_nodes();
        if !self.wears() || !(0..nc).any(|i| crossing(i).is_some()) {
            return None;
        }
        let share = |i: usize| {
            crossing(i).map_or(1.0, |(p_n, g)| {
                let own = c.w.block(i)[0][0] * p_n;
                own / (own + g)
            })
        };
        Some((0..nc).map(share).collect())
    }

    /// Acceptance of a converged increment: every node's contact conditions hold with the
    /// displacement `u` recomputed from the forces (`NodeLaw::violation`, to twice the
    /// termination bound plus 1e-12 of the largest force), and the rigid-mode balance
    /// rows hold. Otherwise the increment is rejected (and cut, when allowed).
    // The acceptance test reads the whole of the increment's solve: its compliance, laws,
    // data, forces, displacements, bound and Newton's figures.
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &self,
        c: Compliance,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &[f64],
        u: &[f64],
        threshold: f64,
        nr: &newton::NewtonReport,
    ) -> Result<()> {
        let nc = self.n_nodes();
        let pmax = x[..3 * nc].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tol_f = 2.0 * threshold.max(nr.residual) + 1e-12 * pmax;
        let reject = |i: Option<usize>, detail: String| {
            Err(Error::NotConverged(Box::new(Failure {
                iterations: nr.iterations,
                line_search_reductions: nr.line_search_reductions,
                residual: nr.residual,
                worst_nodes: i.into_iter().collect(),
                detail,
                ..Failure::new(FailureKind::Rejected)
            })))
        };
        for (i, law) in laws.iter().enumerate() {
            if let Some(v) = law.violation(
                [x[3 * i], x[3 * i + 1], x[3 * i + 2]],
                u[3 * i],
                inc.slip(u, i),
                inc.gap[i],
                inc.trial_t[i],
                tol_f,
            ) {
                return reject(Some(i), format!("contact node {i} {v}"));
            }
        }
        for (j, b) in inc.balance.iter().enumerate() {
            let r = (0..3 * nc).map(|k| c.g[(k, j)] * x[k]).sum::<f64>() - b;
            if r.abs() > tol_f {
                let what = if j < self.bulk.n_rigid() {
                    format!("the load along rigid mode {j}")
                } else {
                    "the prescribed foundation force".to_string()
                };
                return reject(None, format!("the contact forces miss {what} by {r:.3e} N"));
            }
        }
        Ok(())
    }

    // ---- outputs ----

    /// Contact pressure `P_n / I_i` per node (Pa).
    pub fn pressure(&self) -> Vec<f64> {
        (0..self.n_nodes()).map(|i| self.state.p[3 * i] / self.weights[i]).collect()
    }
    /// The body's displacement on K's DOFs at the current state under the external load
    /// `f` (FE bodies): one back-substitution, `u = K_p^-1 (F - Cᵀ P) + R α` (eq. 1).
    pub fn displacement(&self, f: &[f64]) -> Result<Vec<f64>> {
        let st = &self.state;
        let p: Vec<f64> = (0..self.n_nodes())
            .flat_map(|i| {
                let t = turned(self.turns[i], [st.p[3 * i + 1], st.p[3 * i + 2]]);
                [st.p[3 * i], t[0], t[1]]
            })
            .collect();
        self.bulk.displacement(f, Some(&p), &st.alpha)
    }

    /// Resultants, areas, wear and dissipation of the surface at the current state.
    pub fn summary(&self) -> SurfaceSummary {
        SurfaceSummary::of(&self.state, &self.weights, &self.patch_edge)
    }

    /// Worst violations of the KKT conditions of eqs (2)-(3) at the current state.
    pub fn kkt(&self) -> Kkt {
        let s = &self.state;
        let mut k = Kkt::default();
        let nc = self.n_nodes();
        let pmax = (0..nc).map(|i| s.p[3 * i].abs()).fold(0.0, f64::max);
        for i in 0..nc {
            let pn = s.p[3 * i];
            let gap = self.gaps[i] - s.foundation.d_n + s.wear[i];
            let pen = s.u[3 * i] - gap; // > 0 is penetration
            k.negative_pressure = k.negative_pressure.max(-pn);
            k.penetration = k.penetration.max(pen);
            k.complementarity =
                k.complementarity.max((pn * pen).abs() / pmax.max(f64::MIN_POSITIVE));
            let pt = length(s.p[3 * i + 1], s.p[3 * i + 2]);
            k.friction_excess = k.friction_excess.max(pt - self.tribology.mu * pn.max(0.0));
            // Eq. (3) at a slipping node: P_T = mu P_n ū / |ū|.
            let sl = s.last_slip[i];
            let sn = length(sl[0], sl[1]);
            if s.status[i] == Status::Slip && sn > 0.0 && self.tribology.mu > 0.0 {
                let c = self.tribology.mu * pn / sn;
                let dev = length(s.p[3 * i + 1] - c * sl[0], s.p[3 * i + 2] - c * sl[1]);
                k.misalignment = k.misalignment.max(dev / (self.tribology.mu * pn));
            }
        }
        k
    }
}

/// Worst KKT violations (N, m, m, N, -).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kkt {
    /// max(-P_n).
    pub negative_pressure: f64,
    /// max(u_n - g - w): penetration into the foundation.
    pub penetration: f64,
    /// max |P_n (u_n - g - w)| / max P_n: the gap where force acts.
    pub complementarity: f64,
    /// max(|P_T| - mu P_n).
    pub friction_excess: f64,
    /// At slipping nodes, max |P_T - mu P_n ū/|ū|| / (mu P_n): maximum dissipation, eq. (3).
    pub misalignment: f64,
}

/// Per direction (n, t, o), the sign relating a force-driven direction's position and
/// force to the body-side shift β and its balance row: `β = SIGN d` and `e^T P = SIGN F`.
/// The indentation moves the foundation onto the body, `d_n = β_n`, and the contact
/// carries the rig's normal force, `sum P_n = F`; a tangential foundation motion is the
/// body's shift reversed, `d_t = -β_t`, and the contact pulls back, `sum P_t = -Q`.
const SHIFT_SIGN: [f64; 3] = [1.0, -1.0, -1.0];

/// (t, o) components in the caller's frame -> in the frame turned by `(cos φ, sin φ)`.
fn turned([c, s]: [f64; 2], v: [f64; 2]) -> [f64; 2] {
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

/// The inverse of `turned`.
fn unturned([c, s]: [f64; 2], v: [f64; 2]) -> [f64; 2] {
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

fn make_laws(
    bulk: &Bulk,
    weights: &[f64],
    t: &Tribology,
    o: &SolverOptions,
) -> Result<Vec<NodeLaw>> {
    if bulk.periodic() && t.mu > 0.0 {
        return invalid!("a periodic half-space is frictionless here (mu = {} given): its mean mode leaves uniform shear without compliance", t.mu);
    }
    (0..weights.len())
        .map(|i| {
            let r = o.penalty.r(bulk.w().block(i)[0][0], weights[i], weights.len());
            let free = [bulk.free()[3 * i], bulk.free()[3 * i + 1], bulk.free()[3 * i + 2]];
            if !free[0] {
                return invalid!(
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

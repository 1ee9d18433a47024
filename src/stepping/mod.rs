//! Time stepping (backward Euler, eqs 5-7): the solver that owns the condensed
//! surface, the internal state (slip reference, wear gap) and the load history.
//! Its parts: `options` (what the user chooses, validated, and the node laws it makes),
//! `adaptive` (halved and adaptive increments), `increment` (one increment's solve and
//! its acceptance), `probe` (the statuses just after an increment), `update` (the
//! internal variables after convergence, eq. 7) and
//! `kkt` (the KKT conditions of a state).
mod adaptive;
mod foundation;
mod increment;
mod kkt;
mod options;
mod probe;
mod update;

pub use adaptive::Plan;
pub use kkt::Kkt;
pub use options::{
    EdgePolicy, Entry, Penalty, SolverOptions, Statuses, Stepping, Tribology, WearRule, MAX_CUTS,
};

use crate::bulk::Scratch;
use crate::bulk::{Bulk, LoadResponse};
use crate::error::{check_finite, invalid, Error, Failure, FailureKind, Result};
use crate::laws::{NodeLaw, Status};
use crate::newton::{self, Frozen};
use crate::state::{Drive, Foundation, State, StepReport};
use crate::summary::SurfaceSummary;
use faer::Mat;
use options::make_laws;
use std::cell::RefCell;
use std::sync::Arc;

/// The external load of an increment, at its end.
#[derive(Debug, Clone, Copy)]
pub enum Load<'a> {
    /// One amplitude per load pattern.
    Patterns(&'a [f64]),
    /// The full external force vector F on K's DOFs.
    Force(&'a [f64]),
}

/// The smallest node weight I_i accepted (m^2): a square femtometre, far below any
/// node's area, and far enough above the denormals (5e-324 gave a NaN state) that
/// `P_n / I_i` and `k / I_i` stay finite.
pub const MIN_WEIGHT: f64 = 1e-30;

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
    /// Per node `M_i`: the foundation's (d_n, d_t, d_o) in its own frame to the gap
    /// closed and the motion along the node's (t, o) (`set_foundation_frame`); None:
    /// along each node's own frame.
    foundation_map: Option<Vec<[[f64; 3]; 3]>>,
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
    /// Newton's buffers, reused over the increments (`newton::solve`).
    workspace: RefCell<newton::Workspace>,
    /// The buffers of W's products (`Bulk::scratch`).
    scratch: RefCell<Scratch>,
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
                "gaps",
                "{nc} contact nodes but {} gaps and {} weights",
                gaps.len(),
                weights.len()
            );
        }
        check_finite("gaps", &gaps)?;
        check_finite("weights", &weights)?;
        if let Some(i) = weights.iter().position(|w| !(*w >= MIN_WEIGHT)) {
            return invalid!(
                format!("weights[{i}]"),
                "weight I_{i} = {:e} m^2 must be at least {MIN_WEIGHT:e} m^2 (a square femtometre): a node's area, below it pressures P_n / I_i and Archard's k / I_i overflow",
                weights[i]
            );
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
        let scratch = RefCell::new(bulk.scratch());
        Ok(Solver {
            bulk,
            gaps,
            weights,
            tribology,
            options,
            laws,
            turns,
            foundation_map: None,
            patterns: vec![],
            force_cache: None,
            patch_edge: vec![false; nc],
            w_inverse,
            state,
            jacobian: None,
            workspace: RefCell::default(),
            scratch,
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
                "patch_edge",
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
                "state",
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
        self.read_state(bytes, n_extra, crate::checkpoint::Model::Same(self.fingerprint()))
    }

    /// Carries the state of a checkpoint of `save` taken on another body with the same
    /// contact nodes (a host's K re-exported after its geometry changed: the wear moved
    /// into its mesh): forces, wear, slip references and statuses go on, and the first
    /// increment on this body measures its slips from the carried displacements (the
    /// difference of the bodies' compliances times the forces shows up as slip once).
    /// Only the image's sizes are checked against this solver.
    pub fn carry(&mut self, bytes: &[u8], n_extra: usize) -> Result<Vec<f64>> {
        self.read_state(bytes, n_extra, crate::checkpoint::Model::Any)
    }

    fn read_state(
        &mut self,
        bytes: &[u8],
        n_extra: usize,
        model: crate::checkpoint::Model,
    ) -> Result<Vec<f64>> {
        let mut r = crate::checkpoint::Reader::open(bytes, crate::checkpoint::Kind::Solver, model)?;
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
            return invalid!(
                "patterns",
                "a half-space takes no load patterns: drive it with the foundation"
            );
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
                        "amplitudes",
                        "{} load amplitudes given, the model has {} load patterns",
                        a.len(),
                        self.patterns.len()
                    );
                }
                check_finite("amplitudes", a)?;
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
        self.step_planned(dt, load, drive, start, &mut Plan::default())
    }

    /// `step_driven` with the sub-steps of `plan` under `Stepping::Adaptive` (a load
    /// program passes the plan of the increment's phase in the cycle before; the check
    /// updates it). Under `Stepping::Fixed` the plan is not used.
    pub fn step_planned(
        &mut self,
        dt: f64,
        load: Load,
        drive: [Drive; 3],
        start: Option<Start>,
        plan: &mut Plan,
    ) -> Result<&StepReport> {
        if !crate::error::finite("dt", dt)?.is_sign_positive() || dt == 0.0 {
            return invalid!(
                "dt",
                "time increment dt = {dt} must be > 0 (every step is an increment of the history)"
            );
        }
        self.jacobian = None;
        let values = drive.map(|d| match d {
            Drive::Position(v) | Drive::Force(v) => v,
        });
        check_finite("drive", &values)?;
        if self.bulk.periodic() && !matches!(drive[0], Drive::Force(_)) {
            return invalid!("drive", "a periodic half-space has no compliance for a uniform pressure: prescribe the normal force (normal-force) instead of the indentation");
        }
        if let Some(Start { forces: x, .. }) = start {
            if x.len() != 3 * self.n_nodes() + self.bulk.n_rigid() {
                return invalid!(
                    "start",
                    "a Newton start of {} values for {} contact nodes and {} rigid modes",
                    x.len(),
                    self.n_nodes(),
                    self.bulk.n_rigid()
                );
            }
            check_finite("start", x)?;
        }
        let external = self.external_response(load)?;
        let mut next = self.state.clone();
        let mut report = StepReport::default();
        let mut jacobian = None;
        match self.options.stepping {
            Stepping::Fixed => self.advance(
                &mut next,
                &external,
                drive,
                self.options.max_cuts,
                start,
                &mut report,
                &mut jacobian,
            )?,
            Stepping::Adaptive { accuracy } => {
                let mut tried = *plan;
                self.advance_planned(
                    &mut next,
                    &external,
                    drive,
                    accuracy,
                    &mut tried,
                    start,
                    &mut report,
                    &mut jacobian,
                )?;
                *plan = tried;
            }
        }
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
        // The probe's chord steps: the increment's last system, else the one it started with.
        let frozen = jacobian.as_ref().or(start.and_then(|s| s.jacobian));
        self.probe_statuses(&mut next, &external, drive, frozen);
        report.count_statuses(&next.status);
        next.time = self.state.time + dt;
        next.increments = self.state.increments + 1;
        next.last = report;
        self.state = next;
        self.jacobian = jacobian;
        Ok(&self.state.last)
    }

    /// Whether any node wears (`k > 0`).
    fn wears(&self) -> bool {
        self.laws.iter().any(|l| l.kappa > 0.0)
    }

    // ---- outputs ----

    /// Contact pressure `P_n / I_i` per node (Pa).
    pub fn pressure(&self) -> Vec<f64> {
        (0..self.n_nodes()).map(|i| self.state.p[3 * i] / self.weights[i]).collect()
    }
    /// The body's displacement on K's DOFs at the current state under the external load
    /// `f` (FE bodies): one back-substitution, `u = K_p^-1 (F - Cᵀ P) + R α` (eq. 1).
    pub fn displacement(&self, f: &[f64]) -> Result<Vec<f64>> {
        self.bulk.displacement(f, Some(&self.bulk_forces()), &self.state.alpha)
    }

    /// The contact forces `P` in the bulk's frames (the tangential ones turned).
    fn bulk_forces(&self) -> Vec<f64> {
        let st = &self.state;
        (0..self.n_nodes())
            .flat_map(|i| {
                let t = turned(self.turns[i], [st.p[3 * i + 1], st.p[3 * i + 2]]);
                [st.p[3 * i], t[0], t[1]]
            })
            .collect()
    }

    /// The resultant contact force in global coordinates, `sum_i F_i^T P_i` over the
    /// nodes' frames `F_i` (N): what a rig measures where the frames differ.
    pub fn force_global(&self) -> [f64; 3] {
        let p = self.bulk_forces();
        let mut out = [0.0; 3];
        for i in 0..self.n_nodes() {
            let f = self.bulk.frame(i);
            for (a, row) in f.iter().enumerate() {
                (0..3).for_each(|x| out[x] += row[x] * p[3 * i + a]);
            }
        }
        out
    }

    /// Resultants, areas, wear and dissipation of the surface at the current state.
    pub fn summary(&self) -> SurfaceSummary {
        SurfaceSummary::of(&self.state, &self.weights, &self.patch_edge)
    }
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

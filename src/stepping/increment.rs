//! One backward-Euler increment (eqs 5-7): its data in the bulk's frames, Newton with
//! the continuation on the wear term, the entering nodes' second solve, and the
//! acceptance of the converged forces.
use super::{turned, Entry, Solver, Start, WearRule, SHIFT_SIGN};
use crate::bulk::LoadResponse;
use crate::error::{Error, Failure, FailureKind, Result};
use crate::laws::{Formulation, NodeLaw, Status};
use crate::newton::{self, Compliance, Frozen, Increment};
use crate::state::{Drive, State, StepReport};
use faer::Mat;

impl Solver {
    /// One backward-Euler increment from `s` (updated on success only). The state is in
    /// the caller's frames; Newton works in the bulk's (tangent bases turned where a
    /// constrained component lies in the tangent plane).
    pub(super) fn solve_increment(
        &self,
        s: &mut State,
        external: &LoadResponse,
        drive: [Drive; 3],
        start: Option<Start>,
        report: &mut StepReport,
        jacobian: &mut Option<Frozen>,
    ) -> Result<()> {
        let data = self.increment_data(s, external, drive);
        let inc = data.increment(external);
        let mut x = self.start_forces(s, start, &data.forced);
        let c = self.compliance(&data);
        let base = self.rule_laws(s);
        let first = self
            .solve_continued(c, &base, &inc, &mut x, start.and_then(|s| s.jacobian))
            .map_err(|e| self.sliding(e, s, &data.forced))?;
        // `Entry::Interpolated`: the increment again (from its solution) with each
        // entering node's wear scaled to its share in contact.
        let share = self.entry_shares(s, c, &x);
        let (converged, laws) = match &share {
            Some(share) => self.solve_scaled(c, &base, share, &inc, &mut x, first)?,
            None => (first, base),
        };
        let threshold = converged.threshold;
        let converged = match self.accept(c, &laws, &inc, &x, &converged, threshold) {
            Ok(()) => converged,
            Err(e) => self.tightened(c, &laws, &inc, &mut x, threshold).ok_or(e)?,
        };
        self.unique_under_wear(&laws, &x, &converged)?;
        let newton::Converged { report: nr, u, status, jacobian: factored, .. } = converged;
        if factored.is_some() {
            *jacobian = factored;
        }
        let exits = self.exit_shares(s, c, &inc, &x, &u);
        let solved = Solved { x, u_c: u, status, laws: &laws, share, exits, g: c.g };
        self.update(s, &data, &inc, solved, report);
        report.newton.add(&nr);
        s.external = external.clone();
        Ok(())
    }

    /// W, and G with the increment's force-driven columns, for Newton.
    pub(super) fn compliance<'a>(&'a self, data: &'a Data) -> Compliance<'a> {
        Compliance {
            w: self.bulk.w(),
            g: data.g.as_ref().unwrap_or(self.bulk.g()),
            w_inverse: self.w_inverse.as_ref(),
            scratch: &self.scratch,
        }
    }

    /// The increment's data in the bulk's frames: gaps, slip references and trial
    /// tangential forces, and for each force-driven direction a column of G (the
    /// foundation moves rigidly along each node's direction) with its balance row.
    pub(super) fn increment_data(
        &self,
        s: &State,
        external: &LoadResponse,
        drive: [Drive; 3],
    ) -> Data {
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
        let at: Vec<[f64; 3]> = (0..nc).map(|i| self.foundation_at(i, position)).collect();
        let gap: Vec<f64> = (0..nc).map(|i| self.gaps[i] - at[i][0] + s.wear[i]).collect();
        let slip_ref: Vec<[f64; 2]> = (0..nc)
            .map(|i| turned(turn[i], [at[i][1] + s.slip_ref[i][0], at[i][2] + s.slip_ref[i][1]]))
            .collect();
        let trial_t: Vec<[f64; 2]> =
            (0..nc).map(|i| turned(turn[i], [s.p[3 * i + 1], s.p[3 * i + 2]])).collect();
        let (g, balance) = if forced.is_empty() {
            (None, external.balance.clone())
        } else {
            (
                Some(self.driven_g(&forced)),
                external
                    .balance
                    .iter()
                    .copied()
                    .chain(forced.iter().map(|&(k, f)| SHIFT_SIGN[k] * f))
                    .collect(),
            )
        };
        Data { position, forced, gap, slip_ref, trial_t, g, balance }
    }

    /// G with a column per force-driven direction k after the rigid modes': the body-side
    /// shift of unit β_k = SHIFT_SIGN[k] d_k at each node (`driven_shift`, in the bulk's
    /// frame), on its free rows.
    fn driven_g(&self, forced: &[(usize, f64)]) -> Mat<f64> {
        let (nc, turn, free) = (self.n_nodes(), &self.turns, self.bulk.free());
        let rigid = self.bulk.g();
        let mut g = Mat::<f64>::zeros(3 * nc, rigid.ncols() + forced.len());
        g.as_mut().submatrix_mut(0, 0, 3 * nc, rigid.ncols()).copy_from(rigid);
        for (col, &(k, _)) in forced.iter().enumerate() {
            for i in 0..nc {
                let [n, t, o] = self.driven_shift(i, k);
                let t = turned(turn[i], [t, o]);
                let v = [n, t[0], t[1]];
                for a in 0..3 {
                    if free[3 * i + a] {
                        g[(3 * i + a, rigid.ncols() + col)] = v[a];
                    }
                }
            }
        }
        g
    }

    /// Newton's start in the bulk's frames: P per node (the converged forces or the
    /// caller's `start`), α per rigid mode, then the force-driven directions' shifts.
    pub(super) fn start_forces(
        &self,
        s: &State,
        start: Option<Start>,
        forced: &[(usize, f64)],
    ) -> Vec<f64> {
        let (nc, turn) = (self.n_nodes(), &self.turns);
        let (p0, alpha0) = match start {
            Some(Start { forces: x, .. }) => x.split_at(3 * nc),
            None => (s.p.as_slice(), s.alpha.as_slice()),
        };
        let was = s.foundation.position();
        (0..nc)
            .flat_map(|i| {
                let t = turned(turn[i], [p0[3 * i + 1], p0[3 * i + 2]]);
                [p0[3 * i], t[0], t[1]]
            })
            .chain(alpha0.iter().copied())
            .chain(forced.iter().map(|&(k, _)| SHIFT_SIGN[k] * was[k]))
            .collect()
    }

    /// The increment's laws: the paper's, or the trapezoidal rule's with its share of the
    /// start's P_n (eq. 4).
    fn rule_laws(&self, s: &State) -> Vec<NodeLaw> {
        match self.options.wear_rule {
            WearRule::Implicit => self.laws.clone(),
            WearRule::Trapezoidal => self
                .laws
                .iter()
                .enumerate()
                .map(|(i, l)| NodeLaw {
                    kappa: 0.5 * l.kappa,
                    wear_per_slip: 0.5 * l.kappa * s.p[3 * i].max(0.0),
                    ..*l
                })
                .collect(),
        }
    }

    /// Newton in the options' formulation.
    pub(super) fn newton(
        &self,
        c: Compliance,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &mut [f64],
        frozen: Option<&Frozen>,
    ) -> std::result::Result<newton::Converged, Box<Failure>> {
        self.newton_with(c, laws, inc, x, frozen, &self.options.newton)
    }

    /// Newton in the options' formulation with the Newton options `o`.
    pub(super) fn newton_with(
        &self,
        c: Compliance,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &mut [f64],
        frozen: Option<&Frozen>,
        o: &newton::NewtonOptions,
    ) -> std::result::Result<newton::Converged, Box<Failure>> {
        let ws = &mut *self.workspace.borrow_mut();
        if self.options.formulation == Formulation::ProjectedEquilibrium {
            newton::solve_projected(c, laws, inc, x, o, ws)
        } else {
            newton::solve(c, laws, inc, x, o, frozen, ws)
        }
    }

    /// Newton from `x`; where it fails on a wearing surface, the continuation on the wear
    /// term: the increment without wear (whose Newton is the paper's contact-friction
    /// one) from the same start, then the full one from its solution.
    fn solve_continued(
        &self,
        c: Compliance,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &mut [f64],
        frozen: Option<&Frozen>,
    ) -> Result<newton::Converged> {
        // The start, kept for the continuation (only wear needs it).
        let start_x = self.wears().then(|| x.to_vec());
        let f = match (self.newton(c, laws, inc, x, frozen), start_x) {
            (Ok(done), _) => return Ok(done),
            (Err(f), None) => f,
            (Err(f), Some(start_x)) => {
                x.copy_from_slice(&start_x);
                match self.newton(c, &worn_by(laws, 0.0), inc, x, None) {
                    Ok(_) => {
                        let unworn_x = x.to_vec();
                        if let Ok(done) = self.newton(c, laws, inc, x, None) {
                            return Ok(done);
                        }
                        x.copy_from_slice(&unworn_x);
                        return self.continue_wear(c, laws, inc, x).map_err(|(f, reached)| {
                            not_converged(self.heavy_wear(f, laws, &unworn_x, reached))
                        });
                    }
                    Err(_) => f,
                }
            }
        };
        Err(not_converged(f))
    }

    /// The continuation on the wear term from the unworn solution `x` (where the full
    /// wear from it fails): the wear scaled by stages that double from `1 / 16` while
    /// Newton converges and halve where it fails, each from the last converged stage,
    /// until the full wear converges (at most `WEAR_STAGES` stages, none smaller than
    /// `1e-4`). A failure says the share of the wear the stages reached.
    fn continue_wear(
        &self,
        c: Compliance,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &mut [f64],
    ) -> std::result::Result<newton::Converged, (Box<Failure>, f64)> {
        let (mut done, mut stage) = (0.0f64, 1.0 / 16.0);
        let mut failed = None;
        for _ in 0..WEAR_STAGES {
            let s = (done + stage).min(1.0);
            let last = x.to_vec();
            match self.newton(c, &worn_by(laws, s), inc, x, None) {
                Ok(converged) if s == 1.0 => return Ok(converged),
                Ok(_) => (done, stage) = (s, 2.0 * stage),
                Err(f) => {
                    x.copy_from_slice(&last);
                    (stage, failed) = (0.5 * stage, Some(f));
                    if stage < 1e-4 {
                        break;
                    }
                }
            }
        }
        match failed {
            Some(f) => Err((f, done)),
            None => self.newton(c, laws, inc, x, None).map_err(|f| (f, done)),
        }
    }

    /// `Entry::Interpolated`'s second solve, from the first's solution `x`, with each
    /// node's wear scaled by its `share` in contact; the counts are both solves', the
    /// residual the second's.
    fn solve_scaled(
        &self,
        c: Compliance,
        base: &[NodeLaw],
        share: &[f64],
        inc: &Increment,
        x: &mut [f64],
        first: newton::Converged,
    ) -> Result<(newton::Converged, Vec<NodeLaw>)> {
        let scaled: Vec<NodeLaw> = base
            .iter()
            .zip(share)
            .map(|(l, f)| NodeLaw { kappa: f * l.kappa, wear_per_slip: f * l.wear_per_slip, ..*l })
            .collect();
        let mut converged = self.newton(c, &scaled, inc, x, None).map_err(not_converged)?;
        let mut both = first.report;
        both.add(&converged.report);
        converged.report = both;
        converged.jacobian = converged.jacobian.or(first.jacobian);
        Ok((converged, scaled))
    }

    /// `Entry::Interpolated`: per node the share of the increment after it touches, at
    /// the increment's solution `x` (1 for nodes loaded at the start), or None
    /// (`Entry::Increment`, no wear, or no node entering). A node open at the start by
    /// `g_0` and loaded by `P_n` at the end would, without its own force, penetrate by
    /// `W_ii P_n` there; along a straight path from the one to the other it touches after
    /// `g_0 / (g_0 + W_ii P_n)` of the increment.
    fn entry_shares(&self, s: &State, c: Compliance, x: &[f64]) -> Option<Vec<f64>> {
        let d = s.foundation.position();
        let g0 = |i: usize| self.gaps[i] - self.foundation_at(i, d)[0] + s.wear[i] - s.u[3 * i];
        let entering = |i: usize| {
            (s.p[3 * i] <= 0.0 && g0(i) > 0.0 && x[3 * i] > 0.0).then(|| (x[3 * i], g0(i)))
        };
        let interpolated = self.options.entry == Entry::Interpolated;
        interpolated.then(|| self.path_shares(c, entering)).flatten()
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
        let trapezoidal = self.options.wear_rule == WearRule::Trapezoidal;
        trapezoidal.then(|| self.path_shares(c, opening)).flatten()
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
    /// termination bound plus 1e-12 of the largest force, and to the displacement
    /// `displacement_tolerance`), and the rigid-mode balance rows hold. Otherwise the
    /// increment is rejected (and cut, when allowed).
    fn accept(
        &self,
        c: Compliance,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &[f64],
        converged: &newton::Converged,
        threshold: f64,
    ) -> Result<()> {
        let (u, nr) = (&converged.u, &converged.report);
        let nc = self.n_nodes();
        let pmax = x[..3 * nc].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tol_f = 2.0 * threshold.max(nr.residual) + 1e-12 * pmax;
        let reject = |i: Option<usize>, detail: String| {
            Err(refused(FailureKind::Rejected, nr, i.into_iter().collect(), detail))
        };
        for (i, law) in laws.iter().enumerate() {
            let tol_u = self.displacement_tolerance(i, law, tol_f);
            if let Some(v) = law.violation(
                [x[3 * i], x[3 * i + 1], x[3 * i + 2]],
                u[3 * i],
                inc.slip(u, i),
                inc.gap[i],
                inc.trial_t[i],
                (tol_f, tol_u),
            ) {
                return reject(
                    Some(i),
                    format!("contact node {i} {v}{}", self.small_penalty(i, law)),
                );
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
}

/// The displacement a node's own compliance gives this many force tolerances bounds the
/// acceptance's displacement errors, whatever the augmentation parameter r: Newton's
/// test in force units leaves errors up to `tol_f / r` in displacement, which a small r
/// makes as large as the motion itself (r = 1e-4 N/m on K = 1e8 N/m accepted a slipping
/// node with no friction force). The automatic penalty (`r W_ii >= 1e-3` up to 1e9
/// nodes) stays inside it, so its increments are judged as before.
pub(super) const DISPLACEMENT_SLACK: f64 = 1e3;

impl Solver {
    /// Node `i`'s displacement tolerance at the force tolerance `tol_f`: `tol_f / r`,
    /// at most `DISPLACEMENT_SLACK tol_f W_ii`.
    pub(super) fn displacement_tolerance(&self, i: usize, law: &NodeLaw, tol_f: f64) -> f64 {
        (tol_f / law.r).min(DISPLACEMENT_SLACK * tol_f * self.bulk.w().block(i)[0][0])
    }

    /// Node `i`'s augmentation parameter against its stiffness: `r W_ii`.
    fn penalty_ratio(&self, i: usize, law: &NodeLaw) -> f64 {
        law.r * self.bulk.w().block(i)[0][0]
    }

    /// An increment rejected under a small penalty, once more: Newton from its solution
    /// `x` with the force tolerance tightened by the smallest `r W_ii DISPLACEMENT_SLACK`,
    /// so that `tol_f / r` is at most the displacement tolerance, and accepted against the
    /// first solve's `threshold`. None when no penalty is that small, or this fails too.
    fn tightened(
        &self,
        c: Compliance,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &mut [f64],
        threshold: f64,
    ) -> Option<newton::Converged> {
        let rho = |(i, law): (usize, &NodeLaw)| self.penalty_ratio(i, law);
        let f = laws.iter().enumerate().map(rho).fold(1.0f64, |m, r| m.min(r * DISPLACEMENT_SLACK));
        if f >= 1.0 {
            return None;
        }
        let mut options = self.options.newton;
        options.tolerance = options.tolerance.tightened(f);
        let converged = self.newton_with(c, laws, inc, x, None, &options).ok()?;
        self.accept(c, laws, inc, x, &converged, threshold).ok().map(|_| converged)
    }

    /// What a rejection adds when node `i`'s penalty is below the slack's range.
    fn small_penalty(&self, i: usize, law: &NodeLaw) -> String {
        let rho = self.penalty_ratio(i, law);
        if rho * DISPLACEMENT_SLACK >= 1.0 {
            return String::new();
        }
        format!(" (its augmentation parameter r = {:.3e} N/m is {rho:.1e} of its stiffness 1/W_ii: Newton's test in force units, tightened by that ratio, cannot reach the displacements' tolerance; raise the penalty, e.g. penalty = {{ scale-free = 0.1 }}, or leave the default)", law.r)
    }
}

impl Solver {
    /// A failed increment under a prescribed tangential force larger than `mu P` (`P`
    /// the prescribed normal force, or the start's): named as the cause (the Jacobian
    /// is singular there, or Newton runs out of iterations, for want of an equilibrium).
    fn sliding(&self, e: Error, s: &State, forced: &[(usize, f64)]) -> Error {
        let f = |k: usize| forced.iter().find(|(d, _)| *d == k).map(|(_, f)| *f);
        let q = f(1).unwrap_or(0.0).hypot(f(2).unwrap_or(0.0));
        let p = f(0).unwrap_or_else(|| s.p.iter().step_by(3).sum());
        let hold = self.tribology.mu * p.max(0.0);
        match e {
            Error::NotConverged(failure) if q > hold => {
                let detail = format!("|Q| = {q:.6e} N against mu P = {hold:.6e} N: the body would slide away, which has no quasi-static equilibrium under force control; keep |Q| below mu P, or drive the tangential direction by displacement (tangential = [...]) to slide");
                Error::NotConverged(Box::new(Failure {
                    kind: FailureKind::Sliding,
                    detail,
                    ..*failure
                }))
            }
            e => e,
        }
    }
}

/// An increment's data in the bulk's frames (`Solver::increment_data`).
pub(super) struct Data {
    /// The foundation's prescribed position per direction (0 where force-driven).
    pub position: [f64; 3],
    /// The force-driven directions and their forces.
    pub forced: Vec<(usize, f64)>,
    pub gap: Vec<f64>,
    pub slip_ref: Vec<[f64; 2]>,
    pub trial_t: Vec<[f64; 2]>,
    /// G with the force-driven directions' columns (None: the bulk's own).
    pub g: Option<Mat<f64>>,
    /// The balance rows: the rigid modes', then the force-driven directions'.
    pub balance: Vec<f64>,
}

impl Data {
    pub(super) fn increment<'a>(&'a self, external: &'a LoadResponse) -> Increment<'a> {
        Increment {
            u_ext: &external.u,
            balance: &self.balance,
            gap: &self.gap,
            slip_ref: &self.slip_ref,
            trial_t: &self.trial_t,
        }
    }
}

/// What a converged, accepted increment hands to the update (`Solver::update`).
pub(super) struct Solved<'a> {
    /// P per node (bulk's frames), α per rigid mode, then the force-driven shifts.
    pub x: Vec<f64>,
    /// Newton's contact displacement, the shifts included.
    pub u_c: Vec<f64>,
    pub status: Vec<crate::laws::Status>,
    /// The laws the increment was solved with.
    pub laws: &'a [NodeLaw],
    /// `Entry::Interpolated`'s shares in contact, `WearRule::Trapezoidal`'s before opening.
    pub share: Option<Vec<f64>>,
    pub exits: Option<Vec<f64>>,
    /// G as Newton solved with it (the force-driven columns included).
    pub g: &'a Mat<f64>,
}

/// The largest wear softening `psi` a converged increment may have (`softening`).
pub(super) const SOFTENING_LIMIT: f64 = 1.0;

impl Solver {
    /// Node `i`'s wear softening under `law` at the forces `x`: the wear per unit slip
    /// `(k/I) P_n` (with the trapezoidal rule's start part) times `mu W_tt / W_nn`. A rise
    /// `dP_n` of a slipping node's pressure wears `(k/I) |ū| dP_n` more, and holds back
    /// `mu W_tt dP_n` of its slip by friction, which wears `(k/I) P_n mu W_tt dP_n` less;
    /// against its own compliance `W_nn` the wear relieves the node only while
    /// `psi < 1` (then the rate problem has one solution). Past 1 a pressure rise wears
    /// less than it compresses, and the increment's equations have other solutions:
    /// Fig. 3 gives the same worn volume with three Newton formulations to 0.1 % up to
    /// `psi = 1.07` (k = 3.5e-8 1/Pa) and 7 % apart at 1.4 (docs/method.md, "Heavy wear").
    pub(super) fn softening(&self, i: usize, law: &NodeLaw, x: &[f64]) -> f64 {
        wear_per_slip(law, x, i) * law.mu * self.softening_ratio(i)
    }

    /// A converged increment whose slipping nodes soften past `SOFTENING_LIMIT`: refused
    /// (`FailureKind::WearCoupling`), since another solution would do as well.
    fn unique_under_wear(
        &self,
        laws: &[NodeLaw],
        x: &[f64],
        converged: &newton::Converged,
    ) -> Result<()> {
        if !self.wears() {
            return Ok(());
        }
        let slipping = (0..laws.len()).filter(|&i| converged.status[i] == Status::Slip);
        let Some((i, psi)) = self.softest(laws, x, slipping) else { return Ok(()) };
        if psi <= SOFTENING_LIMIT {
            return Ok(());
        }
        let detail = format!(
            "slipping node {i} wears {:.3} m per metre of slip (pressure {:.3e} Pa), and with \
             mu W_tt / W_nn its wear softening is {:.2}, past 1: a rise of its pressure wears \
             less, not more, so the increment's solution is not unique and the wear would \
             depend on the solver's path (docs/method.md, \"Heavy wear\"). Lower the wear \
             coefficient below about {:.2e} 1/Pa (the wear scales with k times cycles: reach \
             it with more cycles, or the same cycles with --jump)",
            wear_per_slip(&laws[i], x, i),
            x[3 * i] / self.weights[i],
            psi,
            self.tribology.wear * SOFTENING_LIMIT / psi,
        );
        Err(refused(FailureKind::WearCoupling, &converged.report, vec![i], detail))
    }

    /// Of `nodes`, the one with the largest wear softening at the forces `x`, and it.
    fn softest(
        &self,
        laws: &[NodeLaw],
        x: &[f64],
        nodes: impl Iterator<Item = usize>,
    ) -> Option<(usize, f64)> {
        nodes.map(|i| (i, self.softening(i, &laws[i], x))).max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// `W_tt / W_nn` of node `i`.
    fn softening_ratio(&self, i: usize) -> f64 {
        let b = self.bulk.w().block(i);
        b[1][1] / b[0][0]
    }
}

/// The stages the wear term's continuation may take (`Solver::continue_wear`).
const WEAR_STAGES: usize = 40;

/// `laws` with their wear (implicit and start parts) scaled by `s`; `0` is the increment
/// without wear (the continuation's start, the probe of `stepping::probe`).
pub(super) fn worn_by(laws: &[NodeLaw], s: f64) -> Vec<NodeLaw> {
    laws.iter()
        .map(|l| NodeLaw { kappa: s * l.kappa, wear_per_slip: s * l.wear_per_slip, ..*l })
        .collect()
}

/// The wear gap per unit slip at node `i` under `law` at the forces `x`: `(k/I) P_n`
/// and the trapezoidal rule's start part.
fn wear_per_slip(law: &NodeLaw, x: &[f64], i: usize) -> f64 {
    law.kappa * x[3 * i].max(0.0) + law.wear_per_slip
}

impl Solver {
    /// A wearing increment that converged without wear and failed with it
    /// (`FailureKind::WearCoupling`), with the largest wear softening (`softening`) at the
    /// unworn solution `x` and the share `reached` of the wear the continuation's stages
    /// reached. The softening does not shrink with the increment, so halving it helps
    /// little.
    fn heavy_wear(
        &self,
        f: Box<Failure>,
        laws: &[NodeLaw],
        x: &[f64],
        reached: f64,
    ) -> Box<Failure> {
        let Some((i, psi)) = self.softest(laws, x, 0..laws.len()) else { return f };
        let detail = format!(
            "without wear the increment converges; with it each metre of slip would wear \
             {:.3} m off node {i} (pressure {:.3e} Pa; wear softening {:.2}), and the wear gap \
             follows the slip too steeply for Newton: the continuation on the wear term stops \
             at {:.0} % of it, where the increment's equations fold (no solution near the one \
             it follows). Past a softening of 1 a rise of pressure wears less, not more, and \
             the increment has no unique solution (docs/method.md, \"Heavy wear\"). It does \
             not fall with the increment, so more increments or max-cuts help little: lower \
             the wear coefficient and reach the wear with more cycles or with cycle jumps \
             (--jump)",
            wear_per_slip(&laws[i], x, i),
            x[3 * i] / self.weights[i],
            psi,
            100.0 * reached,
        );
        Box::new(Failure { kind: FailureKind::WearCoupling, detail, ..*f })
    }
}

/// A converged increment refused as `kind` after Newton's `report`, at `nodes`.
fn refused(
    kind: FailureKind,
    report: &newton::NewtonReport,
    nodes: Vec<usize>,
    detail: String,
) -> Error {
    Error::NotConverged(Box::new(Failure {
        iterations: report.iterations,
        line_search_reductions: report.line_search_reductions,
        residual: report.residual,
        worst_nodes: nodes,
        detail,
        ..Failure::new(kind)
    }))
}

fn not_converged(f: Box<Failure>) -> Error {
    Error::NotConverged(f)
}

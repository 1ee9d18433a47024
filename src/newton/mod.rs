//! Pang's B-differentiable Newton method with an Armijo line search (Sect. 3, 4),
//! on the unknowns condensed to the contact surface (Sect. 4.2).
//!
//! Equilibrium (the first block of eq. 8) holds exactly after condensation,
//! `u_c = u_ext - W P`, so `H` reduces to the contact rows and
//! `J = B - A W` (`A = ∂H/∂u_c`, `B = ∂H/∂P`, node-diagonal blocks from eq. 12).
//! Rows of open nodes are `-dP`: their update is `z = H` and only the remaining
//! rows need a dense solve.
mod active;
mod condensed;
pub mod gmres;
mod projected;

pub use active::Frozen;
pub use condensed::solve;
pub use projected::solve_projected;

use crate::bulk::Scratch;
use crate::error::{Failure, FailureKind};
use crate::laws::{Evaluation, NodeLaw, Status};
use faer::prelude::*;
use faer::Mat;
use std::cell::RefCell;

/// Termination test of step (4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// `|H|_2 <= tol max(|P|_2, min(|P^0|_2, F_0))`: scale-free, the force unit cancels
    /// (the default, tol = 1e-10; exact `H = 0` is accepted too). The start `P^0` (the
    /// last converged forces) keeps a scale when the contact opens; `F_0 =
    /// |(u_ext,n - gap)_+ / W_ii|_2`, the nodal forces that would close each node's
    /// penetration alone, caps it so that a start far from the solution cannot loosen
    /// the test. The rigid-mode loads count as forces too.
    Relative(f64),
    /// The paper's `θ = ½ H^T H <= ε` in the caller's units (the paper: ε = 1e-2 N²).
    PaperTheta(f64),
}

impl Tolerance {
    /// The test `f` times as strict on `|H|_2` (`θ` goes as its square).
    pub fn tightened(self, f: f64) -> Tolerance {
        match self {
            Tolerance::Relative(t) => Tolerance::Relative(t * f),
            Tolerance::PaperTheta(eps) => Tolerance::PaperTheta(eps * f * f),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    pub tolerance: Tolerance,
    pub max_iterations: usize,
    /// Upper bound on the Armijo exponent m (the paper: 22, so β^m >= 0.098).
    pub max_line_search: usize,
    pub beta: f64,
    pub gamma: f64,
    /// Take full Newton steps (no line search): a comparison method, not the paper's.
    pub full_steps: bool,
    /// Take chord steps with an earlier increment's factored system when given one
    /// (`solve`); false: the paper's Newton iteration alone.
    pub chord_steps: bool,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        NewtonOptions {
            tolerance: Tolerance::Relative(1e-10),
            max_iterations: 60,
            max_line_search: 22,
            beta: 0.9,
            gamma: 0.1,
            full_steps: false,
            chord_steps: true,
        }
    }
}

/// The data of one increment, all node-major, 3 per node in the frames.
pub struct Increment<'a> {
    /// Contact displacements caused by the external load alone, `C K_p^-1 F`.
    pub u_ext: &'a [f64],
    /// Per rigid mode, the load `R^T F` the contact forces balance (empty for a definite `K`).
    pub balance: &'a [f64],
    /// Per node `g_i(t_{k+1}) + w̄_i` (m).
    pub gap: &'a [f64],
    /// Per node the tangential reference `d_T(t_{k+1}) + u_T^k`: the slip increment is
    /// `ū = C_T u - reference` (eq. 5).
    pub slip_ref: &'a [[f64; 2]],
    /// Per node the last converged tangential force (the penalty form's trial base).
    pub trial_t: &'a [[f64; 2]],
}

/// The condensed bulk seen by Newton: `u_c = u_ext - W P + G α`.
#[derive(Clone, Copy)]
pub struct Compliance<'a> {
    pub w: crate::bulk::Operator<'a>,
    /// `C R`, one column per rigid mode (zero columns for a definite `K`).
    pub g: &'a Mat<f64>,
    /// `V = W^-1` on the free rows (zero elsewhere), when W is dense and small enough
    /// to keep its inverse (`Bulk::dense_inverse`).
    pub w_inverse: Option<&'a Mat<f64>>,
    /// The buffers of W's products (`Bulk::scratch`), owned by the step solver.
    pub scratch: &'a RefCell<Scratch>,
}

impl Compliance<'_> {
    /// `out += sign W z`.
    pub fn apply_w(&self, z: &[f64], sign: f64, out: &mut [f64]) {
        self.w.apply(z, sign, out, &mut self.scratch.borrow_mut());
    }
    /// W's approximate inverse (`bulk::Operator::approximate_inverse`); false for a dense W.
    pub fn approximate_inverse(&self, u: &[f64], out: &mut [f64]) -> bool {
        self.w.approximate_inverse(u, out, &mut self.scratch.borrow_mut())
    }
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct NewtonReport {
    pub iterations: usize,
    pub line_search_reductions: usize,
    /// `|H|_2` at the returned state.
    pub residual: f64,
    /// The size of the largest system solved for a direction.
    pub max_active_rows: usize,
    /// Krylov iterations (products with the Jacobian) over all directions.
    pub krylov_iterations: usize,
    /// Chord steps (directions from an earlier increment's factored system, `solve`).
    pub chord_steps: usize,
}

impl NewtonReport {
    /// Adds the later solve `r` to this one: counts summed, the largest system, `r`'s residual.
    pub fn add(&mut self, r: &NewtonReport) {
        self.iterations += r.iterations;
        self.line_search_reductions += r.line_search_reductions;
        self.krylov_iterations += r.krylov_iterations;
        self.chord_steps += r.chord_steps;
        self.max_active_rows = self.max_active_rows.max(r.max_active_rows);
        self.residual = r.residual;
    }
}

impl Increment<'_> {
    /// The slip increment `ū_i` (eq. 5) of node `i` at contact displacements `u`.
    pub fn slip(&self, u: &[f64], i: usize) -> [f64; 2] {
        [u[3 * i + 1] - self.slip_ref[i][0], u[3 * i + 2] - self.slip_ref[i][1]]
    }
}

/// Evaluates `H` at `x = (P, α)` with contact displacements `u`: the contact rows per
/// node and, per rigid mode, the balance row `G^T P - R^T F`.
fn evaluate_all(
    laws: &[NodeLaw],
    c: Compliance,
    inc: &Increment,
    x: &[f64],
    u: &[f64],
    out: &mut Evaluations,
) {
    out.nodes.clear();
    for (i, law) in laws.iter().enumerate() {
        let q = [x[3 * i], x[3 * i + 1], x[3 * i + 2]];
        out.nodes.push(law.evaluate(q, u[3 * i], inc.slip(u, i), inc.gap[i], inc.trial_t[i]));
    }
    let n = 3 * laws.len();
    out.balance.clear();
    for (j, b) in inc.balance.iter().enumerate() {
        out.balance.push((0..n).map(|r| c.g[(r, j)] * x[r]).sum::<f64>() - b);
    }
}

#[derive(Default)]
pub(crate) struct Evaluations {
    nodes: Vec<Evaluation>,
    balance: Vec<f64>,
}

impl Evaluations {
    fn norm(&self) -> f64 {
        self.nodes
            .iter()
            .flat_map(|e| e.h)
            .chain(self.balance.iter().copied())
            .map(|h| h * h)
            .sum::<f64>()
            .sqrt()
    }
}

/// `u = u_ext - W P + G α`.
fn contact_displacement(c: Compliance, u_ext: &[f64], x: &[f64]) -> Vec<f64> {
    let n = u_ext.len();
    let d = direction_displacement(c, x);
    (0..n).map(|i| u_ext[i] + d[i]).collect()
}

/// `-W z_P + G z_α`: the change of `u_c` along a direction `z = (z_P, z_α)`.
pub(crate) fn direction_displacement(c: Compliance, z: &[f64]) -> Vec<f64> {
    let n = c.w.dim();
    let mut out = vec![0.0; n];
    c.apply_w(&z[..n], -1.0, &mut out);
    for (mode, &za) in z[n..].iter().enumerate() {
        for (o, gc) in out.iter_mut().zip(c.g.col_as_slice(mode)) {
            *o += gc * za;
        }
    }
    out
}

/// `a b` on this thread (faer's `*` takes the global parallelism, rayon's pool, whose
/// start and spinning cost more than the product on Newton's sizes).
pub(crate) fn product(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> Mat<f64> {
    let mut out = Mat::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(out.as_mut(), faer::Accum::Replace, a, b, 1.0, faer::Par::Seq);
    out
}

/// `j^-1 rhs` by LU with partial pivoting, in place (`j` holds its factors after), on this
/// thread: Newton's dense systems are a few hundred rows, where faer's parallel LU is
/// slower (`fretting run examples/scenes/fig45_block.toml` with faer's default parallel
/// LU: 8.4 s under RAYON_NUM_THREADS=1, 11.4 s on two threads). A singular `j` gives
/// non-finite entries.
pub(crate) fn lu_solve(mut j: faer::MatMut<'_, f64>, rhs: faer::MatRef<'_, f64>) -> Mat<f64> {
    let (fwd, bwd) = lu_in_place(j.rb_mut());
    lu_apply(j.rb(), &fwd, &bwd, rhs)
}

/// Factors `j` in place (`lu_solve`); returns the row permutation (forward, inverse).
fn lu_in_place(j: faer::MatMut<'_, f64>) -> (Vec<usize>, Vec<usize>) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    let n = j.nrows();
    let (mut fwd, mut bwd) = (vec![0usize; n], vec![0usize; n]);
    let mut mem = MemBuffer::new(
        faer::linalg::lu::partial_pivoting::factor::lu_in_place_scratch::<usize, f64>(
            n,
            n,
            faer::Par::Seq,
            Default::default(),
        ),
    );
    faer::linalg::lu::partial_pivoting::factor::lu_in_place(
        j,
        &mut fwd,
        &mut bwd,
        faer::Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    );
    (fwd, bwd)
}

/// `rhs` solved with the factors of `lu_in_place`.
fn lu_apply(
    factors: faer::MatRef<'_, f64>,
    fwd: &[usize],
    bwd: &[usize],
    rhs: faer::MatRef<'_, f64>,
) -> Mat<f64> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::lu::partial_pivoting::solve;
    let n = factors.nrows();
    let mut x = rhs.to_owned();
    let mut mem =
        MemBuffer::new(solve::solve_in_place_scratch::<usize, f64>(n, x.ncols(), faer::Par::Seq));
    let perm = faer::perm::PermRef::new_checked(fwd, bwd, n);
    solve::solve_in_place_with_conj(
        factors,
        factors,
        perm,
        faer::Conj::No,
        x.as_mut(),
        faer::Par::Seq,
        MemStack::new(&mut mem),
    );
    x
}

/// A dense LU factorisation kept for later solves (`lu_solve`'s, owning its factors).
pub(crate) struct Lu {
    factors: Mat<f64>,
    /// The row permutation, forward and inverse.
    fwd: Vec<usize>,
    bwd: Vec<usize>,
}

impl Lu {
    pub(crate) fn factor(mut j: Mat<f64>) -> Lu {
        let (fwd, bwd) = lu_in_place(j.as_mut());
        Lu { factors: j, fwd, bwd }
    }
    pub(crate) fn solve(&self, rhs: faer::MatRef<'_, f64>) -> Mat<f64> {
        lu_apply(self.factors.as_ref(), &self.fwd, &self.bwd, rhs)
    }
}

/// Components without an unknown (symmetry directions) carry no force, whatever the start.
fn zero_constrained(laws: &[NodeLaw], x: &mut [f64]) {
    for (i, law) in laws.iter().enumerate() {
        for k in 0..3 {
            if !law.free[k] {
                x[3 * i + k] = 0.0;
            }
        }
    }
}

/// The start of an increment and the force scale of its relative termination test
/// besides `|P|` (see `Tolerance`): the start's `|P^0|`, capped by the data scale `F_0 =
/// |(u_ext,n - gap)_+ / W_ii|_2` (the nodal forces that would close each node's
/// penetration alone), and the rigid-mode loads. When the data close no node (`F_0 = 0`)
/// and no rigid-mode load is to be balanced, `x` becomes `P = 0`: there every `a_i` of
/// eq. (9) is <= 0 and every disc has radius 0, so `H = 0` exactly. From the last forces
/// instead, Newton would chase `P -> 0` against a bound relative to `|P|` (the cap leaves
/// no other scale).
fn start(c: Compliance, laws: &[NodeLaw], inc: &Increment, x: &mut [f64]) -> f64 {
    let f0 = (0..laws.len())
        .map(|i| ((inc.u_ext[3 * i] - inc.gap[i]).max(0.0) / c.w.block(i)[0][0]).powi(2))
        .sum::<f64>()
        .sqrt();
    if inc.balance.is_empty() && f0 == 0.0 {
        x.fill(0.0);
    }
    norm(&x[..3 * laws.len()]).min(f0).max(norm(inc.balance))
}

/// A converged increment: the report, the contact displacements `u_c` and each node's status.
pub struct Converged {
    pub report: NewtonReport,
    pub u: Vec<f64>,
    pub status: Vec<Status>,
    /// The bound on `|H|_2` (N) the termination test applied.
    pub threshold: f64,
    /// The last system Newton factored (None if it factored none), for chord steps of
    /// a later increment.
    pub jacobian: Option<Frozen>,
}

/// The termination test of step (4) for one increment.
struct Termination {
    tolerance: Tolerance,
    /// The force scale besides `|P|` (`start`).
    scale: f64,
}

impl Termination {
    /// The bound on `|H|_2` at forces of norm `p_norm`.
    fn threshold(&self, p_norm: f64) -> f64 {
        match self.tolerance {
            Tolerance::Relative(tol) => tol * p_norm.max(self.scale),
            Tolerance::PaperTheta(eps) => (2.0 * eps).sqrt(),
        }
    }
    fn met(&self, hnorm: f64, p_norm: f64) -> bool {
        hnorm == 0.0 || hnorm <= self.threshold(p_norm)
    }
}

/// Armijo's rule, step (2): the first `m` with `θ(y + β^m z) <= (1 - 2γ β^m) θ(y)`, at
/// most `max_line_search` reductions (the step is taken then anyway, as in the paper);
/// `trial(α)` evaluates `θ` at `y + α z` and keeps that trial. Returns `m`.
fn armijo(opts: &NewtonOptions, theta0: f64, mut trial: impl FnMut(f64) -> f64) -> usize {
    let (mut alpha, mut ls) = (1.0, 0);
    loop {
        let theta = trial(alpha);
        if opts.full_steps
            || theta <= (1.0 - 2.0 * opts.gamma * alpha) * theta0
            || ls >= opts.max_line_search
        {
            return ls;
        }
        ls += 1;
        alpha *= opts.beta;
    }
}

/// A failure of `kind` at the report's figures, with the nodes of largest residual.
fn failure(kind: FailureKind, report: &NewtonReport, evals: &Evaluations) -> Box<Failure> {
    let mut idx: Vec<usize> = (0..evals.nodes.len()).collect();
    let hn = |i: usize| evals.nodes[i].h.iter().map(|h| h * h).sum::<f64>();
    idx.sort_by(|&a, &b| hn(b).total_cmp(&hn(a)));
    idx.truncate(5);
    Box::new(Failure {
        iterations: report.iterations,
        line_search_reductions: report.line_search_reductions,
        residual: report.residual,
        worst_nodes: idx,
        ..Failure::new(kind)
    })
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Newton's buffers, owned by the step solver and reused over its increments: the
/// direction's systems and the evaluations at the iterate and at the line search's trial.
#[derive(Default)]
pub struct Workspace {
    direction: active::Direction,
    evals: Evaluations,
    trial: Evaluations,
    x_trial: Vec<f64>,
    u_trial: Vec<f64>,
}

/// One formulation's iterate in the loop of steps (1) to (4) (`iterate_to`).
trait Formulation {
    /// The residual's norm at the iterate (`|H|_2`, or the formulation's).
    fn residual(&self) -> f64;
    /// `|P|_2` at the iterate.
    fn force_norm(&self) -> f64;
    /// `|H|_2` with the displacement recomputed from the forces.
    fn recheck(&mut self) -> f64;
    /// A step cheaper than Newton's (a chord step); true when it was taken.
    fn shortcut(&mut self, _report: &mut NewtonReport) -> bool {
        false
    }
    /// Newton's direction at the iterate, `bound` being the termination bound and `hnorm`
    /// the residual; false when it is not finite.
    fn direction(&mut self, report: &mut NewtonReport, bound: f64, hnorm: f64) -> bool;
    /// `θ` at the iterate plus `alpha` times the direction, kept as the trial.
    fn trial(&mut self, alpha: f64) -> f64;
    /// The trial becomes the iterate, after `reductions` of the line search.
    fn take_trial(&mut self, reductions: usize);
    /// The laws' evaluations at the iterate.
    fn evaluations(&self) -> &Evaluations;
    fn converged(self, report: NewtonReport, threshold: f64) -> Converged;
}

/// Steps (1) to (4) from the iterate `f`: the termination test, confirmed with the
/// displacement recomputed from the forces (the line search updates it incrementally,
/// `u + α Δu`, which drifts when the directions are large), the iteration limit, the
/// direction and Armijo's line search.
fn iterate_to<F: Formulation>(
    mut f: F,
    test: &Termination,
    opts: &NewtonOptions,
) -> Result<Converged, Box<Failure>> {
    let mut report = NewtonReport::default();
    loop {
        let hnorm = f.residual();
        report.residual = hnorm;
        if !hnorm.is_finite() {
            return Err(failure(FailureKind::NonFinite, &report, f.evaluations()));
        }
        if test.met(hnorm, f.force_norm()) {
            report.residual = f.recheck();
            if test.met(report.residual, f.force_norm()) {
                let threshold = test.threshold(f.force_norm());
                return Ok(f.converged(report, threshold));
            }
        }
        if f.shortcut(&mut report) {
            continue;
        }
        if report.iterations >= opts.max_iterations {
            return Err(failure(FailureKind::IterationLimit, &report, f.evaluations()));
        }
        report.iterations += 1;
        if !f.direction(&mut report, test.threshold(f.force_norm()), hnorm) {
            return Err(failure(FailureKind::SingularJacobian, &report, f.evaluations()));
        }
        let reductions = armijo(opts, 0.5 * hnorm * hnorm, |alpha| f.trial(alpha));
        report.line_search_reductions += reductions;
        f.take_trial(reductions);
    }
}

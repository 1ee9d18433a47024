//! Pang's B-differentiable Newton method with an Armijo line search (Sect. 3, 4),
//! on the unknowns condensed to the contact surface (Sect. 4.2).
//!
//! Equilibrium (the first block of eq. 8) holds exactly after condensation,
//! `u_c = u_ext - W P`, so `H` reduces to the contact rows and
//! `J = B - A W` (`A = ∂H/∂u_c`, `B = ∂H/∂P`, node-diagonal blocks from eq. 12).
//! Rows of open nodes are `-dP`: their update is `z = H` and only the remaining
//! rows need a dense solve.
mod active;
pub mod gmres;

pub use active::Frozen;

use crate::error::{Failure, FailureKind};
use crate::laws::{Evaluation, NodeLaw, Status};
use faer::prelude::*;
use faer::Mat;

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
    c.w.apply(&z[..n], -1.0, &mut out);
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

/// Start of a body held only by the contact (rigid modes, no node in contact yet): the
/// frictionless bonded solution, every node's normal gap closed and the load balanced,
/// `W_nn P_n - G_n α = u_ext,n - gap`, `G_n^T P_n = R^T F`. Without it every node is
/// open and the generalised Jacobian is singular in `α`.
/// Columns of `G` without a normal part (a force-driven tangential direction of the
/// foundation) keep their start.
fn bonded_start(c: Compliance, inc: &Increment, x: &mut [f64]) {
    let nc = inc.gap.len();
    let modes: Vec<usize> =
        (0..inc.balance.len()).filter(|&j| (0..nc).any(|i| c.g[(3 * i, j)] != 0.0)).collect();
    let Some(w) = c.w.dense() else { return bonded_start_operator(c, inc, x, &modes) };
    let m = modes.len();
    let k = nc + m;
    let mut a = Mat::<f64>::zeros(k, k);
    let mut rhs = Mat::<f64>::zeros(k, 1);
    for i in 0..nc {
        for j in 0..nc {
            a[(i, j)] = w[(3 * i, 3 * j)];
        }
        for (jj, &j) in modes.iter().enumerate() {
            a[(i, nc + jj)] = -c.g[(3 * i, j)];
            a[(nc + jj, i)] = c.g[(3 * i, j)];
        }
        rhs[(i, 0)] = inc.u_ext[3 * i] - inc.gap[i];
    }
    for (jj, &j) in modes.iter().enumerate() {
        rhs[(nc + jj, 0)] = inc.balance[j];
    }
    let sol = lu_solve(a.as_mut(), rhs.as_ref());
    if (0..k).all(|r| sol[(r, 0)].is_finite()) {
        x[..3 * nc].iter_mut().for_each(|v| *v = 0.0);
        for i in 0..nc {
            x[3 * i] = sol[(i, 0)];
        }
        for (jj, &j) in modes.iter().enumerate() {
            x[3 * nc + j] = sol[(nc + jj, 0)];
        }
    }
}

/// `bonded_start` on an operator W (the FFT half-spaces): the system `[[W_nn, -G_n],
/// [G_n^T, 0]] (P_n, α) = (u_ext,n - gap, R^T F)` by GMRES, preconditioned by its block
/// LU with W's approximate inverse M (Schur complement `G_n^T M G_n`, m x m). The
/// saddle form also covers a periodic W, singular on the mean that α carries. Left as
/// it is when GMRES does not converge (Newton then starts from the last forces).
fn bonded_start_operator(c: Compliance, inc: &Increment, x: &mut [f64], modes: &[usize]) {
    let nc = inc.gap.len();
    let m = modes.len();
    let buffers = std::cell::RefCell::new((vec![0.0; 3 * nc], vec![0.0; 3 * nc]));
    // W_nn v, or M v (W's approximate inverse, or the diagonal's).
    let normal = |v: &[f64], out: &mut [f64], inverse: bool| {
        let (z, wz) = &mut *buffers.borrow_mut();
        z.iter_mut().for_each(|x| *x = 0.0);
        wz.iter_mut().for_each(|x| *x = 0.0);
        (0..nc).for_each(|i| z[3 * i] = v[i]);
        if !inverse {
            c.w.apply(z, 1.0, wz);
        } else if !c.w.approximate_inverse(z, wz) {
            (0..nc).for_each(|i| wz[3 * i] = z[3 * i] / c.w.block(i)[0][0]);
        }
        (0..nc).for_each(|i| out[i] = wz[3 * i]);
    };
    let g = |a: usize, i: usize| c.g[(3 * i, modes[a])];
    let gn: Vec<Vec<f64>> = (0..m).map(|a| (0..nc).map(|i| g(a, i)).collect()).collect();
    let minus_gn: Vec<Vec<f64>> = gn.iter().map(|col| col.iter().map(|v| -v).collect()).collect();
    let inverse = |v: &[f64], out: &mut [f64]| normal(v, out, true);
    let border = gmres::Bordered::new(minus_gn, gn, inverse);
    if border.singular() {
        return;
    }
    let apply = |v: &[f64], out: &mut [f64]| {
        normal(&v[..nc], &mut out[..nc], false);
        for a in 0..m {
            (0..nc).for_each(|i| out[i] -= g(a, i) * v[nc + a]);
            out[nc + a] = (0..nc).map(|i| g(a, i) * v[i]).sum();
        }
    };
    let precondition = |v: &[f64], out: &mut [f64]| border.apply(v, out, inverse);
    let rhs: Vec<f64> = (0..nc)
        .map(|i| inc.u_ext[3 * i] - inc.gap[i])
        .chain(modes.iter().map(|&j| inc.balance[j]))
        .collect();
    let r = gmres::gmres(
        apply,
        precondition,
        &rhs,
        gmres::GmresParams { restart: 80, max_cycles: 20, tolerance: 1e-10 },
    );
    if r.converged && r.x.iter().all(|v| v.is_finite()) {
        x[..3 * nc].iter_mut().for_each(|v| *v = 0.0);
        (0..nc).for_each(|i| x[3 * i] = r.x[i]);
        for (b, &j) in modes.iter().enumerate() {
            x[3 * nc + j] = r.x[nc + b];
        }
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

/// At most this many chord steps an increment.
const MAX_CHORD_STEPS: usize = 10;

/// A chord step is taken when it brings `|H|` below this fraction of its value.
const CHORD_CONTRACTION: f64 = 0.5;

/// A chord step from `x` (`solve`): taken (`x`, `u` and `evals` updated) when it brings
/// `|H|` below `CHORD_CONTRACTION` of its value; the trial buffers are scratch.
#[allow(clippy::too_many_arguments)]
fn chord_step(
    f: &Frozen,
    ws: &mut active::Workspace,
    c: Compliance,
    laws: &[NodeLaw],
    inc: &Increment,
    x: &mut [f64],
    u: &mut Vec<f64>,
    evals: &mut Evaluations,
    x_trial: &mut [f64],
    u_trial: &mut Vec<f64>,
    trial: &mut Evaluations,
) -> bool {
    if !ws.chord(f, c, evals) || ws.z.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let du = ws.du.take().unwrap_or_else(|| direction_displacement(c, &ws.z));
    x_trial.iter_mut().zip(x.iter().zip(&ws.z)).for_each(|(t, (a, z))| *t = a + z);
    u_trial.iter_mut().zip(u.iter().zip(&du)).for_each(|(t, (a, d))| *t = a + d);
    evaluate_all(laws, c, inc, x_trial, u_trial, trial);
    if !(trial.norm() <= CHORD_CONTRACTION * evals.norm()) {
        return false;
    }
    x.copy_from_slice(x_trial);
    std::mem::swap(u, u_trial);
    std::mem::swap(evals, trial);
    true
}

/// Solves `H(P, α) = 0` from the start `x = (P, α)` (3 per node, then one per rigid
/// mode; updated in place on success).
///
/// With `frozen`, the factored system of an earlier increment (the same phase of the
/// previous load cycle), the increment first takes chord steps `x += z`, `J_f z = -H`:
/// each costs two triangular solves instead of an assembly and an LU, and is taken only
/// if it halves `|H|` (at most `MAX_CHORD_STEPS`). The first step that does not hands over to the paper's Newton iteration from the last iterate. Convergence is
/// the same termination test either way.
pub fn solve(
    c: Compliance,
    laws: &[NodeLaw],
    inc: &Increment,
    x: &mut [f64],
    opts: &NewtonOptions,
    frozen: Option<&Frozen>,
) -> Result<Converged, Box<Failure>> {
    let n = 3 * laws.len();
    let m = inc.balance.len();
    let nx = n + m;
    debug_assert_eq!(x.len(), nx);
    let mut report = NewtonReport::default();
    zero_constrained(laws, x);
    if m > 0 && (0..laws.len()).all(|i| x[3 * i] <= 0.0) {
        bonded_start(c, inc, x);
    }
    let test = Termination { tolerance: opts.tolerance, scale: start(c, laws, inc, x) };
    let mut u = contact_displacement(c, inc.u_ext, x);
    let (mut evals, mut trial) = (Evaluations::default(), Evaluations::default());
    evaluate_all(laws, c, inc, x, &u, &mut evals);
    let mut ws = active::Workspace::default();
    let (mut x_trial, mut u_trial) = (vec![0.0; nx], vec![0.0; n]);
    let mut forcing = 1e-2;
    let mut chord = frozen.filter(|_| opts.chord_steps);
    loop {
        let hnorm = evals.norm();
        report.residual = hnorm;
        if !hnorm.is_finite() {
            return Err(failure(FailureKind::NonFinite, &report, &evals));
        }
        if test.met(hnorm, norm(&x[..n])) {
            // The line search updates u incrementally (u + α Δu), which drifts from
            // u_ext - W P + G α when the directions are large: converged is only what
            // the displacement recomputed from the forces confirms.
            u = contact_displacement(c, inc.u_ext, x);
            evaluate_all(laws, c, inc, x, &u, &mut evals);
            report.residual = evals.norm();
            if test.met(report.residual, norm(&x[..n])) {
                let threshold = test.threshold(norm(&x[..n]));
                return Ok(Converged {
                    report,
                    u,
                    status: evals.nodes.iter().map(|e| e.status).collect(),
                    threshold,
                    jacobian: ws.factored.take(),
                });
            }
        }
        if let Some(f) = chord.filter(|_| report.chord_steps < MAX_CHORD_STEPS) {
            if chord_step(
                f,
                &mut ws,
                c,
                laws,
                inc,
                x,
                &mut u,
                &mut evals,
                &mut x_trial,
                &mut u_trial,
                &mut trial,
            ) {
                report.chord_steps += 1;
                continue;
            }
        }
        chord = None;
        if report.iterations >= opts.max_iterations {
            return Err(failure(FailureKind::IterationLimit, &report, &evals));
        }
        report.iterations += 1;
        // Inexact Newton: the Krylov solve of a matrix-free direction to a relative
        // residual of `forcing` (1e-2 to start), relaxed to what brings |H| to a tenth of
        // the termination bound when that is looser, and tightened a hundredfold for the
        // rest of the increment whenever the line search had to cut a step more than
        // three times (measured on 64^2 to 256^2 half-spaces: Eisenstat and Walker's
        // forcing, looser early, cost more Newton iterations and line searches than it
        // saved; a uniformly tight one cost more Krylov iterations than it saved; a loose
        // one alone stalled frictional increments on fine grids).
        let needed = 0.1 * test.threshold(norm(&x[..n])) / hnorm;
        ws.forcing = needed.clamp(forcing, 0.1);
        let na = ws.direction(c, laws, inc, x, &u, &evals);
        report.max_active_rows = report.max_active_rows.max(na);
        report.krylov_iterations += ws.krylov_iterations;
        let z = &ws.z;
        if z.iter().any(|v| !v.is_finite()) {
            return Err(failure(FailureKind::SingularJacobian, &report, &evals));
        }
        let du = ws.du.take().unwrap_or_else(|| direction_displacement(c, z));
        let reductions = armijo(opts, 0.5 * hnorm * hnorm, |alpha| {
            for r in 0..nx {
                x_trial[r] = x[r] + alpha * z[r];
            }
            for r in 0..n {
                u_trial[r] = u[r] + alpha * du[r];
            }
            evaluate_all(laws, c, inc, &x_trial, &u_trial, &mut trial);
            0.5 * trial.norm().powi(2)
        });
        report.line_search_reductions += reductions;
        if reductions > 3 {
            forcing = (forcing * 1e-2).max(1e-12);
        }
        x.copy_from_slice(&x_trial);
        std::mem::swap(&mut u, &mut u_trial);
        std::mem::swap(&mut evals, &mut trial);
    }
}

/// The predecessor formulation (Strömberg 1997, Sect. 3 of the paper): equilibrium with
/// the projections `Φ = H + P` in place of `P`, condensed: `R_u = r (u_c - u_ext + W Φ)`
/// (scaled to forces by each node's `r`) and `R_P = -P + Φ = H`, both unknowns in one
/// Newton system `[[r (I + W A), r W (B + I)], [A, B]]` of size 6 n_c, solved densely,
/// with the same Armijo search on `½ |R|²`. Bodies with rigid modes are not supported;
/// no chord steps (`solve`'s `frozen` is ignored).
pub fn solve_projected(
    c: Compliance,
    laws: &[NodeLaw],
    inc: &Increment,
    x: &mut [f64],
    opts: &NewtonOptions,
    _frozen: Option<&Frozen>,
) -> Result<Converged, Box<Failure>> {
    let n = 3 * laws.len();
    let mut report = NewtonReport::default();
    if !inc.balance.is_empty() {
        return Err(Box::new(Failure { detail: "the projected-equilibrium formulation does not handle bodies held only by the contact (rigid modes)".into(), ..Failure::new(FailureKind::Unsupported) }));
    }
    let Some(w) = c.w.dense() else {
        return Err(Box::new(Failure { detail: "the projected-equilibrium formulation needs a dense W (body.compliance = \"dense\")".into(), ..Failure::new(FailureKind::Unsupported) }));
    };
    zero_constrained(laws, x);
    let test = Termination { tolerance: opts.tolerance, scale: start(c, laws, inc, x) };
    // Unknowns y = (u_c, P); the start u_c is the condensed response to P.
    let mut y: Vec<f64> =
        contact_displacement(c, inc.u_ext, x).into_iter().chain(x[..n].iter().copied()).collect();
    let r: Vec<f64> = (0..n).map(|row| laws[row / 3].r).collect();
    let residual = |y: &[f64], evals: &mut Evaluations| -> Vec<f64> {
        evaluate_all(laws, c, inc, &y[n..], &y[..n], evals);
        let phi: Vec<f64> =
            (0..n).map(|row| evals.nodes[row / 3].h[row % 3] + y[n + row]).collect();
        let wphi = product(w.as_ref(), MatRef::from_column_major_slice(&phi, n, 1));
        (0..n)
            .map(|row| r[row] * (y[row] - inc.u_ext[row] + wphi[(row, 0)]))
            .chain((0..n).map(|row| evals.nodes[row / 3].h[row % 3]))
            .collect()
    };
    let (mut evals, mut trial) = (Evaluations::default(), Evaluations::default());
    let mut res = residual(&y, &mut evals);
    let mut j = Mat::<f64>::zeros(2 * n, 2 * n);
    loop {
        let hnorm = norm(&res);
        report.residual = hnorm;
        if !hnorm.is_finite() {
            return Err(failure(FailureKind::NonFinite, &report, &evals));
        }
        if test.met(hnorm, norm(&y[n..])) {
            // Converged only if the laws hold with the displacement the forces cause.
            let u = contact_displacement(c, inc.u_ext, &y[n..]);
            evaluate_all(laws, c, inc, &y[n..], &u, &mut trial);
            if test.met(trial.norm(), norm(&y[n..])) {
                report.residual = trial.norm();
                x[..n].copy_from_slice(&y[n..]);
                let threshold = test.threshold(norm(&y[n..]));
                return Ok(Converged {
                    report,
                    u,
                    status: trial.nodes.iter().map(|e| e.status).collect(),
                    threshold,
                    jacobian: None,
                });
            }
        }
        if report.iterations >= opts.max_iterations {
            return Err(failure(FailureKind::IterationLimit, &report, &evals));
        }
        report.iterations += 1;
        j.fill(0.0);
        for i in 0..laws.len() {
            let q = [y[n + 3 * i], y[n + 3 * i + 1], y[n + 3 * i + 2]];
            let jac = laws[i].jacobian(q, inc.slip(&y[..n], i), &evals.nodes[i]);
            for a in 0..3 {
                for col in 0..3 {
                    // dR_P/du = A, dR_P/dP = B; dΦ/du = A, dΦ/dP = B + I.
                    j[(n + 3 * i + a, 3 * i + col)] = jac.a[a][col];
                    j[(n + 3 * i + a, n + 3 * i + col)] = jac.b[a][col];
                }
            }
            for row in 0..n {
                for a in 0..3 {
                    let wa = w[(row, 3 * i + a)];
                    if wa == 0.0 {
                        continue;
                    }
                    for col in 0..3 {
                        j[(row, 3 * i + col)] += r[row] * wa * jac.a[a][col];
                        j[(row, n + 3 * i + col)] +=
                            r[row] * wa * (jac.b[a][col] + (a == col) as u8 as f64);
                    }
                }
            }
        }
        report.max_active_rows = 2 * n;
        for row in 0..n {
            j[(row, row)] += r[row];
        }
        let rhs = Mat::from_fn(2 * n, 1, |k, _| -res[k]);
        let z = lu_solve(j.as_mut(), rhs.as_ref());
        if (0..2 * n).any(|k| !z[(k, 0)].is_finite()) {
            return Err(failure(FailureKind::SingularJacobian, &report, &evals));
        }
        let mut next = (vec![], vec![]);
        report.line_search_reductions += armijo(opts, 0.5 * hnorm * hnorm, |alpha| {
            let yt: Vec<f64> = (0..2 * n).map(|k| y[k] + alpha * z[(k, 0)]).collect();
            let rt = residual(&yt, &mut trial);
            let theta = 0.5 * norm(&rt).powi(2);
            next = (yt, rt);
            theta
        });
        (y, res) = next;
        std::mem::swap(&mut evals, &mut trial);
    }
}

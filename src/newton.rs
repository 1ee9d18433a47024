//! Pang's B-differentiable Newton method with an Armijo line search (Sect. 3, 4),
//! on the unknowns condensed to the contact surface (Sect. 4.2).
//!
//! Equilibrium (the first block of eq. 8) holds exactly after condensation,
//! `u_c = u_ext - W P`, so `H` reduces to the contact rows and
//! `J = B - A W` (`A = ∂H/∂u_c`, `B = ∂H/∂P`, node-diagonal blocks from eq. 12).
//! Rows of open nodes are `-dP`: their update is `z = H` and only the remaining
//! rows need a dense solve.
use crate::laws::{Evaluation, NodeLaw, Status};
use faer::prelude::*;
use faer::Mat;

/// Termination test of step (4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// `|H|_2 <= tol max(|P|_2, |P^0|_2)`: scale-free, the force unit cancels
    /// (the default, tol = 1e-10; exact `H = 0` is accepted too).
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
}

impl Default for NewtonOptions {
    fn default() -> Self {
        NewtonOptions { tolerance: Tolerance::Relative(1e-10), max_iterations: 60, max_line_search: 22, beta: 0.9, gamma: 0.1, full_steps: false }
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
}

/// The condensed bulk seen by Newton: `u_c = u_ext - W P + G α`.
#[derive(Clone, Copy)]
pub struct Bulk<'a> {
    pub w: &'a Mat<f64>,
    /// `C R`, one column per rigid mode (zero columns for a definite `K`).
    pub g: &'a Mat<f64>,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct NewtonReport {
    pub iterations: usize,
    pub line_search_reductions: usize,
    /// `|H|_2` at the returned state.
    pub residual: f64,
    /// The size of the largest dense system solved.
    pub max_active_rows: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct NewtonFailure {
    pub report: NewtonReport,
    pub reason: String,
    /// Nodes with the largest residual at the last iterate.
    pub worst_nodes: Vec<usize>,
}

impl Increment<'_> {
    /// The slip increment `ū_i` (eq. 5) of node `i` at contact displacements `u`.
    pub fn slip(&self, u: &[f64], i: usize) -> [f64; 2] {
        [u[3 * i + 1] - self.slip_ref[i][0], u[3 * i + 2] - self.slip_ref[i][1]]
    }
}

/// Evaluates `H` at `x = (P, α)` with contact displacements `u`: the contact rows per
/// node and, per rigid mode, the balance row `G^T P - R^T F`.
fn evaluate_all(laws: &[NodeLaw], bulk: Bulk, inc: &Increment, x: &[f64], u: &[f64], out: &mut Evaluations) {
    out.nodes.clear();
    for (i, law) in laws.iter().enumerate() {
        let q = [x[3 * i], x[3 * i + 1], x[3 * i + 2]];
        out.nodes.push(law.evaluate(q, u[3 * i], inc.slip(u, i), inc.gap[i]));
    }
    let n = 3 * laws.len();
    out.balance.clear();
    for (j, b) in inc.balance.iter().enumerate() {
        out.balance.push((0..n).map(|r| bulk.g[(r, j)] * x[r]).sum::<f64>() - b);
    }
}

#[derive(Default)]
struct Evaluations {
    nodes: Vec<Evaluation>,
    balance: Vec<f64>,
}

impl Evaluations {
    fn norm(&self) -> f64 {
        self.nodes.iter().flat_map(|e| e.h).chain(self.balance.iter().copied()).map(|h| h * h).sum::<f64>().sqrt()
    }
}

/// `u = u_ext - W P + G α`.
fn contact_displacement(bulk: Bulk, u_ext: &[f64], x: &[f64]) -> Vec<f64> {
    let n = u_ext.len();
    let d = direction_displacement(bulk, x);
    (0..n).map(|i| u_ext[i] + d[i]).collect()
}

/// `-W z_P + G z_α`: the change of `u_c` along a direction `z = (z_P, z_α)`.
fn direction_displacement(bulk: Bulk, z: &[f64]) -> Vec<f64> {
    let n = bulk.w.nrows();
    let wz = bulk.w * MatRef::from_column_major_slice(&z[..n], n, 1);
    let m = bulk.g.ncols();
    let gz = bulk.g * MatRef::from_column_major_slice(&z[n..n + m], m, 1);
    (0..n).map(|i| gz[(i, 0)] - wz[(i, 0)]).collect()
}

/// Start of a body held only by the contact (rigid modes, no node in contact yet): the
/// frictionless bonded solution, every node's normal gap closed and the load balanced,
/// `W_nn P_n - G_n α = u_ext,n - gap`, `G_n^T P_n = R^T F`. Without it every node is
/// open and the generalised Jacobian is singular in `α`.
fn bonded_start(bulk: Bulk, inc: &Increment, x: &mut [f64]) {
    let nc = inc.gap.len();
    let m = inc.balance.len();
    let k = nc + m;
    let mut a = Mat::<f64>::zeros(k, k);
    let mut rhs = Mat::<f64>::zeros(k, 1);
    for i in 0..nc {
        for j in 0..nc {
            a[(i, j)] = bulk.w[(3 * i, 3 * j)];
        }
        for j in 0..m {
            a[(i, nc + j)] = -bulk.g[(3 * i, j)];
            a[(nc + j, i)] = bulk.g[(3 * i, j)];
        }
        rhs[(i, 0)] = inc.u_ext[3 * i] - inc.gap[i];
    }
    for j in 0..m {
        rhs[(nc + j, 0)] = inc.balance[j];
    }
    let sol = a.partial_piv_lu().solve(&rhs);
    if (0..k).all(|r| sol[(r, 0)].is_finite()) {
        x.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..nc {
            x[3 * i] = sol[(i, 0)];
        }
        for j in 0..m {
            x[3 * nc + j] = sol[(nc + j, 0)];
        }
    }
}

/// A converged increment: the report, the contact displacements `u_c` and each node's status.
pub struct Converged {
    pub report: NewtonReport,
    pub u: Vec<f64>,
    pub status: Vec<Status>,
}

/// Solves `H(P, α) = 0` from the start `x = (P, α)` (3 per node, then one per rigid
/// mode; updated in place on success).
pub fn solve(bulk: Bulk, laws: &[NodeLaw], inc: &Increment, x: &mut [f64], opts: &NewtonOptions) -> Result<Converged, NewtonFailure> {
    let n = 3 * laws.len();
    let m = inc.balance.len();
    let nx = n + m;
    debug_assert_eq!(x.len(), nx);
    let mut report = NewtonReport::default();
    if m > 0 && (0..laws.len()).all(|i| x[3 * i] <= 0.0) {
        bonded_start(bulk, inc, x);
    }
    let p_norm = |x: &[f64]| x[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
    let p0_norm = p_norm(x).max(inc.balance.iter().map(|v| v * v).sum::<f64>().sqrt());
    let mut u = contact_displacement(bulk, inc.u_ext, x);
    let mut evals = Evaluations::default();
    let mut trial = Evaluations::default();
    evaluate_all(laws, bulk, inc, x, &u, &mut evals);
    let fail = |report: &NewtonReport, reason: String, evals: &Evaluations| {
        let mut idx: Vec<usize> = (0..evals.nodes.len()).collect();
        let hn = |i: usize| evals.nodes[i].h.iter().map(|h| h * h).sum::<f64>();
        idx.sort_by(|&a, &b| hn(b).total_cmp(&hn(a)));
        idx.truncate(5);
        NewtonFailure { report: report.clone(), reason, worst_nodes: idx }
    };
    loop {
        let hnorm = evals.norm();
        report.residual = hnorm;
        if !hnorm.is_finite() {
            return Err(fail(&report, format!("residual became {hnorm}"), &evals));
        }
        let converged = match opts.tolerance {
            Tolerance::Relative(tol) => hnorm == 0.0 || hnorm <= tol * p_norm(x).max(p0_norm),
            Tolerance::PaperTheta(eps) => 0.5 * hnorm * hnorm <= eps,
        };
        if converged {
            return Ok(Converged { report, u, status: evals.nodes.iter().map(|e| e.status).collect() });
        }
        if report.iterations >= opts.max_iterations {
            return Err(fail(&report, "iteration limit reached before the tolerance".into(), &evals));
        }
        report.iterations += 1;

        // Search direction, eq. (13): J z = -H. Trivial (open) rows give z = H; the
        // others, the balance rows and the α columns form a dense system.
        let mut z = vec![0.0; nx];
        let mut jac = Vec::with_capacity(laws.len());
        let mut active = Vec::new();
        for (i, law) in laws.iter().enumerate() {
            let q = [x[3 * i], x[3 * i + 1], x[3 * i + 2]];
            let j = law.jacobian(q, inc.slip(&u, i), &evals.nodes[i]);
            for k in 0..3 {
                if !law.free[k] {
                    continue;
                }
                if j.is_trivial_row(k) {
                    z[3 * i + k] = evals.nodes[i].h[k];
                } else {
                    active.push(3 * i + k);
                }
            }
            jac.push(j);
        }
        let na = active.len();
        report.max_active_rows = report.max_active_rows.max(na);
        if na + m > 0 {
            // Change of u_c by the trivial part, then J_NN z_N = -H_N - J_NT z_T.
            let du_t = direction_displacement(bulk, &z);
            let k = na + m;
            let mut jnn = Mat::<f64>::zeros(k, k);
            let mut rhs = Mat::<f64>::zeros(k, 1);
            for (ra, &row) in active.iter().enumerate() {
                let (i, kk) = (row / 3, row % 3);
                let j = &jac[i];
                let mut r = -evals.nodes[i].h[kk];
                for c in 0..3 {
                    r -= j.b[kk][c] * z[3 * i + c] + j.a[kk][c] * du_t[3 * i + c];
                }
                rhs[(ra, 0)] = r;
                for (ca, &col) in active.iter().enumerate() {
                    let mut v = if col / 3 == i { j.b[kk][col % 3] } else { 0.0 };
                    for c in 0..3 {
                        if j.a[kk][c] != 0.0 {
                            v -= j.a[kk][c] * bulk.w[(3 * i + c, col)];
                        }
                    }
                    jnn[(ra, ca)] = v;
                }
                for mode in 0..m {
                    jnn[(ra, na + mode)] = (0..3).map(|c| j.a[kk][c] * bulk.g[(3 * i + c, mode)]).sum();
                }
            }
            for mode in 0..m {
                let gt_zt: f64 = (0..n).map(|r| bulk.g[(r, mode)] * z[r]).sum();
                rhs[(na + mode, 0)] = -evals.balance[mode] - gt_zt;
                for (ca, &col) in active.iter().enumerate() {
                    jnn[(na + mode, ca)] = bulk.g[(col, mode)];
                }
            }
            let zn = jnn.partial_piv_lu().solve(&rhs);
            for (ra, &row) in active.iter().enumerate() {
                z[row] = zn[(ra, 0)];
            }
            for mode in 0..m {
                z[n + mode] = zn[(na + mode, 0)];
            }
        }
        if z.iter().any(|v| !v.is_finite()) {
            return Err(fail(&report, "the Jacobian of eq. (12) is singular (search direction not finite)".into(), &evals));
        }

        // Armijo line search, step (2).
        let du = direction_displacement(bulk, &z);
        let theta0 = 0.5 * hnorm * hnorm;
        let mut alpha = 1.0;
        let mut ls = 0;
        let mut x_trial = vec![0.0; nx];
        let mut u_trial = vec![0.0; n];
        loop {
            for r in 0..nx {
                x_trial[r] = x[r] + alpha * z[r];
            }
            for r in 0..n {
                u_trial[r] = u[r] + alpha * du[r];
            }
            evaluate_all(laws, bulk, inc, &x_trial, &u_trial, &mut trial);
            let th = 0.5 * trial.norm().powi(2);
            if opts.full_steps || th <= (1.0 - 2.0 * opts.gamma * alpha) * theta0 || ls >= opts.max_line_search {
                break;
            }
            ls += 1;
            alpha *= opts.beta;
        }
        report.line_search_reductions += ls;
        x.copy_from_slice(&x_trial);
        std::mem::swap(&mut u, &mut u_trial);
        std::mem::swap(&mut evals, &mut trial);
    }
}

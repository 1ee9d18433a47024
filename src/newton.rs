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
    /// Contact displacements caused by the external load alone, `C K^-1 F`.
    pub u_ext: &'a [f64],
    /// Per node `g_i(t_{k+1}) + w̄_i` (m).
    pub gap: &'a [f64],
    /// Per node the tangential reference `d_T(t_{k+1}) + u_T^k`: the slip increment is
    /// `ū = C_T u - reference` (eq. 5).
    pub slip_ref: &'a [[f64; 2]],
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

/// Evaluates `H` at `p` with contact displacements `u`.
fn evaluate_all(laws: &[NodeLaw], inc: &Increment, p: &[f64], u: &[f64], out: &mut Vec<Evaluation>) {
    out.clear();
    for (i, law) in laws.iter().enumerate() {
        let q = [p[3 * i], p[3 * i + 1], p[3 * i + 2]];
        out.push(law.evaluate(q, u[3 * i], inc.slip(u, i), inc.gap[i]));
    }
}

fn norm(evals: &[Evaluation]) -> f64 {
    evals.iter().flat_map(|e| e.h).map(|h| h * h).sum::<f64>().sqrt()
}

/// `u = u_ext - W p`.
fn contact_displacement(w: &Mat<f64>, u_ext: &[f64], p: &[f64]) -> Vec<f64> {
    let pm = MatRef::from_column_major_slice(p, p.len(), 1);
    let wp = w * pm;
    (0..u_ext.len()).map(|i| u_ext[i] - wp[(i, 0)]).collect()
}

/// A converged increment: the report, the contact displacements `u_c` and each node's status.
pub struct Converged {
    pub report: NewtonReport,
    pub u: Vec<f64>,
    pub status: Vec<Status>,
}

/// Solves `H(P) = 0` from the start `p` (updated in place on success).
pub fn solve(w: &Mat<f64>, laws: &[NodeLaw], inc: &Increment, p: &mut [f64], opts: &NewtonOptions) -> Result<Converged, NewtonFailure> {
    let n = 3 * laws.len();
    let mut report = NewtonReport::default();
    let p0_norm = p.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut u = contact_displacement(w, inc.u_ext, p);
    let mut evals = Vec::with_capacity(laws.len());
    let mut trial = Vec::with_capacity(laws.len());
    evaluate_all(laws, inc, p, &u, &mut evals);
    let fail = |report: &NewtonReport, reason: String, evals: &[Evaluation]| {
        let mut idx: Vec<usize> = (0..evals.len()).collect();
        let hn = |i: usize| evals[i].h.iter().map(|h| h * h).sum::<f64>();
        idx.sort_by(|&a, &b| hn(b).total_cmp(&hn(a)));
        idx.truncate(5);
        NewtonFailure { report: report.clone(), reason, worst_nodes: idx }
    };
    loop {
        let hnorm = norm(&evals);
        report.residual = hnorm;
        if !hnorm.is_finite() {
            return Err(fail(&report, format!("residual became {hnorm}"), &evals));
        }
        let converged = match opts.tolerance {
            Tolerance::Relative(tol) => {
                let pn = p.iter().map(|x| x * x).sum::<f64>().sqrt();
                hnorm == 0.0 || hnorm <= tol * pn.max(p0_norm)
            }
            Tolerance::PaperTheta(eps) => 0.5 * hnorm * hnorm <= eps,
        };
        if converged {
            return Ok(Converged { report, u, status: evals.iter().map(|e| e.status).collect() });
        }
        if report.iterations >= opts.max_iterations {
            return Err(fail(&report, "iteration limit reached before the tolerance".into(), &evals));
        }
        report.iterations += 1;

        // Search direction, eq. (13): J z = -H.
        let mut z = vec![0.0; n];
        let mut jac = Vec::with_capacity(laws.len());
        let mut active = Vec::new();
        for (i, law) in laws.iter().enumerate() {
            let q = [p[3 * i], p[3 * i + 1], p[3 * i + 2]];
            let j = law.jacobian(q, inc.slip(&u, i), &evals[i]);
            for k in 0..3 {
                if !law.free[k] {
                    continue;
                }
                if j.is_trivial_row(k) {
                    z[3 * i + k] = evals[i].h[k];
                } else {
                    active.push(3 * i + k);
                }
            }
            jac.push(j);
        }
        let na = active.len();
        report.max_active_rows = report.max_active_rows.max(na);
        if na > 0 {
            // W z_T over the trivial part, then J_NN z_N = -H_N - J_NT z_T.
            let wz_t = {
                let zm = MatRef::from_column_major_slice(&z, n, 1);
                w * zm
            };
            let mut jnn = Mat::<f64>::zeros(na, na);
            let mut rhs = Mat::<f64>::zeros(na, 1);
            for (ra, &row) in active.iter().enumerate() {
                let (i, k) = (row / 3, row % 3);
                let j = &jac[i];
                let mut r = -evals[i].h[k];
                for c in 0..3 {
                    r -= j.b[k][c] * z[3 * i + c];
                    r += j.a[k][c] * wz_t[(3 * i + c, 0)];
                }
                rhs[(ra, 0)] = r;
                for (ca, &col) in active.iter().enumerate() {
                    let mut v = if col / 3 == i { j.b[k][col % 3] } else { 0.0 };
                    for c in 0..3 {
                        if j.a[k][c] != 0.0 {
                            v -= j.a[k][c] * w[(3 * i + c, col)];
                        }
                    }
                    jnn[(ra, ca)] = v;
                }
            }
            let zn = jnn.partial_piv_lu().solve(&rhs);
            for (ra, &row) in active.iter().enumerate() {
                z[row] = zn[(ra, 0)];
            }
        }
        if z.iter().any(|v| !v.is_finite()) {
            return Err(fail(&report, "the Jacobian of eq. (12) is singular (search direction not finite)".into(), &evals));
        }

        // Armijo line search, step (2).
        let wz = {
            let zm = MatRef::from_column_major_slice(&z, n, 1);
            w * zm
        };
        let theta0 = 0.5 * hnorm * hnorm;
        let mut alpha = 1.0;
        let mut m = 0;
        let mut p_trial = vec![0.0; n];
        let mut u_trial = vec![0.0; n];
        loop {
            for r in 0..n {
                p_trial[r] = p[r] + alpha * z[r];
                u_trial[r] = u[r] - alpha * wz[(r, 0)];
            }
            evaluate_all(laws, inc, &p_trial, &u_trial, &mut trial);
            let th = 0.5 * norm(&trial).powi(2);
            if opts.full_steps || th <= (1.0 - 2.0 * opts.gamma * alpha) * theta0 || m >= opts.max_line_search {
                break;
            }
            m += 1;
            alpha *= opts.beta;
        }
        report.line_search_reductions += m;
        p.copy_from_slice(&p_trial);
        std::mem::swap(&mut u, &mut u_trial);
        std::mem::swap(&mut evals, &mut trial);
    }
}

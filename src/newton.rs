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
    /// Per node the last converged tangential force (the penalty form's trial base).
    pub trial_t: &'a [[f64; 2]],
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
        out.nodes.push(law.evaluate(q, u[3 * i], inc.slip(u, i), inc.gap[i], inc.trial_t[i]));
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

/// `-W z_P + G z_α`: the change of `u_c` along a direction `z = (z_P, z_α)`. Only the
/// columns of W with `z_P != 0` are read (open nodes without force have none): W is
/// dense and large patches are bound by reading it.
fn direction_displacement(bulk: Bulk, z: &[f64]) -> Vec<f64> {
    let n = bulk.w.nrows();
    let mut out = vec![0.0; n];
    for (c, &zc) in z[..n].iter().enumerate() {
        if zc != 0.0 {
            for (o, wc) in out.iter_mut().zip(bulk.w.col_as_slice(c)) {
                *o -= wc * zc;
            }
        }
    }
    for (mode, &za) in z[n..].iter().enumerate() {
        for (o, gc) in out.iter_mut().zip(bulk.g.col_as_slice(mode)) {
            *o += gc * za;
        }
    }
    out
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

/// Above this many rows the search direction comes from GMRES instead of a dense LU
/// (O(k^2) per iteration against O(k^3)): large half-space patches.
const ITERATIVE_ROWS: usize = 1500;

/// Solves `J_NN z = rhs`: LU, or for large systems without rigid-mode rows restarted
/// GMRES with a node-block Jacobi preconditioner (falling back to LU if it stalls).
fn solve_dense(j: &Mat<f64>, rhs: &Mat<f64>, active: &[usize], m: usize) -> Mat<f64> {
    let k = j.nrows();
    if k > ITERATIVE_ROWS && m == 0 {
        if let Some(z) = gmres(j, rhs, active) {
            return z;
        }
    }
    j.partial_piv_lu().solve(rhs)
}

/// Right-preconditioned GMRES(60) to a relative residual of 1e-12 (at most 600
/// iterations); the preconditioner inverts J's diagonal blocks of each node's rows.
fn gmres(j: &Mat<f64>, rhs: &Mat<f64>, active: &[usize]) -> Option<Mat<f64>> {
    let k = j.nrows();
    // Node blocks: consecutive active rows of the same node.
    let mut blocks: Vec<(usize, usize)> = vec![];
    for (r, &row) in active.iter().enumerate() {
        match blocks.last_mut() {
            Some((start, len)) if active[*start] / 3 == row / 3 => *len += 1,
            _ => blocks.push((r, 1)),
        }
    }
    let inverses: Vec<Mat<f64>> = blocks
        .iter()
        .map(|&(s, l)| {
            let b = Mat::from_fn(l, l, |a, c| j[(s + a, s + c)]);
            b.partial_piv_lu().solve(Mat::<f64>::identity(l, l))
        })
        .collect();
    if inverses.iter().any(|m| (0..m.nrows()).any(|a| (0..m.ncols()).any(|c| !m[(a, c)].is_finite()))) {
        return None;
    }
    let precondition = |v: &Mat<f64>| -> Mat<f64> {
        let mut out = Mat::<f64>::zeros(k, 1);
        for (&(s, l), inv) in blocks.iter().zip(&inverses) {
            for a in 0..l {
                out[(s + a, 0)] = (0..l).map(|c| inv[(a, c)] * v[(s + c, 0)]).sum();
            }
        }
        out
    };
    let norm = |v: &Mat<f64>| (0..v.nrows()).map(|i| v[(i, 0)] * v[(i, 0)]).sum::<f64>().sqrt();
    let b_norm = norm(rhs);
    if b_norm == 0.0 {
        return Some(Mat::zeros(k, 1));
    }
    let restart = 60;
    let mut x = Mat::<f64>::zeros(k, 1);
    for _cycle in 0..10 {
        let r = rhs - j * &x;
        let beta = norm(&r);
        if beta <= 1e-12 * b_norm {
            return Some(x);
        }
        let mut v: Vec<Mat<f64>> = vec![&r * faer::Scale(1.0 / beta)];
        let mut h = Mat::<f64>::zeros(restart + 1, restart);
        let (mut cs, mut sn) = (vec![0.0; restart], vec![0.0; restart]);
        let mut g = vec![0.0; restart + 1];
        g[0] = beta;
        let mut used = 0;
        for it in 0..restart {
            let mut w = j * precondition(&v[it]);
            for (a, va) in v.iter().enumerate() {
                let dot: f64 = (0..k).map(|i| w[(i, 0)] * va[(i, 0)]).sum();
                h[(a, it)] = dot;
                for i in 0..k {
                    w[(i, 0)] -= dot * va[(i, 0)];
                }
            }
            let wn = norm(&w);
            h[(it + 1, it)] = wn;
            for a in 0..it {
                let t = cs[a] * h[(a, it)] + sn[a] * h[(a + 1, it)];
                h[(a + 1, it)] = -sn[a] * h[(a, it)] + cs[a] * h[(a + 1, it)];
                h[(a, it)] = t;
            }
            let d = h[(it, it)].hypot(h[(it + 1, it)]);
            if d == 0.0 {
                return None;
            }
            cs[it] = h[(it, it)] / d;
            sn[it] = h[(it + 1, it)] / d;
            h[(it, it)] = d;
            h[(it + 1, it)] = 0.0;
            g[it + 1] = -sn[it] * g[it];
            g[it] *= cs[it];
            used = it + 1;
            if g[it + 1].abs() <= 1e-12 * b_norm || wn == 0.0 {
                break;
            }
            v.push(&w * faer::Scale(1.0 / wn));
        }
        // Back substitution for the Krylov coefficients, then x += M^-1 V y.
        let mut y = vec![0.0; used];
        for a in (0..used).rev() {
            y[a] = (g[a] - (a + 1..used).map(|c| h[(a, c)] * y[c]).sum::<f64>()) / h[(a, a)];
        }
        let mut update = Mat::<f64>::zeros(k, 1);
        for (a, ya) in y.iter().enumerate() {
            for i in 0..k {
                update[(i, 0)] += ya * v[a][(i, 0)];
            }
        }
        x += precondition(&update);
    }
    let r = rhs - j * &x;
    (norm(&r) <= 1e-10 * b_norm).then_some(x)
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

/// The force scale of the relative termination test besides `|P|` (see `Tolerance`):
/// the start's `|P^0|`, capped by the increment's data scale, and the rigid-mode loads.
fn start_scale(bulk: Bulk, laws: &[NodeLaw], inc: &Increment, p0: &[f64]) -> f64 {
    let data_scale = (0..laws.len()).map(|i| ((inc.u_ext[3 * i] - inc.gap[i]).max(0.0) / bulk.w[(3 * i, 3 * i)]).powi(2)).sum::<f64>().sqrt();
    let p0 = p0.iter().map(|v| v * v).sum::<f64>().sqrt();
    p0.min(data_scale).max(inc.balance.iter().map(|v| v * v).sum::<f64>().sqrt())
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
    zero_constrained(laws, x);
    if m > 0 && (0..laws.len()).all(|i| x[3 * i] <= 0.0) {
        bonded_start(bulk, inc, x);
    }
    let p_norm = |x: &[f64]| x[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
    let p0_norm = start_scale(bulk, laws, inc, &x[..n]);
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
                    if col / 3 == i {
                        jnn[(ra, ca)] = j.b[kk][col % 3];
                    }
                }
                for mode in 0..m {
                    jnn[(ra, na + mode)] = (0..3).map(|c| j.a[kk][c] * bulk.g[(3 * i + c, mode)]).sum();
                }
            }
            // -A W on the active columns, column by column (W and J_NN are column-major).
            let rows_a: Vec<[f64; 3]> = active.iter().map(|&row| jac[row / 3].a[row % 3]).collect();
            for (ca, &col) in active.iter().enumerate() {
                let wcol = bulk.w.col_as_slice(col);
                let jcol = jnn.col_as_slice_mut(ca);
                for (ra, &row) in active.iter().enumerate() {
                    let (a, base) = (&rows_a[ra], 3 * (row / 3));
                    jcol[ra] -= a[0] * wcol[base] + a[1] * wcol[base + 1] + a[2] * wcol[base + 2];
                }
            }
            for mode in 0..m {
                let gt_zt: f64 = (0..n).map(|r| bulk.g[(r, mode)] * z[r]).sum();
                rhs[(na + mode, 0)] = -evals.balance[mode] - gt_zt;
                for (ca, &col) in active.iter().enumerate() {
                    jnn[(na + mode, ca)] = bulk.g[(col, mode)];
                }
            }
            let zn = solve_dense(&jnn, &rhs, &active, m);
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

/// The predecessor formulation (Strömberg 1997, Sect. 3 of the paper): equilibrium with
/// the projections `Φ = H + P` in place of `P`, condensed: `R_u = r (u_c - u_ext + W Φ)`
/// (scaled to forces by each node's `r`) and `R_P = -P + Φ = H`, both unknowns in one
/// Newton system `[[r (I + W A), r W (B + I)], [A, B]]` of size 6 n_c, solved densely,
/// with the same Armijo search on `½ |R|²`. Bodies with rigid modes are not supported.
pub fn solve_projected(bulk: Bulk, laws: &[NodeLaw], inc: &Increment, x: &mut [f64], opts: &NewtonOptions) -> Result<Converged, NewtonFailure> {
    let n = 3 * laws.len();
    let mut report = NewtonReport::default();
    let none = |reason: &str| NewtonFailure { report: NewtonReport::default(), reason: reason.into(), worst_nodes: vec![] };
    if !inc.balance.is_empty() {
        return Err(none("the projected-equilibrium formulation does not handle bodies held only by the contact (rigid modes)"));
    }
    zero_constrained(laws, x);
    // Unknowns y = (u_c, P); the start u_c is the condensed response to P.
    let mut y: Vec<f64> = contact_displacement(bulk, inc.u_ext, x).into_iter().chain(x[..n].iter().copied()).collect();
    let r: Vec<f64> = (0..n).map(|row| laws[row / 3].r).collect();
    let residual = |y: &[f64], evals: &mut Evaluations| -> Vec<f64> {
        evaluate_all(laws, bulk, inc, &y[n..], &y[..n], evals);
        let phi: Vec<f64> = (0..n).map(|row| evals.nodes[row / 3].h[row % 3] + y[n + row]).collect();
        let wphi = bulk.w * MatRef::from_column_major_slice(&phi, n, 1);
        (0..n).map(|row| r[row] * (y[row] - inc.u_ext[row] + wphi[(row, 0)])).chain((0..n).map(|row| evals.nodes[row / 3].h[row % 3])).collect()
    };
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut evals = Evaluations::default();
    let mut res = residual(&y, &mut evals);
    let p0 = start_scale(bulk, laws, inc, &y[n..]);
    loop {
        let hnorm = norm(&res);
        report.residual = hnorm;
        if !hnorm.is_finite() {
            return Err(NewtonFailure { report, reason: format!("residual became {hnorm}"), worst_nodes: vec![] });
        }
        let converged = match opts.tolerance {
            Tolerance::Relative(tol) => hnorm == 0.0 || hnorm <= tol * norm(&y[n..]).max(p0),
            Tolerance::PaperTheta(eps) => 0.5 * hnorm * hnorm <= eps,
        };
        if converged {
            x[..n].copy_from_slice(&y[n..]);
            return Ok(Converged { report, u: y[..n].to_vec(), status: evals.nodes.iter().map(|e| e.status).collect() });
        }
        if report.iterations >= opts.max_iterations {
            return Err(NewtonFailure { report, reason: "iteration limit reached before the tolerance".into(), worst_nodes: vec![] });
        }
        report.iterations += 1;
        let mut j = Mat::<f64>::zeros(2 * n, 2 * n);
        for i in 0..laws.len() {
            let q = [y[n + 3 * i], y[n + 3 * i + 1], y[n + 3 * i + 2]];
            let jac = laws[i].jacobian(q, inc.slip(&y[..n], i), &evals.nodes[i]);
            for a in 0..3 {
                for c in 0..3 {
                    // dR_P/du = A, dR_P/dP = B; dΦ/du = A, dΦ/dP = B + I.
                    j[(n + 3 * i + a, 3 * i + c)] = jac.a[a][c];
                    j[(n + 3 * i + a, n + 3 * i + c)] = jac.b[a][c];
                }
            }
            for row in 0..n {
                for a in 0..3 {
                    let wa = bulk.w[(row, 3 * i + a)];
                    if wa == 0.0 {
                        continue;
                    }
                    for c in 0..3 {
                        j[(row, 3 * i + c)] += r[row] * wa * jac.a[a][c];
                        j[(row, n + 3 * i + c)] += r[row] * wa * (jac.b[a][c] + (a == c) as u8 as f64);
                    }
                }
            }
            report.max_active_rows = 2 * n;
        }
        for row in 0..n {
            j[(row, row)] += r[row];
        }
        let rhs = Mat::from_fn(2 * n, 1, |k, _| -res[k]);
        let z = j.partial_piv_lu().solve(&rhs);
        if (0..2 * n).any(|k| !z[(k, 0)].is_finite()) {
            return Err(NewtonFailure { report, reason: "the Jacobian is singular (search direction not finite)".into(), worst_nodes: vec![] });
        }
        let theta0 = 0.5 * hnorm * hnorm;
        let (mut alpha, mut ls) = (1.0, 0);
        let mut trial = Evaluations::default();
        let (y_next, res_next) = loop {
            let yt: Vec<f64> = (0..2 * n).map(|k| y[k] + alpha * z[(k, 0)]).collect();
            let rt = residual(&yt, &mut trial);
            let th = 0.5 * norm(&rt).powi(2);
            if opts.full_steps || th <= (1.0 - 2.0 * opts.gamma * alpha) * theta0 || ls >= opts.max_line_search {
                break (yt, rt);
            }
            ls += 1;
            alpha *= opts.beta;
        };
        report.line_search_reductions += ls;
        y = y_next;
        res = res_next;
        std::mem::swap(&mut evals, &mut trial);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// GMRES with the node-block preconditioner solves a W-like system (J = B - A W
    /// with W a smooth dense kernel) to the LU solution.
    #[test]
    fn gmres_matches_lu() {
        let k = 300;
        let j = Mat::<f64>::from_fn(k, k, |r, c| {
            let (x, y) = (r as f64 * 0.01, c as f64 * 0.01);
            let w = 1.0 / (0.005 + (x - y).abs());
            if r == c { 2.0 + w } else { -0.3 * w }
        });
        let rhs = Mat::<f64>::from_fn(k, 1, |r, _| (r as f64 * 0.37).sin());
        let active: Vec<usize> = (0..k).collect();
        let z = gmres(&j, &rhs, &active).expect("GMRES converges");
        let lu = j.partial_piv_lu().solve(&rhs);
        let err = (0..k).map(|r| (z[(r, 0)] - lu[(r, 0)]).abs()).fold(0.0, f64::max);
        let scale = (0..k).map(|r| lu[(r, 0)].abs()).fold(0.0, f64::max);
        assert!(err <= 1e-9 * scale, "{err} vs {scale}");
    }
}

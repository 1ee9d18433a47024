//! The search direction of eq. (13), `J z = -H` with `J = B - A W`, on the condensed
//! unknowns: rows of open nodes are `-dP` (their update is `z = H`), the remaining
//! "active" rows, the rigid-mode balance rows and the `α` columns form a system that
//! is assembled densely when W is dense, and solved matrix-free by GMRES (products
//! `J v = B v - A (W v)` with the FFT operator, never forming J) when W is an operator.
use super::gmres::{gmres, GmresParams};
use super::{direction_displacement, product, Compliance, Evaluations, Increment};
use crate::laws::{Jacobian, NodeLaw};
use faer::prelude::*;
use faer::Mat;

/// Above this many rows the direction comes from GMRES instead of a dense LU
/// (O(k^2) per iteration against O(k^3)): large half-space patches.
const ITERATIVE_ROWS: usize = 1500;

/// Buffers of the direction, kept across the iterations of an increment.
pub struct Workspace {
    pub z: Vec<f64>,
    /// Relative residual the Krylov solve must reach (inexact Newton's forcing term).
    pub forcing: f64,
    /// Krylov iterations of the last direction.
    pub krylov_iterations: usize,
    /// `du = -W z_P + G z_α` of the direction when its solve gave it (`reduced`).
    pub du: Option<Vec<f64>>,
    jac: Vec<Jacobian>,
    active: Vec<usize>,
    jnn: Mat<f64>,
    rhs: Mat<f64>,
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace { z: vec![], forcing: 1e-12, krylov_iterations: 0, du: None, jac: vec![], active: vec![], jnn: Mat::zeros(0, 0), rhs: Mat::zeros(0, 0) }
    }
}

impl Workspace {
    /// Computes `z` (in `self.z`, length `3 n_c + n_rigid`); returns the number of active rows.
    pub fn direction(&mut self, c: Compliance, laws: &[NodeLaw], inc: &Increment, x: &[f64], u: &[f64], evals: &Evaluations) -> usize {
        let n = 3 * laws.len();
        let m = inc.balance.len();
        self.z.clear();
        self.z.resize(n + m, 0.0);
        self.du = None;
        self.jac.clear();
        self.active.clear();
        for (i, law) in laws.iter().enumerate() {
            let q = [x[3 * i], x[3 * i + 1], x[3 * i + 2]];
            let j = law.jacobian(q, inc.slip(u, i), &evals.nodes[i]);
            for k in 0..3 {
                if !law.free[k] {
                    continue;
                }
                if j.is_trivial_row(k) {
                    self.z[3 * i + k] = evals.nodes[i].h[k];
                } else {
                    self.active.push(3 * i + k);
                }
            }
            self.jac.push(j);
        }
        let na = self.active.len();
        self.krylov_iterations = 0;
        if na + m > 0 && c.w.dense().is_none() {
            self.matrix_free(c, evals);
        } else if let Some(v) = c.w_inverse.filter(|_| na + m > 0 && self.reduces(laws)) {
            self.reduced(c, v, laws, evals, m);
        } else if na + m > 0 {
            self.assemble(c, evals, m);
            let zn = solve(&mut self.jnn, &self.rhs, &self.active, m);
            for (ra, &row) in self.active.iter().enumerate() {
                self.z[row] = zn[(ra, 0)];
            }
            for mode in 0..m {
                self.z[n + mode] = zn[(na + mode, 0)];
            }
        }
        na
    }

    /// Whether the reduced system is smaller than `J_NN`: fewer trivial rows than
    /// compliance rows (`Jacobian::is_compliance_row`).
    fn reduces(&self, laws: &[NodeLaw]) -> bool {
        let (mut trivial, mut compliance) = (0, 0);
        for (law, j) in laws.iter().zip(&self.jac) {
            for k in (0..3).filter(|&k| law.free[k]) {
                trivial += j.is_trivial_row(k) as usize;
                compliance += j.is_compliance_row(k) as usize;
            }
        }
        trivial < compliance
    }

    /// `J z = -H` in the unknowns `y = W z_P - G z_α = -du` and `z_α`, with `z_P = V (y
    /// + G z_α)` (`V = W^-1` on the free rows): a compliance row reads `-a_kk y_k =
    /// -h_k` and gives its `y_k` at once, so the dense system keeps the trivial rows
    /// (`z_k = h_k`), the other active rows (slip, wear) and the balance rows, instead
    /// of every active row. The same direction as `assemble` up to round-off; cheaper
    /// when most nodes stick, as on the paper's block.
    fn reduced(&mut self, c: Compliance, v: &Mat<f64>, laws: &[NodeLaw], evals: &Evaluations, m: usize) {
        let jac = &self.jac;
        let n = 3 * jac.len();
        let h = |r: usize| evals.nodes[r / 3].h[r % 3];
        // Known y on the compliance rows; the unknown rows in order, with their place.
        let mut y = vec![0.0; n];
        let mut unknown = vec![];
        let mut place = vec![usize::MAX; n];
        for (i, law) in laws.iter().enumerate() {
            for k in (0..3).filter(|&k| law.free[k]) {
                let r = 3 * i + k;
                if jac[i].is_compliance_row(k) {
                    y[r] = h(r) / jac[i].a[k][k];
                } else {
                    place[r] = unknown.len();
                    unknown.push(r);
                }
            }
        }
        let ku = unknown.len();
        let gamma = product(v.as_ref(), c.g.as_ref());
        let lambda = product(c.g.transpose(), gamma.as_ref());
        let vy = product(v.as_ref(), MatRef::from_column_major_slice(&y, n, 1));
        let k = ku + m;
        self.jnn.resize_with(k, k, |_, _| 0.0);
        self.jnn.fill(0.0);
        self.rhs.resize_with(k, 1, |_, _| 0.0);
        // Row ra: z_r = (V y)_r + (Γ z_α)_r (Γ = V G) for a trivial row, B z - A y for
        // the others: weights of the node's three z components.
        let weights: Vec<[f64; 3]> = unknown
            .iter()
            .map(|&r| {
                let j = &jac[r / 3];
                if j.is_trivial_row(r % 3) { std::array::from_fn(|c| (c == r % 3) as u8 as f64) } else { j.b[r % 3] }
            })
            .collect();
        // The V part column by column (V symmetric: column u holds row u).
        for (ca, &u) in unknown.iter().enumerate() {
            let vcol = v.col_as_slice(u);
            let mcol = self.jnn.col_as_slice_mut(ca);
            for (ra, (&r, wr)) in unknown.iter().zip(&weights).enumerate() {
                let base = 3 * (r / 3);
                mcol[ra] = wr[0] * vcol[base] + wr[1] * vcol[base + 1] + wr[2] * vcol[base + 2];
            }
        }
        for (ra, (&r, wr)) in unknown.iter().zip(&weights).enumerate() {
            let (i, kk) = (r / 3, r % 3);
            let j = &jac[i];
            let trivial = j.is_trivial_row(kk);
            let mut rhs = if trivial { h(r) } else { -h(r) };
            for (c3, &bc) in wr.iter().enumerate().filter(|(_, b)| **b != 0.0) {
                for mode in 0..m {
                    self.jnn[(ra, ku + mode)] += bc * gamma[(3 * i + c3, mode)];
                }
                rhs -= bc * vy[(3 * i + c3, 0)];
            }
            if !trivial {
                // - A y: the row's own node's components.
                for (c3, &ac) in j.a[kk].iter().enumerate().filter(|(_, a)| **a != 0.0) {
                    match place[3 * i + c3] {
                        usize::MAX => rhs += ac * y[3 * i + c3],
                        ca => self.jnn[(ra, ca)] -= ac,
                    }
                }
            }
            self.rhs[(ra, 0)] = rhs;
        }
        // Balance rows: G^T z_P = Γ^T y + Λ z_α = -h_b.
        for mode in 0..m {
            for (ca, &u) in unknown.iter().enumerate() {
                self.jnn[(ku + mode, ca)] = gamma[(u, mode)];
            }
            for l in 0..m {
                self.jnn[(ku + mode, ku + l)] = lambda[(mode, l)];
            }
            self.rhs[(ku + mode, 0)] = -evals.balance[mode] - (0..n).map(|r| gamma[(r, mode)] * y[r]).sum::<f64>();
        }
        let sol = super::lu_solve(self.jnn.as_mut(), self.rhs.as_ref());
        for (ca, &u) in unknown.iter().enumerate() {
            y[u] = sol[(ca, 0)];
        }
        self.du = Some(y.iter().map(|v| -v).collect());
        for mode in 0..m {
            self.z[n + mode] = sol[(ku + mode, 0)];
            y.iter_mut().zip(c.g.col_as_slice(mode)).for_each(|(yr, g)| *yr += g * sol[(ku + mode, 0)]);
        }
        let z = product(v.as_ref(), MatRef::from_column_major_slice(&y, n, 1));
        for (i, law) in laws.iter().enumerate() {
            for k in (0..3).filter(|&k| law.free[k]) {
                let r = 3 * i + k;
                self.z[r] = if jac[i].is_trivial_row(k) { h(r) } else { z[(r, 0)] };
            }
        }
    }

    /// `J_NN z_N = -H_N - J_NT z_T` with the trivial part `z_T` already in `z`.
    fn assemble(&mut self, c: Compliance, evals: &Evaluations, m: usize) {
        let (active, jac, z) = (&self.active, &self.jac, &self.z);
        let na = active.len();
        let n = jac.len() * 3;
        let k = na + m;
        let du_t = direction_displacement(c, z);
        let w = c.w.dense().expect("the dense assembly needs a dense W");
        self.jnn.resize_with(k, k, |_, _| 0.0);
        self.jnn.fill(0.0);
        self.rhs.resize_with(k, 1, |_, _| 0.0);
        for (ra, &row) in active.iter().enumerate() {
            let (i, kk) = (row / 3, row % 3);
            let j = &jac[i];
            let mut r = -evals.nodes[i].h[kk];
            for col in 0..3 {
                r -= j.b[kk][col] * z[3 * i + col] + j.a[kk][col] * du_t[3 * i + col];
            }
            self.rhs[(ra, 0)] = r;
            for (ca, &col) in active.iter().enumerate() {
                if col / 3 == i {
                    self.jnn[(ra, ca)] = j.b[kk][col % 3];
                }
            }
            for mode in 0..m {
                self.jnn[(ra, na + mode)] = (0..3).map(|col| j.a[kk][col] * c.g[(3 * i + col, mode)]).sum();
            }
        }
        // -A W on the active columns, column by column (W and J_NN are column-major).
        let rows_a: Vec<[f64; 3]> = active.iter().map(|&row| jac[row / 3].a[row % 3]).collect();
        for (ca, &col) in active.iter().enumerate() {
            let wcol = w.col_as_slice(col);
            let jcol = self.jnn.col_as_slice_mut(ca);
            for (ra, &row) in active.iter().enumerate() {
                let (a, base) = (&rows_a[ra], 3 * (row / 3));
                jcol[ra] -= a[0] * wcol[base] + a[1] * wcol[base + 1] + a[2] * wcol[base + 2];
            }
        }
        for mode in 0..m {
            let gt_zt: f64 = (0..n).map(|r| c.g[(r, mode)] * z[r]).sum();
            self.rhs[(na + mode, 0)] = -evals.balance[mode] - gt_zt;
            for (ca, &col) in active.iter().enumerate() {
                self.jnn[(na + mode, ca)] = c.g[(col, mode)];
            }
        }
    }
}

impl Workspace {
    /// `J_NN z_N = -H_N - J_NT z_T` by GMRES on products with `J = B - A W` (the operator
    /// form is the half-space's), preconditioned by the inverses of J's node diagonal
    /// blocks `B_i - A_i W_ii` (and W's approximate inverse on frictionless contact
    /// rows), to the relative residual `forcing`. Balance rows (a force-driven
    /// foundation direction: `G^T z_P = -h_b`, columns `A G` in the contact rows) border
    /// the system; the preconditioner is then the block LU of `[[M, A G], [G^T, 0]]`
    /// with M the node-block one, whose Schur complement `-G^T M^-1 A G` is m x m.
    fn matrix_free(&mut self, c: Compliance, evals: &Evaluations) {
        let (active, jac) = (&self.active, &self.jac);
        let n = 3 * jac.len();
        let na = active.len();
        let m = evals.balance.len();
        let du_t = direction_displacement(c, &self.z);
        let mut rhs: Vec<f64> = active
            .iter()
            .map(|&row| {
                let (i, kk) = (row / 3, row % 3);
                let j = &jac[i];
                -evals.nodes[i].h[kk] - (0..3).map(|col| j.b[kk][col] * self.z[3 * i + col] + j.a[kk][col] * du_t[3 * i + col]).sum::<f64>()
            })
            .collect();
        for mode in 0..m {
            let gt_zt: f64 = (0..n).map(|r| c.g[(r, mode)] * self.z[r]).sum();
            rhs.push(-evals.balance[mode] - gt_zt);
        }
        // Node blocks of the active rows and the inverses of J's diagonal blocks on them.
        let mut blocks: Vec<(usize, usize)> = vec![];
        for (r, &row) in active.iter().enumerate() {
            match blocks.last_mut() {
                Some((start, len)) if active[*start] / 3 == row / 3 => *len += 1,
                _ => blocks.push((r, 1)),
            }
        }
        // Inverses of J's diagonal blocks on the active components (at most 3 x 3).
        let inverses: Vec<[[f64; 3]; 3]> = blocks
            .iter()
            .map(|&(s, l)| {
                let i = active[s] / 3;
                let (j, wii) = (&jac[i], c.w.block(i));
                let mut m = nalgebra::Matrix3::<f64>::identity();
                for a in 0..l {
                    for b in 0..l {
                        let (ra, cb) = (active[s + a] % 3, active[s + b] % 3);
                        m[(a, b)] = j.b[ra][cb] - (0..3).map(|k| j.a[ra][k] * wii[k][cb]).sum::<f64>();
                    }
                }
                let inv = m.try_inverse().unwrap_or_else(|| nalgebra::Matrix3::from_element(f64::NAN));
                std::array::from_fn(|a| std::array::from_fn(|b| inv[(a, b)]))
            })
            .collect();
        let jacobi = |v: &[f64], out: &mut [f64]| {
            for (&(s, l), inv) in blocks.iter().zip(&inverses) {
                for a in 0..l {
                    out[s + a] = (0..l).map(|b| inv[a][b] * v[s + b]).sum();
                }
            }
        };
        // Without friction every active row is a contact row, J ~ -r W on the contact
        // set: the approximate inverse of W preconditions it (measured: 3.6 times fewer
        // Krylov iterations than block Jacobi on 64^2 and 128^2 grids). With friction the
        // stick and slip rows mix local and nonlocal terms, and block Jacobi alone was
        // faster in time (the spectral step costs a product and saved too few iterations).
        let w_rows: Vec<bool> = active
            .iter()
            .map(|&row| {
                let (i, kk) = (row / 3, row % 3);
                (jac[i].a[kk][kk] * c.w.block(i)[kk][kk]).abs() > jac[i].b[kk][kk].abs()
            })
            .collect();
        let spectral = active.iter().all(|&row| row % 3 == 0);
        let pbuf = std::cell::RefCell::new((vec![0.0; n], vec![0.0; n]));
        // M^-1 on the active rows.
        let contact_rows = |v: &[f64], out: &mut [f64]| {
            jacobi(v, out);
            if !spectral {
                return;
            }
            let (y, q) = &mut *pbuf.borrow_mut();
            y.iter_mut().for_each(|x| *x = 0.0);
            for (r, &row) in active.iter().enumerate() {
                if w_rows[r] {
                    y[row] = v[r] / jac[row / 3].a[row % 3][row % 3];
                }
            }
            c.w.approximate_inverse(y, q);
            for (r, &row) in active.iter().enumerate() {
                if w_rows[r] {
                    out[r] = -q[row];
                }
            }
        };
        // The border: the columns A G on the active rows, the rows G^T.
        let ag: Vec<Vec<f64>> = (0..m)
            .map(|mode| active.iter().map(|&row| (0..3).map(|col| jac[row / 3].a[row % 3][col] * c.g[(3 * (row / 3) + col, mode)]).sum()).collect())
            .collect();
        let gt: Vec<Vec<f64>> = (0..m).map(|mode| active.iter().map(|&row| c.g[(row, mode)]).collect()).collect();
        let border = super::gmres::Bordered::new(ag, gt, &contact_rows);
        let precondition = |v: &[f64], out: &mut [f64]| border.apply(v, out, &contact_rows);
        let buffers = std::cell::RefCell::new((vec![0.0; n], vec![0.0; n]));
        let apply = |v: &[f64], out: &mut [f64]| {
            let (zf, wz) = &mut *buffers.borrow_mut();
            zf.iter_mut().for_each(|x| *x = 0.0);
            wz.iter_mut().for_each(|x| *x = 0.0);
            for (r, &row) in active.iter().enumerate() {
                zf[row] = v[r];
            }
            c.w.apply(zf, -1.0, wz);
            for mode in 0..m {
                for (o, gc) in wz.iter_mut().zip(c.g.col_as_slice(mode)) {
                    *o += gc * v[na + mode];
                }
            }
            for (r, &row) in active.iter().enumerate() {
                let (i, kk) = (row / 3, row % 3);
                let j = &jac[i];
                out[r] = (0..3).map(|col| j.b[kk][col] * zf[3 * i + col] + j.a[kk][col] * wz[3 * i + col]).sum();
            }
            for mode in 0..m {
                out[na + mode] = (0..na).map(|r| c.g[(active[r], mode)] * v[r]).sum();
            }
        };
        let params = GmresParams { restart: 80, max_cycles: 20, tolerance: self.forcing };
        let res = gmres(apply, precondition, &rhs, params);
        self.krylov_iterations = res.iterations;
        // An inexact direction with a relative residual below one is still a descent
        // direction of θ; beyond that Newton cannot use it.
        let usable = res.converged || res.relative_residual < 0.5;
        for (r, &row) in active.iter().enumerate() {
            self.z[row] = if usable { res.x[r] } else { f64::NAN };
        }
        for mode in 0..m {
            self.z[n + mode] = if usable { res.x[na + mode] } else { f64::NAN };
        }
        debug_assert!(na + m == rhs.len());
    }
}

/// Solves `J_NN z = rhs`: LU, or for large systems without rigid-mode rows GMRES with a
/// node-block Jacobi preconditioner (falling back to LU if it does not converge).
fn solve(j: &mut Mat<f64>, rhs: &Mat<f64>, active: &[usize], m: usize) -> Mat<f64> {
    let k = j.nrows();
    if k > ITERATIVE_ROWS && m == 0 {
        if let Some(z) = block_jacobi_gmres(j, rhs, active) {
            return Mat::from_fn(k, 1, |r, _| z[r]);
        }
    }
    super::lu_solve(j.as_mut(), rhs.as_ref())
}

/// GMRES(60) to 1e-12 with the inverse of J's diagonal block of each node's rows as
/// preconditioner; None when a block is singular or GMRES does not converge.
fn block_jacobi_gmres(j: &Mat<f64>, rhs: &Mat<f64>, active: &[usize]) -> Option<Vec<f64>> {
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
        .map(|&(s, l)| super::lu_solve(Mat::from_fn(l, l, |a, c| j[(s + a, s + c)]).as_mut(), Mat::<f64>::identity(l, l).as_ref()))
        .collect();
    if inverses.iter().any(|m| (0..m.nrows()).any(|a| (0..m.ncols()).any(|c| !m[(a, c)].is_finite()))) {
        return None;
    }
    let precondition = |v: &[f64], out: &mut [f64]| {
        for (&(s, l), inv) in blocks.iter().zip(&inverses) {
            for a in 0..l {
                out[s + a] = (0..l).map(|c| inv[(a, c)] * v[s + c]).sum();
            }
        }
    };
    let apply = |v: &[f64], out: &mut [f64]| {
        let y = product(j.as_ref(), MatRef::from_column_major_slice(v, k, 1));
        (0..k).for_each(|r| out[r] = y[(r, 0)]);
    };
    let b: Vec<f64> = (0..k).map(|r| rhs[(r, 0)]).collect();
    let res = gmres(apply, precondition, &b, GmresParams::default());
    res.converged.then_some(res.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bulk::Operator;
    use crate::laws::tests::Lcg;
    use crate::laws::Formulation;
    use crate::newton::{contact_displacement, evaluate_all};

    /// Property (300 seeded cases; a failure names its seed): the reduced direction
    /// (through `W^-1`) solves `J z = -H` with a backward error below 1e-10 per row
    /// (each row's residual over the size of its terms; LU is backward stable, so this
    /// is round-off) and equals the dense `J_NN` direction to 1e-10 of its norm, on
    /// random SPD compliances with symmetry components, 0 to 2 rigid modes, open,
    /// stick and slip nodes, with and without wear, both formulations. Measured: 1.2e-13
    /// and 2.1e-13 at worst; the reduced form ran in 130 of the cases (the others have
    /// more open than sticking rows, where it is not used).
    #[test]
    fn the_reduced_direction_equals_the_direct_one() {
        let (mut reduced_cases, mut worst_backward, mut worst_forward) = (0, 0.0f64, 0.0f64);
        for seed in 0..300u64 {
            let mut rng = Lcg(seed * 7919 + 1);
            let nc = 3 + (seed % 10) as usize;
            let n = 3 * nc;
            let m = (seed % 3) as usize;
            let free: Vec<bool> = (0..n).map(|r| !(r % 3 == 1 && (r / 3) % 4 == 0) && !(r % 3 == 2 && (r / 3) % 5 == 1)).collect();
            let b = Mat::<f64>::from_fn(n, n, |_, _| rng.next());
            let mut w = (&b * b.transpose()) * 1e-12;
            for r in 0..n {
                w[(r, r)] += 1e-12 * n as f64 * (1.0 + rng.next().abs());
                for col in 0..n {
                    if !free[r] || !free[col] {
                        w[(r, col)] = 0.0;
                    }
                }
            }
            // Rigid modes with displacements of W's order per unit amplitude, so that J is
            // well conditioned and the two directions can be compared entry by entry.
            let g = Mat::<f64>::from_fn(n, m, |r, _| 1e-11 * if free[r] && r % 3 == 0 { 1.0 + 0.3 * rng.next() } else if free[r] { 0.1 * rng.next() } else { 0.0 });
            let mu = [0.0, 0.3, 0.8][(seed % 3) as usize];
            let kappa = if seed % 2 == 0 { 0.0 } else { 1e-9 };
            let formulation = if seed % 7 == 3 { Formulation::Penalty } else { Formulation::AugmentedLagrangian };
            let laws: Vec<NodeLaw> = (0..nc)
                .map(|i| NodeLaw { r: 1e12 * (1.0 + rng.next().abs()), mu, kappa, wear_per_slip: 0.0, free: [free[3 * i], free[3 * i + 1], free[3 * i + 2]], formulation })
                .collect();
            // Normal approaches of 1e-5 m (most nodes in contact, some open), forces of 1e5 N.
            let u_ext: Vec<f64> = (0..n).map(|r| if r % 3 == 0 { 1e-5 * (0.5 + rng.next()) } else { 1e-6 * rng.next() }).collect();
            let gap: Vec<f64> = (0..nc).map(|_| 1e-6 * rng.next()).collect();
            let trial_t: Vec<[f64; 2]> = (0..nc).map(|_| [1e4 * rng.next(), 1e4 * rng.next()]).collect();
            let balance: Vec<f64> = (0..m).map(|_| 1e-6 * rng.next()).collect();
            let x: Vec<f64> = (0..n + m).map(|r| if r < n && r % 3 == 0 { 1e5 * (0.8 + rng.next()) } else { 2e4 * rng.next() }).collect();
            let direct = Compliance { w: Operator::Dense(&w), g: &g, w_inverse: None };
            let u = contact_displacement(direct, &u_ext, &x);
            // Two nodes in three nearly at their reference (stick likely), the others slipping.
            let slip_ref: Vec<[f64; 2]> = (0..nc)
                .map(|i| if i % 3 == 0 { [1e-6 * rng.next(), 1e-6 * rng.next()] } else { [u[3 * i + 1] + 1e-9 * rng.next(), u[3 * i + 2] + 1e-9 * rng.next()] })
                .collect();
            let inc = Increment { u_ext: &u_ext, balance: &balance, gap: &gap, slip_ref: &slip_ref, trial_t: &trial_t };
            let v = {
                use faer::linalg::solvers::DenseSolveCore;
                let idx: Vec<usize> = (0..n).filter(|&r| free[r]).collect();
                let inv = Mat::from_fn(idx.len(), idx.len(), |a, b| w[(idx[a], idx[b])]).llt(faer::Side::Lower).unwrap().inverse();
                let mut v = Mat::<f64>::zeros(n, n);
                for (a, &ra) in idx.iter().enumerate() {
                    for (bb, &rb) in idx.iter().enumerate() {
                        v[(ra, rb)] = inv[(a, bb)];
                    }
                }
                v
            };
            let with_inverse = Compliance { w_inverse: Some(&v), ..direct };
            let mut evals = Evaluations::default();
            evaluate_all(&laws, direct, &inc, &x, &u, &mut evals);
            let mut ws = Workspace::default();
            ws.direction(direct, &laws, &inc, &x, &u, &evals);
            let z1 = ws.z.clone();
            ws.direction(with_inverse, &laws, &inc, &x, &u, &evals);
            if ws.reduces(&laws) {
                reduced_cases += 1;
            }
            // Backward error: each row's residual of J z = -H over the size of its terms.
            let backward = |z: &[f64]| -> f64 {
                let (mut du, mut du_size) = (vec![0.0; n], vec![0.0; n]);
                for r in 0..n {
                    for col in 0..n {
                        du[r] -= w[(r, col)] * z[col];
                        du_size[r] += (w[(r, col)] * z[col]).abs();
                    }
                    for mode in 0..m {
                        du[r] += g[(r, mode)] * z[n + mode];
                        du_size[r] += (g[(r, mode)] * z[n + mode]).abs();
                    }
                }
                let mut worst = 0.0f64;
                for r in (0..n).filter(|&r| free[r]) {
                    let (i, k, j) = (r / 3, r % 3, &ws.jac[r / 3]);
                    let h = evals.nodes[i].h[k];
                    let res = (0..3).map(|c| j.b[k][c] * z[3 * i + c] + j.a[k][c] * du[3 * i + c]).sum::<f64>() + h;
                    let size = (0..3).map(|c| (j.b[k][c] * z[3 * i + c]).abs() + (j.a[k][c]).abs() * du_size[3 * i + c]).sum::<f64>() + h.abs();
                    worst = worst.max(res.abs() / size.max(f64::MIN_POSITIVE));
                }
                for mode in 0..m {
                    let res = (0..n).map(|r| g[(r, mode)] * z[r]).sum::<f64>() + evals.balance[mode];
                    let size = (0..n).map(|r| (g[(r, mode)] * z[r]).abs()).sum::<f64>() + evals.balance[mode].abs();
                    worst = worst.max(res.abs() / size.max(f64::MIN_POSITIVE));
                }
                worst
            };
            let (b1, b2) = (backward(&z1), backward(&ws.z));
            assert!(b1 <= 1e-10 && b2 <= 1e-10, "seed {seed}: backward errors direct {b1:e}, reduced {b2:e}");
            let scale = z1.iter().map(|v| v * v).sum::<f64>().sqrt();
            let diff = z1.iter().zip(&ws.z).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            assert!(diff <= 1e-10 * scale, "seed {seed}: |z_reduced - z_direct| = {diff:e}, |z| = {scale:e}");
            worst_backward = worst_backward.max(b2);
            worst_forward = worst_forward.max(diff / scale);
        }
        eprintln!("reduced direction: {reduced_cases} of 300 cases; worst backward error {worst_backward:e}, worst difference {worst_forward:e}");
        assert!(reduced_cases >= 100, "the reduced form ran in only {reduced_cases} of 300 cases");
    }
}

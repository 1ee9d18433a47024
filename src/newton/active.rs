//! The search direction of eq. (13), `J z = -H` with `J = B - A W`, on the condensed
//! unknowns: rows of open nodes are `-dP` (their update is `z = H`), the remaining
//! "active" rows, the rigid-mode balance rows and the `α` columns form a dense system.
use super::gmres::{gmres, GmresParams};
use super::{direction_displacement, Compliance, Evaluations, Increment};
use crate::laws::{Jacobian, NodeLaw};
use faer::prelude::*;
use faer::Mat;

/// Above this many rows the direction comes from GMRES instead of a dense LU
/// (O(k^2) per iteration against O(k^3)): large half-space patches.
const ITERATIVE_ROWS: usize = 1500;

/// Buffers of the direction, kept across the iterations of an increment.
pub struct Workspace {
    pub z: Vec<f64>,
    jac: Vec<Jacobian>,
    active: Vec<usize>,
    jnn: Mat<f64>,
    rhs: Mat<f64>,
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace { z: vec![], jac: vec![], active: vec![], jnn: Mat::zeros(0, 0), rhs: Mat::zeros(0, 0) }
    }
}

impl Workspace {
    /// Computes `z` (in `self.z`, length `3 n_c + n_rigid`); returns the number of active rows.
    pub fn direction(&mut self, c: Compliance, laws: &[NodeLaw], inc: &Increment, x: &[f64], u: &[f64], evals: &Evaluations) -> usize {
        let n = 3 * laws.len();
        let m = inc.balance.len();
        self.z.clear();
        self.z.resize(n + m, 0.0);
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
        if na + m > 0 {
            self.assemble(c, evals, m);
            let zn = solve(&self.jnn, &self.rhs, &self.active, m);
            for (ra, &row) in self.active.iter().enumerate() {
                self.z[row] = zn[(ra, 0)];
            }
            for mode in 0..m {
                self.z[n + mode] = zn[(na + mode, 0)];
            }
        }
        na
    }

    /// `J_NN z_N = -H_N - J_NT z_T` with the trivial part `z_T` already in `z`.
    fn assemble(&mut self, c: Compliance, evals: &Evaluations, m: usize) {
        let (active, jac, z) = (&self.active, &self.jac, &self.z);
        let na = active.len();
        let n = jac.len() * 3;
        let k = na + m;
        let du_t = direction_displacement(c, z);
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
            let wcol = c.w.col_as_slice(col);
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

/// Solves `J_NN z = rhs`: LU, or for large systems without rigid-mode rows GMRES with a
/// node-block Jacobi preconditioner (falling back to LU if it does not converge).
fn solve(j: &Mat<f64>, rhs: &Mat<f64>, active: &[usize], m: usize) -> Mat<f64> {
    let k = j.nrows();
    if k > ITERATIVE_ROWS && m == 0 {
        if let Some(z) = block_jacobi_gmres(j, rhs, active) {
            return Mat::from_fn(k, 1, |r, _| z[r]);
        }
    }
    j.partial_piv_lu().solve(rhs)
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
        .map(|&(s, l)| Mat::from_fn(l, l, |a, c| j[(s + a, s + c)]).partial_piv_lu().solve(Mat::<f64>::identity(l, l)))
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
        let y = j * MatRef::from_column_major_slice(v, k, 1);
        (0..k).for_each(|r| out[r] = y[(r, 0)]);
    };
    let b: Vec<f64> = (0..k).map(|r| rhs[(r, 0)]).collect();
    let res = gmres(apply, precondition, &b, GmresParams::default());
    res.converged.then_some(res.x)
}

//! The search direction of eq. (13), `J z = -H` with `J = B - A W`, on the condensed
//! unknowns: rows of open nodes are `-dP` (their update is `z = H`), the remaining
//! "active" rows, the rigid-mode balance rows and the `α` columns form a system that
//! is assembled densely when W is dense, and solved matrix-free by GMRES (products
//! `J v = B v - A (W v)` with the FFT operator, never forming J) when W is an operator.
//! A dense system's factors are kept (`Frozen`) for chord steps in a later increment.
use super::gmres::{gmres, GmresParams};
use super::{direction_displacement, product, Compliance, Evaluations, Increment, Lu};
use crate::checkpoint::{Reader, Writer};
use crate::error::{invalid, Result};
use crate::laws::{Jacobian, NodeLaw};
use faer::prelude::*;
use faer::Mat;

/// Above this many rows the direction comes from GMRES instead of a dense LU
/// (O(k^2) per iteration against O(k^3)): large half-space patches.
const ITERATIVE_ROWS: usize = 1500;

/// What a row of `J` is: which unknowns its system keeps (`Direction::reduced`,
/// `Direction::assemble`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Row {
    /// A component without an unknown (symmetry).
    Constrained,
    /// `-dP_k` alone (`Jacobian::is_trivial_row`).
    Trivial,
    /// `a_kk du_k` alone (`Jacobian::is_compliance_row`).
    Compliance,
    /// Any other (slip, wear).
    Other,
}

/// A factored dense Newton system `J` (eq. 13) at one iterate: its node blocks, the
/// rows' structure and the LU of the system `Direction::direction` solved with it.
/// `Direction::chord` solves `J z = -H` with it at another iterate (`newton::solve`'s
/// chord steps).
pub struct Frozen {
    jac: Vec<Jacobian>,
    rows: Vec<Row>,
    /// Whether `lu` factors the reduced system (`Direction::reduced`) or `J_NN`.
    reduced: bool,
    balance_rows: usize,
    lu: Lu,
}

impl Frozen {
    /// Memory held (bytes).
    pub fn bytes(&self) -> usize {
        let k = self.lu.factors.nrows();
        8 * k * k + std::mem::size_of::<Jacobian>() * self.jac.len() + 16 * k + 9 * self.rows.len()
    }

    /// Into a run checkpoint (`Run::checkpoint`), bit for bit.
    pub fn write(&self, w: &mut Writer) {
        w.usize(self.jac.len()).usize(self.balance_rows).usize(self.reduced as usize);
        for j in &self.jac {
            w.f64s(j.a.as_flattened()).f64s(j.b.as_flattened());
        }
        for &row in &self.rows {
            w.usize(row as usize);
        }
        let k = self.lu.factors.nrows();
        w.usize(k);
        for col in 0..k {
            w.f64s(self.lu.factors.col_as_slice(col));
        }
        for &p in self.lu.fwd.iter().chain(&self.lu.bwd) {
            w.usize(p);
        }
    }

    /// From a checkpoint, validated against a surface of `n_nodes` nodes with at most
    /// `max_balance` balance rows.
    pub fn read(r: &mut Reader, n_nodes: usize, max_balance: usize) -> Result<Frozen> {
        let nodes = r.count("a Newton system's nodes", n_nodes)?;
        if nodes != n_nodes {
            return invalid!(
                "checkpoint",
                "a Newton system of {nodes} nodes for {n_nodes} contact nodes"
            );
        }
        let balance_rows = r.count("a Newton system's balance rows", max_balance)?;
        let reduced = r.count("a Newton system's form", 1)? == 1;
        let mut jac = Vec::with_capacity(nodes);
        for _ in 0..nodes {
            let (a, b) =
                (r.f64s("a Newton system's A block", 9)?, r.f64s("a Newton system's B block", 9)?);
            jac.push(Jacobian {
                a: std::array::from_fn(|i| std::array::from_fn(|j| a[3 * i + j])),
                b: std::array::from_fn(|i| std::array::from_fn(|j| b[3 * i + j])),
            });
        }
        const KINDS: [Row; 4] = [Row::Constrained, Row::Trivial, Row::Compliance, Row::Other];
        let rows = (0..3 * nodes)
            .map(|_| Ok(KINDS[r.count("a Newton system's row kind", 3)?]))
            .collect::<Result<Vec<Row>>>()?;
        let k = r.count("a Newton system's size", 3 * nodes + balance_rows)?;
        let count = |kinds: &[Row]| rows.iter().filter(|r| kinds.contains(r)).count();
        let expected = balance_rows
            + if reduced {
                count(&[Row::Trivial, Row::Other])
            } else {
                count(&[Row::Compliance, Row::Other])
            };
        if k != expected {
            return invalid!(
                "checkpoint",
                "a Newton system of {k} rows where its row kinds give {expected}"
            );
        }
        let mut factors = Mat::<f64>::zeros(k, k);
        for col in 0..k {
            factors.col_as_slice_mut(col).copy_from_slice(&r.f64s("a Newton system's factors", k)?);
        }
        let perm = (0..2 * k)
            .map(|_| r.count("a Newton system's row permutation", k.saturating_sub(1)))
            .collect::<Result<Vec<usize>>>()?;
        let (fwd, bwd) = perm.split_at(k);
        if (0..k).any(|i| bwd[fwd[i]] != i) {
            return invalid!("checkpoint", "a Newton system's row permutation is not one");
        }
        Ok(Frozen {
            jac,
            rows,
            reduced,
            balance_rows,
            lu: Lu { factors, fwd: fwd.to_vec(), bwd: bwd.to_vec() },
        })
    }
}

/// Buffers of the direction, kept across the iterations of an increment.
pub struct Direction {
    pub z: Vec<f64>,
    /// Relative residual the Krylov solve must reach (inexact Newton's forcing term).
    pub forcing: f64,
    /// Krylov iterations of the last direction.
    pub krylov_iterations: usize,
    /// `du = -W z_P + G z_α` of the direction when its solve gave it (`reduced`).
    pub du: Option<Vec<f64>>,
    /// The last system factored, with the structure it was factored for.
    pub factored: Option<Frozen>,
    jac: Vec<Jacobian>,
    rows: Vec<Row>,
    active: Vec<usize>,
    rhs: Mat<f64>,
}

impl Default for Direction {
    fn default() -> Self {
        Direction {
            z: vec![],
            forcing: 1e-12,
            krylov_iterations: 0,
            du: None,
            factored: None,
            jac: vec![],
            rows: vec![],
            active: vec![],
            rhs: Mat::zeros(0, 0),
        }
    }
}

impl Direction {
    /// Forgets an earlier solve's direction and factored system.
    pub fn reset(&mut self) {
        *self = Direction { forcing: 1e-12, du: None, factored: None, ..std::mem::take(self) };
    }

    /// J's node blocks at `x` and the kinds of its rows (`arrange`).
    fn linearise(
        &mut self,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &[f64],
        u: &[f64],
        evals: &Evaluations,
    ) {
        self.jac.clear();
        self.rows.clear();
        for (i, law) in laws.iter().enumerate() {
            let q = [x[3 * i], x[3 * i + 1], x[3 * i + 2]];
            let j = law.jacobian(q, inc.slip(u, i), &evals.nodes[i]);
            self.rows.extend((0..3).map(|k| {
                match (law.free[k], j.is_trivial_row(k), j.is_compliance_row(k)) {
                    (false, _, _) => Row::Constrained,
                    (true, true, _) => Row::Trivial,
                    (true, false, true) => Row::Compliance,
                    (true, false, false) => Row::Other,
                }
            }));
            self.jac.push(j);
        }
        self.arrange(evals);
    }

    /// From the row kinds: the active rows, `z = H` on the trivial ones, `z = 0` elsewhere.
    fn arrange(&mut self, evals: &Evaluations) {
        self.z.clear();
        self.z.resize(self.rows.len() + evals.balance.len(), 0.0);
        self.du = None;
        self.krylov_iterations = 0;
        self.active.clear();
        for (r, &kind) in self.rows.iter().enumerate() {
            match kind {
                Row::Trivial => self.z[r] = evals.nodes[r / 3].h[r % 3],
                Row::Compliance | Row::Other => self.active.push(r),
                Row::Constrained => {}
            }
        }
    }

    /// Computes `z` (in `self.z`, length `3 n_c + n_rigid`); returns the number of active rows.
    pub fn direction(
        &mut self,
        c: Compliance,
        laws: &[NodeLaw],
        inc: &Increment,
        x: &[f64],
        u: &[f64],
        evals: &Evaluations,
    ) -> usize {
        self.linearise(laws, inc, x, u, evals);
        let (na, m) = (self.active.len(), inc.balance.len());
        if na + m > 0 && c.w.dense().is_none() {
            self.matrix_free(c, evals);
        } else if na + m > 0 {
            let reduce = c.w_inverse.filter(|_| self.reduces());
            self.solve_dense(c, reduce, evals, m, None);
        }
        na
    }

    /// A chord step's direction: `J_f z = -H` with the frozen system `f` (its node
    /// blocks, rows and factors) in place of the Jacobian at the iterate; false (and `z`
    /// unset) when `f` is of another problem's size.
    pub fn chord(&mut self, f: &Frozen, c: Compliance, evals: &Evaluations) -> bool {
        let n = 3 * evals.nodes.len();
        let m = evals.balance.len();
        if f.rows.len() != n || f.balance_rows != m || (f.reduced && c.w_inverse.is_none()) {
            return false;
        }
        self.jac.clone_from(&f.jac);
        self.rows.clone_from(&f.rows);
        self.arrange(evals);
        let reduce = c.w_inverse.filter(|_| f.reduced);
        self.solve_dense(c, reduce, evals, m, Some(&f.lu));
        true
    }

    /// The dense direction, reduced through `v = W^-1` or on `J_NN`, with the factors
    /// `lu` of that system or (None) factoring it.
    fn solve_dense(
        &mut self,
        c: Compliance,
        reduce: Option<&Mat<f64>>,
        evals: &Evaluations,
        m: usize,
        lu: Option<&Lu>,
    ) {
        let n = 3 * self.jac.len();
        // The last factors' storage holds the new system.
        let mut jnn = if lu.is_none() { self.factored.take().map(|f| f.lu.factors) } else { None }
            .unwrap_or_else(|| Mat::zeros(0, 0));
        if let Some(v) = reduce {
            let y = self.reduced(c, v, evals, m, lu.is_none().then_some(&mut jnn));
            let sol = match lu {
                Some(lu) => lu.solve(self.rhs.as_ref()),
                None => self.factor(jnn, true, m),
            };
            self.reduced_back(c, v, y, &sol, m);
        } else {
            self.assemble(c, evals, m, lu.is_none().then_some(&mut jnn));
            let na = self.active.len();
            let zn = match lu {
                Some(lu) => lu.solve(self.rhs.as_ref()),
                None if na + m > ITERATIVE_ROWS && m == 0 => {
                    match block_jacobi_gmres(&jnn, &self.rhs, &self.active) {
                        Some(z) => Mat::from_fn(na, 1, |r, _| z[r]),
                        None => self.factor(jnn, false, m),
                    }
                }
                None => self.factor(jnn, false, m),
            };
            for (ra, &row) in self.active.iter().enumerate() {
                self.z[row] = zn[(ra, 0)];
            }
            for mode in 0..m {
                self.z[n + mode] = zn[(na + mode, 0)];
            }
        }
    }

    /// Factors `jnn` (the reduced system or `J_NN`), keeps it as `factored` and solves `rhs`.
    fn factor(&mut self, jnn: Mat<f64>, reduced: bool, m: usize) -> Mat<f64> {
        let lu = Lu::factor(jnn);
        let sol = lu.solve(self.rhs.as_ref());
        // Singular factors are of no use later (and a checkpoint holds finite reals only).
        let finite = (0..lu.factors.ncols())
            .all(|col| lu.factors.col_as_slice(col).iter().all(|v| v.is_finite()));
        self.factored = finite.then(|| Frozen {
            jac: self.jac.clone(),
            rows: self.rows.clone(),
            reduced,
            balance_rows: m,
            lu,
        });
        sol
    }

    /// Whether the reduced system is smaller than `J_NN`: fewer trivial rows than
    /// compliance rows.
    fn reduces(&self) -> bool {
        let count = |kind: Row| self.rows.iter().filter(|&&r| r == kind).count();
        count(Row::Trivial) < count(Row::Compliance)
    }

    /// `J z = -H` in the unknowns `y = W z_P - G z_α = -du` and `z_α`, with
    /// `z_P = V (y + G z_α)` (`V = W^-1` on the free rows): a compliance row reads
    /// `-a_kk y_k = -h_k` and gives its `y_k` at once, so the dense system keeps the trivial rows
    /// (`z_k = h_k`), the other active rows (slip, wear) and the balance rows, instead
    /// of every active row. The same direction as `assemble` up to round-off; cheaper
    /// when most nodes stick, as on the paper's block. Sets `rhs`, and the system in
    /// `jnn` when given; returns the known y, which `reduced_back` completes with the
    /// solution and takes to `z`.
    fn reduced(
        &mut self,
        c: Compliance,
        v: &Mat<f64>,
        evals: &Evaluations,
        m: usize,
        jnn: Option<&mut Mat<f64>>,
    ) -> Vec<f64> {
        let jac = &self.jac;
        let n = 3 * jac.len();
        let h = |r: usize| evals.nodes[r / 3].h[r % 3];
        // Known y on the compliance rows; the unknown rows in order, with their place.
        let mut y = vec![0.0; n];
        let mut unknown = vec![];
        let mut place = vec![usize::MAX; n];
        for (r, &kind) in self.rows.iter().enumerate() {
            match kind {
                Row::Constrained => {}
                Row::Compliance => y[r] = h(r) / jac[r / 3].a[r % 3][r % 3],
                Row::Trivial | Row::Other => {
                    place[r] = unknown.len();
                    unknown.push(r);
                }
            }
        }
        let ku = unknown.len();
        let gamma = product(v.as_ref(), c.g.as_ref());
        let vy = product(v.as_ref(), MatRef::from_column_major_slice(&y, n, 1));
        let k = ku + m;
        self.rhs.resize_with(k, 1, |_, _| 0.0);
        // Row ra: z_r = (V y)_r + (Γ z_α)_r (Γ = V G) for a trivial row, B z - A y for
        // the others: weights of the node's three z components.
        let weights: Vec<[f64; 3]> = unknown
            .iter()
            .map(|&r| {
                if self.rows[r] == Row::Trivial {
                    std::array::from_fn(|c| (c == r % 3) as u8 as f64)
                } else {
                    jac[r / 3].b[r % 3]
                }
            })
            .collect();
        for (ra, (&r, wr)) in unknown.iter().zip(&weights).enumerate() {
            let trivial = self.rows[r] == Row::Trivial;
            let mut rhs = if trivial { h(r) } else { -h(r) };
            for (c3, &bc) in wr.iter().enumerate().filter(|(_, b)| **b != 0.0) {
                rhs -= bc * vy[(3 * (r / 3) + c3, 0)];
            }
            if !trivial {
                // - A y: the known y of the row's own node.
                for (c3, &ac) in jac[r / 3].a[r % 3].iter().enumerate().filter(|(_, a)| **a != 0.0)
                {
                    if place[3 * (r / 3) + c3] == usize::MAX {
                        rhs += ac * y[3 * (r / 3) + c3];
                    }
                }
            }
            self.rhs[(ra, 0)] = rhs;
        }
        // Balance rows: G^T z_P = Γ^T y + Λ z_α = -h_b.
        for mode in 0..m {
            self.rhs[(ku + mode, 0)] =
                -evals.balance[mode] - (0..n).map(|r| gamma[(r, mode)] * y[r]).sum::<f64>();
        }
        let Some(jnn) = jnn else { return y };
        jnn.resize_with(k, k, |_, _| 0.0);
        jnn.fill(0.0);
        // The V part column by column (V symmetric: column u holds row u).
        for (ca, &u) in unknown.iter().enumerate() {
            let vcol = v.col_as_slice(u);
            let mcol = jnn.col_as_slice_mut(ca);
            for (ra, (&r, wr)) in unknown.iter().zip(&weights).enumerate() {
                let base = 3 * (r / 3);
                mcol[ra] = wr[0] * vcol[base] + wr[1] * vcol[base + 1] + wr[2] * vcol[base + 2];
            }
        }
        for (ra, (&r, wr)) in unknown.iter().zip(&weights).enumerate() {
            let i = r / 3;
            for (c3, &bc) in wr.iter().enumerate().filter(|(_, b)| **b != 0.0) {
                for mode in 0..m {
                    jnn[(ra, ku + mode)] += bc * gamma[(3 * i + c3, mode)];
                }
            }
            if self.rows[r] != Row::Trivial {
                // - A y: the unknown y of the row's own node.
                for (c3, &ac) in jac[i].a[r % 3].iter().enumerate().filter(|(_, a)| **a != 0.0) {
                    let ca = place[3 * i + c3];
                    if ca != usize::MAX {
                        jnn[(ra, ca)] -= ac;
                    }
                }
            }
        }
        let lambda = product(c.g.transpose(), gamma.as_ref());
        for mode in 0..m {
            for (ca, &u) in unknown.iter().enumerate() {
                jnn[(ku + mode, ca)] = gamma[(u, mode)];
            }
            for l in 0..m {
                jnn[(ku + mode, ku + l)] = lambda[(mode, l)];
            }
        }
        y
    }

    /// `z` from the known `y` and the reduced system's solution `sol` (the unknown y
    /// rows, then `z_α`).
    fn reduced_back(
        &mut self,
        c: Compliance,
        v: &Mat<f64>,
        mut y: Vec<f64>,
        sol: &Mat<f64>,
        m: usize,
    ) {
        let n = 3 * self.jac.len();
        let ku = sol.nrows() - m;
        let unknown = (0..n).filter(|&r| matches!(self.rows[r], Row::Trivial | Row::Other));
        for (ca, u) in unknown.enumerate() {
            y[u] = sol[(ca, 0)];
        }
        self.du = Some(y.iter().map(|v| -v).collect());
        for mode in 0..m {
            self.z[n + mode] = sol[(ku + mode, 0)];
            y.iter_mut()
                .zip(c.g.col_as_slice(mode))
                .for_each(|(yr, g)| *yr += g * sol[(ku + mode, 0)]);
        }
        let z = product(v.as_ref(), MatRef::from_column_major_slice(&y, n, 1));
        for (r, &kind) in self.rows.iter().enumerate() {
            if matches!(kind, Row::Compliance | Row::Other) {
                self.z[r] = z[(r, 0)];
            }
        }
    }

    /// `J_NN z_N = -H_N - J_NT z_T` with the trivial part `z_T` already in `z`: sets
    /// `rhs`, and `J_NN` in `jnn` when given.
    fn assemble(
        &mut self,
        c: Compliance,
        evals: &Evaluations,
        m: usize,
        jnn: Option<&mut Mat<f64>>,
    ) {
        let (active, jac, z) = (&self.active, &self.jac, &self.z);
        let na = active.len();
        let n = jac.len() * 3;
        let k = na + m;
        let du_t = direction_displacement(c, z);
        self.rhs.resize_with(k, 1, |_, _| 0.0);
        for (ra, &row) in active.iter().enumerate() {
            let (i, kk) = (row / 3, row % 3);
            let j = &jac[i];
            let mut r = -evals.nodes[i].h[kk];
            for col in 0..3 {
                r -= j.b[kk][col] * z[3 * i + col] + j.a[kk][col] * du_t[3 * i + col];
            }
            self.rhs[(ra, 0)] = r;
        }
        for mode in 0..m {
            let gt_zt: f64 = (0..n).map(|r| c.g[(r, mode)] * z[r]).sum();
            self.rhs[(na + mode, 0)] = -evals.balance[mode] - gt_zt;
        }
        let Some(jnn) = jnn else { return };
        let w = c.w.dense().expect("the dense assembly needs a dense W");
        jnn.resize_with(k, k, |_, _| 0.0);
        jnn.fill(0.0);
        for (ra, &row) in active.iter().enumerate() {
            let (i, kk) = (row / 3, row % 3);
            let j = &jac[i];
            for (ca, &col) in active.iter().enumerate() {
                if col / 3 == i {
                    jnn[(ra, ca)] = j.b[kk][col % 3];
                }
            }
            for mode in 0..m {
                jnn[(ra, na + mode)] =
                    (0..3).map(|col| j.a[kk][col] * c.g[(3 * i + col, mode)]).sum();
            }
        }
        // -A W on the active columns, column by column (W and J_NN are column-major).
        let rows_a: Vec<[f64; 3]> = active.iter().map(|&row| jac[row / 3].a[row % 3]).collect();
        for (ca, &col) in active.iter().enumerate() {
            let wcol = w.col_as_slice(col);
            let jcol = jnn.col_as_slice_mut(ca);
            for (ra, &row) in active.iter().enumerate() {
                let (a, base) = (&rows_a[ra], 3 * (row / 3));
                jcol[ra] -= a[0] * wcol[base] + a[1] * wcol[base + 1] + a[2] * wcol[base + 2];
            }
        }
        for mode in 0..m {
            for (ca, &col) in active.iter().enumerate() {
                jnn[(na + mode, ca)] = c.g[(col, mode)];
            }
        }
    }
}

impl Direction {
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
        let rhs = self.matrix_free_rhs(c, evals);
        let jacobi = NodeBlocks::new(active, jac, c);
        // Without friction every active row is a contact row, J ~ -r W on the contact
        // set: the approximate inverse of W preconditions it. With friction the stick and
        // slip rows mix local and nonlocal terms: block Jacobi alone (measured against
        // the spectral step: `docs/solver-measurements.md`).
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
            jacobi.apply(v, out);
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
            c.approximate_inverse(y, q);
            for (r, &row) in active.iter().enumerate() {
                if w_rows[r] {
                    out[r] = -q[row];
                }
            }
        };
        let (ag, gt) = border_columns(active, jac, c, m);
        let border = super::gmres::Bordered::new(ag, gt, contact_rows);
        let precondition = |v: &[f64], out: &mut [f64]| border.apply(v, out, contact_rows);
        let buffers = std::cell::RefCell::new((vec![0.0; n], vec![0.0; n]));
        let apply = |v: &[f64], out: &mut [f64]| {
            let (zf, wz) = &mut *buffers.borrow_mut();
            zf.iter_mut().for_each(|x| *x = 0.0);
            wz.iter_mut().for_each(|x| *x = 0.0);
            for (r, &row) in active.iter().enumerate() {
                zf[row] = v[r];
            }
            c.apply_w(zf, -1.0, wz);
            for mode in 0..m {
                for (o, gc) in wz.iter_mut().zip(c.g.col_as_slice(mode)) {
                    *o += gc * v[na + mode];
                }
            }
            for (r, &row) in active.iter().enumerate() {
                let (i, kk) = (row / 3, row % 3);
                let j = &jac[i];
                out[r] = (0..3)
                    .map(|col| j.b[kk][col] * zf[3 * i + col] + j.a[kk][col] * wz[3 * i + col])
                    .sum();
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

    /// The right-hand side of `matrix_free`: `-H_N - J_NT z_T` on the active rows, then
    /// `-h_b - G^T z_T` on the balance rows.
    fn matrix_free_rhs(&self, c: Compliance, evals: &Evaluations) -> Vec<f64> {
        let (active, jac) = (&self.active, &self.jac);
        let du_t = direction_displacement(c, &self.z);
        let mut rhs: Vec<f64> = active
            .iter()
            .map(|&row| {
                let (i, kk) = (row / 3, row % 3);
                let j = &jac[i];
                -evals.nodes[i].h[kk]
                    - (0..3)
                        .map(|col| {
                            j.b[kk][col] * self.z[3 * i + col] + j.a[kk][col] * du_t[3 * i + col]
                        })
                        .sum::<f64>()
            })
            .collect();
        for mode in 0..evals.balance.len() {
            let gt_zt: f64 = (0..3 * jac.len()).map(|r| c.g[(r, mode)] * self.z[r]).sum();
            rhs.push(-evals.balance[mode] - gt_zt);
        }
        rhs
    }
}

/// Block Jacobi on the active rows: the inverses of J's node diagonal blocks
/// `B_i - A_i W_ii` restricted to the node's active components (at most 3 x 3).
struct NodeBlocks {
    /// (first active row, count) of each node's run of active rows.
    blocks: Vec<(usize, usize)>,
    inverses: Vec<[[f64; 3]; 3]>,
}

impl NodeBlocks {
    fn new(active: &[usize], jac: &[Jacobian], c: Compliance) -> NodeBlocks {
        let mut blocks: Vec<(usize, usize)> = vec![];
        for (r, &row) in active.iter().enumerate() {
            match blocks.last_mut() {
                Some((start, len)) if active[*start] / 3 == row / 3 => *len += 1,
                _ => blocks.push((r, 1)),
            }
        }
        let inverses = blocks
            .iter()
            .map(|&(s, l)| {
                let i = active[s] / 3;
                let (j, wii) = (&jac[i], c.w.block(i));
                let mut m = nalgebra::Matrix3::<f64>::identity();
                for a in 0..l {
                    for b in 0..l {
                        let (ra, cb) = (active[s + a] % 3, active[s + b] % 3);
                        m[(a, b)] =
                            j.b[ra][cb] - (0..3).map(|k| j.a[ra][k] * wii[k][cb]).sum::<f64>();
                    }
                }
                let inv =
                    m.try_inverse().unwrap_or_else(|| nalgebra::Matrix3::from_element(f64::NAN));
                std::array::from_fn(|a| std::array::from_fn(|b| inv[(a, b)]))
            })
            .collect();
        NodeBlocks { blocks, inverses }
    }

    fn apply(&self, v: &[f64], out: &mut [f64]) {
        for (&(s, l), inv) in self.blocks.iter().zip(&self.inverses) {
            for a in 0..l {
                out[s + a] = (0..l).map(|b| inv[a][b] * v[s + b]).sum();
            }
        }
    }
}

/// The border of the balance rows: the columns `A G` on the active rows and the rows
/// `G^T`, one of each per balance mode.
#[allow(clippy::type_complexity)] // the two halves of one border, named at the caller
fn border_columns(
    active: &[usize],
    jac: &[Jacobian],
    c: Compliance,
    m: usize,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let ag = (0..m)
        .map(|mode| {
            active
                .iter()
                .map(|&row| {
                    (0..3)
                        .map(|col| jac[row / 3].a[row % 3][col] * c.g[(3 * (row / 3) + col, mode)])
                        .sum()
                })
                .collect()
        })
        .collect();
    let gt = (0..m).map(|mode| active.iter().map(|&row| c.g[(row, mode)]).collect()).collect();
    (ag, gt)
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
        .map(|&(s, l)| {
            super::lu_solve(
                Mat::from_fn(l, l, |a, c| j[(s + a, s + c)]).as_mut(),
                Mat::<f64>::identity(l, l).as_ref(),
            )
        })
        .collect();
    if inverses
        .iter()
        .any(|m| (0..m.nrows()).any(|a| (0..m.ncols()).any(|c| !m[(a, c)].is_finite())))
    {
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

    /// A random increment (`seed`): an SPD compliance with symmetry components, 0 to 2
    /// rigid modes, open, stick and slip nodes, with and without wear, both
    /// formulations, and an iterate `x` with its displacements `u`.
    struct Case {
        free: Vec<bool>,
        w: Mat<f64>,
        g: Mat<f64>,
        v: Mat<f64>,
        laws: Vec<NodeLaw>,
        u_ext: Vec<f64>,
        gap: Vec<f64>,
        trial_t: Vec<[f64; 2]>,
        balance: Vec<f64>,
        slip_ref: Vec<[f64; 2]>,
        x: Vec<f64>,
        u: Vec<f64>,
        scratch: std::cell::RefCell<crate::bulk::Scratch>,
    }

    impl Case {
        fn inc(&self) -> Increment<'_> {
            Increment {
                u_ext: &self.u_ext,
                balance: &self.balance,
                gap: &self.gap,
                slip_ref: &self.slip_ref,
                trial_t: &self.trial_t,
            }
        }
        /// With or without `V = W^-1` (the reduced or the `J_NN` direction).
        fn compliance(&self, inverse: bool) -> Compliance<'_> {
            Compliance {
                w: Operator::Dense(&self.w),
                g: &self.g,
                w_inverse: inverse.then_some(&self.v),
                scratch: &self.scratch,
            }
        }
    }

    fn case(seed: u64) -> Case {
        let mut rng = Lcg(seed * 7919 + 1);
        let nc = 3 + (seed % 10) as usize;
        let n = 3 * nc;
        let m = (seed % 3) as usize;
        let free: Vec<bool> = (0..n)
            .map(|r| !(r % 3 == 1 && (r / 3) % 4 == 0 || r % 3 == 2 && (r / 3) % 5 == 1))
            .collect();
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
        let g = Mat::<f64>::from_fn(n, m, |r, _| {
            1e-11
                * if free[r] && r % 3 == 0 {
                    1.0 + 0.3 * rng.next()
                } else if free[r] {
                    0.1 * rng.next()
                } else {
                    0.0
                }
        });
        let mu = [0.0, 0.3, 0.8][(seed % 3) as usize];
        let kappa = if seed % 2 == 0 { 0.0 } else { 1e-9 };
        let formulation =
            if seed % 7 == 3 { Formulation::Penalty } else { Formulation::AugmentedLagrangian };
        let laws: Vec<NodeLaw> = (0..nc)
            .map(|i| NodeLaw {
                r: 1e12 * (1.0 + rng.next().abs()),
                mu,
                kappa,
                wear_per_slip: 0.0,
                free: [free[3 * i], free[3 * i + 1], free[3 * i + 2]],
                formulation,
            })
            .collect();
        // Normal approaches of 1e-5 m (most nodes in contact, some open), forces of 1e5 N.
        let u_ext: Vec<f64> = (0..n)
            .map(|r| if r % 3 == 0 { 1e-5 * (0.5 + rng.next()) } else { 1e-6 * rng.next() })
            .collect();
        let gap: Vec<f64> = (0..nc).map(|_| 1e-6 * rng.next()).collect();
        let trial_t: Vec<[f64; 2]> =
            (0..nc).map(|_| [1e4 * rng.next(), 1e4 * rng.next()]).collect();
        let balance: Vec<f64> = (0..m).map(|_| 1e-6 * rng.next()).collect();
        let x: Vec<f64> = (0..n + m)
            .map(|r| if r < n && r % 3 == 0 { 1e5 * (0.8 + rng.next()) } else { 2e4 * rng.next() })
            .collect();
        let u = contact_displacement(
            Compliance {
                w: Operator::Dense(&w),
                g: &g,
                w_inverse: None,
                scratch: &Default::default(),
            },
            &u_ext,
            &x,
        );
        // Two nodes in three nearly at their reference (stick likely), the others slipping.
        let slip_ref: Vec<[f64; 2]> = (0..nc)
            .map(|i| {
                if i % 3 == 0 {
                    [1e-6 * rng.next(), 1e-6 * rng.next()]
                } else {
                    [u[3 * i + 1] + 1e-9 * rng.next(), u[3 * i + 2] + 1e-9 * rng.next()]
                }
            })
            .collect();
        let v = {
            use faer::linalg::solvers::DenseSolveCore;
            let idx: Vec<usize> = (0..n).filter(|&r| free[r]).collect();
            let inv = Mat::from_fn(idx.len(), idx.len(), |a, b| w[(idx[a], idx[b])])
                .llt(faer::Side::Lower)
                .unwrap()
                .inverse();
            let mut v = Mat::<f64>::zeros(n, n);
            for (a, &ra) in idx.iter().enumerate() {
                for (bb, &rb) in idx.iter().enumerate() {
                    v[(ra, rb)] = inv[(a, bb)];
                }
            }
            v
        };
        Case {
            free,
            w,
            g,
            v,
            laws,
            u_ext,
            gap,
            trial_t,
            balance,
            slip_ref,
            x,
            u,
            scratch: Default::default(),
        }
    }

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
            let cs = case(seed);
            let (n, m, free, w, g) = (cs.free.len(), cs.balance.len(), &cs.free, &cs.w, &cs.g);
            let (laws, inc, x, u) = (&cs.laws, cs.inc(), &cs.x, &cs.u);
            let direct = cs.compliance(false);
            let with_inverse = cs.compliance(true);
            let mut evals = Evaluations::default();
            evaluate_all(laws, direct, &inc, x, u, &mut evals);
            let mut ws = Direction::default();
            ws.direction(direct, laws, &inc, x, u, &evals);
            let z1 = ws.z.clone();
            ws.direction(with_inverse, laws, &inc, x, u, &evals);
            if ws.reduces() {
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
                    let res = (0..3)
                        .map(|c| j.b[k][c] * z[3 * i + c] + j.a[k][c] * du[3 * i + c])
                        .sum::<f64>()
                        + h;
                    let size = (0..3)
                        .map(|c| {
                            (j.b[k][c] * z[3 * i + c]).abs()
                                + (j.a[k][c]).abs() * du_size[3 * i + c]
                        })
                        .sum::<f64>()
                        + h.abs();
                    worst = worst.max(res.abs() / size.max(f64::MIN_POSITIVE));
                }
                for mode in 0..m {
                    let res =
                        (0..n).map(|r| g[(r, mode)] * z[r]).sum::<f64>() + evals.balance[mode];
                    let size = (0..n).map(|r| (g[(r, mode)] * z[r]).abs()).sum::<f64>()
                        + evals.balance[mode].abs();
                    worst = worst.max(res.abs() / size.max(f64::MIN_POSITIVE));
                }
                worst
            };
            let (b1, b2) = (backward(&z1), backward(&ws.z));
            assert!(
                b1 <= 1e-10 && b2 <= 1e-10,
                "seed {seed}: backward errors direct {b1:e}, reduced {b2:e}"
            );
            let scale = z1.iter().map(|v| v * v).sum::<f64>().sqrt();
            let diff = z1.iter().zip(&ws.z).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            assert!(
                diff <= 1e-10 * scale,
                "seed {seed}: |z_reduced - z_direct| = {diff:e}, |z| = {scale:e}"
            );
            worst_backward = worst_backward.max(b2);
            worst_forward = worst_forward.max(diff / scale);
        }
        eprintln!("reduced direction: {reduced_cases} of 300 cases; worst backward error {worst_backward:e}, worst difference {worst_forward:e}");
        assert!(reduced_cases >= 100, "the reduced form ran in only {reduced_cases} of 300 cases");
    }

    /// Property (300 seeded cases of `case`): a chord step with the system factored at
    /// the same iterate (`Direction::factored`) is that iterate's Newton direction, to
    /// round-off (the same right-hand side and factors; measured: identical bits), for
    /// the reduced and the `J_NN` systems.
    #[test]
    fn a_chord_step_with_the_iterates_own_system_is_its_newton_direction() {
        let mut factored = 0;
        for seed in 0..300u64 {
            let cs = case(seed);
            for inverse in [false, true] {
                let c = cs.compliance(inverse);
                let mut evals = Evaluations::default();
                evaluate_all(&cs.laws, c, &cs.inc(), &cs.x, &cs.u, &mut evals);
                let mut ws = Direction::default();
                ws.direction(c, &cs.laws, &cs.inc(), &cs.x, &cs.u, &evals);
                let Some(frozen) = ws.factored.take() else { continue };
                factored += 1;
                let mut chord = Direction::default();
                assert!(
                    chord.chord(&frozen, c, &evals),
                    "seed {seed}: the chord refused its own system"
                );
                let scale = ws.z.iter().map(|v| v * v).sum::<f64>().sqrt();
                let diff =
                    ws.z.iter().zip(&chord.z).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
                assert!(diff <= 1e-13 * scale, "seed {seed}, inverse {inverse}: |z_chord - z_newton| = {diff:e} of |z| = {scale:e}");
                assert_eq!(ws.du.is_some(), chord.du.is_some(), "seed {seed}");
            }
        }
        assert!(factored >= 500, "only {factored} of 600 directions were factored");
    }

    /// Property (200 seeded cases of `case`): Newton from a solution of a nearby
    /// increment (gaps shifted by up to 2e-8 m, as a cycle's wear shifts them) converges
    /// the same with and without chord steps on the first increment's factored system
    /// (cases where Newton alone fails are skipped): both meet the termination test
    /// (the default relative 1e-10), and the two solutions agree to 1e-9 of |P| (both
    /// stop within 1e-10 |P| of H = 0; the bound leaves a factor 10 for J's
    /// conditioning; measured: 2.0e-12 at worst). Chord steps were taken in most cases
    /// (asserted: at least half of those that converged; measured: 96 of 96).
    #[test]
    fn chord_steps_reach_the_newton_solution_of_a_nearby_increment() {
        let opts = crate::newton::NewtonOptions::default();
        let (mut converged, mut with_chords, mut worst) = (0, 0, 0.0f64);
        for seed in 0..200u64 {
            let mut cs = case(seed);
            let c = cs.compliance(seed % 2 == 1);
            let mut x0 = cs.x.clone();
            let Ok(first) = crate::newton::solve(
                c,
                &cs.laws,
                &cs.inc(),
                &mut x0,
                &opts,
                None,
                &mut Default::default(),
            ) else {
                continue;
            };
            let Some(frozen) = first.jacobian else { continue };
            let mut rng = Lcg(seed + 17);
            for g in cs.gap.iter_mut() {
                *g += 2e-8 * rng.next();
            }
            let c = Compliance {
                w: Operator::Dense(&cs.w),
                g: &cs.g,
                w_inverse: (seed % 2 == 1).then_some(&cs.v),
                scratch: &cs.scratch,
            };
            let (mut xn, mut xc) = (x0.clone(), x0.clone());
            let newton = crate::newton::solve(
                c,
                &cs.laws,
                &cs.inc(),
                &mut xn,
                &opts,
                None,
                &mut Default::default(),
            );
            let chord = crate::newton::solve(
                c,
                &cs.laws,
                &cs.inc(),
                &mut xc,
                &opts,
                Some(&frozen),
                &mut Default::default(),
            );
            let Ok(_) = newton else { continue };
            let ch = chord.unwrap_or_else(|f| {
                panic!("seed {seed}: Newton converged, with chord steps it did not: {f}")
            });
            converged += 1;
            with_chords += (ch.report.chord_steps > 0) as usize;
            let pn = xn.iter().map(|v| v * v).sum::<f64>().sqrt();
            let diff = xn.iter().zip(&xc).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            assert!(
                diff <= 1e-9 * pn,
                "seed {seed}: the solutions differ by {diff:e} of |P| = {pn:e}"
            );
            worst = worst.max(diff / pn);
        }
        eprintln!("chord steps: {with_chords} of {converged} converged cases; worst difference {worst:e} of |P|");
        assert!(
            converged >= 50 && 2 * with_chords >= converged,
            "{converged} cases converged, {with_chords} with chord steps"
        );
    }

    /// Property (100 seeded cases of `case`): a factored system written into a checkpoint
    /// and read back gives the same chord direction to the bit; a checkpoint whose row
    /// permutation is not one, or of another surface, is refused by name.
    #[test]
    fn a_factored_system_round_trips_through_a_checkpoint() {
        use crate::checkpoint::Kind;
        let mut trips = 0;
        for seed in 0..100u64 {
            let cs = case(seed);
            let c = cs.compliance(seed % 2 == 0);
            let mut evals = Evaluations::default();
            evaluate_all(&cs.laws, c, &cs.inc(), &cs.x, &cs.u, &mut evals);
            let mut ws = Direction::default();
            ws.direction(c, &cs.laws, &cs.inc(), &cs.x, &cs.u, &evals);
            let Some(frozen) = ws.factored.take() else { continue };
            let image = |f: &Frozen| {
                let mut w = Writer::new(Kind::Run, 7);
                f.write(&mut w);
                w.finish()
            };
            let bytes = image(&frozen);
            let nc = cs.laws.len();
            let mut r = Reader::open(&bytes, Kind::Run, crate::checkpoint::Model::Same(7)).unwrap();
            let back = Frozen::read(&mut r, nc, 2).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            r.end().unwrap();
            let (mut a, mut b) = (Direction::default(), Direction::default());
            assert!(a.chord(&frozen, c, &evals) && b.chord(&back, c, &evals));
            assert!(
                a.z.iter().zip(&b.z).all(|(x, y)| x.to_bits() == y.to_bits()),
                "seed {seed}: the read system steps otherwise"
            );
            let refusal = |bytes: &[u8], nodes: usize| match Reader::open(
                bytes,
                Kind::Run,
                crate::checkpoint::Model::Same(7),
            )
            .and_then(|mut r| Frozen::read(&mut r, nodes, 2))
            {
                Ok(_) => panic!("seed {seed}: a bad system was read"),
                Err(e) => e.to_string(),
            };
            assert!(refusal(&bytes, nc + 1).contains("contact nodes"), "seed {seed}");
            // Swap two entries of the forward permutation only: no longer inverse to the other.
            let mut bad = frozen;
            if bad.lu.fwd.len() >= 2 {
                bad.lu.fwd.swap(0, 1);
                let err = refusal(&image(&bad), nc);
                assert!(err.contains("permutation"), "seed {seed}: {err}");
            }
            trips += 1;
        }
        assert!(trips >= 80, "only {trips} of 100 cases factored a system");
    }
}

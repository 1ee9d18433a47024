//! The bulk seen by the step solver: the compliance `W` of the contact nodes and
//! what loads do there, from a condensed finite-element body or an elastic half-space.
use crate::condense::Condensation;
use crate::error::{invalid, Result};
use crate::halfspace::{HalfSpace, Storage};
use faer::Mat;

pub use crate::halfspace::fft::Scratch;

/// A dense W of at most this many rows keeps its inverse beside it (the reduced Newton
/// direction of `newton::active`; 18 MB at the bound).
const DENSE_INVERSE_ROWS: usize = 1500;

// One bulk per model, shared through an `Arc`: the variants' sizes cost nothing.
#[allow(clippy::large_enum_variant)]
pub enum Bulk {
    Fe(Condensation),
    HalfSpace(HalfSpace),
}

/// The compliance `W` as the solver applies it: a dense matrix, or one of the
/// half-space's FFT operators (zero-padded or periodic) with its diagonal blocks.
#[derive(Clone, Copy)]
pub enum Operator<'a> {
    Dense(&'a Mat<f64>),
    Fft(&'a dyn Convolution, &'a [[[f64; 3]; 3]]),
}

/// W as products: `out += sign W z`, and an approximate inverse for preconditioning.
/// The buffers of a product live in `s` (`Bulk::scratch`), owned by the caller.
pub trait Convolution: Sync {
    fn apply(&self, z: &[f64], sign: f64, out: &mut [f64], s: &mut Scratch);
    fn approximate_inverse(&self, u: &[f64], out: &mut [f64], s: &mut Scratch);
}

impl Convolution for crate::halfspace::fft::FftOperator {
    fn apply(&self, z: &[f64], sign: f64, out: &mut [f64], s: &mut Scratch) {
        self.apply(z, sign, out, s)
    }
    fn approximate_inverse(&self, u: &[f64], out: &mut [f64], s: &mut Scratch) {
        self.approximate_inverse(u, out, s)
    }
}

impl Convolution for crate::halfspace::periodic::PeriodicOperator {
    fn apply(&self, z: &[f64], sign: f64, out: &mut [f64], s: &mut Scratch) {
        self.apply(z, sign, out, s)
    }
    fn approximate_inverse(&self, u: &[f64], out: &mut [f64], s: &mut Scratch) {
        self.approximate_inverse(u, out, s)
    }
}

impl<'a> Operator<'a> {
    /// Rows of W (3 per node).
    pub fn dim(&self) -> usize {
        match self {
            Operator::Dense(w) => w.nrows(),
            Operator::Fft(_, d) => 3 * d.len(),
        }
    }
    /// `out += sign W z` (`sign` = 1 or -1: `sign z_c` scales column c exactly). The dense
    /// form reads only the columns where `z != 0`: large dense patches are bound by
    /// reading W. A convolution's buffers are `s`.
    pub fn apply(&self, z: &[f64], sign: f64, out: &mut [f64], s: &mut Scratch) {
        match self {
            Operator::Dense(w) => {
                z.iter().enumerate().filter(|(_, zc)| **zc != 0.0).for_each(|(col, &zc)| {
                    crate::kernels::axpy(out, w.col_as_slice(col), sign * zc)
                });
            }
            Operator::Fft(op, _) => op.apply(z, sign, out, s),
        }
    }
    /// The 3 x 3 diagonal block of node `i`.
    pub fn block(&self, i: usize) -> [[f64; 3]; 3] {
        match self {
            Operator::Dense(w) => {
                std::array::from_fn(|a| std::array::from_fn(|b| w[(3 * i + a, 3 * i + b)]))
            }
            Operator::Fft(_, d) => d[i],
        }
    }
    /// An approximate inverse of W (FFT operators only; None for a dense W).
    pub fn approximate_inverse(&self, u: &[f64], out: &mut [f64], s: &mut Scratch) -> bool {
        match self {
            Operator::Dense(_) => false,
            Operator::Fft(op, _) => {
                op.approximate_inverse(u, out, s);
                true
            }
        }
    }
    /// The dense matrix, when W is one.
    pub fn dense(&self) -> Option<&'a Mat<f64>> {
        match self {
            Operator::Dense(w) => Some(w),
            Operator::Fft(..) => None,
        }
    }
}

impl Bulk {
    /// The compliance as an operator.
    pub fn w(&self) -> Operator<'_> {
        match self {
            Bulk::Fe(c) => Operator::Dense(&c.w),
            Bulk::HalfSpace(h) => match &h.storage {
                Storage::Dense(w) => Operator::Dense(w),
                Storage::Fft(op) => Operator::Fft(op, &h.diagonal),
                Storage::Periodic(op) => Operator::Fft(op, &h.diagonal),
            },
        }
    }
    /// Buffers for the products of `w()` (empty for a dense W).
    pub fn scratch(&self) -> Scratch {
        match self {
            Bulk::HalfSpace(h) => match &h.storage {
                Storage::Fft(op) => op.scratch(),
                Storage::Periodic(op) => op.scratch(),
                Storage::Dense(_) => Scratch::default(),
            },
            Bulk::Fe(_) => Scratch::default(),
        }
    }
    /// `G = C R` per rigid mode (no columns for a half-space).
    pub fn g(&self) -> &Mat<f64> {
        match self {
            Bulk::Fe(c) => &c.g,
            Bulk::HalfSpace(h) => &h.g,
        }
    }
    pub fn free(&self) -> &[bool] {
        match self {
            Bulk::Fe(c) => &c.free,
            Bulk::HalfSpace(h) => &h.free,
        }
    }
    /// Per node `(cos φ, sin φ)` of the turn of the tangent basis against the caller's
    /// frame (`condense::Condensation::tangent_turns`; none for a half-space).
    pub fn tangent_turns(&self) -> Vec<[f64; 2]> {
        match self {
            Bulk::Fe(c) => c.tangent_turns.clone(),
            Bulk::HalfSpace(_) => vec![[1.0, 0.0]; self.n_nodes()],
        }
    }
    pub fn n_nodes(&self) -> usize {
        self.w().dim() / 3
    }
    /// Whether the bulk is a periodic half-space (one period of a repeated surface).
    pub fn periodic(&self) -> bool {
        matches!(self, Bulk::HalfSpace(HalfSpace { storage: Storage::Periodic(_), .. }))
    }
    pub fn n_rigid(&self) -> usize {
        self.g().ncols()
    }
    /// DOFs of the external force vector (0 for a half-space: it takes no body loads).
    pub fn n_dofs(&self) -> usize {
        match self {
            Bulk::Fe(c) => c.n_dofs,
            Bulk::HalfSpace(_) => 0,
        }
    }
    pub fn fe(&self) -> Option<&Condensation> {
        match self {
            Bulk::Fe(c) => Some(c),
            Bulk::HalfSpace(_) => None,
        }
    }
    /// `V = W^-1` on the free rows (zero rows and columns elsewhere), for a dense W of
    /// at most `DENSE_INVERSE_ROWS` rows that is positive definite on them; None otherwise.
    pub fn dense_inverse(&self) -> Option<Mat<f64>> {
        let w = self.w().dense()?;
        let free: Vec<usize> = (0..w.nrows()).filter(|&r| self.free()[r]).collect();
        if w.nrows() > DENSE_INVERSE_ROWS || free.is_empty() {
            return None;
        }
        let wff = Mat::from_fn(free.len(), free.len(), |a, b| w[(free[a], free[b])]);
        use faer::linalg::solvers::DenseSolveCore;
        let inv = wff.llt(faer::Side::Lower).ok()?.inverse();
        let mut v = Mat::zeros(w.nrows(), w.ncols());
        for (b, &cb) in free.iter().enumerate() {
            for (a, &ra) in free.iter().enumerate() {
                v[(ra, cb)] = inv[(a, b)];
            }
        }
        let finite = v.col_iter().all(|c| c.iter().all(|x| x.is_finite()));
        finite.then_some(v)
    }

    /// Identifies the compliance in checkpoints (O(n) values of it): every node's
    /// diagonal 3 x 3 block, the displacements under a unit force on node 0, the free
    /// directions, `G` and the number of DOFs.
    pub fn fingerprint(&self) -> u64 {
        let (w, n) = (self.w(), self.n_nodes());
        let mut h = crate::hash::Hasher::default();
        h.word(n as u64).word(self.n_dofs() as u64).word(self.n_rigid() as u64);
        let columns: Vec<Vec<f64>> = (0..3)
            .map(|b| {
                let mut e = vec![0.0; 3 * n];
                e[b] = 1.0;
                let mut col = vec![0.0; 3 * n];
                w.apply(&e, 1.0, &mut col, &mut self.scratch());
                col
            })
            .collect();
        for i in 0..n {
            let block = w.block(i);
            for a in 0..3 {
                for b in 0..3 {
                    h.word(block[a][b].to_bits()).word(columns[b][3 * i + a].to_bits());
                }
                h.word(self.free()[3 * i + a] as u64);
            }
        }
        let g = self.g();
        for j in 0..g.ncols() {
            h.reals(g.col_as_slice(j));
        }
        h.finish()
    }

    /// Contact node `i`'s frame, rows (n, t, o) in global coordinates: the FE body's
    /// (its tangent basis turned where a component is constrained), the half-space's
    /// (z, x, y).
    pub fn frame(&self, i: usize) -> [[f64; 3]; 3] {
        match self {
            Bulk::Fe(c) => c.frames[i],
            Bulk::HalfSpace(_) => [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        }
    }

    /// What an external force vector does at the surface.
    pub fn load_response(&self, f: &[f64]) -> Result<LoadResponse> {
        match self {
            Bulk::Fe(c) => c.load_response(f),
            Bulk::HalfSpace(_) => {
                invalid!("loads", "a half-space takes no body loads: drive it with the foundation")
            }
        }
    }
    /// The full displacement field (FE bodies only) for forces `p` in the bulk's frames
    /// (`stepping::Solver::displacement` gives it for the state).
    pub fn displacement(&self, f: &[f64], p: Option<&[f64]>, alpha: &[f64]) -> Result<Vec<f64>> {
        match self {
            Bulk::Fe(c) => c.displacement(f, p, alpha),
            Bulk::HalfSpace(_) => {
                invalid!(
                    "displacement",
                    "a half-space model has no body displacement field (only the surface)"
                )
            }
        }
    }
}

/// The response of the condensed body to an external load `F`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadResponse {
    /// Contact displacements `C K_p^-1 F` (3 per node, frames).
    pub u: Vec<f64>,
    /// `R^T F`: the load the contact forces must balance along each rigid mode.
    pub balance: Vec<f64>,
}

impl LoadResponse {
    pub fn zeros(n_nodes: usize, n_rigid: usize) -> Self {
        LoadResponse { u: vec![0.0; 3 * n_nodes], balance: vec![0.0; n_rigid] }
    }
    /// Adds `a` times `other`.
    pub fn add_scaled(&mut self, a: f64, other: &LoadResponse) {
        self.u.iter_mut().zip(&other.u).for_each(|(x, y)| *x += a * y);
        self.balance.iter_mut().zip(&other.balance).for_each(|(x, y)| *x += a * y);
    }
    /// The response a fraction `theta` of the way to `other` (beyond it for `theta > 1`).
    pub fn between(&self, other: &LoadResponse, theta: f64) -> LoadResponse {
        let mut m = self.clone();
        m.add_scaled(-theta, self);
        m.add_scaled(theta, other);
        m
    }
}

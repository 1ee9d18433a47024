//! The bulk seen by the step solver: the compliance `W` of the contact nodes and
//! what loads do there, from a condensed finite-element body or an elastic half-space.
use crate::condense::{Condensation, LoadResponse};
use crate::error::{invalid, Result};
use crate::halfspace::HalfSpace;
use faer::Mat;

pub enum Bulk {
    Fe(Condensation),
    HalfSpace(HalfSpace),
}

impl Bulk {
    pub fn w(&self) -> &Mat<f64> {
        match self {
            Bulk::Fe(c) => &c.w,
            Bulk::HalfSpace(h) => &h.w,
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
        self.w().nrows() / 3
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
    /// Identifies the compliance in checkpoints (O(n) values of it): every node's
    /// diagonal 3 x 3 block, the couplings of every node with node 0, the free
    /// directions, `G` and the number of DOFs.
    pub fn fingerprint(&self) -> u64 {
        let (w, n) = (self.w(), self.n_nodes());
        let mut h = crate::hash::Hasher::default();
        h.word(n as u64).word(self.n_dofs() as u64).word(self.n_rigid() as u64);
        for i in 0..n {
            for a in 0..3 {
                for b in 0..3 {
                    h.word(w[(3 * i + a, 3 * i + b)].to_bits()).word(w[(3 * i + a, b)].to_bits());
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

    /// What an external force vector does at the surface.
    pub fn load_response(&self, f: &[f64]) -> Result<LoadResponse> {
        match self {
            Bulk::Fe(c) => c.load_response(f),
            Bulk::HalfSpace(_) => invalid!("a half-space takes no body loads: drive it with the foundation"),
        }
    }
    /// The full displacement field (FE bodies only) for forces `p` in the bulk's frames
    /// (`stepping::Solver::displacement` gives it for the state).
    pub fn displacement(&self, f: &[f64], p: Option<&[f64]>, alpha: &[f64]) -> Result<Vec<f64>> {
        match self {
            Bulk::Fe(c) => c.displacement(f, p, alpha),
            Bulk::HalfSpace(_) => invalid!("a half-space model has no body displacement field (only the surface)"),
        }
    }
}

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
    /// What an external force vector does at the surface.
    pub fn load_response(&self, f: &[f64]) -> Result<LoadResponse> {
        match self {
            Bulk::Fe(c) => c.load_response(f),
            Bulk::HalfSpace(_) => invalid!("a half-space takes no body loads: drive it with the foundation"),
        }
    }
    /// The full displacement field (FE bodies only).
    pub fn displacement(&self, f: &[f64], p: Option<&[f64]>, alpha: &[f64]) -> Result<Vec<f64>> {
        match self {
            Bulk::Fe(c) => c.displacement(f, p, alpha),
            Bulk::HalfSpace(_) => invalid!("a half-space model has no body displacement field (only the surface)"),
        }
    }
}

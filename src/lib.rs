//! `fretting`: three-dimensional quasi-static fretting problems (Signorini contact,
//! Coulomb friction, Archard wear against a rigid foundation) solved by the
//! augmented-Lagrangian / B-differentiable Newton method of Strömberg (1999).
pub mod condense;
pub mod error;
pub mod fe;
pub mod mesh;
pub mod surface;

pub use error::{Error, Result};

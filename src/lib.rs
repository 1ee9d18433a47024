//! `fretting`: three-dimensional quasi-static fretting problems (Signorini contact,
//! Coulomb friction, Archard wear against a rigid foundation) solved by the
//! augmented-Lagrangian / B-differentiable Newton method of Strömberg (1999).
//!
//! Data flows one way: [`mesh`] and [`fe`] (the body) with [`surface`] form a
//! [`model`] (built in code or from a [`scene`] file with its load [`program`]);
//! [`condense`] (or [`halfspace`]) reduces it to the contact surface, the [`bulk`];
//! [`stepping`] advances the [`state`] with [`newton`] solving the [`laws`]
//! of each increment; [`summary`], [`subsurface`], [`output`] and [`checkpoint`] read the state, and
//! [`run`] drives a scene's program; [`convergence`] extrapolates refinement studies. The C ABI ([`capi`], feature `capi`) is a shell
//! over this core, as are the FMU (`fmu/`) and the `fretting` program (`src/bin`).
// Validation writes `!(x > 0.0)` so that NaN is refused with the out-of-range values;
// `partial_cmp` would hide that.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// The kernels index several arrays by one node or DOF index, as the paper's equations do.
#![allow(clippy::needless_range_loop)]
pub mod analytic;
pub mod bulk;
#[cfg(feature = "capi")]
pub mod capi;
pub mod checkpoint;
pub mod condense;
pub mod convergence;
pub mod csr;
pub mod error;
pub mod fatigue;
pub mod fe;
pub mod halfspace;
pub mod hash;
pub mod host;
pub mod jump;
mod kernels;
pub mod laws;
pub mod mesh;
pub mod mirror;
pub mod model;
mod multifrontal;
pub mod newton;
pub mod ordering;
pub mod output;
pub mod plausibility;
pub mod program;
pub mod regime;
pub mod roughness;
pub mod run;
pub mod scene;
pub mod sizes;
pub mod state;
pub mod stepping;
pub mod subsurface;
pub mod summary;
pub mod surface;

pub use error::{Error, Result};

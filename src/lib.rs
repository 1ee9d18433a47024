//! `fretting`: three-dimensional quasi-static fretting problems (Signorini contact,
//! Coulomb friction, Archard wear against a rigid foundation) solved by the
//! augmented-Lagrangian / B-differentiable Newton method of Strömberg (1999).
//!
//! Data flows one way: [`mesh`] and [`fe`] (the body) with [`surface`] form a
//! [`model`] (built in code or from a [`scene`] file with its load [`program`]);
//! [`condense`] reduces it to the contact surface; [`stepping`] advances the state with
//! [`newton`] solving the [`laws`] of each increment.
pub mod bulk;
pub mod capi;
pub mod condense;
pub mod error;
pub mod fe;
pub mod halfspace;
pub mod laws;
pub mod mesh;
pub mod model;
pub mod newton;
pub mod output;
pub mod plot;
pub mod program;
pub mod run;
pub mod scene;
pub mod stepping;
pub mod study;
pub mod surface;

pub use error::{Error, Result};

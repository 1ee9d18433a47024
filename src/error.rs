//! One error type for the whole crate; the C ABI maps each kind to a status code.
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// Bad input: the message names the argument and what is wrong with it.
    InvalidInput(String),
    /// A value is NaN or infinite.
    NonFinite(String),
    /// The stiffness matrix could not be factorised (not positive definite, singular).
    Singular(String),
    /// An increment did not converge; the solver state is the last converged one.
    NotConverged(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidInput(m) => write!(f, "invalid input: {m}"),
            Error::NonFinite(m) => write!(f, "non-finite value: {m}"),
            Error::Singular(m) => write!(f, "singular system: {m}"),
            Error::NotConverged(m) => write!(f, "not converged: {m}"),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

/// `Err(InvalidInput)` built from a format string.
macro_rules! invalid {
    ($($arg:tt)*) => { Err($crate::error::Error::InvalidInput(format!($($arg)*))) };
}
pub(crate) use invalid;

/// Checks that every value of `v` is finite; `what` names the argument in the error.
pub fn check_finite(what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::NonFinite(format!("{what}[{i}] = {}", v[i]))),
    }
}

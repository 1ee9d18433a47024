//! One error type for the whole crate; the C ABI and the FMU each map it to their
//! status codes in one place.
use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Debug, Clone)]
pub enum Error {
    /// Bad input: the message names the argument and what is wrong with it.
    InvalidInput(String),
    /// A value is NaN or infinite.
    NonFinite(String),
    /// The stiffness matrix could not be factorised (not positive definite, singular).
    Singular(String),
    /// An increment did not converge or was rejected; the solver state is the last converged one.
    NotConverged(Box<Failure>),
    /// A file could not be read or written.
    Io { path: PathBuf, source: Arc<std::io::Error> },
}

/// Why an increment failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// Newton reached its iteration limit before the termination test.
    IterationLimit,
    /// The generalised Jacobian of eq. (12) is singular (the search direction is not finite).
    SingularJacobian,
    /// The residual became NaN or infinite.
    NonFinite,
    /// Newton met its tolerance, but the converged forces violate a contact condition
    /// with the displacement recomputed from them (see `stepping::Acceptance`).
    Rejected,
    /// The formulation cannot solve this model (the projected form with rigid modes).
    Unsupported,
    /// The contact reaches the edge of the contact patch (`stepping::EdgePolicy::Refuse`).
    PatchEdge,
}

impl FailureKind {
    fn describe(self) -> &'static str {
        match self {
            FailureKind::IterationLimit => "iteration limit reached before the tolerance",
            FailureKind::SingularJacobian => {
                "the Jacobian of eq. (12) is singular (search direction not finite)"
            }
            FailureKind::NonFinite => "the residual became non-finite",
            FailureKind::Rejected => "the converged increment violates the contact conditions",
            FailureKind::Unsupported => "the formulation does not handle this model",
            FailureKind::PatchEdge => "the contact reaches the edge of the contact patch",
        }
    }
}

/// A failed increment: what happened, where in the program, and Newton's last figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub kind: FailureKind,
    /// Increment (from 1) and cycle (0 outside cycles) of a scene's program, when known.
    pub increment: Option<usize>,
    pub cycle: Option<usize>,
    pub iterations: usize,
    pub line_search_reductions: usize,
    /// `|H|_2` at the last iterate (N).
    pub residual: f64,
    /// Nodes with the largest residual (or violation) at the last iterate.
    pub worst_nodes: Vec<usize>,
    /// What was violated or why (may be empty).
    pub detail: String,
    /// Where the last converged state was saved, when a run saved it.
    pub checkpoint: Option<PathBuf>,
}

impl Failure {
    pub fn new(kind: FailureKind) -> Failure {
        Failure {
            kind,
            increment: None,
            cycle: None,
            iterations: 0,
            line_search_reductions: 0,
            residual: f64::NAN,
            worst_nodes: vec![],
            detail: String::new(),
            checkpoint: None,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(k) = self.increment {
            write!(f, "increment {k} (cycle {}): ", self.cycle.unwrap_or(0))?;
        }
        write!(f, "{}", self.kind.describe())?;
        if !self.detail.is_empty() {
            write!(f, ": {}", self.detail)?;
        }
        write!(
            f,
            " after {} iterations and {} line-search reductions (|H| = {:.3e})",
            self.iterations, self.line_search_reductions, self.residual
        )?;
        if !self.worst_nodes.is_empty() {
            write!(f, "; largest residuals at nodes {:?}", self.worst_nodes)?;
        }
        if let Some(p) = &self.checkpoint {
            write!(f, "; the last converged state is in {}", p.display())?;
        }
        Ok(())
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidInput(m) => write!(f, "invalid input: {m}"),
            Error::NonFinite(m) => write!(f, "non-finite value: {m}"),
            Error::Singular(m) => write!(f, "singular system: {m}"),
            Error::NotConverged(x) => write!(f, "not converged: {x}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source.as_ref()),
            _ => None,
        }
    }
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io { path: path.into(), source: Arc::new(source) }
    }
    /// The same error with `context` (a file, a key) in front of its message.
    pub fn context(self, context: impl fmt::Display) -> Error {
        match self {
            Error::InvalidInput(m) => Error::InvalidInput(format!("{context}: {m}")),
            Error::NonFinite(m) => Error::NonFinite(format!("{context}: {m}")),
            Error::Singular(m) => Error::Singular(format!("{context}: {m}")),
            e => e,
        }
    }
    /// The failure of a not-converged increment.
    pub fn failure(&self) -> Option<&Failure> {
        match self {
            Error::NotConverged(f) => Some(f),
            _ => None,
        }
    }
}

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

/// Checks a scalar: `Err(NonFinite)` for NaN or infinity.
pub fn finite(what: &str, x: f64) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::NonFinite(format!("{what} = {x}")))
    }
}

//! One error type for the whole crate; the C ABI and the FMU each map it to their
//! status codes in one place.
use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Debug, Clone)]
pub enum Error {
    /// Bad input. `key` names it as the caller wrote it: a scene key (`contact.mu`,
    /// `program[2].to`), a C argument (`n_nodes`, `options.penalty`), an FMU variable, a
    /// checkpoint's field; `reason` says what is wrong.
    InvalidInput { key: String, reason: String },
    /// A value is NaN or infinite: `key` names it as `InvalidInput`'s does (`values[12]`).
    NonFinite { key: String, value: f64 },
    /// A matrix could not be factorised (not positive definite, singular): `what` names
    /// it (`K`, `the condensed matrix`), `reason` says where it broke down.
    Singular { what: String, reason: String },
    /// An increment did not converge or was rejected; the solver state is the last converged one.
    NotConverged(Box<Failure>),
    /// A file could not be read or written.
    Io { path: PathBuf, source: Arc<std::io::Error> },
    /// An error in the file `path` (a scene, a height map, a checkpoint).
    InFile { path: PathBuf, error: Box<Error> },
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
    /// Heavy wear: at a slipping node the wear per unit slip (`k p`, eq. 4) times `mu`
    /// (and `W_tt / W_nn`) passes 1, where a rise of pressure wears less, not more, and
    /// the increment's solution is no longer unique (`stepping::Solver`'s wear softening, docs/method.md "Heavy wear"),
    /// or Newton cannot follow the wear at all.
    WearCoupling,
    /// A prescribed tangential force exceeds what friction holds (`mu P`): under force
    /// control gross sliding has no quasi-static equilibrium.
    Sliding,
}

impl FailureKind {
    /// A stable name to match on (`iteration_limit`, `patch_edge`, ...).
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::IterationLimit => "iteration_limit",
            FailureKind::SingularJacobian => "singular_jacobian",
            FailureKind::NonFinite => "non_finite",
            FailureKind::Rejected => "rejected",
            FailureKind::Unsupported => "unsupported",
            FailureKind::PatchEdge => "patch_edge",
            FailureKind::WearCoupling => "wear_coupling",
            FailureKind::Sliding => "sliding",
        }
    }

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
            FailureKind::WearCoupling => {
                "the wear per unit slip is too large for a unique increment (heavy wear)"
            }
            FailureKind::Sliding => {
                "the prescribed tangential force exceeds what friction holds (mu P)"
            }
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
            Error::InvalidInput { key, reason } if key.is_empty() => {
                write!(f, "invalid input: {reason}")
            }
            Error::InvalidInput { key, reason } => write!(f, "invalid input: {key}: {reason}"),
            Error::NonFinite { key, value } => write!(f, "non-finite value: {key} = {value}"),
            Error::Singular { what, reason } => write!(f, "singular system: {what}: {reason}"),
            Error::NotConverged(x) => write!(f, "not converged: {x}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::InFile { path, error } => write!(f, "{}: {error}", path.display()),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source.as_ref()),
            Error::InFile { error, .. } => Some(error.as_ref()),
            _ => None,
        }
    }
}

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io { path: path.into(), source: Arc::new(source) }
    }
    /// Bad input named by `key` (see `InvalidInput`).
    pub fn invalid(key: impl fmt::Display, reason: impl Into<String>) -> Error {
        Error::InvalidInput { key: key.to_string(), reason: reason.into() }
    }
    /// The same error inside the table, argument or variable `prefix`: an input error's
    /// key becomes `prefix.key` (`prefix[i]` for an index key `[i]`), a singular
    /// matrix's name `prefix: what`, a failure's detail `prefix: detail`; an I/O error
    /// names its path already and is returned as it is.
    pub fn context(self, prefix: impl fmt::Display) -> Error {
        let join = |key: String| match key.as_bytes().first() {
            None => prefix.to_string(),
            Some(b'[') => format!("{prefix}{key}"),
            Some(_) => format!("{prefix}.{key}"),
        };
        match self {
            Error::InvalidInput { key, reason } => Error::InvalidInput { key: join(key), reason },
            Error::NonFinite { key, value } => Error::NonFinite { key: join(key), value },
            Error::Singular { what, reason } => {
                Error::Singular { what: format!("{prefix}: {what}"), reason }
            }
            Error::NotConverged(mut f) => {
                f.detail = if f.detail.is_empty() {
                    prefix.to_string()
                } else {
                    format!("{prefix}: {}", f.detail)
                };
                Error::NotConverged(f)
            }
            Error::InFile { path, error } => {
                Error::InFile { path, error: Box::new(error.context(prefix)) }
            }
            e @ Error::Io { .. } => e,
        }
    }
    /// The same error, found in the file `path`.
    pub fn in_file(self, path: impl Into<PathBuf>) -> Error {
        match self {
            e @ (Error::Io { .. } | Error::InFile { .. }) => e,
            e => Error::InFile { path: path.into(), error: Box::new(e) },
        }
    }
    /// The error without the file it was found in.
    pub fn root(&self) -> &Error {
        match self {
            Error::InFile { error, .. } => error.root(),
            e => e,
        }
    }
    /// The key of an input error (`InvalidInput`, `NonFinite`).
    pub fn key(&self) -> Option<&str> {
        match self.root() {
            Error::InvalidInput { key, .. } | Error::NonFinite { key, .. } if !key.is_empty() => {
                Some(key)
            }
            _ => None,
        }
    }
    /// What the error names, for a shell to report beside its message (the C ABI's
    /// `fretting_last_error_key`, the Python package's `FrettingError.key`): an input's
    /// key, the matrix that is singular, the file, or the failure's kind; empty when it
    /// names nothing.
    pub fn subject(&self) -> String {
        match (self.root(), self) {
            (Error::Singular { what, .. }, _) => what.clone(),
            (Error::Io { path, .. }, _) => path.display().to_string(),
            (Error::NotConverged(f), _) => f.kind.name().to_string(),
            (root, e) => match (root.key(), e) {
                (Some(key), _) => key.to_string(),
                (None, Error::InFile { path, .. }) => path.display().to_string(),
                (None, _) => String::new(),
            },
        }
    }
    /// A stable name of the error's kind (`invalid_input`, `non_finite`, `singular`,
    /// `not_converged`, `io`), of the error without its file.
    pub fn kind_name(&self) -> &'static str {
        match self.root() {
            Error::InvalidInput { .. } => "invalid_input",
            Error::NonFinite { .. } => "non_finite",
            Error::Singular { .. } => "singular",
            Error::NotConverged(_) => "not_converged",
            Error::Io { .. } | Error::InFile { .. } => "io",
        }
    }
    /// The failure of a not-converged increment.
    pub fn failure(&self) -> Option<&Failure> {
        match self.root() {
            Error::NotConverged(f) => Some(f),
            _ => None,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// `Err(InvalidInput)` of the key `$key` with the reason built from a format string.
macro_rules! invalid {
    ($key:expr, $($arg:tt)*) => { Err($crate::error::Error::invalid($key, format!($($arg)*))) };
}
pub(crate) use invalid;

/// Checks that every value of `v` is finite; `what` names the argument in the error.
pub fn check_finite(what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::NonFinite { key: format!("{what}[{i}]"), value: v[i] }),
    }
}

/// Checks a scalar: `Err(NonFinite)` for NaN or infinity.
pub fn finite(what: &str, x: f64) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::NonFinite { key: what.into(), value: x })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn context_composes_keys_as_the_caller_wrote_them() {
        let e = Error::invalid("mu", "negative").context("contact");
        assert_eq!(e.key(), Some("contact.mu"));
        assert_eq!(e.to_string(), "invalid input: contact.mu: negative");
        let e = check_finite("values", &[0.0, f64::NAN]).unwrap_err().context("patterns[2]");
        assert_eq!(e.key(), Some("patterns[2].values[1]"));
        let e = finite("increments", f64::INFINITY).unwrap_err().context("program[0]");
        assert_eq!(e.key(), Some("program[0].increments"));
        let e = Error::invalid("[3]", "out of range").context("program");
        assert_eq!(e.key(), Some("program[3]"));
        // A parse error has no key.
        assert_eq!(Error::invalid("", "line 2: expected `=`").key(), None);
    }

    #[test]
    fn context_keeps_what_it_cannot_key() {
        let e = Error::Singular { what: "K".into(), reason: "pivot 3".into() }.context("body");
        assert!(matches!(&e, Error::Singular { what, .. } if what == "body: K"), "{e}");
        let mut f = Failure::new(FailureKind::IterationLimit);
        f.iterations = 7;
        let e = Error::NotConverged(Box::new(f)).context("program[1]");
        let f = e.failure().unwrap();
        assert_eq!(
            (f.kind, f.iterations, f.detail.as_str()),
            (FailureKind::IterationLimit, 7, "program[1]")
        );
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = Error::io("a.csv", io).context("contact").in_file("b.toml");
        assert!(matches!(&e, Error::Io { path, .. } if path.as_os_str() == "a.csv"), "{e}");
    }

    #[test]
    fn an_error_in_a_file_keeps_its_key_and_kind() {
        let e = Error::invalid("spacing", "must be positive").in_file("map.csv").context("contact");
        assert_eq!(e.key(), Some("contact.spacing"));
        assert_eq!(e.to_string(), "map.csv: invalid input: contact.spacing: must be positive");
        let e = e.in_file("scene.toml");
        assert!(matches!(&e, Error::InFile { path, .. } if path.as_os_str() == "map.csv"), "{e}");
        let f =
            Error::NotConverged(Box::new(Failure::new(FailureKind::Rejected))).in_file("s.toml");
        assert_eq!(f.failure().map(|f| f.kind), Some(FailureKind::Rejected));
    }
}

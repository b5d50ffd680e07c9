//! The one error type of the engine: every user mistake names its argument.

use std::fmt;

/// An error from the engine. Every variant names what was wrong so that a
/// binding can show it to the user unchanged.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// An argument has an impossible value: `(argument, what was expected, what was given)`.
    InvalidArgument {
        /// Name of the argument (or scene key) at fault.
        arg: String,
        /// What the argument must be, and what it was.
        msg: String,
    },
    /// A handle (body, constraint, free variable) that does not belong to this world.
    UnknownHandle(String),
    /// A step produced a non-finite state; the world was rolled back.
    NonFinite(String),
    /// The run diverged (energy beyond what the external work allows, issue 9 §2); the world
    /// was rolled back to the last state that passed the check. The message names the
    /// quantity, its value, the step and time, and the largest stable step.
    Diverged(String),
}

impl Error {
    /// Shorthand for [`Error::InvalidArgument`].
    pub fn arg(arg: &str, msg: impl Into<String>) -> Self {
        Error::InvalidArgument { arg: arg.to_string(), msg: msg.into() }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidArgument { arg, msg } => write!(f, "{arg}: {msg}"),
            Error::UnknownHandle(msg) => write!(f, "{msg}"),
            Error::NonFinite(msg) | Error::Diverged(msg) => write!(f, "{msg}"),
        }
    }
}

impl std::error::Error for Error {}

/// Result alias of the engine.
pub type Result<T> = std::result::Result<T, Error>;

/// Check that `x` is finite, naming `arg` otherwise.
pub fn finite(arg: &str, x: f64) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::arg(arg, format!("must be finite, got {x}")))
    }
}

/// Check that every coordinate of `v` is finite.
pub fn finite3(arg: &str, v: [f64; 3]) -> Result<[f64; 3]> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(Error::arg(arg, format!("must be finite, got {v:?}")))
    }
}

/// Check that `x` is a curve parameter in `[0, 1]`.
pub fn unit(arg: &str, x: f64) -> Result<f64> {
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(Error::arg(arg, format!("must be in [0, 1], got {x}")))
    }
}

/// Check that `x` is finite and strictly positive.
pub fn positive(arg: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Error::arg(arg, format!("must be a finite number > 0, got {x}")))
    }
}

/// Check that `x` is finite and non-negative.
pub fn non_negative(arg: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(Error::arg(arg, format!("must be a finite number >= 0, got {x}")))
    }
}

//! Error type shared by the library and the command line.
//!
//! Every error carries a one-line message that names the file, line, field or value at fault.
//! The command line maps [`Error::exit_code`] to the process exit code: 2 for bad input and for
//! numerical failures a user must act on (e.g. forward kinematics that does not converge).

use std::fmt;

/// What went wrong, with a message meant for a person.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The input (file, option, field, value) is malformed or out of its domain.
    Input(String),
    /// A numerical procedure (e.g. forward-kinematics Newton iterations) failed to converge.
    NoConvergence(String),
    /// A file could not be read or written.
    Io(String),
}

impl Error {
    /// Shorthand for [`Error::Input`].
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Input(msg.into())
    }

    /// The process exit code for this error (always 2: the run could not answer the question).
    pub fn exit_code(&self) -> i32 {
        2
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input(m) => write!(f, "{m}"),
            Error::NoConvergence(m) => write!(f, "{m}"),
            Error::Io(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for Error {}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Reject NaN and infinities, naming the value's role in the message.
pub fn require_finite(value: f64, what: &str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::input(format!(
            "{what} must be a finite number, got {value}"
        )))
    }
}

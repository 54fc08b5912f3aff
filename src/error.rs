//! The library's error type: every user-facing failure says what, where and which value.

use std::path::PathBuf;

/// Errors returned by voronet's library functions (never panics on user input).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter is outside its valid range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    Param {
        name: &'static str,
        value: String,
        reason: String,
    },
    /// An input file has a malformed line or value.
    #[error("{path}:{line}: {message}", path = path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// Input data violates a precondition (duplicate seeds, points outside the box, ...).
    #[error("invalid input: {0}")]
    Input(String),
    /// A command-line flag with an invalid value (the message names the flag and the value).
    #[error("{0}")]
    Flag(String),
    /// An output path refused by the output policy (`crate::output`), or outputs in conflict.
    #[error("{0}")]
    Output(String),
    /// A bug: an internal consistency check failed (not the user's input).
    #[error("internal error (please report): {0}")]
    Internal(String),
    /// An I/O failure, with the path concerned. (The cause is printed in the message and not
    /// chained as a `source`, so it is not repeated by error reporters.)
    #[error("{}: {err}", path.display())]
    Io { path: PathBuf, err: std::io::Error },
}

/// Result alias used throughout the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Shorthand for a parameter error.
    pub fn param(name: &'static str, value: impl ToString, reason: impl Into<String>) -> Self {
        Error::Param {
            name,
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// Shorthand for an I/O error on a path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            err: source,
        }
    }
}

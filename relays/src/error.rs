//! The relays error type.

use grid_model::dynamics::sim::SimError;
use grid_model::GridError;

/// Errors of the protection layer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RelayError {
    /// The settings file is not valid TOML or has unknown or mistyped fields.
    #[error("relay settings: {0}")]
    Settings(String),
    /// A settings value is out of its range.
    #[error("relay settings: {field}: {message}")]
    InvalidSetting {
        /// Dotted name of the field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A line-limits file does not match the case or cannot be read.
    #[error("line limits: {0}")]
    Limits(String),
    /// Reading or writing a file failed.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error: in the message, so not also the error's `source()`, which
        /// would print it twice in a chain (`{:#}`).
        error: std::io::Error,
    },
    /// The network data are unusable.
    #[error(transparent)]
    Grid(#[from] GridError),
    /// The simulation failed for a reason other than a collapse (bad options).
    #[error(transparent)]
    Sim(#[from] SimError),
}

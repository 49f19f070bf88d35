//! The grid-model error type.

pub use crate::io::ParseError;

/// Errors returned by grid-model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GridError {
    /// A case or dynamic-data file could not be parsed.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// A file could not be read.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The underlying error: in the message, so not also the error's `source()`, which
        /// would print it twice in a chain (`{:#}`).
        error: std::io::Error,
    },
    /// The case is inconsistent (unknown bus reference, no buses, …).
    #[error("invalid case: {0}")]
    InvalidCase(String),
    /// Newton power flow did not converge.
    #[error("power flow did not converge in {iterations} iterations: max mismatch {max_mismatch:.3e} pu at bus {worst_bus}")]
    PowerFlowDiverged {
        /// Iterations done.
        iterations: usize,
        /// Largest mismatch at the last iterate, pu.
        max_mismatch: f64,
        /// External number of the bus with the largest mismatch.
        worst_bus: u32,
    },
    /// No bus is energised: no island has an in-service generator (a power flow needs one
    /// per island, on the swing bus or chosen as it).
    #[error("no in-service generator or swing bus: {buses} buses, {in_service} in-service generators on live buses; nothing to solve")]
    NoGeneration {
        /// Buses in the case.
        buses: usize,
        /// In-service generators on live buses (0 here).
        in_service: usize,
    },
    /// A sparse factorisation failed (singular Jacobian or Ybus).
    #[error("singular matrix in {context}")]
    Singular {
        /// Where it happened.
        context: String,
    },
}

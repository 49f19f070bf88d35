//! The error every parser reports: `file:line: field: what was expected`.

use std::fmt;
use std::path::PathBuf;

/// A parse error that names the file, the 1-based line and the field.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    /// File being read (`<input>` when parsing a string).
    pub file: PathBuf,
    /// 1-based line number (0 when the error concerns the whole file).
    pub line: usize,
    /// Field or record being read, e.g. `bus.VM` or `GENROU.H`.
    pub field: String,
    /// What was expected or what went wrong.
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}: {}: {}",
            self.file.display(),
            self.line,
            self.field,
            self.message
        )
    }
}

impl std::error::Error for ParseError {}

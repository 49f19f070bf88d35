//! Case-format detection: MATPOWER `.m` or PSS/E `.raw`.

use std::path::Path;

use crate::case::Case;
use crate::error::GridError;

/// The case formats gridswitch reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseFormat {
    /// MATPOWER version-2 `.m`.
    Matpower,
    /// PSS/E RAW.
    PsseRaw,
}

/// Guesses the format from the extension (`.m`, `.raw`, case-insensitive) or, failing that,
/// from the content (`function mpc` or `mpc.` means MATPOWER, anything else RAW).
pub fn detect_format(path: &Path, text: &str) -> CaseFormat {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("m") => CaseFormat::Matpower,
        Some("raw") => CaseFormat::PsseRaw,
        _ if text.contains("function mpc") || text.contains("mpc.") => CaseFormat::Matpower,
        _ => CaseFormat::PsseRaw,
    }
}

/// Reads a MATPOWER or PSS/E RAW case, choosing the parser with [`detect_format`].
pub fn read_case(path: impl AsRef<Path>) -> Result<Case, GridError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|error| GridError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let mut case = match detect_format(path, &text) {
        CaseFormat::Matpower => super::matpower::parse_matpower(&text, path)?,
        CaseFormat::PsseRaw => super::psse_raw::read_raw(path)?,
    };
    case.source = Some(path.to_path_buf());
    Ok(case)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_by_extension_then_content() {
        assert_eq!(detect_format(Path::new("a.M"), ""), CaseFormat::Matpower);
        assert_eq!(
            detect_format(Path::new("a.RAW"), "mpc."),
            CaseFormat::PsseRaw
        );
        assert_eq!(
            detect_format(Path::new("case"), "function mpc = x"),
            CaseFormat::Matpower
        );
        assert_eq!(
            detect_format(Path::new("case.txt"), "0, 100.0"),
            CaseFormat::PsseRaw
        );
    }
}

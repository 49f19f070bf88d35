//! MATPOWER version-2 case files (`.m`).

//! PSS/E DYR dynamic-data files.

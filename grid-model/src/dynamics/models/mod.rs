//! Dynamic device models, one per file.

//! PSS/E RAW files (v32–v35).

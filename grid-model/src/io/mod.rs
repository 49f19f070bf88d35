//! Readers for the files power-systems users have: MATPOWER `.m`, PSS/E RAW and DYR.
//! Every error names the file, the line and the field ([`ParseError`]).

pub mod detect;
pub mod dyr;
mod error;
pub mod matpower;
pub mod psse_raw;

pub use detect::read_case;
pub use error::ParseError;

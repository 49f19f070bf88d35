//! ras-policies: remedial action policies for gridswitch and the offline islanding levels
//! they use.
//!
//! - [`Policy`]: maps the simulation state (plus a small shared [`PolicyMemory`]) to
//!   actions; [`Noop`], [`LoadShedding`] (paper Eq. 1) and [`Islanding`] (next
//!   pre-computed level; [`Decision::Unavailable`] beyond the last, the paper's I*).
//! - [`IslandingLevels`]: recursive electrical-distance bisection balancing generation and
//!   load, and the JSON cut-set file users may supply instead.
//! - [`parse_policy_list`]: `noop,LS,LS(0.2),I` from a command line.
//!
//! ```
//! use ras_policies::{parse_policy_list, PolicySpec};
//! let specs = parse_policy_list("I,LS(0.2)").unwrap();
//! assert_eq!(specs[1], PolicySpec::LoadShedding { ratio: 0.2 });
//! assert_eq!(specs[1].name(), "LS(0.2)");
//! ```
#![deny(missing_docs)]

mod error;
mod islanding;
mod policy;
mod registry;

pub use error::{IslandingError, PolicyError, RegistryError};
pub use islanding::{
    BranchRef, IslandingFile, IslandingLevels, IslandingOptions, Level, LevelFile,
};
pub use policy::{
    load_is_operating, operational_load_mva, Decision, Islanding, LoadShedding, Noop, Policy,
    PolicyInput, PolicyMemory,
};
pub use registry::{build_policies, parse_policy_list, PolicySpec};

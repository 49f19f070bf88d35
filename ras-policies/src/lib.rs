//! ras-policies: remedial action policies for gridswitch and the offline islanding levels
//! they use.
//!
//! - [`Policy`]: maps the simulation state (plus a small shared [`PolicyMemory`]) to
//!   actions; [`Noop`], [`LoadShedding`] (paper Eq. 1), [`LocatedLoadShedding`] (only near
//!   low-voltage buses), [`GeneratorRejection`] (one unit in an over-frequency or
//!   over-voltage island), [`Islanding`] (next pre-computed level;
//!   [`Decision::Unavailable`] beyond the last, the paper's I*) and [`IslandingTo`]
//!   (straight to level k).
//! - [`IslandingLevels`]: recursive electrical-distance bisection balancing generation and
//!   load, and the JSON cut-set file users may supply instead.
//! - [`parse_policy_list`]: `noop,LS,LS(0.2),LSV,GR,I,I2` or `library` from a command line;
//!   [`build_policies`] expands `library` ([`library_specs`]) for the levels given.
//!
//! ```
//! use ras_policies::{parse_policy_list, PolicySpec};
//! let specs = parse_policy_list("I,LS(0.2)").unwrap();
//! assert_eq!(specs[1], PolicySpec::LoadShedding { ratio: 0.2 });
//! assert_eq!(specs[1].name(), "LS(0.2)");
//! // `library` is expanded once the number of islanding levels is known.
//! let lib = parse_policy_list("library").unwrap();
//! assert_eq!(lib, [PolicySpec::Library]);
//! assert_eq!(ras_policies::expand_policy_list(&lib, 2).unwrap().len(), 10);
//! ```
#![deny(missing_docs)]

mod error;
mod islanding;
mod located;
mod policy;
mod registry;
mod rejection;

pub use error::{IslandingError, PolicyError, RegistryError};
pub use islanding::{
    BranchRef, IslandingFile, IslandingLevels, IslandingOptions, Level, LevelFile,
};
pub use located::LocatedLoadShedding;
pub use policy::{
    load_is_operating, operational_load_mva, Decision, Islanding, IslandingTo, LoadShedding, Noop,
    Policy, PolicyInput, PolicyMemory,
};
pub use registry::{
    build_policies, expand_policy_list, library_specs, parse_policy_list, PolicySpec,
};
pub use rejection::{island_states, GeneratorRejection, IslandState};

//! Error types of ras-policies.

use grid_model::GridError;

/// Errors while evaluating or constructing a policy.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// A parameter is out of its range.
    #[error("policy {policy}: {message}")]
    InvalidParameter {
        /// The policy family.
        policy: String,
        /// What is wrong.
        message: String,
    },
    /// The simulation does not belong to the case (or to the islanding levels) given.
    #[error("policy {policy}: {message}")]
    CaseMismatch {
        /// The policy.
        policy: String,
        /// What does not match.
        message: String,
    },
}

/// Errors while parsing a policy list (`noop,LS,LS(0.2),I`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RegistryError {
    /// A name that is not a known policy.
    #[error(
        "unknown policy `{0}` (known: noop, LS, LS(R), LSV, LSV(R) with 0 < R < 1, GR, I, \
         I1, I2, … and library)"
    )]
    Unknown(String),
    /// A parameter that does not parse or is out of range.
    #[error("policy `{name}`: {message}")]
    BadParameter {
        /// The name as written.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// The same policy twice.
    #[error("policy `{0}` is listed twice")]
    Duplicate(String),
    /// An empty list or an empty item.
    #[error("empty policy name in `{0}`")]
    Empty(String),
    /// `I`, `I<k>` or `library` was asked for but no islanding levels were given.
    #[error(
        "policies `I`, `I<k>` and `library` need islanding levels (compute them or load a \
         cut-set file)"
    )]
    NoIslandingLevels,
    /// `I<k>` beyond the last islanding level.
    #[error("policy `{name}`: the islanding levels have only {levels} level(s)")]
    NoSuchLevel {
        /// The name, `I<k>`.
        name: String,
        /// Number of levels available.
        levels: usize,
    },
    /// A name listed besides `library` that `library` already holds.
    #[error("policy `{0}` is listed twice: `library` already holds it")]
    InLibrary(String),
    /// `library` given to [`PolicySpec::build`](crate::PolicySpec::build) unexpanded.
    #[error("`library` is a set of policies: expand it with `expand_policy_list` first")]
    NotExpanded,
}

/// Errors while computing, loading or validating islanding levels.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IslandingError {
    /// The base-case DC power flow failed.
    #[error("base-case DC power flow: {0}")]
    Grid(#[from] GridError),
    /// The cut-set file is not valid JSON of the expected shape.
    #[error("cut-set file: {0}")]
    Json(#[from] serde_json::Error),
    /// Options out of range.
    #[error("islanding options: {0}")]
    InvalidOptions(String),
    /// The case has no energised island with a machine.
    #[error("the case has no in-service machine: nothing to island")]
    NoMachine,
    /// A bus number the case does not have.
    #[error("level {level}: bus {bus} is not in the case")]
    UnknownBus {
        /// Level (1-based).
        level: usize,
        /// External bus number.
        bus: u32,
    },
    /// A branch the case does not have.
    #[error("level {level}: no branch {from}–{to}{} in the case", ckt_suffix(.ckt))]
    UnknownBranch {
        /// Level (1-based).
        level: usize,
        /// From bus number.
        from: u32,
        /// To bus number.
        to: u32,
        /// Circuit, if given.
        ckt: Option<String>,
    },
    /// Several circuits join the buses and none was named.
    #[error("level {level}: several branches join {from}–{to}: give `ckt`")]
    AmbiguousBranch {
        /// Level (1-based).
        level: usize,
        /// From bus number.
        from: u32,
        /// To bus number.
        to: u32,
    },
    /// The stated parts are not the islands the cut sets produce.
    #[error("level {level}: {detail}")]
    PartsMismatch {
        /// Level (1-based).
        level: usize,
        /// Which part differs and how.
        detail: String,
    },
    /// A stated part has no in-service machine.
    #[error("level {level}: the part containing bus {bus} has no in-service machine")]
    PartWithoutMachine {
        /// Level (1-based).
        level: usize,
        /// External number of the part's first bus.
        bus: u32,
    },
    /// Levels refer to bus or branch indices the case does not have.
    #[error("islanding levels do not belong to this case: {0}")]
    CaseMismatch(String),
}

fn ckt_suffix(ckt: &Option<String>) -> String {
    ckt.as_ref()
        .map(|c| format!(" ckt {c}"))
        .unwrap_or_default()
}

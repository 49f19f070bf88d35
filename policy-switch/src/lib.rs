//! policy-switch: the MDP simulator over the protected grid simulation, reward and value
//! (paper Eq. 4–5), base-policy rollouts, the policy-switching engine (Eq. 3) and the full
//! enumeration of policy sequences (Table 2).
//!
//! A [`World`] holds what is fixed (case, model, relays, policy set, settings); a
//! [`Worker`] holds one simulation and its relays and is reused across stages; an
//! [`MdpState`] is a snapshot of everything that evolves. Rollouts run in parallel with
//! rayon, one worker per thread, and faer runs sequentially inside each.
#![deny(missing_docs)]

mod budget;
mod enumerate;
mod error;
mod experiment;
mod gain;
mod mdp;
mod network;
mod process;
mod reward;
mod rollout;
mod sweep;
mod switching;
mod timeline;

pub use budget::{estimate_with, Budget, HALVING_FIRST};
pub use enumerate::{enumerate, Cell, Sequence};
pub use error::SwitchError;
pub use experiment::{
    run_experiments, EnumeratedSequence, EnumerationCheck, Experiment, Report, StageRow,
};
pub use gain::{
    band_broke, is_decision, outcome_key, summarise, whole_set, GainSummary, LevelGain,
    VersusFixed, STRICT_GAIN,
};
pub use mdp::{
    Exogenous, MdpConfig, MdpState, StageAction, StageRecord, Step, StreamKey, Worker, World,
    WorldSpec, NONE,
};
pub use network::NetworkState;
pub use process::Mdp;
pub use reward::{counted_load_mva, stage_reward, terminal_reward, value, ValueKind};
pub use rollout::{estimate, rollout, rollout_states, Estimate, Rollout, RolloutStates};
pub use sweep::{
    at_points, branch_id, contingency_list, failed_point_record, merge_records, pending,
    read_records, run_contingency, run_sweep, trip_events, BaseLookup, Contingency, ContingencySet,
    ExperimentRecord, JsonlWriter, MergeCheck, OperatingPoint, OutcomeType, Shard, StageSummary,
    SweepBase, SweepBases, SweepConfig, SweepError, SweepRecord,
};
pub use switching::{
    argmax, switch, switch_from, switch_known, DecisionRecord, SwitchConfig, SwitchRun,
};
pub use timeline::{replay, replay_states, TimelinePoint};

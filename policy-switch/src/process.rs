//! The decision-process interface the rollout and switching engines work on. [`World`]
//! (the protected grid simulation) implements it; tests implement it on toy processes
//! whose optimal switching is known.

use crate::error::SwitchError;
use crate::mdp::{MdpState, StageRecord, Step, StreamKey, Worker, World};

/// A finite-horizon decision process with a fixed policy set.
pub trait Mdp: Sync {
    /// A state (a snapshot: cheap to clone).
    type State: Clone + Send + Sync;
    /// Per-thread machinery that runs stages.
    type Worker: Send;
    /// What one stage reports.
    type Record: Clone + Send;

    /// A fresh worker.
    fn new_worker(&self) -> Result<Self::Worker, SwitchError>;
    /// Number of policies.
    fn n_policies(&self) -> usize;
    /// Name of policy `p`.
    fn policy_name(&self, p: usize) -> String;
    /// Stages in the horizon.
    fn horizon(&self) -> usize;
    /// Stages done in `s`.
    fn stage(&self, s: &Self::State) -> usize;
    /// Time of `s` (s; the stage index for processes without a clock).
    fn time(&self, s: &Self::State) -> f64 {
        self.stage(s) as f64
    }
    /// Whether nothing is left to decide in `s` (goal reached or system lost).
    fn is_terminal(&self, s: &Self::State) -> bool;
    /// Whether the process draws random numbers (otherwise one rollout is exact).
    fn is_stochastic(&self) -> bool;
    /// Offers `s` to policy `p` for one stage.
    fn advance(
        &self,
        w: &mut Self::Worker,
        s: &Self::State,
        p: usize,
        stream: Option<StreamKey>,
    ) -> Result<Step<Self::State, Self::Record>, SwitchError>;
    /// Value of the stages `records` run from `s0`.
    fn value(&self, s0: &Self::State, records: &[Self::Record]) -> f64;
    /// Whether a policy must decide in `s` (for [`World`]: the band is broken). Where it
    /// need not, the stage runs through [`Mdp::idle`]. Default: always.
    fn needs_action(&self, _s: &Self::State) -> bool {
        true
    }
    /// Runs one stage from `s` with no remedial action. The default has no such stage
    /// ([`Step::NotNeeded`]: the trajectory ends there).
    fn idle(
        &self,
        _w: &mut Self::Worker,
        _s: &Self::State,
        _stream: Option<StreamKey>,
    ) -> Result<Step<Self::State, Self::Record>, SwitchError> {
        Ok(Step::NotNeeded)
    }
    /// Name of the policy that acted in a stage (`"none"` when nothing did).
    fn record_policy(&self, _r: &Self::Record) -> Option<String> {
        None
    }
}

impl Mdp for World {
    type State = MdpState;
    type Worker = Worker;
    type Record = StageRecord;

    fn new_worker(&self) -> Result<Worker, SwitchError> {
        self.worker()
    }

    fn n_policies(&self) -> usize {
        self.policies().len()
    }

    fn policy_name(&self, p: usize) -> String {
        self.policies()[p].name()
    }

    fn horizon(&self) -> usize {
        self.config().stages
    }

    fn stage(&self, s: &MdpState) -> usize {
        s.stage
    }

    fn time(&self, s: &MdpState) -> f64 {
        s.outcome.t
    }

    fn is_terminal(&self, s: &MdpState) -> bool {
        s.outcome.collapsed || s.served_mva() <= 0.0
    }

    fn needs_action(&self, s: &MdpState) -> bool {
        !s.outcome.band_ok
    }

    fn is_stochastic(&self) -> bool {
        self.config().exogenous.is_on()
    }

    fn advance(
        &self,
        w: &mut Worker,
        s: &MdpState,
        p: usize,
        stream: Option<StreamKey>,
    ) -> Result<Step<MdpState, StageRecord>, SwitchError> {
        self.step(w, s, p, stream)
    }

    fn value(&self, s0: &MdpState, records: &[StageRecord]) -> f64 {
        self.value_of(s0, records)
    }

    fn idle(
        &self,
        w: &mut Worker,
        s: &MdpState,
        stream: Option<StreamKey>,
    ) -> Result<Step<MdpState, StageRecord>, SwitchError> {
        World::idle(self, w, s, stream)
    }

    fn record_policy(&self, r: &StageRecord) -> Option<String> {
        Some(r.policy.clone())
    }
}

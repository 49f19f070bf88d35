//! Policy switching (paper Eq. 3): at every dispatch time, estimate each base policy's
//! value from the current state and act like the best one for one interval.

use crate::budget::{estimate_with, Budget};
use crate::error::SwitchError;
use crate::mdp::{Step, StreamKey, NONE};
use crate::process::Mdp;
use crate::rollout::{summarise, Estimate, RolloutStates};

/// Rollout settings of the switching engine.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SwitchConfig {
    /// Rollouts per policy and decision (used only when the MDP is stochastic).
    pub rollouts: usize,
    /// Seed of every random stream.
    pub seed: u64,
    /// How the rollouts of a decision are spent across the policies.
    pub budget: Budget,
}

impl Default for SwitchConfig {
    fn default() -> Self {
        SwitchConfig {
            rollouts: 8,
            seed: 1,
            budget: Budget::Uniform,
        }
    }
}

/// One decision of the engine.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DecisionRecord {
    /// Dispatch time, s.
    pub t: f64,
    /// Stage index (0-based).
    pub stage: usize,
    /// The estimates, in policy-set order.
    pub estimates: Vec<Estimate>,
    /// The chosen policy (`None` only for an empty policy set).
    pub chosen: Option<String>,
}

/// The trajectory the engine produced.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SwitchRun<R = crate::mdp::StageRecord> {
    /// Policies applied, one per stage (`"none"` where nothing acted).
    pub path: Vec<String>,
    /// The stages as they happened.
    pub stages: Vec<R>,
    /// Every decision with its estimates.
    pub decisions: Vec<DecisionRecord>,
    /// Value of the trajectory.
    pub value: f64,
}

impl<R> SwitchRun<R> {
    fn empty() -> Self {
        SwitchRun {
            path: Vec::new(),
            stages: Vec::new(),
            decisions: Vec::new(),
            value: 0.0,
        }
    }
}

/// Seed of the rollouts of decision `stage`, distinct from the real trajectory's streams.
fn decision_seed(seed: u64, stage: usize) -> u64 {
    seed.wrapping_add(0xA076_1D64_78BD_642F_u64.wrapping_mul(stage as u64 + 1))
}

/// Runs policy switching over the policies `set` (indices into the world's policy list)
/// from `s0` to the horizon. The "real" system draws its exogenous effects from stream
/// `u64::MAX` of the seed, which no rollout uses.
pub fn switch<M: Mdp>(
    mdp: &M,
    w: &mut M::Worker,
    s0: &M::State,
    set: &[usize],
    cfg: &SwitchConfig,
) -> Result<SwitchRun<M::Record>, SwitchError> {
    switch_from(mdp, w, s0, set, cfg, None)
}

/// [`switch`] with the estimates of the first decision already known (one per policy of
/// `set`, in order) — in a deterministic process they are the base policies' own rollouts
/// from `s0`, which a caller that ran them need not pay for twice.
pub fn switch_from<M: Mdp>(
    mdp: &M,
    w: &mut M::Worker,
    s0: &M::State,
    set: &[usize],
    cfg: &SwitchConfig,
    first: Option<Vec<Estimate>>,
) -> Result<SwitchRun<M::Record>, SwitchError> {
    if first.as_ref().is_some_and(|f| f.len() != set.len()) {
        return Err(SwitchError::Config(
            "first-decision estimates do not match the policy set".into(),
        ));
    }
    let mut run = SwitchRun::empty();
    continue_switch(mdp, w, s0, s0.clone(), set, cfg, first, &mut run)?;
    Ok(run)
}

/// [`switch`] in a deterministic process whose base policies' rollouts from `s0` are known
/// (one per policy of `set`, with the state after each stage, as
/// [`crate::rollout::rollout_states`] returns them). The first decision takes their values;
/// the chosen policy's trajectory is then the real one until a state needs a decision
/// again, so those stages are taken from its rollout instead of being simulated twice.
pub fn switch_known<M: Mdp>(
    mdp: &M,
    w: &mut M::Worker,
    s0: &M::State,
    set: &[usize],
    cfg: &SwitchConfig,
    known: &[RolloutStates<M::Record, M::State>],
) -> Result<SwitchRun<M::Record>, SwitchError> {
    if known.len() != set.len() || mdp.is_stochastic() {
        return Err(SwitchError::Config(
            "known rollouts need a deterministic process and one rollout per policy".into(),
        ));
    }
    let estimates: Vec<Estimate> = set
        .iter()
        .zip(known)
        .map(|(&p, (r, _))| summarise(mdp.policy_name(p), &[r.value]))
        .collect();
    let best = argmax(&estimates);
    let needs = mdp.needs_action(s0) && !mdp.is_terminal(s0) && mdp.stage(s0) < mdp.horizon();
    let (Some(k), true) = (best, needs) else {
        return switch_from(mdp, w, s0, set, cfg, Some(estimates));
    };
    let mut run = SwitchRun::empty();
    run.decisions.push(DecisionRecord {
        t: mdp.time(s0),
        stage: mdp.stage(s0),
        chosen: Some(estimates[k].policy.clone()),
        estimates,
    });
    let (r, states) = &known[k];
    let mut s = s0.clone();
    for (j, (record, next)) in r.stages.iter().zip(states).enumerate() {
        if j > 0 && mdp.needs_action(&s) {
            break;
        }
        let decided = (j == 0).then(|| mdp.policy_name(set[k]));
        run.path.push(stage_name(mdp, record, decided));
        run.stages.push(record.clone());
        s = next.clone();
    }
    continue_switch(mdp, w, s0, s, set, cfg, None, &mut run)?;
    Ok(run)
}

/// The switching loop from `s` (reached from `s0` along `run`) to the horizon; sets the
/// value of `run`.
#[allow(clippy::too_many_arguments)]
fn continue_switch<M: Mdp>(
    mdp: &M,
    w: &mut M::Worker,
    s0: &M::State,
    mut s: M::State,
    set: &[usize],
    cfg: &SwitchConfig,
    mut first: Option<Vec<Estimate>>,
    run: &mut SwitchRun<M::Record>,
) -> Result<(), SwitchError> {
    let real = StreamKey {
        seed: cfg.seed,
        rollout: u64::MAX,
    };
    while mdp.stage(&s) < mdp.horizon() && !mdp.is_terminal(&s) {
        let stage = mdp.stage(&s);
        let step = if mdp.needs_action(&s) {
            let known = first.take().filter(|_| stage == mdp.stage(s0));
            decide(mdp, w, &s, set, cfg, known, real, &mut run.decisions)?
        } else {
            mdp.idle(w, &s, Some(real))?
        };
        let Step::Advanced(next, record) = step else {
            break;
        };
        let decided = run
            .decisions
            .last()
            .filter(|d| d.stage == stage)
            .and_then(|d| d.chosen.clone());
        run.path.push(stage_name(mdp, &record, decided));
        run.stages.push(record);
        s = *next;
    }
    run.value = mdp.value(s0, &run.stages);
    Ok(())
}

/// The path entry of a stage: the policy its record names, or, for a process whose records
/// do not name one, the policy decided for it; `"none"` when neither.
fn stage_name<M: Mdp>(mdp: &M, record: &M::Record, decided: Option<String>) -> String {
    mdp.record_policy(record)
        .or(decided)
        .unwrap_or_else(|| NONE.into())
}

/// One decision at `s`: estimates every policy of `set` (or takes the known ones), records
/// the decision and runs the stage of the best policy; should the chosen policy find
/// nothing to do on the real trajectory, the stage runs with no action.
#[allow(clippy::too_many_arguments)]
fn decide<M: Mdp>(
    mdp: &M,
    w: &mut M::Worker,
    s: &M::State,
    set: &[usize],
    cfg: &SwitchConfig,
    known: Option<Vec<Estimate>>,
    real: StreamKey,
    decisions: &mut Vec<DecisionRecord>,
) -> Result<Step<M::State, M::Record>, SwitchError> {
    let stage = mdp.stage(s);
    let estimates = match known {
        Some(known) => known,
        None => estimate_with(
            mdp,
            s,
            set,
            cfg.rollouts,
            decision_seed(cfg.seed, stage),
            cfg.budget,
        )?,
    };
    let best = argmax(&estimates);
    decisions.push(DecisionRecord {
        t: mdp.time(s),
        stage,
        chosen: best.map(|k| estimates[k].policy.clone()),
        estimates,
    });
    match best {
        Some(k) => match mdp.advance(w, s, set[k], Some(real))? {
            Step::Unavailable => mdp.idle(w, s, Some(real)),
            step => Ok(step),
        },
        None => mdp.idle(w, s, Some(real)),
    }
}

/// Index of the estimate with the largest mean (the first on ties), among those with the
/// most rollouts (a policy a rollout budget dropped early has fewer); `None` when empty.
pub fn argmax(estimates: &[Estimate]) -> Option<usize> {
    let full = estimates.iter().map(|e| e.rollouts).max()?;
    let mut best: Option<usize> = None;
    for (k, e) in estimates.iter().enumerate() {
        if e.rollouts == full && best.is_none_or(|b| e.mean > estimates[b].mean) {
            best = Some(k);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(mean: f64, rollouts: usize) -> Estimate {
        Estimate {
            policy: String::new(),
            mean,
            std: 0.0,
            rollouts,
        }
    }

    #[test]
    fn argmax_prefers_full_estimates_and_keeps_the_first_tie() {
        assert_eq!(argmax(&[est(0.3, 4), est(0.9, 2), est(0.5, 4)]), Some(2));
        assert_eq!(argmax(&[est(0.5, 1), est(0.5, 1)]), Some(0));
        assert_eq!(argmax(&[]), None);
    }
}

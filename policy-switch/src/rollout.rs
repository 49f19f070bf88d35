//! Base-policy rollouts and value estimates. A rollout runs to the horizon: at every
//! dispatch time where the band is broken the policy acts; where the band holds, or the
//! policy has no action left, the stage runs under protection alone. It ends early only
//! when the system collapses or blacks out.

use rayon::prelude::*;

use crate::error::SwitchError;
use crate::mdp::{Step, StreamKey};
use crate::process::Mdp;

/// One rollout of one policy.
#[derive(Debug, Clone)]
pub struct Rollout<R> {
    /// Stages simulated.
    pub stages: Vec<R>,
    /// Its value (see [`crate::ValueKind`]).
    pub value: f64,
}

/// Runs policy `p` from `s0` to the horizon. A policy with no action in a state lets that
/// stage run under protection alone ("wait until p applies"), so its value, and what
/// switching may choose, includes the actions it takes later.
pub fn rollout<M: Mdp>(
    mdp: &M,
    w: &mut M::Worker,
    s0: &M::State,
    p: usize,
    stream: Option<StreamKey>,
) -> Result<Rollout<M::Record>, SwitchError> {
    Ok(rollout_states(mdp, w, s0, p, stream)?.0)
}

/// A rollout with the state after each of its stages.
pub type RolloutStates<R, S> = (Rollout<R>, Vec<S>);

/// [`rollout`], also returning the state after each stage (for a caller that continues
/// from them).
pub fn rollout_states<M: Mdp>(
    mdp: &M,
    w: &mut M::Worker,
    s0: &M::State,
    p: usize,
    stream: Option<StreamKey>,
) -> Result<RolloutStates<M::Record, M::State>, SwitchError> {
    let mut states = Vec::new();
    let mut stages = Vec::new();
    let mut s = s0.clone();
    while mdp.stage(&s) < mdp.horizon() && !mdp.is_terminal(&s) {
        let step = if mdp.needs_action(&s) {
            match mdp.advance(w, &s, p, stream)? {
                // No action now (GR with no over-frequency island, I past its last
                // level): the stage runs under protection alone and the policy acts again
                // once it has something to do.
                Step::Unavailable => mdp.idle(w, &s, stream)?,
                step => step,
            }
        } else {
            mdp.idle(w, &s, stream)?
        };
        match step {
            Step::Advanced(next, record) => {
                stages.push(record);
                states.push((*next).clone());
                s = *next;
            }
            Step::NotNeeded | Step::Unavailable | Step::Collapsed => break,
        }
    }
    let value = mdp.value(s0, &stages);
    Ok((Rollout { stages, value }, states))
}

/// The estimate of one policy's value from a state.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// Policy name.
    pub policy: String,
    /// Mean rollout value.
    pub mean: f64,
    /// Sample standard deviation of the rollout values (0 for one rollout).
    pub std: f64,
    /// Rollouts used.
    pub rollouts: usize,
}

/// Estimates every policy in `policies` from `s` with `m` rollouts each, in parallel.
/// Rollout `r` of every policy uses the stream `(seed, r)`: common random numbers. Without
/// exogenous randomness the process is deterministic and one rollout per policy is exact.
pub fn estimate<M: Mdp>(
    mdp: &M,
    s: &M::State,
    policies: &[usize],
    m: usize,
    seed: u64,
) -> Result<Vec<Estimate>, SwitchError> {
    let m = if mdp.is_stochastic() { m.max(1) } else { 1 };
    let tasks: Vec<(usize, usize)> = policies
        .iter()
        .flat_map(|&p| (0..m).map(move |r| (p, r)))
        .collect();
    let mut results = run_rollouts(mdp, s, &tasks, seed)?.into_iter();
    let mut out = Vec::with_capacity(policies.len());
    for &p in policies {
        let values: Vec<f64> = results.by_ref().take(m).map(|r| r.value).collect();
        out.push(summarise(mdp.policy_name(p), &values));
    }
    Ok(out)
}

/// Runs the rollouts `tasks` (pairs of policy and rollout number) from `s` in parallel, one
/// worker per thread; rollout `r` uses the stream `(seed, r)` when the process is
/// stochastic. The results are in task order, whatever the thread count.
pub(crate) fn run_rollouts<M: Mdp>(
    mdp: &M,
    s: &M::State,
    tasks: &[(usize, usize)],
    seed: u64,
) -> Result<Vec<Rollout<M::Record>>, SwitchError> {
    let stochastic = mdp.is_stochastic();
    let results: Vec<Result<Rollout<M::Record>, SwitchError>> = tasks
        .par_iter()
        .map_init(
            || mdp.new_worker(),
            |w, &(p, r)| {
                let w = w.as_mut().map_err(|e| SwitchError::Config(e.to_string()))?;
                let key = stochastic.then_some(StreamKey {
                    seed,
                    rollout: r as u64,
                });
                rollout(mdp, w, s, p, key)
            },
        )
        .collect();
    // The first error in task order, not the first to happen.
    results.into_iter().collect()
}

/// The estimate of a policy from its rollout values.
pub(crate) fn summarise(policy: String, values: &[f64]) -> Estimate {
    let (mean, std) = mean_std(values);
    Estimate {
        policy,
        mean,
        std,
        rollouts: values.len(),
    }
}

/// Mean and sample standard deviation (0 for fewer than two values).
pub(crate) fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

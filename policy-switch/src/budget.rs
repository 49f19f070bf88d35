//! Rollout budgets of one decision: uniform allocation (every policy gets the M rollouts) or
//! successive halving across the policies with common random numbers.
//!
//! Halving runs rollouts `0..m0` of every policy, then repeatedly drops the policies the
//! leader (largest mean) beats with confidence and doubles the survivors' rollouts, until
//! one policy is left or the survivors have M. Rollout `r` of every policy still uses the
//! stream `(seed, r)`, so the differences to the leader are paired; which rollouts run
//! depends only on their values, never on timing, so the result is the same at any thread
//! count. A policy is dropped when the mean paired difference `d̄` over the `m` common
//! rollouts exceeds the one-sided 97.5 % Student-t bound `t(m−1)·s_d/√m` (`s_d` the sample
//! standard deviation of the differences), or when every difference is exactly 0 (a tie the
//! argmax would break for the leader anyway).

use std::fmt;
use std::str::FromStr;

use crate::error::SwitchError;
use crate::process::Mdp;
use crate::rollout::{estimate, mean_std, run_rollouts, summarise, Estimate};

/// Rollouts of every policy in the first round of halving unless `halving:N` says otherwise.
pub const HALVING_FIRST: usize = 4;

/// How the M rollouts per policy of a decision are spent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum Budget {
    /// M rollouts for every policy (`uniform`).
    #[default]
    Uniform,
    /// Successive halving starting at `first` rollouts per policy (`halving` or
    /// `halving:N`).
    Halving {
        /// Rollouts of every policy in the first round.
        first: usize,
    },
}

impl fmt::Display for Budget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Budget::Uniform => write!(f, "uniform"),
            Budget::Halving { first } => write!(f, "halving:{first}"),
        }
    }
}

impl FromStr for Budget {
    type Err = SwitchError;

    fn from_str(s: &str) -> Result<Self, SwitchError> {
        let bad = || {
            SwitchError::Config(format!(
                "rollout budget `{s}`: expected uniform, halving or halving:N with N ≥ 1"
            ))
        };
        match s.trim() {
            "uniform" => Ok(Budget::Uniform),
            "halving" => Ok(Budget::Halving {
                first: HALVING_FIRST,
            }),
            other => match other.strip_prefix("halving:").map(str::parse::<usize>) {
                Some(Ok(first)) if first > 0 => Ok(Budget::Halving { first }),
                _ => Err(bad()),
            },
        }
    }
}

impl From<Budget> for String {
    fn from(b: Budget) -> String {
        b.to_string()
    }
}

impl TryFrom<String> for Budget {
    type Error = SwitchError;

    fn try_from(s: String) -> Result<Self, SwitchError> {
        s.parse()
    }
}

/// Estimates every policy in `policies` from `s` with at most `m` rollouts each, spent as
/// `budget` says ([`estimate`] for [`Budget::Uniform`]). Under halving a dropped policy's
/// estimate has fewer rollouts than the survivors'; [`crate::argmax`] picks among the
/// policies with the most rollouts.
pub fn estimate_with<M: Mdp>(
    mdp: &M,
    s: &M::State,
    policies: &[usize],
    m: usize,
    seed: u64,
    budget: Budget,
) -> Result<Vec<Estimate>, SwitchError> {
    match budget {
        Budget::Halving { first } if mdp.is_stochastic() && policies.len() > 1 => {
            halving(mdp, s, policies, m.max(1), first.max(1), seed)
        }
        _ => estimate(mdp, s, policies, m, seed),
    }
}

fn halving<M: Mdp>(
    mdp: &M,
    s: &M::State,
    policies: &[usize],
    m: usize,
    first: usize,
    seed: u64,
) -> Result<Vec<Estimate>, SwitchError> {
    let n = policies.len();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); n];
    let mut alive: Vec<usize> = (0..n).collect();
    let (mut done, mut target) = (0, first.min(m));
    loop {
        let tasks: Vec<(usize, usize)> = alive
            .iter()
            .flat_map(|&k| (done..target).map(move |r| (policies[k], r)))
            .collect();
        let owners = alive.iter().flat_map(|&k| (done..target).map(move |_| k));
        for (k, r) in owners.zip(run_rollouts(mdp, s, &tasks, seed)?) {
            values[k].push(r.value);
        }
        done = target;
        alive = survivors(&values, &alive);
        if alive.len() <= 1 || done >= m {
            break;
        }
        target = (2 * done).min(m);
    }
    Ok((0..n)
        .map(|k| summarise(mdp.policy_name(policies[k]), &values[k]))
        .collect())
}

/// The policies of `alive` (ascending) that the leader does not beat with confidence. All
/// of them have the same number of values.
fn survivors(values: &[Vec<f64>], alive: &[usize]) -> Vec<usize> {
    let mean = |k: usize| mean_std(&values[k]).0;
    let mut leader: Option<usize> = None;
    for &k in alive {
        if leader.is_none_or(|l| mean(k) > mean(l)) {
            leader = Some(k);
        }
    }
    let Some(l) = leader else {
        return Vec::new();
    };
    alive
        .iter()
        .copied()
        .filter(|&k| k == l || !beaten(&values[l], &values[k]))
        .collect()
}

/// Whether `leader` beats `other` with confidence on their common rollouts.
fn beaten(leader: &[f64], other: &[f64]) -> bool {
    let d: Vec<f64> = leader.iter().zip(other).map(|(a, b)| a - b).collect();
    if d.len() < 2 {
        return false;
    }
    if d.iter().all(|&x| x == 0.0) {
        return true;
    }
    let (mean, sd) = mean_std(&d);
    mean > t975(d.len() - 1) * sd / (d.len() as f64).sqrt()
}

/// One-sided 97.5 % quantile of Student's t with `df` degrees of freedom (the 30-df value
/// beyond, which errs on the cautious side).
fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    T[df.clamp(1, T.len()) - 1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::{Step, StreamKey};
    use crate::switching::argmax;
    use rand::Rng;

    /// One stage; policy p ends at `mu[p] + common + own[p]` where `common` is a draw every
    /// policy shares on a stream (common random numbers) and `own` a smaller private draw.
    struct Bandit {
        mu: Vec<f64>,
    }

    impl Mdp for Bandit {
        type State = usize;
        type Worker = ();
        type Record = f64;

        fn new_worker(&self) -> Result<(), SwitchError> {
            Ok(())
        }
        fn n_policies(&self) -> usize {
            self.mu.len()
        }
        fn policy_name(&self, p: usize) -> String {
            format!("p{p}")
        }
        fn horizon(&self) -> usize {
            1
        }
        fn stage(&self, s: &usize) -> usize {
            *s
        }
        fn is_terminal(&self, _: &usize) -> bool {
            false
        }
        fn is_stochastic(&self) -> bool {
            true
        }
        fn advance(
            &self,
            _: &mut (),
            s: &usize,
            p: usize,
            stream: Option<StreamKey>,
        ) -> Result<Step<usize, f64>, SwitchError> {
            let mut rng = stream.map(|k| k.rng(*s));
            let mut draw = || rng.as_mut().map_or(0.0, |g| g.gen::<f64>() - 0.5);
            let common = 4.0 * draw();
            let own: Vec<f64> = (0..self.mu.len()).map(|_| 0.2 * draw()).collect();
            Ok(Step::Advanced(
                Box::new(s + 1),
                self.mu[p] + common + own[p],
            ))
        }
        fn value(&self, _: &usize, records: &[f64]) -> f64 {
            records.last().copied().unwrap_or(0.0)
        }
    }

    const HALVING: Budget = Budget::Halving { first: 4 };

    #[test]
    fn halving_picks_the_best_policy_with_fewer_rollouts() {
        let mdp = Bandit {
            mu: vec![0.0, 1.0, 0.5, 0.9, 0.2, 0.95],
        };
        let all: Vec<usize> = (0..6).collect();
        let uniform = estimate_with(&mdp, &0, &all, 32, 3, Budget::Uniform).unwrap();
        let halved = estimate_with(&mdp, &0, &all, 32, 3, HALVING).unwrap();
        assert_eq!(argmax(&uniform), Some(1));
        assert_eq!(argmax(&halved), Some(1));
        let used = |e: &[Estimate]| e.iter().map(|e| e.rollouts).sum::<usize>();
        assert_eq!(used(&uniform), 6 * 32);
        assert!(used(&halved) < used(&uniform) / 2, "{}", used(&halved));
        // The clear losers go after the first round; the best runs the most rollouts.
        assert_eq!(halved[0].rollouts, 4);
        assert_eq!(halved[4].rollouts, 4);
        assert!(halved.iter().all(|e| e.rollouts <= halved[1].rollouts));
        // Common random numbers: a dropped policy's rollouts are uniform's first ones.
        let first4 = estimate_with(&mdp, &0, &[0], 4, 3, Budget::Uniform).unwrap();
        assert_eq!(halved[0], first4[0]);
    }

    #[test]
    fn halving_is_identical_at_one_and_two_threads() {
        let mdp = Bandit {
            mu: vec![0.0, 1.0, 0.97, 0.9],
        };
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| estimate_with(&mdp, &0, &[0, 1, 2, 3], 16, 11, HALVING).unwrap())
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a, b);
        assert!(a.iter().any(|e| e.rollouts > 4), "a second round ran");
    }

    #[test]
    fn exact_ties_go_early() {
        let values = vec![vec![1.0, 2.0], vec![1.0, 2.0], vec![0.5, 2.5]];
        // 1 ties the leader 0 on every rollout; 2 has the same mean but is not beaten.
        assert_eq!(survivors(&values, &[0, 1, 2]), [0, 2]);
        assert_eq!(survivors(&values, &[]), Vec::<usize>::new());
    }

    #[test]
    fn argmax_ignores_policies_dropped_early() {
        let e = |mean: f64, rollouts: usize| Estimate {
            policy: String::new(),
            mean,
            std: 0.0,
            rollouts,
        };
        // Dropped after 4 rollouts with a mean the survivors' later rollouts fell below.
        assert_eq!(argmax(&[e(0.9, 4), e(0.8, 16), e(0.7, 16)]), Some(1));
        assert_eq!(argmax(&[e(0.9, 4), e(0.8, 8)]), Some(1));
    }

    #[test]
    fn budgets_parse_and_print() {
        assert_eq!("uniform".parse::<Budget>().unwrap(), Budget::Uniform);
        assert_eq!(
            "halving".parse::<Budget>().unwrap(),
            Budget::Halving { first: 4 }
        );
        assert_eq!(
            "halving:2".parse::<Budget>().unwrap().to_string(),
            "halving:2"
        );
        assert!("halving:0".parse::<Budget>().is_err());
        assert!("racing".parse::<Budget>().is_err());
        let json = serde_json::to_string(&HALVING).unwrap();
        assert_eq!(json, "\"halving:4\"");
        assert_eq!(serde_json::from_str::<Budget>(&json).unwrap(), HALVING);
    }
}

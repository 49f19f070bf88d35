//! The measured gain of policy switching over a sweep, per load level: within each
//! contingency (switching against the best single policy *for that contingency*) and across
//! the population (switching against an operator's choice of one fixed scheme for every
//! contingency).

use std::collections::BTreeMap;

use crate::mdp::NONE;
use crate::sweep::{ExperimentRecord, OutcomeType, SweepRecord};

/// A within-contingency gain above this counts as strict (`V_switch > max_i V_i + 1e-6`).
pub const STRICT_GAIN: f64 = 1e-6;

/// Switching against one fixed policy over the decision contingencies of a load level.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct VersusFixed {
    /// Contingencies where switching has the higher value (by more than 1e-6).
    pub better: usize,
    /// Contingencies where the fixed policy has the higher value (by more than 1e-6).
    pub worse: usize,
    /// The rest (equal to 1e-6).
    pub equal: usize,
    /// Mean of `V_switch − V_p`.
    pub value_gain_mean: f64,
    /// Mean of the served-load difference at the horizon, MVA.
    pub served_mva_gain_mean: f64,
}

/// The gain figures of one load level (and converter share, when the sweep has shares).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LevelGain {
    /// The load scale.
    pub load_scale: f64,
    /// The converter share of the level; `None` when no record of the sweep has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub renewable_share: Option<f64>,
    /// Operating-point samples at this level (1 without operating-point noise).
    pub op_samples: usize,
    /// Records (contingency × sample) at this level.
    pub contingencies: usize,
    /// Records with a decision (band broken, no failure) and a switching experiment.
    pub decisions: usize,
    /// Records per outcome type.
    pub outcomes: BTreeMap<String, usize>,
    /// Decisions with `V_switch > max_i V_i + 1e-6`.
    pub strict_gain: usize,
    /// `strict_gain / decisions`.
    pub strict_gain_share: f64,
    /// Mean of `V_switch − max_i V_i` over the decisions.
    pub gain_mean: f64,
    /// Largest `V_switch − max_i V_i`.
    pub gain_max: f64,
    /// Mean within-contingency gain over the decisions with a strict gain.
    pub strict_gain_mean: f64,
    /// Switching paths (`-`-joined, `none` where nothing acted) and their counts.
    pub paths: BTreeMap<String, usize>,
    /// Number of stages in which a RAS acted, and how many switching paths have it.
    pub path_lengths: BTreeMap<usize, usize>,
    /// Paths that mix two or more distinct policies.
    pub mixed_paths: usize,
    /// Switching against each fixed policy.
    pub vs_fixed: BTreeMap<String, VersusFixed>,
}

/// The gain summary of a sweep.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct GainSummary {
    /// One entry per load scale (per load scale and converter share when records have
    /// shares), ascending by load scale, then share.
    pub by_load_scale: Vec<LevelGain>,
}

/// The experiment over the whole policy set (the key with the most `+`-joined policies).
pub fn whole_set(r: &SweepRecord) -> Option<(&str, &ExperimentRecord)> {
    r.experiments
        .iter()
        .filter(|(k, _)| k.contains('+'))
        .max_by_key(|(k, _)| k.split('+').count())
        .map(|(k, e)| (k.as_str(), e))
}

/// Whether the band broke and no failure intervened (whatever the policy set).
pub fn band_broke(r: &SweepRecord) -> bool {
    !matches!(
        r.outcome,
        OutcomeType::Stable | OutcomeType::NumericalFailure | OutcomeType::PowerFlowFailed
    )
}

/// Whether the record holds a switching decision: [`band_broke`] with a whole-set
/// experiment.
pub fn is_decision(r: &SweepRecord) -> bool {
    band_broke(r) && whole_set(r).is_some()
}

/// The gain summary of `records`, grouped by load scale and converter share (over every
/// operating-point sample of that point).
pub fn summarise(records: &[SweepRecord]) -> GainSummary {
    let shares = records.iter().any(|r| r.renewable_share != 0.0);
    let mut levels: Vec<(f64, f64)> = records
        .iter()
        .map(|r| (r.load_scale, r.renewable_share))
        .collect();
    levels.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    levels.dedup();
    GainSummary {
        by_load_scale: levels
            .into_iter()
            .map(|(l, s)| {
                let at: Vec<&SweepRecord> = records
                    .iter()
                    .filter(|r| r.load_scale == l && r.renewable_share == s)
                    .collect();
                level(l, shares.then_some(s), &at)
            })
            .collect(),
    }
}

impl LevelGain {
    /// Whether record `r` belongs to this level.
    pub fn holds(&self, r: &SweepRecord) -> bool {
        r.load_scale == self.load_scale && r.renewable_share == self.renewable_share.unwrap_or(0.0)
    }
}

fn level(load_scale: f64, renewable_share: Option<f64>, records: &[&SweepRecord]) -> LevelGain {
    let mut g = LevelGain {
        load_scale,
        renewable_share,
        contingencies: records.len(),
        gain_max: f64::NAN,
        ..Default::default()
    };
    let mut samples: Vec<Option<usize>> = records.iter().map(|r| r.op_sample).collect();
    samples.sort_unstable();
    samples.dedup();
    g.op_samples = samples.len();
    let mut sums: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let (mut gain_sum, mut strict_sum) = (0.0, 0.0);
    for r in records {
        *g.outcomes.entry(outcome_key(r.outcome).into()).or_default() += 1;
        if !is_decision(r) {
            continue;
        }
        let Some((_, ps)) = whole_set(r) else {
            continue;
        };
        g.decisions += 1;
        let gain = r.theorem1_gap.unwrap_or(0.0);
        gain_sum += gain;
        g.gain_max = if g.gain_max.is_nan() {
            gain
        } else {
            g.gain_max.max(gain)
        };
        if gain > STRICT_GAIN {
            g.strict_gain += 1;
            strict_sum += gain;
        }
        *g.paths.entry(ps.path.join("-")).or_default() += 1;
        let acted: Vec<&String> = ps.path.iter().filter(|p| *p != NONE).collect();
        *g.path_lengths.entry(acted.len()).or_default() += 1;
        let mut distinct = acted.clone();
        distinct.sort();
        distinct.dedup();
        g.mixed_paths += usize::from(distinct.len() > 1);
        for (name, e) in r.experiments.iter().filter(|(k, _)| !k.contains('+')) {
            let v = g.vs_fixed.entry(name.clone()).or_default();
            let dv = ps.value - e.value;
            if dv > STRICT_GAIN {
                v.better += 1;
            } else if dv < -STRICT_GAIN {
                v.worse += 1;
            } else {
                v.equal += 1;
            }
            let s = sums.entry(name.clone()).or_default();
            s.0 += dv;
            s.1 += ps.served_mva - e.served_mva;
        }
    }
    let n = g.decisions.max(1) as f64;
    g.gain_mean = if g.decisions > 0 {
        gain_sum / n
    } else {
        f64::NAN
    };
    g.strict_gain_share = g.strict_gain as f64 / n;
    g.strict_gain_mean = if g.strict_gain > 0 {
        strict_sum / g.strict_gain as f64
    } else {
        f64::NAN
    };
    for (name, v) in g.vs_fixed.iter_mut() {
        let (dv, ds) = sums[name];
        let m = (v.better + v.worse + v.equal).max(1) as f64;
        v.value_gain_mean = dv / m;
        v.served_mva_gain_mean = ds / m;
    }
    g
}

/// The snake-case name of an outcome type.
pub fn outcome_key(o: OutcomeType) -> &'static str {
    match o {
        OutcomeType::Stable => "stable",
        OutcomeType::Saved => "saved",
        OutcomeType::NotSaved => "not_saved",
        OutcomeType::Collapsed => "collapsed",
        OutcomeType::NumericalFailure => "numerical_failure",
        OutcomeType::PowerFlowFailed => "power_flow_failed",
    }
}

//! Monte-Carlo contingency sweeps: contingency lists (all N-1, all N-2, random N-2), one
//! record per contingency (every single-policy experiment and the switching experiment),
//! JSON Lines output appended and flushed per contingency, resume, deterministic shards and
//! the merge of shard outputs.
//!
//! The contingency-independent parts (case, built model, N-1 limits, policies with their
//! islanding levels) live once in a [`SweepBase`]; a [`World`] per contingency clones them.
//! Rayon runs contingencies in parallel; records depend only on the contingency and the
//! seed, never on the thread count or the shard split.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::Mutex;
use std::time::Instant;

use grid_model::dynamics::build::BuiltModel;
use grid_model::dynamics::event::{find_branch, EventSpec};
use grid_model::dynamics::sim::SimOptions;
use grid_model::io::dyr::DynamicData;
use grid_model::Case;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ras_policies::Policy;
use rayon::prelude::*;
use relays::{LineLimits, Outcome, Settings};

use crate::budget::Budget;
use crate::error::SwitchError;
use crate::mdp::{MdpConfig, MdpState, StageRecord, StreamKey, World, WorldSpec};
use crate::reward::{counted_load_mva, value};
use crate::rollout::rollout_states;
use crate::switching::{switch, switch_known, SwitchConfig};

/// Errors of a sweep, its output files and the merge.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// An invalid argument (contingency set, shard, jobs).
    #[error("{0}")]
    Args(String),
    /// Reading or writing a results file failed.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error: in the message, so not also the error's `source()`, which
        /// would print it twice in a chain (`{:#}`).
        error: std::io::Error,
    },
    /// A results file holds a line that is not a record.
    #[error("{path}:{line}: not a sweep record: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Line number (1-based).
        line: usize,
        /// What serde said.
        message: String,
    },
    /// Records that do not fit together (other sweep, duplicates, gaps).
    #[error("{0}")]
    Inconsistent(String),
    /// Setting up the sweep failed (not one contingency's failure, which is recorded).
    #[error(transparent)]
    Switch(#[from] SwitchError),
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |error| SweepError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// The contingency-independent parts of a sweep, computed once and cloned into the world of
/// every contingency.
pub struct SweepBase {
    /// The case.
    pub case: Case,
    /// Its dynamic data.
    pub dyn_data: Option<DynamicData>,
    /// The built, initialised model.
    pub built: BuiltModel,
    /// Integration settings.
    pub sim_opts: SimOptions,
    /// Relay settings.
    pub relays: Settings,
    /// N-1-secure line limits (computed once).
    pub limits: Option<LineLimits>,
    /// The policy set Π (sharing one set of islanding levels).
    pub policies: Vec<Box<dyn Policy>>,
    /// Decision-process settings.
    pub config: MdpConfig,
}

impl SweepBase {
    /// The world of one contingency.
    pub fn world(&self, contingency: Vec<EventSpec>) -> Result<World, SwitchError> {
        World::new(WorldSpec {
            case: self.case.clone(),
            dyn_data: self.dyn_data.clone(),
            built: self.built.clone(),
            sim_opts: self.sim_opts.clone(),
            relays: self.relays.clone(),
            limits: self.limits.clone(),
            policies: self.policies.clone(),
            contingency,
            config: self.config.clone(),
        })
    }
}

/// The bases of a sweep, one per operating point. A point whose power flow or model failed
/// holds the error instead, and its tasks are recorded as `power_flow_failed`.
pub struct SweepBases {
    points: Vec<(OperatingPoint, Result<SweepBase, String>)>,
}

impl SweepBases {
    /// One base at the nominal operating point.
    pub fn single(base: SweepBase) -> Self {
        Self::new(vec![(OperatingPoint::NOMINAL, Ok(base))])
    }

    /// Bases for the given operating points.
    pub fn new(points: Vec<(OperatingPoint, Result<SweepBase, String>)>) -> Self {
        SweepBases { points }
    }

    /// The operating points, in order.
    pub fn points(&self) -> Vec<OperatingPoint> {
        self.points.iter().map(|(p, _)| *p).collect()
    }

    /// The base of operating point `p`.
    pub fn get(&self, p: &OperatingPoint) -> Option<&Result<SweepBase, String>> {
        self.points.iter().find(|(q, _)| q == p).map(|(_, b)| b)
    }
}

/// Where a sweep finds the base of an operating point: one [`SweepBase`] serves the nominal
/// point, [`SweepBases`] every point it holds.
pub trait BaseLookup: Sync {
    /// The base of `p`, the reason it has none, or `None` for a point it does not hold.
    fn base_for(&self, p: &OperatingPoint) -> Option<Result<&SweepBase, &str>>;
}

impl BaseLookup for SweepBase {
    fn base_for(&self, p: &OperatingPoint) -> Option<Result<&SweepBase, &str>> {
        (*p == OperatingPoint::NOMINAL).then_some(Ok(self))
    }
}

impl BaseLookup for SweepBases {
    fn base_for(&self, p: &OperatingPoint) -> Option<Result<&SweepBase, &str>> {
        self.get(p).map(|b| b.as_ref().map_err(String::as_str))
    }
}

/// Which contingencies a sweep covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContingencySet {
    /// Every in-service branch alone.
    AllN1,
    /// Every pair of in-service branches.
    AllN2,
    /// `N` distinct N-2 pairs drawn from the seed.
    Random(usize),
}

impl FromStr for ContingencySet {
    type Err = SweepError;

    fn from_str(s: &str) -> Result<Self, SweepError> {
        match s.trim() {
            "all-n1" => Ok(ContingencySet::AllN1),
            "all-n2" => Ok(ContingencySet::AllN2),
            other => match other.strip_prefix("random:").map(str::parse::<usize>) {
                Some(Ok(n)) if n > 0 => Ok(ContingencySet::Random(n)),
                _ => Err(SweepError::Args(format!(
                    "contingency set `{s}`: expected all-n1, all-n2 or random:N with N ≥ 1"
                ))),
            },
        }
    }
}

/// An operating point of a sweep: a load level, a converter share and, with operating-point
/// noise, one Monte-Carlo sample of it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OperatingPoint {
    /// Every load's P and Q times this (generation re-dispatched to match).
    pub load_scale: f64,
    /// Monte-Carlo operating-point sample (`None` without operating-point noise).
    pub op_sample: Option<usize>,
    /// Share of the online generation moved to converter plants
    /// (`grid_model::operating_point::renewable`; 0: the dynamic data as given).
    #[serde(default)]
    pub renewable_share: f64,
}

impl OperatingPoint {
    /// The case as given.
    pub const NOMINAL: OperatingPoint = OperatingPoint {
        load_scale: 1.0,
        op_sample: None,
        renewable_share: 0.0,
    };
}

impl Default for OperatingPoint {
    fn default() -> Self {
        Self::NOMINAL
    }
}

/// One task of the list: branches tripped together at one operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct Contingency {
    /// Position in the full list (the record key).
    pub index: usize,
    /// Branch indices into the case.
    pub branches: Vec<usize>,
    /// Branch ids `FROM-TO-CKT`.
    pub ids: Vec<String>,
    /// The operating point.
    pub point: OperatingPoint,
}

/// Every contingency of `list` at every operating point of `points` (point-major), indexed
/// anew: the task list of a sweep over load levels and operating-point samples.
pub fn at_points(list: &[Contingency], points: &[OperatingPoint]) -> Vec<Contingency> {
    points
        .iter()
        .flat_map(|&point| list.iter().map(move |c| Contingency { point, ..c.clone() }))
        .enumerate()
        .map(|(index, c)| Contingency { index, ..c })
        .collect()
}

/// The id `FROM-TO-CKT` of branch `b` (external bus numbers).
pub fn branch_id(case: &Case, b: usize) -> String {
    let br = &case.branches[b];
    format!(
        "{}-{}-{}",
        case.buses[br.from].number,
        case.buses[br.to].number,
        br.ckt.trim()
    )
}

/// In-service branches whose id resolves back to themselves (a duplicated id would trip
/// another branch, so such branches are left out).
fn resolvable_branches(case: &Case) -> Vec<usize> {
    (0..case.branches.len())
        .filter(|&b| {
            let br = &case.branches[b];
            br.in_service
                && find_branch(
                    case,
                    case.buses[br.from].number,
                    case.buses[br.to].number,
                    Some(br.ckt.trim()),
                ) == Some(b)
        })
        .collect()
}

/// The contingency list of `set` on `case`; `seed` draws the random subsets.
pub fn contingency_list(
    case: &Case,
    set: ContingencySet,
    seed: u64,
) -> Result<Vec<Contingency>, SweepError> {
    let branches = resolvable_branches(case);
    let pairs = || {
        branches
            .iter()
            .enumerate()
            .flat_map(|(k, &a)| branches[k + 1..].iter().map(move |&b| vec![a, b]))
    };
    let lists: Vec<Vec<usize>> = match set {
        ContingencySet::AllN1 => branches.iter().map(|&b| vec![b]).collect(),
        ContingencySet::AllN2 => pairs().collect(),
        ContingencySet::Random(n) => {
            let mut all: Vec<Vec<usize>> = pairs().collect();
            if n > all.len() {
                return Err(SweepError::Args(format!(
                    "random:{n} asks for more than the {} N-2 pairs of the case",
                    all.len()
                )));
            }
            // Partial Fisher–Yates: the first n of a seeded shuffle.
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            for k in 0..n {
                let j = rng.gen_range(k..all.len());
                all.swap(k, j);
            }
            all.truncate(n);
            all
        }
    };
    Ok(lists
        .into_iter()
        .enumerate()
        .map(|(index, branches)| Contingency {
            index,
            ids: branches.iter().map(|&b| branch_id(case, b)).collect(),
            branches,
            point: OperatingPoint::NOMINAL,
        })
        .collect())
}

/// A deterministic partition of the contingency list: shard `index` of `count` holds the
/// contingencies whose position is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole list.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether contingency `position` belongs to this shard.
    pub fn contains(&self, position: usize) -> bool {
        position % self.count == self.index
    }
}

impl FromStr for Shard {
    type Err = SweepError;

    fn from_str(s: &str) -> Result<Self, SweepError> {
        let bad = || SweepError::Args(format!("shard `{s}`: expected i/k with 0 ≤ i < k"));
        let (i, k) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<usize>().map_err(|_| bad())?,
            k.trim().parse::<usize>().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// How a contingency ended under the switching experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutcomeType {
    /// The band held through the detection window: nothing to do.
    Stable,
    /// The band holds at the end with load still served.
    Saved,
    /// Numerical collapse or blackout.
    Collapsed,
    /// Load served but the band broken at the end of the horizon.
    NotSaved,
    /// The simulation failed; recorded in `error`.
    NumericalFailure,
    /// The operating point has no power-flow solution (or no dynamic model could be
    /// initialised from it); recorded in `error`.
    PowerFlowFailed,
}

/// One stage of an experiment's trajectory.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageSummary {
    /// Policy that acted, or `none` (band held, or no action left).
    pub policy: String,
    /// Dispatch time, s.
    pub t_start: f64,
    /// End of the stage, s.
    pub t_end: f64,
    /// Served load at the end, MVA (0 after a collapse).
    pub served_mva: f64,
    /// Band satisfied at the end.
    pub band_ok: bool,
}

impl From<&StageRecord> for StageSummary {
    fn from(r: &StageRecord) -> Self {
        StageSummary {
            policy: r.policy.clone(),
            t_start: r.t_start,
            t_end: r.t_end,
            served_mva: counted_load_mva(&r.outcome),
            band_ok: r.outcome.band_ok,
        }
    }
}

/// One experiment of a contingency.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExperimentRecord {
    /// Value of the trajectory.
    pub value: f64,
    /// Served load at the end, MVA (0 after a collapse).
    pub served_mva: f64,
    /// Band satisfied at the end (the paper's B).
    pub band_ok: bool,
    /// Collapsed numerically.
    pub collapsed: bool,
    /// Why the simulation was declared collapsed (docs/grid-dae.md, "Collapse").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collapse_cause: Option<grid_model::dynamics::sim::CollapseCause>,
    /// Buses lost at the end.
    pub buses_lost: usize,
    /// Generators lost at the end.
    pub generators_lost: usize,
    /// Loads fully lost at the end.
    pub full_loads_lost: usize,
    /// Lines and transformers lost at the end.
    pub lines_lost: usize,
    /// Policies applied, one per stage (`none` where nothing acted).
    pub path: Vec<String>,
    /// The stages to the horizon (empty in files older than the field).
    #[serde(default)]
    pub stages: Vec<StageSummary>,
    /// Look-ahead rollouts simulated for the decisions (0 for a base policy, which needs
    /// none).
    pub rollouts: usize,
}

impl ExperimentRecord {
    fn at(end: &Outcome, value: f64, stages: &[StageRecord], rollouts: usize) -> Self {
        ExperimentRecord {
            value,
            served_mva: counted_load_mva(end),
            band_ok: end.band_ok,
            collapsed: end.collapsed,
            collapse_cause: end.collapse_cause.clone(),
            buses_lost: end.buses_lost,
            generators_lost: end.generators_lost,
            full_loads_lost: end.full_loads_lost,
            lines_lost: end.lines_lost + end.transformers_lost,
            path: stages.iter().map(|r| r.policy.clone()).collect(),
            stages: stages.iter().map(StageSummary::from).collect(),
            rollouts,
        }
    }

    fn of_stages(world: &World, s0: &MdpState, stages: &[StageRecord], rollouts: usize) -> Self {
        let end = stages.last().map_or(&s0.outcome, |r| &r.outcome);
        Self::at(end, world.value_of(s0, stages), stages, rollouts)
    }
}

/// One line of `results.jsonl`: one contingency.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SweepRecord {
    /// Position in the full contingency list.
    pub index: usize,
    /// Length of the full contingency list (for the merge's gap check).
    pub total: usize,
    /// Branch ids `FROM-TO-CKT` tripped.
    pub contingency: Vec<String>,
    /// Load level of the operating point (1 in files older than the field).
    #[serde(default = "one")]
    pub load_scale: f64,
    /// Monte-Carlo operating-point sample, with operating-point noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub op_sample: Option<usize>,
    /// Converter share of the operating point (0 in files older than the field).
    #[serde(default)]
    pub renewable_share: f64,
    /// Outcome type of the switching experiment.
    pub outcome: OutcomeType,
    /// First dispatch time (the band first broken), s; `None` when stable or failed.
    pub t_first_dispatch: Option<f64>,
    /// Experiments keyed by the policy set joined with `+` (`I`, `LS`, `I+LS`).
    pub experiments: BTreeMap<String, ExperimentRecord>,
    /// Theorem-1 statistic `V_PS − max_i V_i` (only with a first dispatch and ≥ 2 policies).
    pub theorem1_gap: Option<f64>,
    /// Rollouts used by every experiment together.
    pub rollouts: usize,
    /// Rollout budget of the switching decisions (`uniform` in files older than the field).
    #[serde(default)]
    pub budget: Budget,
    /// The error of a numerical failure.
    pub error: Option<String>,
    /// Wall time of the contingency, s.
    pub wall_s: f64,
}

fn one() -> f64 {
    1.0
}

impl SweepRecord {
    /// Whether this record is the result of task `c`.
    pub fn is_of(&self, c: &Contingency) -> bool {
        self.contingency == c.ids
            && self.load_scale == c.point.load_scale
            && self.op_sample == c.point.op_sample
            && self.renewable_share == c.point.renewable_share
    }

    /// The record with its wall time zeroed: what must not depend on the machine.
    pub fn without_timing(&self) -> SweepRecord {
        SweepRecord {
            wall_s: 0.0,
            ..self.clone()
        }
    }
}

/// The trip events of a contingency at time `t`.
pub fn trip_events(case: &Case, c: &Contingency, t: f64) -> Vec<EventSpec> {
    c.branches
        .iter()
        .map(|&b| {
            let br = &case.branches[b];
            EventSpec::Trip {
                from: case.buses[br.from].number,
                to: case.buses[br.to].number,
                ckt: Some(br.ckt.trim().to_string()),
                t,
            }
        })
        .collect()
}

/// Settings of a sweep besides the base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepConfig {
    /// Rollouts and seed of the switching engine.
    pub switch: SwitchConfig,
    /// Time of the branch trips, s.
    pub t_trip: f64,
    /// Threads across contingencies (rayon pool size; ≥ 1).
    pub jobs: usize,
}

struct Evaluated {
    outcome: OutcomeType,
    t_first_dispatch: Option<f64>,
    experiments: BTreeMap<String, ExperimentRecord>,
    theorem1_gap: Option<f64>,
}

/// Runs one contingency: every single-policy experiment and, with two or more policies,
/// switching over the whole set. A failure (error or panic) becomes a
/// `numerical_failure` record.
pub fn run_contingency(
    base: &SweepBase,
    c: &Contingency,
    total: usize,
    cfg: &SweepConfig,
) -> SweepRecord {
    let t0 = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| evaluate(base, c, cfg)));
    let (ev, error) = match result {
        Ok(Ok(ev)) => (Some(ev), None),
        Ok(Err(e)) => (None, Some(e.to_string())),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            (None, Some(format!("panic: {msg}")))
        }
    };
    let ev = ev.unwrap_or(Evaluated {
        outcome: OutcomeType::NumericalFailure,
        t_first_dispatch: None,
        experiments: BTreeMap::new(),
        theorem1_gap: None,
    });
    SweepRecord {
        index: c.index,
        total,
        contingency: c.ids.clone(),
        load_scale: c.point.load_scale,
        op_sample: c.point.op_sample,
        renewable_share: c.point.renewable_share,
        outcome: ev.outcome,
        t_first_dispatch: ev.t_first_dispatch,
        rollouts: ev.experiments.values().map(|e| e.rollouts).sum(),
        budget: cfg.switch.budget,
        experiments: ev.experiments,
        theorem1_gap: ev.theorem1_gap,
        error,
        wall_s: t0.elapsed().as_secs_f64(),
    }
}

/// The record of a task whose operating point has no base (`message` says why).
pub fn failed_point_record(
    c: &Contingency,
    total: usize,
    cfg: &SweepConfig,
    message: &str,
) -> SweepRecord {
    SweepRecord {
        index: c.index,
        total,
        contingency: c.ids.clone(),
        load_scale: c.point.load_scale,
        op_sample: c.point.op_sample,
        renewable_share: c.point.renewable_share,
        outcome: OutcomeType::PowerFlowFailed,
        t_first_dispatch: None,
        experiments: BTreeMap::new(),
        theorem1_gap: None,
        rollouts: 0,
        budget: cfg.switch.budget,
        error: Some(message.to_string()),
        wall_s: 0.0,
    }
}

fn evaluate(
    base: &SweepBase,
    c: &Contingency,
    cfg: &SweepConfig,
) -> Result<Evaluated, SwitchError> {
    let world = base.world(trip_events(&base.case, c, cfg.t_trip))?;
    let names: Vec<String> = world.policies().iter().map(|p| p.name()).collect();
    let all: Vec<usize> = (0..names.len()).collect();
    let whole_key = names.join("+");
    let mut w = world.worker()?;
    let mut experiments = BTreeMap::new();
    let Some(s0) = world.initial_state(&mut w)? else {
        // Nothing to do: every experiment ends where the detection window ends.
        let end = world.outcome(&mut w);
        let v = value(
            world.config().value,
            end.served_mva,
            end.band_ok,
            &[],
            world.l_total(),
        );
        for key in names.iter().chain(std::iter::once(&whole_key)) {
            experiments.insert(key.clone(), ExperimentRecord::at(&end, v, &[], 0));
        }
        return Ok(Evaluated {
            outcome: OutcomeType::Stable,
            t_first_dispatch: None,
            experiments,
            theorem1_gap: None,
        });
    };
    // Switching over one policy follows that policy's own trajectory on the real stream.
    let real = StreamKey {
        seed: cfg.switch.seed,
        rollout: u64::MAX,
    };
    let mut best_single = f64::NEG_INFINITY;
    let mut known = Vec::with_capacity(names.len());
    for (p, name) in names.iter().enumerate() {
        let (r, states) = rollout_states(&world, &mut w, &s0, p, Some(real))?;
        best_single = best_single.max(r.value);
        experiments.insert(
            name.clone(),
            ExperimentRecord::of_stages(&world, &s0, &r.stages, 0),
        );
        known.push((r, states));
    }
    let mut theorem1_gap = None;
    if names.len() > 1 {
        let run = if world.config().exogenous.is_on() {
            switch(&world, &mut w, &s0, &all, &cfg.switch)?
        } else {
            // Deterministic: the single-policy rollouts are the first decision's exact
            // estimates, and the chosen one's stages are the real trajectory's.
            switch_known(&world, &mut w, &s0, &all, &cfg.switch, &known)?
        };
        let used = run
            .decisions
            .iter()
            .flat_map(|d| d.estimates.iter().map(|e| e.rollouts))
            .sum();
        let rec = ExperimentRecord::of_stages(&world, &s0, &run.stages, used);
        theorem1_gap = Some(rec.value - best_single);
        experiments.insert(whole_key.clone(), rec);
    }
    let outcome = experiments
        .get(&whole_key)
        .map_or(OutcomeType::NotSaved, |e| {
            if e.collapsed || e.served_mva <= 0.0 {
                OutcomeType::Collapsed
            } else if e.band_ok {
                OutcomeType::Saved
            } else {
                OutcomeType::NotSaved
            }
        });
    Ok(Evaluated {
        outcome,
        t_first_dispatch: Some(s0.outcome.t),
        experiments,
        theorem1_gap,
    })
}

/// Runs the contingencies `todo` of `list` on a pool of `cfg.jobs` threads, handing every
/// record to `sink` as soon as it is done (in completion order). Stops at the first error
/// of `sink`.
pub fn run_sweep<B, F>(
    bases: &B,
    list: &[Contingency],
    todo: &[usize],
    cfg: &SweepConfig,
    sink: F,
) -> Result<(), SweepError>
where
    B: BaseLookup + ?Sized,
    F: Fn(SweepRecord) -> Result<(), SweepError> + Sync,
{
    if cfg.jobs == 0 {
        return Err(SweepError::Args("--jobs must be ≥ 1".into()));
    }
    if let Some(&bad) = todo.iter().find(|&&k| k >= list.len()) {
        return Err(SweepError::Args(format!(
            "no contingency {bad} in the list"
        )));
    }
    if let Some(c) = todo
        .iter()
        .map(|&k| &list[k])
        .find(|c| bases.base_for(&c.point).is_none())
    {
        return Err(SweepError::Args(format!(
            "no base for the operating point of contingency {} (load scale {}, renewable share {})",
            c.index, c.point.load_scale, c.point.renewable_share
        )));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.jobs)
        .build()
        .map_err(|e| SweepError::Args(format!("thread pool: {e}")))?;
    let total = list.len();
    pool.install(|| {
        todo.par_iter().with_max_len(1).try_for_each(|&k| {
            let c = &list[k];
            sink(match bases.base_for(&c.point) {
                Some(Ok(base)) => run_contingency(base, c, total, cfg),
                Some(Err(m)) => failed_point_record(c, total, cfg, m),
                None => failed_point_record(c, total, cfg, "no base for this operating point"),
            })
        })
    })
}

/// The positions of `list` in `shard` that `done` does not hold yet. Checks that the done
/// records belong to this list.
pub fn pending(
    list: &[Contingency],
    shard: Shard,
    done: &[SweepRecord],
) -> Result<Vec<usize>, SweepError> {
    let mut have = vec![false; list.len()];
    for r in done {
        let fits = r.total == list.len() && list.get(r.index).is_some_and(|c| r.is_of(c));
        if !fits {
            return Err(SweepError::Inconsistent(format!(
                "record {} ({}) does not belong to this contingency list of {}: \
                 another case, set or seed?",
                r.index,
                r.contingency.join(", "),
                list.len()
            )));
        }
        have[r.index] = true;
    }
    Ok((0..list.len())
        .filter(|&k| shard.contains(k) && !have[k])
        .collect())
}

/// Reads every record of a JSON Lines file (blank lines skipped).
pub fn read_records(path: &Path) -> Result<Vec<SweepRecord>, SweepError> {
    let file = File::open(path).map_err(io_err(path))?;
    let mut out = Vec::new();
    for (k, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(io_err(path))?;
        if line.trim().is_empty() {
            continue;
        }
        let rec = serde_json::from_str(&line).map_err(|e| SweepError::Parse {
            path: path.to_path_buf(),
            line: k + 1,
            message: e.to_string(),
        })?;
        out.push(rec);
    }
    Ok(out)
}

/// An output file that takes one record per line, written and flushed per record.
pub struct JsonlWriter {
    path: PathBuf,
    file: Mutex<File>,
}

impl JsonlWriter {
    /// Creates `path` (refusing a non-empty existing file unless `resume`). With `resume`,
    /// returns the records already there, after cutting a torn last line (a kill mid-write).
    pub fn open(path: &Path, resume: bool) -> Result<(Self, Vec<SweepRecord>), SweepError> {
        let exists = path.metadata().map(|m| m.len() > 0).unwrap_or(false);
        if exists && !resume {
            return Err(SweepError::Args(format!(
                "{} already holds results: pass --resume to continue it, or remove it",
                path.display()
            )));
        }
        let mut done = Vec::new();
        if exists {
            cut_torn_line(path)?;
            done = read_records(path)?;
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io_err(path))?;
        let writer = JsonlWriter {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        };
        Ok((writer, done))
    }

    /// Appends one record and flushes it to the operating system.
    pub fn write(&self, rec: &SweepRecord) -> Result<(), SweepError> {
        let mut line = serde_json::to_string(rec)
            .map_err(|e| SweepError::Inconsistent(format!("serialising a record: {e}")))?;
        line.push('\n');
        let mut file = self
            .file
            .lock()
            .map_err(|_| SweepError::Inconsistent("output lock poisoned".into()))?;
        file.write_all(line.as_bytes())
            .and_then(|()| file.flush())
            .map_err(io_err(&self.path))
    }
}

/// Truncates `path` after its last newline.
fn cut_torn_line(path: &Path) -> Result<(), SweepError> {
    let mut bytes = Vec::new();
    File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(io_err(path))?;
    if bytes.last() == Some(&b'\n') {
        return Ok(());
    }
    let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |k| k + 1);
    OpenOptions::new()
        .write(true)
        .open(path)
        .and_then(|f| f.set_len(keep as u64))
        .map_err(io_err(path))
}

/// What the merge found.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MergeCheck {
    /// Positions present more than once with identical records (kept once).
    pub duplicates: Vec<usize>,
    /// Positions present more than once with different records (ignoring wall time).
    pub conflicts: Vec<usize>,
    /// Positions of the full list missing from every input.
    pub gaps: Vec<usize>,
}

impl MergeCheck {
    /// Whether the merged records are exactly the full list, each once.
    pub fn is_complete(&self) -> bool {
        self.conflicts.is_empty() && self.gaps.is_empty()
    }
}

/// Merges records of one sweep (from any number of shards) into list order, one per
/// position, and reports duplicates, conflicts and gaps.
pub fn merge_records(
    records: Vec<SweepRecord>,
) -> Result<(Vec<SweepRecord>, MergeCheck), SweepError> {
    let Some(total) = records.first().map(|r| r.total) else {
        return Ok((Vec::new(), MergeCheck::default()));
    };
    if let Some(r) = records
        .iter()
        .find(|r| r.total != total || r.index >= total)
    {
        return Err(SweepError::Inconsistent(format!(
            "record {} claims a list of {} contingencies, others {total}: not one sweep",
            r.index, r.total
        )));
    }
    let budget = records[0].budget;
    if let Some(r) = records.iter().find(|r| r.budget != budget) {
        return Err(SweepError::Inconsistent(format!(
            "record {} used the rollout budget {}, others {budget}: not one sweep",
            r.index, r.budget
        )));
    }
    let mut slots: Vec<Option<SweepRecord>> = vec![None; total];
    let mut check = MergeCheck::default();
    for r in records {
        let k = r.index;
        match &slots[k] {
            None => slots[k] = Some(r),
            Some(old) if old.without_timing() == r.without_timing() => check.duplicates.push(k),
            Some(_) => check.conflicts.push(k),
        }
    }
    check.gaps = (0..total).filter(|&k| slots[k].is_none()).collect();
    for v in [&mut check.duplicates, &mut check.conflicts] {
        v.sort_unstable();
        v.dedup();
    }
    Ok((slots.into_iter().flatten().collect(), check))
}

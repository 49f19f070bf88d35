//! The case-wide set-up that `simulate`, `switch`, `reproduce` and `sweep` share: operating
//! points, the initial power flow, the dynamic model, N-1 line limits, islanding levels and
//! the policy set. No command imports another; they all come here.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context};
use grid_model::dynamics::build::{build, BuiltModel, DynamicOptions};
use grid_model::dynamics::initial_pf::solve_initial;
use grid_model::dynamics::sim::SimOptions;
use grid_model::io::dyr::DynamicData;
use grid_model::operating_point::{at_renewable_share, operating_point};
use grid_model::powerflow::PfOptions;
use grid_model::Case;
use policy_switch::{Exogenous, MdpConfig, OperatingPoint, SweepBase, SweepBases};
use ras_policies::{build_policies, IslandingLevels, IslandingOptions, Policy};
use relays::LineLimits;

use crate::args::EngineArgs;

/// A progress line on stderr with the time since `t0`.
pub fn progress(msg: &str, t0: Instant) {
    eprintln!("[{:7.2} s] {msg}", t0.elapsed().as_secs_f64());
}

/// Relay settings from a TOML file, or the documented defaults.
pub fn relay_settings(path: Option<&Path>) -> anyhow::Result<relays::Settings> {
    let Some(path) = path else {
        return Ok(relays::Settings::default());
    };
    relays::Settings::read(path).with_context(|| format!("relay settings {}", path.display()))
}

/// Parses `--load-scale` (a comma list of factors > 0).
pub fn load_scales(list: &str) -> anyhow::Result<Vec<f64>> {
    let mut out: Vec<f64> = Vec::new();
    for item in list.split(',') {
        let v: f64 = item
            .trim()
            .parse()
            .with_context(|| format!("--load-scale: `{item}` is not a number"))?;
        if !(v.is_finite() && v > 0.0) {
            bail!("--load-scale: {v} must be a finite factor > 0");
        }
        if out.contains(&v) {
            bail!("--load-scale: {v} is listed twice");
        }
        out.push(v);
    }
    Ok(out)
}

/// The one load scale of a command that runs a single operating point.
pub fn single_load_scale(engine: &EngineArgs) -> anyhow::Result<f64> {
    match load_scales(&engine.load_scale)?[..] {
        [l] => Ok(l),
        _ => bail!("--load-scale takes one factor here (a list only with `sweep`)"),
    }
}

/// Parses `--renewable-share` (a comma list of fractions in [0, 1]).
pub fn renewable_shares(list: &str) -> anyhow::Result<Vec<f64>> {
    let mut out: Vec<f64> = Vec::new();
    for item in list.split(',') {
        let v: f64 = item
            .trim()
            .parse()
            .with_context(|| format!("--renewable-share: `{item}` is not a number"))?;
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            bail!("--renewable-share: {v} must be a fraction in [0, 1]");
        }
        if out.contains(&v) {
            bail!("--renewable-share: {v} is listed twice");
        }
        out.push(v);
    }
    Ok(out)
}

/// The one renewable share of a command that runs a single operating point.
pub fn single_renewable_share(engine: &EngineArgs) -> anyhow::Result<f64> {
    match renewable_shares(&engine.renewable_share)?[..] {
        [s] => Ok(s),
        _ => bail!("--renewable-share takes one share here (a list only with `sweep`)"),
    }
}

/// Operating-point noise of a sweep: σ of the per-load lognormal factors, and the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpNoise {
    /// Log-standard deviation (0: off).
    pub sigma: f64,
    /// Seed of the factor streams.
    pub seed: u64,
}

impl OpNoise {
    /// No operating-point noise.
    pub const OFF: OpNoise = OpNoise {
        sigma: 0.0,
        seed: 0,
    };
}

/// A case moved to an operating point, with its dynamic data and initialised model.
pub struct ModelAt {
    /// The case at the point (loads scaled, generation re-dispatched).
    pub case: Case,
    /// The dynamic data at the point (converter plants in place of the units the renewable
    /// share converts).
    pub dyn_data: DynamicData,
    /// The initialised model.
    pub built: BuiltModel,
}

/// The case at operating point `point`, its initial power flow and the initialised model:
/// loads scaled first, then (with a renewable share) units converted on the re-dispatched
/// case. Notes and warnings go to stderr, prefixed with the point when it is not the case
/// as given.
pub fn model_at(
    case: &Case,
    dyn_data: &DynamicData,
    point: OperatingPoint,
    noise: OpNoise,
    opts: &DynamicOptions,
) -> anyhow::Result<ModelAt> {
    let label = point_label(point);
    let case = if point.load_scale == 1.0 && point.op_sample.is_none() {
        case.clone()
    } else {
        let sample = point.op_sample.map(|k| k as u64);
        operating_point(case, point.load_scale, noise.sigma, noise.seed, sample)
            .with_context(|| format!("operating point {label}"))?
    };
    let dyn_data = if point.renewable_share > 0.0 {
        let share = at_renewable_share(&case, dyn_data, point.renewable_share)
            .with_context(|| format!("operating point {label}"))?;
        let units: Vec<String> = share
            .converted
            .iter()
            .map(|c| format!("{} ({:.0} MW)", c.bus, c.p_mw))
            .collect();
        eprintln!(
            "note: {label}: converter share {:.1} % (was {:.1} %): {} unit(s) replaced by \
             REGCA1 + REECA1 + REPCA1{}{}",
            100.0 * share.reached,
            100.0 * share.before,
            units.len(),
            if units.is_empty() { "" } else { " at buses " },
            units.join(", ")
        );
        for w in share
            .dyn_data
            .warnings
            .iter()
            .filter(|w| !dyn_data.warnings.contains(w))
        {
            eprintln!("warning: {label}: {w}");
        }
        share.dyn_data
    } else {
        dyn_data.clone()
    };
    let init = solve_initial(&case, &PfOptions::default())
        .with_context(|| format!("power flow at {label}"))?;
    if init.q_limited {
        eprintln!("note: {label}: power flow with generator Q limits");
    }
    let built = build(&case, &dyn_data, &init.solution, opts)
        .with_context(|| format!("building the dynamic model at {label}"))?;
    for w in &built.warnings {
        eprintln!("warning: {label}: {w}");
    }
    Ok(ModelAt {
        case,
        dyn_data,
        built,
    })
}

/// `load scale 1.05, sample 3`, `load scale 1, renewable share 0.4` (or `the nominal
/// point`).
pub fn point_label(p: OperatingPoint) -> String {
    let mut s = match (p == OperatingPoint::NOMINAL, p.op_sample) {
        (true, _) => return "the nominal point".into(),
        (false, None) => format!("load scale {}", p.load_scale),
        (false, Some(k)) => format!("load scale {}, sample {k}", p.load_scale),
    };
    if p.renewable_share != 0.0 {
        s.push_str(&format!(", renewable share {}", p.renewable_share));
    }
    s
}

/// What does not depend on the operating point: line limits, islanding levels and the
/// policy set are those of the case as given (an operator's limits do not follow the load).
pub struct Common {
    limits: LineLimits,
    policies: Vec<Box<dyn Policy>>,
    relays: relays::Settings,
    config: MdpConfig,
}

impl Common {
    /// Computes (or reads, with `--limits`) the N-1 limits, the islanding levels and the
    /// policy set of `case`.
    pub fn new(
        case: &Case,
        policy_list: &str,
        engine: &EngineArgs,
        t0: Instant,
    ) -> anyhow::Result<Self> {
        let limits = match &engine.limits {
            Some(p) => {
                LineLimits::read(p).with_context(|| format!("line limits {}", p.display()))?
            }
            None => {
                progress("computing N-1 line limits", t0);
                relays::n1_limits(case, engine.margin, &PfOptions::default())
                    .context("N-1 line limits")?
            }
        };
        let levels = Arc::new(
            IslandingLevels::compute(case, &IslandingOptions::default())
                .context("islanding levels")?,
        );
        let policies = build_policies(policy_list, Some(&levels))?;
        let names: Vec<String> = policies.iter().map(|p| p.name()).collect();
        progress(
            &format!(
                "{} islanding levels; policies {}",
                levels.levels.len(),
                names.join(", ")
            ),
            t0,
        );
        Ok(Common {
            limits,
            policies,
            relays: relay_settings(engine.relays.as_deref())?,
            config: mdp_config(engine),
        })
    }

    /// Size of the policy set.
    pub fn policy_count(&self) -> usize {
        self.policies.len()
    }

    /// The same with `stages` dispatch stages in the horizon.
    pub fn with_stages(mut self, stages: usize) -> Self {
        self.config.stages = stages;
        self
    }

    /// The base of one operating point.
    pub fn base(
        &self,
        case: &Case,
        dyn_data: &DynamicData,
        point: OperatingPoint,
        noise: OpNoise,
    ) -> anyhow::Result<SweepBase> {
        let at = model_at(case, dyn_data, point, noise, &DynamicOptions::default())?;
        let ModelAt {
            case,
            dyn_data,
            built,
        } = at;
        Ok(SweepBase {
            case,
            dyn_data: Some(dyn_data),
            built,
            sim_opts: SimOptions::default(),
            relays: self.relays.clone(),
            limits: Some(self.limits.clone()),
            policies: self.policies.clone(),
            config: self.config.clone(),
        })
    }

    /// The bases of every point; a point whose power flow or model fails keeps the error
    /// (its tasks are recorded as `power_flow_failed` and the sweep goes on).
    pub fn bases(
        &self,
        case: &Case,
        dyn_data: &DynamicData,
        points: &[OperatingPoint],
        noise: OpNoise,
        t0: Instant,
    ) -> SweepBases {
        let out = points
            .iter()
            .map(|&p| {
                let base = self
                    .base(case, dyn_data, p, noise)
                    .map_err(|e| format!("{e:#}"));
                if let Err(e) = &base {
                    progress(&format!("{}: no operating point: {e}", point_label(p)), t0);
                }
                (p, base)
            })
            .collect();
        SweepBases::new(out)
    }
}

/// The decision-process settings of the engine arguments.
pub fn mdp_config(engine: &EngineArgs) -> MdpConfig {
    MdpConfig {
        dispatch_interval: engine.dispatch,
        stages: engine.stages,
        value: engine.value.into(),
        l_total_mva: engine.l_total,
        exogenous: Exogenous {
            load_noise: engine.load_noise,
        },
        ..Default::default()
    }
}

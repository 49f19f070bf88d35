//! Command-line arguments (clap derive; no I/O here).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

/// gridswitch: power-system dynamics, protection and remedial-action policy switching.
#[derive(Debug, Parser)]
#[command(name = "gridswitch", version, about)]
pub struct Cli {
    /// What to run.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands. Each one's arguments are built only when it is the one run (`defer`):
/// `gridswitch pf` then builds none of the other ten (≈ 50 page faults fewer at start). Its
/// help then opens with its arguments struct's doc comment, which repeats the variant's
/// (test `subcommand_help_opens_with_its_listing`).
#[derive(Debug, Subcommand)]
#[command(defer = true)]
pub enum Command {
    /// Solve an AC power flow (Newton–Raphson) and print bus voltages and branch flows.
    Pf(PfArgs),
    /// Run a time-domain simulation of a case with DYR dynamics through a list of events.
    Simulate(SimulateArgs),
    /// Reproduce the paper's Tables 1 and 2 on the embedded IEEE 39 (N-2 of 19–20 and 2–25).
    Reproduce(ReproduceArgs),
    /// Run policy switching on any case and contingency.
    Switch(SwitchArgs),
    /// Compute (or validate) the islanding levels of a case and write the cut sets.
    Islands(IslandsArgs),
    /// Compute N-1-secure branch limits (worst flow over all N-1 outages plus a margin).
    N1Limits(N1LimitsArgs),
    /// Run policy switching over a contingency list (all N-1, all N-2, random N-2) to JSON Lines.
    Sweep(SweepArgs),
    /// Merge the results files of a sweep's shards, checking duplicates and gaps.
    Merge(MergeArgs),
    /// Summary tables and plots of a sweep's results.
    Report(ReportArgs),
    /// Write plausible GENROU + exciter + governor DYR data for a static case.
    SynthDyr(SynthDyrArgs),
    /// Draw the network (SVG or PNG), as given or at a recorded state of `reproduce`/`switch`.
    Draw(DrawArgs),
}

/// Run a time-domain simulation of a case with DYR dynamics through a list of events.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Case file (PSS/E `.raw` or MATPOWER `.m`).
    pub case: PathBuf,
    /// Dynamic data (PSS/E `.dyr`).
    #[arg(long)]
    pub dyr: PathBuf,
    /// An event: `fault:BUS:T_ON:T_OFF[:X_PU]`, `trip:FROM-TO[-CKT]:T`, `close:FROM-TO[-CKT]:T`,
    /// `gentrip:BUS[-ID]:T`, `load:BUS:T:FACTOR`, `busdisconnect:BUS:T`. Repeatable.
    #[arg(long, value_parser = parse_event)]
    pub event: Vec<grid_model::dynamics::event::EventSpec>,
    /// A TOML scenario file with `tf`, `step` and `[[events]]` tables (`kind = "trip"`, …).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Final time, s (default 20, or the scenario's).
    #[arg(long)]
    pub tf: Option<f64>,
    /// Integration step, s or a fraction like `1/120` (default 1/120).
    #[arg(long)]
    pub step: Option<String>,
    /// Swing-equation form: `psse` (Pm/ω, PSS/E) or `torque` (ANDES).
    #[arg(long, value_enum, default_value_t = Swing::Psse)]
    pub swing: Swing,
    /// Newton tolerances `UPDATE[,RESIDUAL]`: scaled update (absolute and relative, pu/rad)
    /// and residual max-norm. Default `1e-7,1e-5` (docs/dae-solver.md, accuracy of the
    /// defaults); e.g. `1e-10,1e-9` for a run compared with another tool to round-off.
    #[arg(long, value_parser = parse_newton_tol)]
    pub newton_tol: Option<(f64, f64)>,
    /// PSS/E CONL-style load split `P_I,P_Y,Q_I,Q_Y`: fractions of the constant-power P and
    /// Q converted to constant current and constant admittance (the rest stays constant
    /// power). Default: every load constant impedance.
    #[arg(long, value_parser = parse_conl)]
    pub conl: Option<grid_model::dynamics::models::load::LoadConversion>,
    /// Trajectory file, streamed as the run advances: `.parquet` for Parquet (zstd, file
    /// metadata naming case, DYR, events, version), anything else CSV. Repeatable.
    #[arg(long)]
    pub out: Vec<PathBuf>,
    /// Channels to write, e.g. `omega,V:1-39,theta,delta:30,31,pe,p_branch:16-19` (README,
    /// "Trajectory channels"). Default `delta,omega,efd,pm,V`. Repeatable.
    #[arg(long)]
    pub channels: Vec<String>,
    /// Write every N-th step (event instants and the last instant are always written).
    #[arg(long, conflicts_with = "out_dt")]
    pub out_every: Option<u64>,
    /// Write every DT seconds (a multiple of the step; event instants always written).
    #[arg(long)]
    pub out_dt: Option<f64>,
    /// Format and write `--out` files on the simulation thread instead of a writer thread
    /// of their own (same files; for measuring the writers' cost).
    #[arg(long)]
    pub out_inline: bool,
    /// Width of the channel values in `--out` files: `f64` (the computed values, exactly) or
    /// `f32` (rounded to single precision, as PSS/E's channel files; `t` stays `f64`).
    #[arg(long, value_enum, default_value_t = OutPrecision::F64)]
    pub out_precision: OutPrecision,
    /// Plot of rotor speeds and bus voltages (`.svg` or `.png`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Run summary JSON (steps, Newton iterations, factorisations, wall seconds, outcome).
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Let protection act: `--relays` alone uses the documented defaults (docs/relays.md),
    /// `--relays settings.toml` reads the settings (`default` also means the defaults).
    #[arg(long, num_args = 0..=1, default_missing_value = "default")]
    pub relays: Option<PathBuf>,
    /// Line limits for the overcurrent relays (from `gridswitch n1-limits`) in place of the
    /// case ratings.
    #[arg(long, requires = "relays")]
    pub limits: Option<PathBuf>,
    /// CSV log of every relay operation and consequence.
    #[arg(long, requires = "relays")]
    pub events_log: Option<PathBuf>,
    /// Load level λ: every load's P and Q times λ, generation re-dispatched in proportion
    /// to each unit's headroom to PMAX, the power flow re-solved before initialising.
    #[arg(long, default_value_t = 1.0)]
    pub load_scale: f64,
    /// Converter share s ∈ [0, 1]: synchronous units replaced by REGCA1 + REECA1 + REPCA1
    /// plants of the same rating and power flow until s of the online MW is converter-based
    /// (docs/sweeps.md, "Renewable share").
    #[arg(long, default_value_t = 0.0)]
    pub renewable_share: f64,
}

/// Width of trajectory values (`--out-precision`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutPrecision {
    /// Double precision: the computed values, exactly.
    F64,
    /// Single precision: each value rounded to the nearest `f32`.
    F32,
}

impl From<OutPrecision> for grid_model::dynamics::output::Precision {
    fn from(p: OutPrecision) -> Self {
        match p {
            OutPrecision::F64 => Self::F64,
            OutPrecision::F32 => Self::F32,
        }
    }
}

/// Swing-equation form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Swing {
    /// `2H dω/dt = (Pm − D Δω)/ω − Te` (PSS/E).
    Psse,
    /// `2H dω/dt = Pm − Te − D Δω` (ANDES: governor output used as torque).
    Torque,
}

impl From<Swing> for grid_model::dynamics::models::genrou::SwingForm {
    fn from(s: Swing) -> Self {
        match s {
            Swing::Psse => Self::Psse,
            Swing::Torque => Self::Torque,
        }
    }
}

/// A comma-separated list of numbers.
fn parse_numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{x}` is not a number"))
        })
        .collect()
}

fn parse_conl(s: &str) -> Result<grid_model::dynamics::models::load::LoadConversion, String> {
    let v = parse_numbers(s)?;
    let [p_current, p_admittance, q_current, q_admittance] = v[..] else {
        return Err("expected four fractions P_I,P_Y,Q_I,Q_Y".into());
    };
    let c = grid_model::dynamics::models::load::LoadConversion {
        p_current,
        p_admittance,
        q_current,
        q_admittance,
        ..Default::default()
    };
    c.validate().map_err(|e| e.to_string())?;
    Ok(c)
}

fn parse_event(s: &str) -> Result<grid_model::dynamics::event::EventSpec, String> {
    s.parse()
        .map_err(|e: grid_model::dynamics::event::EventError| e.message)
}

/// Solve an AC power flow (Newton–Raphson) and print bus voltages and branch flows.
#[derive(Debug, clap::Args)]
pub struct PfArgs {
    /// Case file (MATPOWER `.m` or PSS/E `.raw`); the embedded IEEE 39-bus case if omitted.
    pub case: Option<PathBuf>,
    /// Switch PV buses to PQ at their reactive limits (MATPOWER `pf.enforce_q_lims`).
    #[arg(long)]
    pub enforce_q_limits: bool,
    /// With `--enforce-q-limits`: return a limited bus to PV when its voltage crosses back
    /// over the set-point (PSS/E, PowerWorld; MATPOWER does not).
    #[arg(long, requires = "enforce_q_limits")]
    pub q_limit_recovery: bool,
    /// Start from Vm = 1 pu, Va = 0 instead of the case's voltages.
    #[arg(long)]
    pub flat_start: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A readable table.
    Text,
    /// JSON on one document.
    Json,
}

/// Settings of the policy-switching engine shared by `reproduce` and `switch`.
#[derive(Debug, clap::Args)]
pub struct EngineArgs {
    /// Value definition: `terminal` (the paper's tables) or `sum` (Eq. 4–5 literally).
    #[arg(long, value_enum, default_value_t = ValueArg::Terminal)]
    pub value: ValueArg,
    /// Rollouts per policy and decision (used when the process is stochastic).
    #[arg(long, default_value_t = 8)]
    pub rollouts: usize,
    /// Rollout budget across the policies: `uniform` (every policy gets --rollouts) or
    /// `halving[:N]` (successive halving from N rollouts, default 4, with common random
    /// numbers; docs/sweeps.md).
    #[arg(long, default_value = "uniform")]
    pub budget: policy_switch::Budget,
    /// Seed of every random stream.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Relative standard deviation of per-stage load noise (0 = deterministic).
    #[arg(long, default_value_t = 0.0)]
    pub load_noise: f64,
    /// Dispatch interval, s.
    #[arg(long, default_value_t = 5.0)]
    pub dispatch: f64,
    /// Number of dispatch stages in the horizon.
    #[arg(long, default_value_t = 3)]
    pub stages: usize,
    /// Margin of the N-1-secure line limits.
    #[arg(long, default_value_t = 0.10)]
    pub margin: f64,
    /// L_total of Eq. 4 in MVA (default: the case's total |S| of the loads).
    #[arg(long)]
    pub l_total: Option<f64>,
    /// Relay settings TOML (default: the documented defaults, docs/relays.md).
    #[arg(long)]
    pub relays: Option<PathBuf>,
    /// Load level λ: every load's P and Q times λ, the change re-dispatched over the
    /// in-service units in proportion to their headroom to PMAX, then the power flow
    /// re-solved (with Q limits where the case needs them). `sweep` takes a comma list.
    #[arg(long, default_value = "1.0")]
    pub load_scale: String,
    /// Converter share s ∈ [0, 1]: synchronous units replaced by REGCA1 + REECA1 + REPCA1
    /// plants of the same rating and power flow until s of the online MW is converter-based
    /// (docs/sweeps.md, "Renewable share"). `sweep` takes a comma list.
    #[arg(long, default_value = "0")]
    pub renewable_share: String,
    /// Line limits for the overcurrent relays (from `gridswitch n1-limits`) in place of
    /// the N-1 limits computed on the case as given.
    #[arg(long)]
    pub limits: Option<PathBuf>,
}

/// Value definitions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ValueArg {
    /// `L_T/(2 L_total) + B_T/2` at the final stage.
    Terminal,
    /// `Σ_t (L_t − L_{t−1})/(2 L_total) + B_t/2`.
    Sum,
}

/// Reproduce the paper's Tables 1 and 2 on the embedded IEEE 39 (N-2 of 19–20 and 2–25).
#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// Report directory (default `gridswitch-report/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Engine settings.
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// Run policy switching on any case and contingency.
#[derive(Debug, clap::Args)]
pub struct SwitchArgs {
    /// Case file (PSS/E `.raw` or MATPOWER `.m`).
    pub case: PathBuf,
    /// Dynamic data (PSS/E `.dyr`).
    #[arg(long)]
    pub dyr: PathBuf,
    /// Contingency events (as for `simulate`). Repeatable.
    #[arg(long, value_parser = parse_event)]
    pub event: Vec<grid_model::dynamics::event::EventSpec>,
    /// Policy set, e.g. `I,LS`, `I,LS,LSV,GR` or `library` (docs/ras-policies.md). `I,LS,LS(0.2),LSV,GR,I2,noop`, or `library` (all of them).
    #[arg(long, default_value = "I,LS")]
    pub policies: String,
    /// Report directory (default `gridswitch-switch/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also enumerate every policy sequence to the horizon (|Π|^stages; the check that
    /// every constant sequence ≤ V_switch ≤ the best sequence) into `enumeration.json`.
    #[arg(long)]
    pub enumerate: bool,
    /// Engine settings.
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// Compute (or validate) the islanding levels of a case and write the cut sets.
#[derive(Debug, clap::Args)]
pub struct IslandsArgs {
    /// Case file (MATPOWER `.m` or PSS/E `.raw`).
    pub case: PathBuf,
    /// Levels to compute at most (level 1: 2 islands, level 2: 4, …).
    #[arg(long, default_value_t = 2)]
    pub levels: usize,
    /// Imbalance bound of a new island as a fraction of its parent's load.
    #[arg(long, default_value_t = ras_policies::IslandingOptions::default().max_imbalance_fraction)]
    pub max_imbalance: f64,
    /// Least share of its parent's buses each new island must hold.
    #[arg(long, default_value_t = ras_policies::IslandingOptions::default().min_share)]
    pub min_share: f64,
    /// Validate this cut-set JSON against the case instead of computing levels.
    #[arg(long)]
    pub cuts: Option<PathBuf>,
    /// Write the cut sets as JSON here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Compute N-1-secure branch limits (worst flow over all N-1 outages plus a margin).
#[derive(Debug, clap::Args)]
pub struct N1LimitsArgs {
    /// Case file (PSS/E `.raw` or MATPOWER `.m`).
    pub case: PathBuf,
    /// Margin added to each branch's worst N-1 flow (0.10 = 10 %, as in the paper).
    #[arg(long, default_value_t = 0.10)]
    pub margin: f64,
    /// Output JSON file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Merge the results files of a sweep's shards, checking duplicates and gaps.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Results files (JSON Lines) of the shards.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Merged results file.
    #[arg(long)]
    pub out: PathBuf,
    /// Write the merged file even when contingencies are missing.
    #[arg(long)]
    pub allow_gaps: bool,
}

/// Summary tables and plots of a sweep's results.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Results file (JSON Lines) of a sweep or a merge.
    pub results: PathBuf,
    /// Report directory (report.md and PNG plots).
    #[arg(long)]
    pub out: PathBuf,
    /// Results of the same contingency list with another rollout budget (normally
    /// `--budget uniform`): adds the rollouts saved and the agreement of the decisions.
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// The sweep's case: also draws on the network each branch's share of its contingencies
    /// that ended not saved or collapsed, and its mean switching gain.
    #[arg(long)]
    pub case: Option<PathBuf>,
}

/// Write plausible GENROU + exciter + governor DYR data for a static case.
#[derive(Debug, clap::Args)]
pub struct SynthDyrArgs {
    /// Case file (MATPOWER `.m`, whose `mpc.genfuel` is used when present, or PSS/E `.raw`).
    pub case: PathBuf,
    /// Output DYR file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Run policy switching over a contingency list (all N-1, all N-2, random N-2) to JSON Lines.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Case file (PSS/E `.raw` or MATPOWER `.m`).
    pub case: PathBuf,
    /// Dynamic data (PSS/E `.dyr`).
    #[arg(long)]
    pub dyr: PathBuf,
    /// Contingency list: `all-n2`, `all-n1` or `random:N` (N-2 pairs drawn from --seed).
    #[arg(long, default_value = "all-n2")]
    pub contingencies: String,
    /// Policy set, e.g. `I,LS`, `I,LS,LSV,GR` or `library` (docs/ras-policies.md).
    #[arg(long, default_value = "I,LS")]
    pub policies: String,
    /// Decision horizon after the first dispatch, s: ⌈T / dispatch⌉ stages (overrides
    /// --stages).
    #[arg(long)]
    pub horizon: Option<f64>,
    /// Threads across contingencies (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only shard `i/k` (0 ≤ i < k): the contingencies at positions ≡ i mod k.
    #[arg(long)]
    pub shard: Option<String>,
    /// Time of the branch trips, s.
    #[arg(long, default_value_t = 1.0)]
    pub t_trip: f64,
    /// Results file: JSON Lines, one contingency a line; or, ending in `.parquet`, Parquet
    /// written at the end (the JSON Lines go to `<out>.jsonl` beside it, for --resume).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue the results file: skip the contingencies it already holds.
    #[arg(long)]
    pub resume: bool,
    /// Operating-point noise: log-standard deviation σ of per-load lognormal factors
    /// (mean 1) drawn from streams keyed by (--seed, sample). Needs --op-samples.
    #[arg(long, default_value_t = 0.0)]
    pub op_noise: f64,
    /// Monte-Carlo operating points per load scale (with --op-noise).
    #[arg(long, default_value_t = 0)]
    pub op_samples: usize,
    /// Engine settings.
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// Draw the network (SVG or PNG), as given or at a recorded state of `reproduce`/`switch`.
#[derive(Debug, clap::Args)]
pub struct DrawArgs {
    /// Case file (PSS/E `.raw` or MATPOWER `.m`).
    pub case: PathBuf,
    /// Dynamic data (PSS/E `.dyr`): names each generator's machine model in the tooltips.
    #[arg(long)]
    pub dyr: Option<PathBuf>,
    /// `results.json` of `reproduce` or `switch`: draw a recorded network state.
    #[arg(long)]
    pub state: Option<PathBuf>,
    /// Stage of the switching path to draw: 0 is the first dispatch, K the end of stage K.
    #[arg(long)]
    pub stage: Option<usize>,
    /// Draw the final state of this Table 2 sequence (1-based) instead of a stage.
    #[arg(long, conflicts_with = "stage")]
    pub sequence: Option<usize>,
    /// Operating point of a `reproduce` results file (`nominal`, `stressed`).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Bus positions, CSV with a `bus,x,y` header (default: a seeded graph layout).
    #[arg(long)]
    pub coords: Option<PathBuf>,
    /// Seed of the graph layout.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Title (default: the case name and the state drawn).
    #[arg(long)]
    pub title: Option<String>,
    /// Output picture: `.svg` or `.png`.
    #[arg(long)]
    pub out: PathBuf,
}

/// `UPDATE[,RESIDUAL]` → (update, residual); the residual tolerance defaults to 100 × update.
fn parse_newton_tol(s: &str) -> Result<(f64, f64), String> {
    let v = parse_numbers(s)?;
    if let Some(bad) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        return Err(format!("`{bad}` is not a positive number"));
    }
    match v[..] {
        [update] => Ok((update, 100.0 * update)),
        [update, residual] => Ok((update, residual)),
        _ => Err(format!("`{s}`: expected UPDATE or UPDATE,RESIDUAL")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn newton_tolerances_parse_with_a_default_residual() {
        assert_eq!(parse_newton_tol("1e-10,1e-9"), Ok((1e-10, 1e-9)));
        assert_eq!(parse_newton_tol("1e-8"), Ok((1e-8, 1e-6)));
        for bad in ["0,1", "-1e-7", "x", "1e-7,1e-5,3", "", "1e-7,"] {
            assert!(parse_newton_tol(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn subcommand_help_opens_with_its_listing() {
        let listing = Cli::command();
        let mut built = Cli::command();
        built.build();
        let mut n = 0;
        for sub in listing.get_subcommands() {
            let name = sub.get_name();
            let mut full = built.find_subcommand_mut(name).expect("subcommand").clone();
            full.build();
            let about = |c: &clap::Command| c.get_about().map(ToString::to_string);
            assert!(about(sub).is_some(), "{name}: no listing text");
            assert_eq!(about(&full), about(sub), "{name}");
            assert!(full.get_long_about().is_none(), "{name}");
            assert!(
                full.get_arguments().count() > 0,
                "{name}: arguments not built"
            );
            n += 1;
        }
        assert_eq!(n, 11);
    }
}

//! `gridswitch simulate`: a time-domain run of a RAW/MATPOWER case with DYR dynamics.

use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context};
use grid_model::dynamics::build::{BuiltModel, DynamicOptions, LoadModel};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::output::{self, Decimated, Sink, Streamer, Stride};
use grid_model::dynamics::sim::{CollapseCause, SimError, SimOptions, Simulation};
use grid_model::io::dyr::read_dyr;
use grid_model::io::read_case;
use grid_model::Case;
use serde::{Deserialize, Serialize};

use policy_switch::OperatingPoint;

use super::Outcome;
use crate::args::SimulateArgs;
use crate::engine::{model_at, OpNoise};

/// A scenario file: events and optional run settings.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Scenario {
    /// Final time, s.
    tf: Option<f64>,
    /// Step, s (a number or a fraction such as "1/120").
    step: Option<toml::Value>,
    /// Events.
    #[serde(default)]
    events: Vec<EventSpec>,
}

/// What `--summary` writes.
#[derive(Debug, Serialize)]
struct Summary {
    outcome: &'static str,
    t_end: f64,
    tf: f64,
    step: f64,
    cause: Option<String>,
    /// The collapse's cause as data (`{"kind": "voltage_out_of_range", "bus": …, "v": …}`).
    collapse_cause: Option<CollapseCause>,
    steps: u64,
    newton_iterations: u64,
    jacobian_evaluations: u64,
    factorizations: u64,
    pivot_reuses: u64,
    linear_solves: u64,
    wall_seconds: f64,
    build_seconds: f64,
}

/// Loads a case and its dynamic data, moves it to load scale `load_scale` and converter
/// share `renewable_share`, solves the initial power flow and builds the initialised model.
pub fn load_model(
    case_path: &Path,
    dyr_path: &Path,
    load_scale: f64,
    renewable_share: f64,
    opts: &DynamicOptions,
) -> anyhow::Result<(Case, BuiltModel)> {
    let case = read_case(case_path)
        .with_context(|| format!("cannot read case {}", case_path.display()))?;
    let dyn_data = read_dyr(dyr_path, &case)
        .with_context(|| format!("cannot read dynamic data {}", dyr_path.display()))?;
    for w in case.warnings.iter().chain(&dyn_data.warnings) {
        eprintln!("warning: {w}");
    }
    if !(load_scale.is_finite() && load_scale > 0.0) {
        bail!("--load-scale must be a finite factor > 0");
    }
    if !(renewable_share.is_finite() && (0.0..=1.0).contains(&renewable_share)) {
        bail!("--renewable-share must be a fraction in [0, 1]");
    }
    let point = OperatingPoint {
        load_scale,
        op_sample: None,
        renewable_share,
    };
    let at = model_at(&case, &dyn_data, point, OpNoise::OFF, opts)
        .with_context(|| format!("initialising {}", case_path.display()))?;
    Ok((at.case, at.built))
}

/// Parses a step given as seconds (`0.008333`) or as a fraction (`1/120`).
pub fn parse_step(s: &str) -> Result<f64, String> {
    let v = match s.split_once('/') {
        Some((a, b)) => {
            let (a, b): (f64, f64) = (
                a.trim().parse().map_err(|_| format!("bad step `{s}`"))?,
                b.trim().parse().map_err(|_| format!("bad step `{s}`"))?,
            );
            a / b
        }
        None => s.trim().parse().map_err(|_| format!("bad step `{s}`"))?,
    };
    if v.is_finite() && v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(format!("step `{s}` must be in (0, 1] s"))
    }
}

fn read_scenario(path: &Path) -> anyhow::Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("scenario {}", path.display()))
}

/// Runs the subcommand.
pub fn run(args: &SimulateArgs) -> anyhow::Result<Outcome> {
    let scenario = match &args.scenario {
        Some(p) => read_scenario(p)?,
        None => Scenario::default(),
    };
    let tf = args.tf.or(scenario.tf).unwrap_or(20.0);
    let step = match (&args.step, &scenario.step) {
        (Some(s), _) => parse_step(s).map_err(anyhow::Error::msg)?,
        (None, Some(toml::Value::String(s))) => parse_step(s).map_err(anyhow::Error::msg)?,
        (None, Some(toml::Value::Float(v))) => {
            parse_step(&v.to_string()).map_err(anyhow::Error::msg)?
        }
        (None, Some(other)) => bail!("scenario step must be a number or \"1/120\", found {other}"),
        (None, None) => 1.0 / 120.0,
    };
    if !(tf.is_finite() && tf > 0.0) {
        bail!("--tf must be > 0");
    }
    let channel_spec = if args.channels.is_empty() {
        output::DEFAULT_CHANNELS.to_string()
    } else {
        args.channels.join(",")
    };
    let channel_items = output::parse_spec(&channel_spec).context("--channels")?;
    let t_build = Instant::now();
    let opts = DynamicOptions {
        swing: args.swing.into(),
        loads: args
            .conl
            .map_or(LoadModel::ConstantImpedance, LoadModel::Conl),
        ..Default::default()
    };
    let (case, built) = load_model(
        &args.case,
        &args.dyr,
        args.load_scale,
        args.renewable_share,
        &opts,
    )?;
    let mut sim_opts = SimOptions {
        h: step,
        ..Default::default()
    };
    if let Some((update, residual)) = args.newton_tol {
        let solver = &mut sim_opts.solver;
        (solver.atol, solver.rtol, solver.residual_tol) = (update, update, residual);
    }
    let mut sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, sim_opts)
        .context("initialising the simulation")?;
    let mut events = scenario.events;
    events.extend(args.event.iter().cloned());
    for e in &events {
        sim.schedule(e.resolve(&case)?);
    }
    let build_seconds = t_build.elapsed().as_secs_f64();

    let stride = match (args.out_every, args.out_dt) {
        (Some(0), _) => bail!("--out-every must be at least 1"),
        (Some(every), _) => Stride { every },
        (None, Some(dt)) => Stride::from_dt(dt, step).map_err(anyhow::Error::msg)?,
        (None, None) => Stride::default(),
    };
    let metadata = file_metadata(args, &case, &events, &channel_spec, step, tf);
    let sinks = args
        .out
        .iter()
        .map(|p| {
            let precision = args.out_precision.into();
            crate::output::open_sink(p, &metadata, precision, !args.out_inline)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut plot_rows = Decimated::new(&["omega_", "V_"], 2000);
    let mut streams = Vec::new();
    // Resolved even without a file, so a wrong spec is reported either way.
    let set = output::resolve(&channel_items, &case, &sim).context("--channels")?;
    if !sinks.is_empty() {
        streams.push(Streamer::new(set, stride, sinks).context("starting the output")?);
    }
    if args.plot.is_some() {
        let set = output::resolve(&output::parse_spec("omega,V")?, &case, &sim)?;
        let sinks: Vec<Box<dyn Sink + '_>> = vec![Box::new(&mut plot_rows)];
        streams.push(Streamer::new(set, Stride::default(), sinks)?);
    }

    let t_run = Instant::now();
    let mut observe = |s: &Simulation| {
        let mut ok = true;
        for st in &mut streams {
            ok &= st.observe(s);
        }
        ok
    };
    observe(&sim);
    let result = match &args.relays {
        None => sim.run_until(tf, &mut observe).map(|_| ()),
        Some(path) => run_protected(
            args,
            path,
            &case,
            &dyr_data(&args.dyr, &case)?,
            &mut sim,
            tf,
            |s| {
                observe(s);
            },
        )?,
    };
    let wall_seconds = t_run.elapsed().as_secs_f64();
    let mut streams = streams.into_iter();
    if !args.out.is_empty() {
        if let Some(st) = streams.next() {
            let names: Vec<String> = args.out.iter().map(|p| p.display().to_string()).collect();
            st.finish()
                .with_context(|| format!("cannot write {}", names.join(", ")))?;
        }
    }
    if let Some(st) = streams.next() {
        st.finish()?;
    }
    drop(streams);
    let stats = sim.stats();
    let (outcome, cause, collapse_cause) = match &result {
        Ok(()) => ("completed", None, None),
        Err(SimError::Collapse { cause, .. }) => {
            ("collapsed", Some(cause.to_string()), Some(cause.clone()))
        }
        Err(e) => ("failed", Some(e.to_string()), None),
    };
    if let Some(path) = &args.plot {
        crate::plot::trajectory_plot(path, &plot_rows.traj, &case.name)
            .with_context(|| format!("cannot write plot {}", path.display()))?;
    }
    let summary = Summary {
        outcome,
        t_end: sim.t(),
        tf,
        step,
        cause: cause.clone(),
        collapse_cause,
        steps: stats.steps,
        newton_iterations: stats.newton_iterations,
        jacobian_evaluations: stats.jacobian_evaluations,
        factorizations: stats.factorizations,
        pivot_reuses: stats.pivot_reuses,
        linear_solves: stats.linear_solves,
        wall_seconds,
        build_seconds,
    };
    if let Some(path) = &args.summary {
        let text = serde_json::to_string_pretty(&summary)?;
        std::fs::write(path, text + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    eprintln!(
        "{}: {} at t = {:.4} s; {} steps, {} Newton iterations, {} factorisations ({} kept their pivots), {:.1} ms",
        case.name,
        outcome,
        sim.t(),
        stats.steps,
        stats.newton_iterations,
        stats.factorizations,
        stats.pivot_reuses,
        wall_seconds * 1e3
    );
    match cause {
        Some(c) => {
            eprintln!("cause: {c}");
            Ok(Outcome::Collapsed)
        }
        None => Ok(Outcome::Success),
    }
}

fn dyr_data(path: &Path, case: &Case) -> anyhow::Result<grid_model::io::dyr::DynamicData> {
    read_dyr(path, case).with_context(|| format!("cannot read dynamic data {}", path.display()))
}

/// Runs under protection, printing the cascade as it happens and the final outcome.
fn run_protected(
    args: &SimulateArgs,
    settings_path: &Path,
    case: &Case,
    dyn_data: &grid_model::io::dyr::DynamicData,
    sim: &mut Simulation,
    tf: f64,
    mut on_step: impl FnMut(&Simulation),
) -> anyhow::Result<Result<(), SimError>> {
    let settings = if settings_path.as_os_str() == "default" {
        relays::Settings::default()
    } else {
        relays::Settings::read(settings_path)
            .with_context(|| format!("relay settings {}", settings_path.display()))?
    };
    let limits = match &args.limits {
        Some(p) => Some(
            relays::LineLimits::read(p).with_context(|| format!("line limits {}", p.display()))?,
        ),
        None => None,
    };
    let mut prot = relays::Protection::new(case, sim, Some(dyn_data), &settings, limits.as_ref())?;
    let mut events = Vec::new();
    let end = prot.run_until_observed(
        sim,
        tf,
        |e| {
            eprintln!(
                "{:9.4} s  {:<18} {:<28} {}",
                e.t,
                format!("{:?}", e.kind),
                e.element,
                e.cause
            );
            events.push(e.clone());
        },
        |s| on_step(s),
    )?;
    if let Some(p) = &args.events_log {
        let f =
            std::fs::File::create(p).with_context(|| format!("cannot create {}", p.display()))?;
        relays::events::write_csv(&events, std::io::BufWriter::new(f))
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    let o = prot.outcome(sim);
    eprintln!("\nOutcome at t = {:.2} s", o.t);
    eprintln!(
        "  served load        {:8.1} of {:.1} MVA",
        o.served_mva, o.total_mva
    );
    eprintln!("  buses lost         {:8}", o.buses_lost);
    eprintln!("  generators lost    {:8}", o.generators_lost);
    eprintln!("  full loads lost    {:8}", o.full_loads_lost);
    eprintln!(
        "  lines lost         {:8} (+ {} transformers)",
        o.lines_lost, o.transformers_lost
    );
    eprintln!("  islands            {:8}", o.islands);
    eprintln!(
        "  voltage band       {} (V {:.3}–{:.3} pu)",
        if o.band_ok {
            "within 0.9–1.12 pu"
        } else {
            "VIOLATED"
        },
        o.v_min,
        o.v_max
    );
    Ok(match end {
        relays::RunEnd::Completed => Ok(()),
        relays::RunEnd::Collapsed(t) => match prot.collapse_cause() {
            Some(cause) => Err(SimError::Collapse {
                t,
                cause: cause.clone(),
            }),
            None => Err(SimError::Invalid(format!("collapsed at t = {t:.4} s"))),
        },
    })
}

/// Key-value metadata of a Parquet trajectory: what was run, with which gridswitch.
fn file_metadata(
    args: &SimulateArgs,
    case: &Case,
    events: &[EventSpec],
    channels: &str,
    step: f64,
    tf: f64,
) -> Vec<(String, String)> {
    let events: Vec<String> = events.iter().map(|e| e.to_string()).collect();
    [
        ("gridswitch_version", env!("CARGO_PKG_VERSION").to_string()),
        ("case", args.case.display().to_string()),
        ("case_name", case.name.clone()),
        ("dyr", args.dyr.display().to_string()),
        ("events", events.join(";")),
        ("channels", channels.to_string()),
        ("step", ryu::Buffer::new().format(step).to_string()),
        (
            "precision",
            format!("{:?}", args.out_precision).to_ascii_lowercase(),
        ),
        ("tf", ryu::Buffer::new().format(tf).to_string()),
        (
            "load_scale",
            ryu::Buffer::new().format(args.load_scale).to_string(),
        ),
        (
            "renewable_share",
            ryu::Buffer::new().format(args.renewable_share).to_string(),
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_parse_as_numbers_or_fractions() {
        assert_eq!(parse_step("1/120").unwrap(), 1.0 / 120.0);
        assert_eq!(parse_step("0.01").unwrap(), 0.01);
        assert!(parse_step("0").is_err());
        assert!(parse_step("1/0").is_err());
        assert!(parse_step("abc").is_err());
    }

    #[test]
    fn scenario_files_parse() {
        let s: Scenario = toml::from_str(
            "tf = 5\nstep = \"1/60\"\n[[events]]\nkind = \"trip\"\nfrom = 19\nto = 20\nt = 1.0\n\
             [[events]]\nkind = \"fault\"\nbus = 16\nt_on = 1.0\nt_off = 1.1\n",
        )
        .unwrap();
        assert_eq!(s.events.len(), 2);
        assert!(matches!(s.events[1], EventSpec::Fault { x, .. } if x == 1e-4));
        assert!(toml::from_str::<Scenario>("tf = 5\nbogus = 1\n").is_err());
    }
}

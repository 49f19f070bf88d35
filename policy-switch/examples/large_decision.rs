//! One policy-switching decision on a large case (issue 8): synthesised dynamics
//! (`grid_model::synth`), relays with N-1 + 10 % limits, islanding levels, policies I and LS,
//! 8 rollouts each over 3 stages of 5 s with 2 % load noise, from the first dispatch after
//! an N-2. Prints the time of every setup step and of the decision (`estimate`).
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release -p policy-switch --example large_decision -- \
//!     case2383wp trip:138-67:1 trip:32-31:1
//! ```
//!
//! The first argument names a case in `cases/matpower/`; the rest are contingency events
//! (as for `gridswitch simulate`). Too slow for a criterion bench (10 samples of tens of
//! seconds each); figures in docs/BENCHMARKS.md, "Large cases".

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::initial_pf::solve_initial;
use grid_model::dynamics::sim::SimOptions;
use grid_model::io::dyr::parse_dyr;
use grid_model::io::read_case;
use grid_model::powerflow::PfOptions;
use grid_model::synth::{read_genfuel, synthesize};
use policy_switch::{estimate, Exogenous, MdpConfig, World, WorldSpec};
use ras_policies::{build_policies, IslandingLevels, IslandingOptions};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("case2383wp", String::as_str);
    let events: Vec<&str> = if args.len() > 1 {
        args[1..].iter().map(String::as_str).collect()
    } else {
        vec!["trip:138-67:1", "trip:32-31:1"]
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cases/matpower")
        .join(format!("{name}.m"));
    let clock = Instant::now();
    let lap = |what: &str, t: &mut (f64, f64)| {
        let now = (clock.elapsed().as_secs_f64(), cpu_seconds());
        eprintln!(
            "{what:<40} {:8.2} s wall {:8.2} s CPU",
            now.0 - t.0,
            now.1 - t.1
        );
        *t = now;
    };
    let mut t = (0.0, cpu_seconds());
    let case = read_case(&path)?;
    let fuels = read_genfuel(&path)?;
    let synth = synthesize(&case, fuels.as_deref())?;
    let dyn_data = parse_dyr(&synth.dyr, Path::new("synth.dyr"), &case)?;
    let pf = solve_initial(&case, &PfOptions::default())?.solution;
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default())?;
    lap("read, synth-dyr, power flow, build", &mut t);
    let limits = relays::n1_limits(&case, 0.10, &PfOptions::default())?;
    lap("N-1 limits", &mut t);
    let levels = Arc::new(IslandingLevels::compute(
        &case,
        &IslandingOptions::default(),
    )?);
    lap("islanding levels", &mut t);
    let contingency = events
        .iter()
        .map(|e| e.parse())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e: grid_model::dynamics::event::EventError| e.message)?;
    let world = World::new(WorldSpec {
        case: case.clone(),
        dyn_data: Some(dyn_data),
        built,
        sim_opts: SimOptions::default(),
        relays: relays::Settings::default(),
        limits: Some(limits),
        policies: build_policies("I,LS", Some(&levels))?,
        contingency,
        config: MdpConfig {
            exogenous: Exogenous { load_noise: 0.02 },
            ..Default::default()
        },
    })?;
    let mut w = world.worker()?;
    let Some(s0) = world.initial_state(&mut w)? else {
        eprintln!("{name}: the band holds after {events:?}: no decision to time");
        return Ok(());
    };
    lap("contingency until the band breaks", &mut t);
    let est = estimate(&world, &s0, &[0, 1], 8, 7)?;
    lap("decision: 2 policies × 8 rollouts", &mut t);
    for e in &est {
        eprintln!(
            "  {:<4} mean {:.4} std {:.4} rollouts {}",
            e.policy, e.mean, e.std, e.rollouts
        );
    }
    Ok(())
}

/// User + system CPU time of this process, s (Linux `/proc/self/stat`, 10 ms ticks; NaN
/// elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}

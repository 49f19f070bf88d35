//! Protection on the IEEE 39-bus system (the paper's data): N-1 limits, the N-2 outage of
//! 19–20 and 2–25, determinism of the event log.

use std::path::{Path, PathBuf};

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::{read_dyr, DynamicData};
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::Case;
use relays::{n1_limits, run_with_protection, Event, LineLimits, Settings};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The paper's case with every load scaled by `load_scale` before the power flow.
fn paper_case(load_scale: f64) -> (Case, DynamicData) {
    let mut case = read_raw(&repo().join("cases/ieee39/ieee39_paper.raw")).unwrap();
    for l in &mut case.loads {
        l.p *= load_scale;
        l.q *= load_scale;
        l.ip *= load_scale;
        l.iq *= load_scale;
        l.yp *= load_scale;
        l.yq *= load_scale;
    }
    for g in &mut case.generators {
        g.pg *= load_scale;
    }
    let dyn_data = read_dyr(&repo().join("cases/ieee39/ieee39_paper.dyr"), &case).unwrap();
    (case, dyn_data)
}

fn simulation(case: &Case, dyn_data: &DynamicData) -> Simulation {
    let pf = solve_ac(case, &PfOptions::default()).unwrap();
    assert!(pf.converged);
    let built = build(case, dyn_data, &pf, &DynamicOptions::default()).unwrap();
    Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap()
}

fn run_n2(load_scale: f64, limits: &LineLimits, t_end: f64) -> (Vec<Event>, relays::Outcome) {
    let (case, dyn_data) = paper_case(load_scale);
    let mut sim = simulation(&case, &dyn_data);
    for e in ["trip:19-20:1.0", "trip:2-25:1.0"] {
        let spec: EventSpec = e.parse().unwrap();
        sim.schedule(spec.resolve(&case).unwrap());
    }
    let mut log = Vec::new();
    let out = run_with_protection(
        &mut sim,
        &case,
        Some(&dyn_data),
        &Settings::default(),
        Some(limits),
        t_end,
        |e| log.push(e.clone()),
    )
    .unwrap();
    (log, out)
}

#[test]
#[ignore = "exploration: prints the cascade for a range of load scales"]
fn explore() {
    for scale in [1.0, 1.05, 1.1, 1.15, 1.2] {
        let (case, _) = paper_case(scale);
        let limits = n1_limits(&case, 0.10, &PfOptions::default()).unwrap();
        let (log, out) = run_n2(scale, &limits, 30.0);
        eprintln!("=== scale {scale}");
        for e in &log {
            eprintln!("{e}");
        }
        eprintln!("{out}");
    }
}

fn csv(log: &[Event]) -> String {
    let mut out = Vec::new();
    relays::events::write_csv(log, &mut out).unwrap();
    String::from_utf8(out).unwrap()
}

#[test]
fn n1_limits_of_the_paper_case() {
    let (case, _) = paper_case(1.0);
    let limits = n1_limits(&case, 0.10, &PfOptions::default()).unwrap();
    assert_eq!(limits.branches.len(), case.branches.len());
    // 19–20 isolates buses 20 and 34: skipped as islanding, like every generator step-up.
    assert!(limits.skipped_islanding.iter().any(|b| b == "19-20(1)"));
    assert!(limits.skipped_diverged.is_empty());
    for b in &limits.branches {
        assert!(b.worst_mva >= b.base_mva - 1e-9);
        assert!((b.limit_mva - 1.1 * b.worst_mva).abs() < 1e-9);
    }
    // Some branch carries more in an outage than in the base case.
    assert!(limits.branches.iter().any(|b| b.worst_outage.is_some()));
    let back = LineLimits::from_json(&limits.to_json()).unwrap();
    assert_eq!(back.mva_for(&case).unwrap().len(), case.branches.len());
    let mut other = case.clone();
    other.branches.pop();
    assert!(back.mva_for(&other).is_err());
}

#[test]
fn n2_outage_cascades_under_n1_limits_deterministically() {
    let (case, _) = paper_case(1.0);
    let limits = n1_limits(&case, 0.10, &PfOptions::default()).unwrap();
    let (log, out) = run_n2(1.0, &limits, 30.0);
    let relay_branch_trips = log
        .iter()
        .filter(|e| e.kind == relays::EventKind::BranchLost && e.cause != "event")
        .count();
    let gen_trips = log
        .iter()
        .filter(|e| e.kind == relays::EventKind::GeneratorLost)
        .count();
    eprintln!("{}\n{out}", csv(&log));
    assert!(relay_branch_trips >= 1, "protection opened no branch");
    assert!(gen_trips >= 1, "no generator lost");
    assert!(out.buses_lost >= 1 && out.served_mva < out.total_mva);
    let (again, out2) = run_n2(1.0, &limits, 30.0);
    assert_eq!(csv(&log), csv(&again), "event logs differ between runs");
    assert_eq!(out, out2);
}

#[test]
fn protection_snapshot_restores_the_continuation() {
    let (case, dyn_data) = paper_case(1.0);
    let limits = n1_limits(&case, 0.10, &PfOptions::default()).unwrap();
    let mut sim = simulation(&case, &dyn_data);
    for e in ["trip:19-20:1.0", "trip:2-25:1.0"] {
        let spec: EventSpec = e.parse().unwrap();
        sim.schedule(spec.resolve(&case).unwrap());
    }
    let settings = Settings::default();
    let mut prot =
        relays::Protection::new(&case, &sim, Some(&dyn_data), &settings, Some(&limits)).unwrap();
    prot.run_until(&mut sim, 20.0, |_| {}).unwrap();
    let (snap_sim, snap_prot) = (sim.snapshot(), prot.snapshot());
    let mut first = Vec::new();
    prot.run_until(&mut sim, 30.0, |e| first.push(e.clone()))
        .unwrap();
    let out1 = prot.outcome(&sim);
    sim.restore(&snap_sim);
    prot.restore(&snap_prot);
    let mut second = Vec::new();
    prot.run_until(&mut sim, 30.0, |e| second.push(e.clone()))
        .unwrap();
    assert!(!first.is_empty(), "the cascade continues after 20 s");
    assert_eq!(csv(&first), csv(&second));
    // The restored run refreshes its Jacobian: voltages agree to round-off, counts exactly.
    let out2 = prot.outcome(&sim);
    assert!((out1.v_min - out2.v_min).abs() < 1e-9 && (out1.v_max - out2.v_max).abs() < 1e-9);
    let counts = |o: &relays::Outcome| {
        (
            o.buses_lost,
            o.generators_lost,
            o.full_loads_lost,
            o.lines_lost,
            o.islands,
        )
    };
    assert_eq!(counts(&out1), counts(&out2));
    assert!((out1.served_mva - out2.served_mva).abs() < 1e-9);
}

//! Collapse detection (issue 14 item 6): the paper's IEEE 39 data with load and generation
//! ×1.10, generator protection off, branches 5–6 and 13–14 tripped at 1 s. Without the
//! collapse criteria the solver kept finding solutions with bus voltages up to 64,547 pu for
//! 255,451 substeps before it failed at 7.175 s; now the run is declared collapsed, with a
//! cause, at a cost bounded by a few normal runs.

use std::path::{Path, PathBuf};

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::initial_pf::solve_initial;
use grid_model::dynamics::sim::{CollapseCause, SimOptions, Simulation};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::PfOptions;
use relays::{run_with_protection, Settings};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs the scaled case for 20 s under protection after `events`; returns the outcome and
/// the integrator's substeps (accepted and rejected).
fn run(events: &[&str]) -> (relays::Outcome, u64, Option<CollapseCause>) {
    let case = read_raw(&repo().join("tests/data/ieee39_paper_x110.raw")).unwrap();
    let dyn_data = read_dyr(&repo().join("cases/ieee39/ieee39_paper.dyr"), &case).unwrap();
    let pf = solve_initial(&case, &PfOptions::default())
        .unwrap()
        .solution;
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let mut sim =
        Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    for e in events {
        let spec: EventSpec = e.parse().unwrap();
        sim.schedule(spec.resolve(&case).unwrap());
    }
    let settings = Settings::read(&repo().join("tests/data/relays_no_generator.toml")).unwrap();
    assert!(!settings.generator.enabled);
    let o = run_with_protection(
        &mut sim,
        &case,
        Some(&dyn_data),
        &settings,
        None,
        20.0,
        |_| {},
    )
    .unwrap();
    let st = sim.stats();
    let cause = sim.collapse().map(|(_, c)| c.clone());
    (o, st.steps + st.rejected_steps, cause)
}

#[test]
fn a_runaway_collapse_is_declared_early_with_its_cause() {
    let (normal, normal_steps, none) = run(&[]);
    assert!(!normal.collapsed && none.is_none(), "{normal}");
    assert!(normal.collapse_cause.is_none());
    let (o, steps, cause) = run(&["trip:5-6:1", "trip:13-14:1"]);
    assert!(o.collapsed, "{o}");
    let cause = cause.expect("the simulation records the cause");
    assert_eq!(
        o.collapse_cause.as_ref(),
        Some(&cause),
        "the outcome carries it"
    );
    assert!(
        !matches!(cause, CollapseCause::NewtonFailure { .. }),
        "a physical criterion, not the solver, ends the run: {cause}"
    );
    eprintln!(
        "collapsed at t = {:.3} s: {cause}; {steps} substeps (normal 20 s run: {normal_steps})",
        o.t
    );
    assert!(
        steps < 5 * normal_steps,
        "{steps} substeps against {normal_steps} for a normal 20 s run ({cause})"
    );
    // The cause round-trips through JSON with its tag, and old records without the field
    // still read.
    let json = serde_json::to_string(&o).unwrap();
    assert!(json.contains("\"collapse_cause\":{\"kind\":"), "{json}");
    let back: relays::Outcome = serde_json::from_str(&json).unwrap();
    assert_eq!(back, o);
    let mut old: serde_json::Value = serde_json::from_str(&json).unwrap();
    old.as_object_mut().unwrap().remove("collapse_cause");
    let old: relays::Outcome = serde_json::from_value(old).unwrap();
    assert!(old.collapse_cause.is_none());
}

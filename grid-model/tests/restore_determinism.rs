//! A restored snapshot continues bit for bit the same whatever the simulation ran before it
//! (other branches, load sheds, machine trips, faults): nothing of an earlier run may leak
//! into the arithmetic of the next one (issue 14 item 1, sweeps differing across shards).

use std::path::{Path, PathBuf};

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::{ActionKind, EventSpec};
use grid_model::dynamics::sim::{SimOptions, Simulation, Snapshot};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::Case;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn setup() -> (Case, Simulation) {
    let dir = repo().join("cases/ieee39");
    let case = read_raw(&dir.join("ieee39_paper.raw")).unwrap();
    let dyn_data = read_dyr(&dir.join("ieee39_paper.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    (case, sim)
}

fn schedule(sim: &mut Simulation, case: &Case, events: &[&str]) {
    for e in events {
        let spec: EventSpec = e.parse().unwrap();
        sim.schedule(spec.resolve(case).unwrap());
    }
}

/// From `s0`: shed 20 % of three loads, run 1.5 s; returns the bits of `y` and the Ybus.
fn continuation(sim: &mut Simulation, s0: &Snapshot) -> (Vec<u64>, Vec<u64>) {
    sim.restore(s0);
    let shed: Vec<ActionKind> = [3, 7, 11]
        .into_iter()
        .map(|load| ActionKind::LoadScale { load, scale: 0.8 })
        .collect();
    sim.apply_now(&shed).unwrap();
    sim.run_until(s0.state.t + 1.5, |_| true).unwrap();
    let y = sim.state().y.iter().map(|v| v.to_bits()).collect();
    let ybus = sim
        .dae()
        .ybus()
        .matrix()
        .val()
        .iter()
        .flat_map(|v| [v.re.to_bits(), v.im.to_bits()])
        .collect();
    (y, ybus)
}

#[test]
fn a_restored_snapshot_does_not_depend_on_what_ran_before() {
    let (case, mut sim) = setup();
    // The paper's N-2: an island forms at 1 s.
    schedule(&mut sim, &case, &["trip:19-20:1", "trip:2-25:1"]);
    sim.run_until(2.0, |_| true).unwrap();
    let s0 = sim.snapshot();
    let reference = continuation(&mut sim, &s0);

    // A predecessor with every kind of status change, each undone or not.
    sim.restore(&s0);
    let odd: Vec<ActionKind> = (0..case.loads.len())
        .map(|load| ActionKind::LoadScale {
            load,
            scale: 0.37 + 0.01 * load as f64,
        })
        .collect();
    sim.apply_now(&odd).unwrap();
    schedule(
        &mut sim,
        &case,
        &["fault:16:2.1:2.2", "trip:16-17:2.3", "close:16-17:2.6"],
    );
    sim.run_until(3.0, |_| true).unwrap();
    let after_other = continuation(&mut sim, &s0);
    assert!(
        after_other.1 == reference.1,
        "Ybus after restore depends on the history"
    );
    assert!(
        after_other.0 == reference.0,
        "the continuation depends on the history"
    );
    // And twice in a row.
    assert!(continuation(&mut sim, &s0) == reference);
}

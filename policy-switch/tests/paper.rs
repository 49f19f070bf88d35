//! The paper's N-2 on IEEE 39 through the whole stack.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::sim::SimOptions;
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use policy_switch::{run_experiments, MdpConfig, SwitchConfig, World, WorldSpec};
use ras_policies::{build_policies, IslandingLevels, IslandingOptions};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn paper_n2_experiments() {
    let case = read_raw(&repo().join("cases/ieee39/ieee39_paper.raw")).unwrap();
    let dyn_data = read_dyr(&repo().join("cases/ieee39/ieee39_paper.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let limits = relays::n1_limits(&case, 0.10, &PfOptions::default()).unwrap();
    let levels = Arc::new(IslandingLevels::compute(&case, &IslandingOptions::default()).unwrap());
    let policies = build_policies("I,LS", Some(&levels)).unwrap();
    let world = World::new(WorldSpec {
        case: case.clone(),
        dyn_data: Some(dyn_data),
        built,
        sim_opts: SimOptions::default(),
        relays: relays::Settings::default(),
        limits: Some(limits),
        policies,
        contingency: vec![
            "trip:19-20:1.0".parse().unwrap(),
            "trip:2-25:1.0".parse().unwrap(),
        ],
        config: MdpConfig::default(),
    })
    .unwrap();
    let mut w = world.worker().unwrap();
    let s0 = world.initial_state(&mut w).unwrap();
    let Some(s0) = s0 else {
        panic!("the band never broke");
    };
    eprintln!("first dispatch at {} s: {:?}", s0.outcome.t, s0.outcome);
    let report = run_experiments(
        &world,
        &s0,
        &[vec![0], vec![1], vec![0, 1]],
        &SwitchConfig::default(),
    )
    .unwrap();
    eprintln!("{}", serde_json::to_string_pretty(&report).unwrap());
    assert!(report.theorem1_holds);
}

#[test]
#[ignore = "diagnostic"]
fn paper_n2_event_log() {
    let case = read_raw(&repo().join("cases/ieee39/ieee39_paper.raw")).unwrap();
    let dyn_data = read_dyr(&repo().join("cases/ieee39/ieee39_paper.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let limits = relays::n1_limits(&case, 0.10, &PfOptions::default()).unwrap();
    let mut sim = grid_model::dynamics::sim::Simulation::new(
        built.dae,
        built.x0,
        built.y0,
        0.0,
        SimOptions::default(),
    )
    .unwrap();
    for e in ["trip:19-20:1.0", "trip:2-25:1.0"] {
        let e: grid_model::dynamics::event::EventSpec = e.parse().unwrap();
        sim.schedule(e.resolve(&case).unwrap());
    }
    let mut prot = relays::Protection::new(
        &case,
        &sim,
        Some(&dyn_data),
        &relays::Settings::default(),
        Some(&limits),
    )
    .unwrap();
    prot.run_until(&mut sim, 1.5, |e| eprintln!("{e:?}"))
        .unwrap();
    eprintln!("at 1.5: {:?}", prot.outcome(&sim));
    let shed: Vec<_> = (0..case.loads.len())
        .map(|k| grid_model::dynamics::event::ActionKind::LoadScale {
            load: k,
            scale: 0.9,
        })
        .collect();
    sim.apply_now(&shed).unwrap();
    prot.run_until(&mut sim, 6.5, |e| eprintln!("{e:?}"))
        .unwrap();
    eprintln!("at 6.5: {:?}", prot.outcome(&sim));
}

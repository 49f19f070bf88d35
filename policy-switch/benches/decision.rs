//! One policy-switching decision on IEEE 39 (the paper's data and N-2, relays with N-1 +
//! 10 % limits): 2 policies × 32 rollouts × a 15 s horizon (3 stages of 5 s), with 2 % load
//! noise so that the rollouts differ; and the cost of one MDP-state snapshot clone.

use std::path::Path;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::sim::SimOptions;
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use policy_switch::{estimate, Exogenous, MdpConfig, World, WorldSpec};
use ras_policies::{build_policies, IslandingLevels, IslandingOptions};

fn world() -> World {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/ieee39");
    let case = read_raw(&dir.join("ieee39_paper.raw")).expect("case");
    let dyn_data = read_dyr(&dir.join("ieee39_paper.dyr"), &case).expect("dyr");
    let pf = solve_ac(&case, &PfOptions::default()).expect("pf");
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).expect("build");
    let limits = relays::n1_limits(&case, 0.10, &PfOptions::default()).expect("limits");
    let levels =
        Arc::new(IslandingLevels::compute(&case, &IslandingOptions::default()).expect("levels"));
    World::new(WorldSpec {
        case: case.clone(),
        dyn_data: Some(dyn_data),
        built,
        sim_opts: SimOptions::default(),
        relays: relays::Settings::default(),
        limits: Some(limits),
        policies: build_policies("I,LS", Some(&levels)).expect("policies"),
        contingency: vec![
            "trip:19-20:1.0".parse().expect("e"),
            "trip:2-25:1.0".parse().expect("e"),
        ],
        config: MdpConfig {
            exogenous: Exogenous { load_noise: 0.02 },
            ..Default::default()
        },
    })
    .expect("world")
}

fn bench(c: &mut Criterion) {
    let world = world();
    let mut w = world.worker().expect("worker");
    let s0 = world
        .initial_state(&mut w)
        .expect("initial")
        .expect("band breaks");
    let mut g = c.benchmark_group("policy_switch");
    g.sample_size(10);
    g.bench_function("mdp_state_clone", |b| {
        b.iter(|| std::hint::black_box(s0.clone()))
    });
    g.bench_function("decision_2x32_15s", |b| {
        b.iter(|| estimate(&world, &s0, &[0, 1], 32, 7).expect("estimate"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Criterion benches: the offline islanding computation (case39, case2383wp) and the cost of
//! one policy decision on a running IEEE 39 simulation (initial state: LSV finds no low bus,
//! GR no over-frequency island, so both measure the full scan).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::io::read_case;
use grid_model::powerflow::{solve_ac, PfOptions};
use ras_policies::{
    GeneratorRejection, Islanding, IslandingLevels, IslandingOptions, LoadShedding,
    LocatedLoadShedding, Noop, Policy, PolicyInput, PolicyMemory,
};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn islanding(c: &mut Criterion) {
    let opts = IslandingOptions::default();
    for name in ["case39", "case2383wp"] {
        let case = read_case(repo().join(format!("cases/matpower/{name}.m"))).unwrap();
        let mut g = c.benchmark_group("islanding");
        if name == "case2383wp" {
            g.sample_size(10);
        }
        g.bench_function(name, |b| {
            b.iter(|| IslandingLevels::compute(black_box(&case), &opts).unwrap())
        });
        g.finish();
    }
}

fn policies(c: &mut Criterion) {
    let dir = repo().join("cases/ieee39");
    let case = read_raw(&dir.join("ieee39.raw")).unwrap();
    let dyn_data = read_dyr(&dir.join("ieee39_ref.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    let levels = Arc::new(IslandingLevels::compute(&case, &IslandingOptions::default()).unwrap());
    let list: Vec<Box<dyn Policy>> = vec![
        Box::new(Noop),
        Box::new(LoadShedding::default()),
        Box::new(LocatedLoadShedding::default()),
        Box::new(GeneratorRejection::default()),
        Box::new(Islanding::new(levels)),
    ];
    let input = PolicyInput {
        case: &case,
        sim: &sim,
    };
    let mut g = c.benchmark_group("decide_ieee39");
    for p in &list {
        g.bench_function(p.name(), |b| {
            b.iter(|| {
                let mut mem = PolicyMemory::default();
                p.decide(black_box(&input), &mut mem).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, islanding, policies);
criterion_main!(benches);

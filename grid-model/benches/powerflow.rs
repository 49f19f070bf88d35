//! Newton AC power flow (case start, no Q limits) and DC power flow, after parsing.
//! `pf_solve` includes the Ybus build, bus roles, symbolic and numeric factorisations.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use grid_model::io::matpower::read_matpower;
use grid_model::network::{Topology, Ybus};
use grid_model::powerflow::{solve_ac, solve_ac_with, solve_dc, PfOptions};

fn case(name: &str) -> grid_model::Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cases/matpower")
        .join(format!("{name}.m"));
    match read_matpower(&path) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("powerflow");
    for name in ["case39", "case2383wp", "case_ACTIVSg10k"] {
        let case = case(name);
        for (label, supernodal) in [("simplicial", false), ("supernodal", true)] {
            let opts = PfOptions {
                supernodal,
                ..Default::default()
            };
            group.bench_function(format!("pf_solve/{name}/{label}"), |b| {
                b.iter(|| solve_ac(black_box(&case), &opts).map(|s| s.iterations))
            });
        }
        let (ybus, topo) = match Ybus::new(&case) {
            Ok(y) => (y, Topology::new(&case)),
            Err(e) => panic!("{e}"),
        };
        let opts = PfOptions::default();
        group.bench_function(format!("pf_prebuilt_ybus/{name}"), |b| {
            b.iter(|| {
                solve_ac_with(black_box(&case), &ybus, &topo, &opts).map(|r| r.solution.iterations)
            })
        });
        group.bench_function(format!("dc_solve/{name}"), |b| {
            b.iter(|| solve_dc(black_box(&case)).map(|s| s.va.len()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

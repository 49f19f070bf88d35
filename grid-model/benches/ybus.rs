//! Ybus construction and a branch switch on MATPOWER cases (after parsing).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use grid_model::io::matpower::read_matpower;
use grid_model::network::{Topology, Ybus};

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
    for name in ["case39", "case2383wp", "case_ACTIVSg10k"] {
        let case = case(name);
        c.bench_function(&format!("ybus_build/{name}"), |b| {
            b.iter(|| Ybus::new(black_box(&case)).map(|y| y.n_bus()))
        });
        let mut ybus = match Ybus::new(&case) {
            Ok(y) => y,
            Err(e) => panic!("{e}"),
        };
        c.bench_function(&format!("ybus_switch_branch/{name}"), |b| {
            b.iter(|| {
                ybus.set_branch_status(0, false);
                ybus.set_branch_status(0, true)
            })
        });
        let topo = Topology::new(&case);
        let (mut br, bus) = Topology::case_status(&case);
        br[0] = false;
        let mut islands = topo.islands(&br, &bus);
        c.bench_function(&format!("islands/{name}"), |b| {
            b.iter(|| {
                topo.islands_into(black_box(&br), &bus, &mut islands);
                islands.count
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

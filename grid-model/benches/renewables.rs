//! The cost of converter plants: a 20 s IEEE 39 run (ieee39.raw + ieee39_ref.dyr) after the
//! paper's N-2 (19–20, 2–25) and after a fault at bus 16, with every unit synchronous and at
//! a 40 % converter share (`at_renewable_share`: the units at 39, 38 and 32 become
//! REGCA1 + REECA1 + REPCA1). The model is built once outside the timed loop; every
//! iteration restores the t = 0 snapshot and runs to 20 s. Target (issue 18): the 40 % run
//! costs at most 1.5× the synchronous one. `cargo bench -p grid-model --bench renewables`.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::operating_point::at_renewable_share;
use grid_model::powerflow::{solve_ac, PfOptions};

/// IEEE 39 at converter share `share` with `events` scheduled, at t = 0.
fn simulation(share: f64, events: &[&str]) -> Simulation {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let case = read_raw(&root.join("cases/ieee39/ieee39.raw")).unwrap_or_else(|e| panic!("{e}"));
    let data = read_dyr(&root.join("cases/ieee39/ieee39_ref.dyr"), &case)
        .unwrap_or_else(|e| panic!("{e}"));
    let data = at_renewable_share(&case, &data, share)
        .unwrap_or_else(|e| panic!("{e}"))
        .dyn_data;
    let pf = solve_ac(&case, &PfOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let built =
        build(&case, &data, &pf, &DynamicOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    for e in events {
        let spec: EventSpec = e.parse().unwrap_or_else(|e| panic!("{e:?}"));
        sim.schedule(spec.resolve(&case).unwrap_or_else(|e| panic!("{e}")));
    }
    sim
}

fn share_runs(c: &mut Criterion) {
    let mut group = c.benchmark_group("renewable_share_run");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    let scenarios: [(&str, &[&str]); 2] = [
        ("n2_19-20_2-25", &["trip:19-20:1", "trip:2-25:1"]),
        ("fault16", &["fault:16:1.0:1.083"]),
    ];
    for (name, events) in scenarios {
        for share in [0.0, 0.4] {
            let mut sim = simulation(share, events);
            let start = sim.snapshot();
            group.bench_function(format!("ieee39_{name}_20s_share_{share}"), |b| {
                b.iter(|| {
                    sim.restore(&start);
                    let done = sim.run_until(20.0, |_| true);
                    black_box(done.unwrap_or_else(|e| panic!("{e}")))
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, share_runs);
criterion_main!(benches);

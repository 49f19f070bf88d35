//! The dynamic simulation: whole runs (model built once outside the timed loop; every
//! iteration restores the t = 0 snapshot and runs to the end), one residual and one Jacobian
//! evaluation of the IEEE 39 grid DAE, and a snapshot clone. Short measurement settings so
//! `cargo bench -p grid-model --bench dynamics` finishes in about a minute.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dae_solver::DaeProblem;
use grid_model::dynamics::build::{build, BuiltModel, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::models::genrou::SwingForm;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::Case;

fn model(raw: &str, dyr: &str) -> (Case, BuiltModel) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let built = read_raw(&root.join(raw))
        .map_err(|e| e.to_string())
        .and_then(|case| {
            let dyn_data = read_dyr(&root.join(dyr), &case).map_err(|e| e.to_string())?;
            let pf = solve_ac(&case, &PfOptions::default()).map_err(|e| e.to_string())?;
            let opts = DynamicOptions {
                swing: SwingForm::Torque,
                ..Default::default()
            };
            let built = build(&case, &dyn_data, &pf, &opts).map_err(|e| e.to_string())?;
            Ok((case, built))
        });
    built.unwrap_or_else(|e| panic!("{raw}: {e}"))
}

/// A simulation at t = 0 with `events` scheduled.
fn simulation(raw: &str, dyr: &str, events: &[&str]) -> Simulation {
    let (case, built) = model(raw, dyr);
    let mut sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    for e in events {
        let spec: EventSpec = e.parse().unwrap_or_else(|e| panic!("{e:?}"));
        sim.schedule(spec.resolve(&case).unwrap_or_else(|e| panic!("{e}")));
    }
    sim
}

const IEEE39: (&str, &str) = ("cases/ieee39/ieee39.raw", "cases/ieee39/ieee39_ref.dyr");
const NPCC: (&str, &str) = ("cases/npcc/npcc.raw", "cases/npcc/npcc_full.dyr");

fn whole_runs(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamics_run");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    let runs: [(&str, (&str, &str), &[&str], f64); 2] = [
        (
            "ieee39_n2_20s",
            IEEE39,
            &["trip:19-20:1", "trip:2-25:1"],
            20.0,
        ),
        ("npcc_fault105_5s", NPCC, &["fault:105:1.0:1.1"], 5.0),
    ];
    for (name, (raw, dyr), events, tf) in runs {
        let mut sim = simulation(raw, dyr, events);
        let start = sim.snapshot();
        group.bench_function(name, |b| {
            b.iter(|| {
                sim.restore(&start);
                let done = sim.run_until(tf, |_| true);
                black_box(done.unwrap_or_else(|e| panic!("{e}")))
            })
        });
    }
    group.finish();
}

fn kernels(c: &mut Criterion) {
    let mut group = c.benchmark_group("dynamics_kernel");
    group
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    let (_, built) = model(IEEE39.0, IEEE39.1);
    let dae = &built.dae;
    let (mut f, mut g) = (vec![0.0; dae.n_diff()], vec![0.0; dae.n_alg()]);
    group.bench_function("ieee39_residual", |b| {
        b.iter(|| dae.residual(0.0, black_box(&built.x0), &built.y0, &mut f, &mut g))
    });
    let mut pattern = Vec::new();
    dae.jacobian_pattern(&mut pattern);
    let mut values = vec![0.0; pattern.len()];
    group.bench_function("ieee39_jacobian", |b| {
        b.iter(|| dae.jacobian_values(0.0, black_box(&built.x0), &built.y0, &mut values))
    });
    let mut sim = simulation(IEEE39.0, IEEE39.1, &["trip:19-20:1", "trip:2-25:1"]);
    sim.run_until(2.0, |_| true)
        .unwrap_or_else(|e| panic!("{e}"));
    group.bench_function("ieee39_snapshot", |b| b.iter(|| black_box(sim.snapshot())));
    group.finish();
}

criterion_group!(benches, kernels, whole_runs);
criterion_main!(benches);

//! Cost of one relay-grid evaluation (sample the state + every relay) against the cost of
//! the 0.1 s of integration between two grid points, on IEEE 39 and ACTIVSg2000.

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};
use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::{read_dyr, DynamicData};
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::Case;
use relays::{Protection, Settings};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn load(raw: &str, dyr: &str) -> Result<(Case, DynamicData, Simulation), String> {
    let case = read_raw(&repo().join(raw)).map_err(|e| e.to_string())?;
    let dyn_data = read_dyr(&repo().join(dyr), &case).map_err(|e| e.to_string())?;
    let pf = solve_ac(&case, &PfOptions::default()).map_err(|e| e.to_string())?;
    let built =
        build(&case, &dyn_data, &pf, &DynamicOptions::default()).map_err(|e| e.to_string())?;
    let sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default())
        .map_err(|e| e.to_string())?;
    Ok((case, dyn_data, sim))
}

fn bench_case(c: &mut Criterion, name: &str, raw: &str, dyr: &str) {
    let (case, dyn_data, mut sim) = match load(raw, dyr) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{name}: skipped ({e})");
            return;
        }
    };
    let settings = Settings {
        distance: relays::settings::DistanceSettings {
            enabled: true,
            ..Default::default()
        },
        ..Settings::default()
    };
    let mut prot = match Protection::new(&case, &sim, Some(&dyn_data), &settings, None) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{name}: skipped ({e})");
            return;
        }
    };
    c.bench_function(&format!("{name}/relay_evaluation"), |b| {
        b.iter(|| prot.evaluate(&sim).len())
    });
    let snap = sim.snapshot();
    c.bench_function(&format!("{name}/integrate_0.1s"), |b| {
        b.iter(|| {
            sim.restore(&snap);
            sim.run_until(snap.state.t + 0.1, |_| true).is_ok()
        })
    });
}

/// Relays alone on a flat synthetic sample sized like `raw` (no simulation needed).
fn bench_relays_only(c: &mut Criterion, name: &str, raw: &str) {
    use faer::c64;
    use relays::relay::Relay;
    use relays::sample::{BranchInfo, GridInfo, LoadInfo, MachineInfo};
    let Ok(case) = read_raw(&repo().join(raw)) else {
        eprintln!("{name}: skipped (unreadable case)");
        return;
    };
    let n_bus = case.buses.len();
    let grid = GridInfo {
        base_mva: case.base_mva,
        freq_hz: 60.0,
        bus_number: case.buses.iter().map(|b| b.number).collect(),
        branches: case
            .branches
            .iter()
            .map(|b| BranchInfo {
                from: b.from,
                to: b.to,
                name: String::new(),
                kind: b.kind,
                z: c64::new(b.r, b.x),
                rates: [b.rate_a, b.rate_b, b.rate_c],
            })
            .collect(),
        loads: case
            .loads
            .iter()
            .map(|l| LoadInfo {
                bus: l.bus,
                name: String::new(),
                s_mva: 1.0,
            })
            .collect(),
        machines: case
            .generators
            .iter()
            .enumerate()
            .map(|(g, gen)| MachineInfo {
                device: g,
                generator: g,
                bus: gen.bus,
                name: String::new(),
                delta: grid_model::dynamics::device::Var::X(0),
                omega: grid_model::dynamics::device::Var::X(1),
                weight: 1.0,
            })
            .collect(),
        bus_live0: vec![true; n_bus],
        branch_on0: vec![true; case.branches.len()],
    };
    let mut s = relays::Sample::default();
    s.bus_vm = vec![1.0; n_bus];
    s.bus_v = vec![c64::new(1.0, 0.0); n_bus];
    s.bus_live = vec![true; n_bus];
    s.island = vec![Some(0); n_bus];
    s.branch_on = vec![true; case.branches.len()];
    s.branch_i = vec![(c64::new(0.1, 0.0), c64::new(-0.1, 0.0)); case.branches.len()];
    s.machine_on = vec![true; case.generators.len()];
    s.machine_omega = vec![1.0; case.generators.len()];
    s.machine_delta = vec![0.1; case.generators.len()];
    s.load_scale = vec![1.0; case.loads.len()];
    s.compute_coi(&grid, 1);
    let st = Settings::default();
    let limits = vec![100.0; case.branches.len()];
    let mut oc = relays::overcurrent::Overcurrent::new(&st.overcurrent, &grid, &limits);
    let mut uv = relays::load_shedding::Uvls::new(&st.uvls, &grid);
    let mut uf = relays::load_shedding::Ufls::new(&st.ufls, &grid);
    let mut gp = relays::generator::GeneratorProtection::new(&st.generator, &grid);
    let mut ds = relays::distance::Distance::new(&st.distance, &grid);
    let mut trips = Vec::new();
    c.bench_function(&format!("{name}/relays_only"), |b| {
        b.iter(|| {
            trips.clear();
            oc.evaluate(&grid, &s, 0.1, &mut trips);
            uv.evaluate(&grid, &s, 0.1, &mut trips);
            uf.evaluate(&grid, &s, 0.1, &mut trips);
            gp.evaluate(&grid, &s, 0.1, &mut trips);
            ds.evaluate(&grid, &s, 0.1, &mut trips);
            trips.len()
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_relays_only(c, "ieee39", "cases/ieee39/ieee39_paper.raw");
    bench_relays_only(c, "activsg2000", "cases/activsg2000/ACTIVSg2000.RAW");
    bench_case(
        c,
        "ieee39",
        "cases/ieee39/ieee39_paper.raw",
        "cases/ieee39/ieee39_paper.dyr",
    );
    bench_case(
        c,
        "activsg2000",
        "cases/activsg2000/ACTIVSg2000.RAW",
        "cases/activsg2000/ACTIVSg2000_dynamics.dyr",
    );
}

criterion_group! {
    name = relay_eval;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(relay_eval);

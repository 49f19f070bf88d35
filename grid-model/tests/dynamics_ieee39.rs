//! The IEEE 39-bus system (ieee39.raw + ieee39_ref.dyr): equilibrium at start, flat runs,
//! and the trajectories against the ANDES references.

use std::path::{Path, PathBuf};

use dae_solver::DaeProblem;
use grid_model::dynamics::build::{build, BuiltModel, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::models::genrou::SwingForm;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::dynamics::trajectory::{compare, Trajectory};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::Case;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn model(dyr: &str, opts: &DynamicOptions) -> (Case, BuiltModel) {
    let case = read_raw(&repo().join("cases/ieee39/ieee39.raw")).unwrap();
    let dyn_data = read_dyr(&repo().join("cases/ieee39").join(dyr), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, opts).unwrap();
    (case, built)
}

fn simulation(built: BuiltModel) -> Simulation {
    Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap()
}

#[test]
fn initial_point_is_an_equilibrium() {
    let (_, built) = model("ieee39_ref.dyr", &DynamicOptions::default());
    let dae = &built.dae;
    let mut f = vec![0.0; dae.n_diff()];
    let mut g = vec![0.0; dae.n_alg()];
    dae.residual(0.0, &built.x0, &built.y0, &mut f, &mut g);
    let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(fmax < 1e-8, "max |f| at init = {fmax:e}");
    assert!(gmax < 1e-6, "max |g| at init = {gmax:e}");
}

fn run_with(events: &[&str], tf: f64, opts: &DynamicOptions) -> Trajectory {
    let (case, built) = model("ieee39_ref.dyr", opts);
    let mut sim = simulation(built);
    for e in events {
        let spec: EventSpec = e.parse().unwrap();
        sim.schedule(spec.resolve(&case).unwrap());
    }
    let mut traj = Trajectory::default();
    sim.run_recording(tf, &mut traj).unwrap();
    traj
}

#[test]
fn flat_run_stays_flat() {
    let traj = run_with(&[], 20.0, &DynamicOptions::default());
    let (mut dw, mut dv) = (0.0f64, 0.0f64);
    for (c, name) in traj.names.iter().enumerate() {
        let first = traj.values[c];
        let gap = traj.column(c).fold(0.0f64, |m, v| m.max((v - first).abs()));
        if name.starts_with("omega_") {
            dw = dw.max(gap);
        } else if name.starts_with("V_") {
            dv = dv.max(gap);
        }
    }
    assert!(dw < 1e-8, "max |Δω| = {dw:e}");
    assert!(dv < 1e-7, "max |ΔV| = {dv:e}");
}

fn check_against(reference: &str, events: &[&str], event_times: &[f64], tf: f64, skip: &[&str]) {
    // ANDES uses the governor output as a torque (see docs/validation.md).
    let andes = DynamicOptions {
        swing: SwingForm::Torque,
        ..Default::default()
    };
    let traj = run_with(events, tf, &andes);
    if let Ok(dir) = std::env::var("GRIDSWITCH_TRAJ_DIR") {
        let mut f = std::fs::File::create(Path::new(&dir).join(reference)).unwrap();
        traj.write_csv(&mut f).unwrap();
    }
    let r =
        Trajectory::read_csv(&repo().join("tests/data/reference/andes").join(reference)).unwrap();
    let cmp = compare(&r, &traj, event_times, 2.5 / 120.0, skip);
    eprintln!("{reference}: {cmp}");
    assert!(cmp.within(1e-4, 0.005, 0.02), "{reference}: {cmp}");
}

#[test]
fn fault16_matches_andes() {
    check_against(
        "ieee39_fault16.csv",
        &["fault:16:1.0:1.083"],
        &[1.0, 1.083],
        10.0,
        &[],
    );
}

#[test]
fn n2_trip_matches_andes() {
    check_against(
        "ieee39_trip_19-20_2-25.csv",
        &["trip:19-20:1.0", "trip:2-25:1.0"],
        &[1.0],
        20.0,
        &[],
    );
}

#[test]
fn fault4_matches_andes() {
    check_against(
        "ieee39_fault4.csv",
        &["fault:4:1.0:1.1"],
        &[1.0, 1.1],
        5.0,
        &[],
    );
}

#[test]
fn generator_trip_matches_andes() {
    // The tripped machine's own columns are frozen and meaningless in both tools.
    check_against(
        "ieee39_gentrip38.csv",
        &["gentrip:38:1.0"],
        &[1.0],
        10.0,
        &["38"],
    );
}

#[test]
fn island_split_keeps_both_halves_running() {
    // Opening 26–28 and 26–29 islands buses 28, 29 and 38 with machine 38.
    let traj = run_with(
        &["trip:26-28:1.0", "trip:26-29:1.0"],
        10.0,
        &DynamicOptions {
            swing: SwingForm::Torque,
            ..Default::default()
        },
    );
    let r = Trajectory::read_csv(
        &repo().join("tests/data/reference/andes/ieee39_split_26-28_26-29.csv"),
    )
    .unwrap();
    // Angles of the islanded machine drift apart from the main island's: compare them
    // over the main island, and the island's own speed separately.
    let cmp = compare(&r, &traj, &[1.0], 2.5 / 120.0, &["38"]);
    eprintln!("split: {cmp}");
    assert!(cmp.within(1e-4, 0.005, 0.02), "split: {cmp}");
    let island = compare(
        &r,
        &traj,
        &[1.0],
        2.5 / 120.0,
        &["30", "31", "32", "33", "34", "35", "36", "37", "39"],
    );
    assert!(island.omega.0 < 1e-4, "island ω: {island}");
    let w38 = traj.column_index("omega_38").unwrap();
    assert!(
        traj.values[(traj.len() - 1) * traj.names.len() + w38] > 1.005,
        "island over-speeds"
    );
}

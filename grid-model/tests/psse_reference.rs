//! Against PSS/E itself: the 3-bus benchmarks of tests/data/reference/psse (line 101–102
//! opened at 1 s; machine at bus 102 against an infinite bus). These decide conventions where
//! PSS/E and ANDES differ, such as the swing equation's power-versus-torque form.

use std::path::{Path, PathBuf};

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::models::genrou::SwingForm;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::dynamics::trajectory::Trajectory;
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};

mod common;
use common::psse_rows;

fn dir(model: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/reference/psse")
        .join(model)
}

fn run(model: &str, dyr: &str, swing: SwingForm) -> Trajectory {
    let case = read_raw(&dir(model).join("ThreeBusMulti.raw")).unwrap();
    let dyn_data = read_dyr(&dir(model).join(dyr), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(
        &case,
        &dyn_data,
        &pf,
        &DynamicOptions {
            swing,
            ..Default::default()
        },
    )
    .unwrap();
    let mut sim =
        Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    let trip: EventSpec = "trip:101-102-1:1.0".parse().unwrap();
    sim.schedule(trip.resolve(&case).unwrap());
    let mut traj = Trajectory::default();
    sim.run_recording(20.0, &mut traj).unwrap();
    traj
}

/// Largest gap between column `ours` and PSS/E column `theirs` (times `scale`), away from
/// the switching instant.
fn gap(traj: &Trajectory, ours: &str, rows: &[Vec<f64>], theirs: usize, scale: f64) -> f64 {
    let c = traj.column_index(ours).unwrap();
    rows.iter()
        .filter(|r| (r[0] - 1.0).abs() > 0.03)
        .map(|r| (traj.interp(c, r[0]) * scale - r[theirs]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn genrou_rotor_angle_matches_psse_with_the_power_form_swing() {
    let rows = psse_rows(&dir("GENROU").join("TEST_GENROU.csv"));
    let psse = run("GENROU", "ThreeBus_GENROU.dyr", SwingForm::Psse);
    let torque = run("GENROU", "ThreeBus_GENROU.dyr", SwingForm::Torque);
    let deg = 180.0 / std::f64::consts::PI;
    let (g_psse, g_torque) = (
        gap(&psse, "delta_102", &rows, 1, deg),
        gap(&torque, "delta_102", &rows, 1, deg),
    );
    eprintln!("GENROU δ: PSS/E form {g_psse:.2e}°, torque form {g_torque:.2e}°");
    assert!(g_psse < 0.02, "PSS/E-form δ gap {g_psse}°");
    assert!(
        g_torque > 3.0 * g_psse,
        "the torque form should be visibly worse"
    );
}

#[test]
fn sexs_voltage_and_field_match_psse() {
    let rows = psse_rows(&dir("SEXS").join("SEXS_RESULTS.csv"));
    let traj = run("SEXS", "ThreeBus_SEXS.dyr", SwingForm::Psse);
    let (dv, de) = (
        gap(&traj, "V_102", &rows, 1, 1.0),
        gap(&traj, "efd_102", &rows, 6, 1.0),
    );
    eprintln!("SEXS: |ΔV| {dv:.2e} pu, |ΔEfd| {de:.2e} pu");
    assert!(dv < 2e-4 && de < 2e-4, "V gap {dv}, Efd gap {de}");
}

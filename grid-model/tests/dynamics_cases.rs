//! Dynamic runs on cases other than the ANDES-reference IEEE 39: the NPCC 140-bus system
//! (RAW v32, multi-line DYR records, GENCLS + GENROU + IEEEX1 + TGOV1, unmodified) and the
//! paper's IEEE 39 data (GENROU with saturation + IEEET1 with PSS/E-computed VRMAX/KE + IEEEG2).

use std::path::{Path, PathBuf};

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::models::genrou::SwingForm;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::dynamics::trajectory::{compare, Trajectory};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run(raw: &str, dyr: &str, events: &[&str], tf: f64, swing: SwingForm) -> Trajectory {
    let case = read_raw(&repo().join(raw)).unwrap();
    let dyn_data = read_dyr(&repo().join(dyr), &case).unwrap();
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
    for e in events {
        sim.schedule(e.parse::<EventSpec>().unwrap().resolve(&case).unwrap());
    }
    let mut traj = Trajectory::default();
    sim.run_recording(tf, &mut traj).unwrap();
    traj
}

fn max_drift(traj: &Trajectory, prefix: &str) -> f64 {
    let mut gap = 0.0f64;
    for (c, name) in traj.names.iter().enumerate() {
        if name.starts_with(prefix) {
            let first = traj.values[c];
            gap = traj.column(c).fold(gap, |m, v| m.max((v - first).abs()));
        }
    }
    gap
}

#[test]
fn npcc_fault_matches_andes() {
    let traj = run(
        "cases/npcc/npcc.raw",
        "cases/npcc/npcc_full.dyr",
        &["fault:105:1.0:1.1"],
        5.0,
        SwingForm::Torque,
    );
    let r =
        Trajectory::read_csv(&repo().join("tests/data/reference/andes/npcc_fault.csv")).unwrap();
    let cmp = compare(&r, &traj, &[1.0, 1.1], 2.5 / 120.0, &[]);
    eprintln!("npcc: {cmp}");
    assert!(cmp.within(1e-4, 0.005, 0.05), "npcc: {cmp}");
}

#[test]
fn paper_data_flat_run_stays_flat() {
    let traj = run(
        "cases/ieee39/ieee39_paper.raw",
        "cases/ieee39/ieee39_paper.dyr",
        &[],
        20.0,
        SwingForm::Psse,
    );
    assert!(max_drift(&traj, "omega_") < 1e-8);
    assert!(max_drift(&traj, "V_") < 1e-7);
}

#[test]
fn paper_data_runs_the_n2_outage() {
    let traj = run(
        "cases/ieee39/ieee39_paper.raw",
        "cases/ieee39/ieee39_paper.dyr",
        &["trip:19-20:1.0", "trip:2-25:1.0"],
        20.0,
        SwingForm::Psse,
    );
    assert!((traj.t.last().unwrap() - 20.0).abs() < 1e-9);
    // Without protection the outage alone leaves every voltage above 0.9 pu at the end
    // (../shared/notes/domain.md: min V ≈ 0.94 with ANDES).
    let n = traj.names.len();
    let last = &traj.values[(traj.len() - 1) * n..];
    let v_min = traj
        .names
        .iter()
        .zip(last)
        .filter(|(name, _)| name.starts_with("V_"))
        .fold(f64::INFINITY, |m, (_, v)| m.min(*v));
    assert!(v_min > 0.9 && v_min < 0.97, "final min V = {v_min}");
}

#[test]
fn conl_load_split_starts_in_equilibrium_and_follows_load_steps() {
    use grid_model::dynamics::build::LoadModel;
    use grid_model::dynamics::models::load::LoadConversion;
    let case = read_raw(&repo().join("cases/ieee39/ieee39.raw")).unwrap();
    let dyn_data = read_dyr(&repo().join("cases/ieee39/ieee39_ref.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    // PSS/E's common choice: P as constant current, Q as constant admittance.
    let conl = LoadConversion {
        p_current: 1.0,
        p_admittance: 0.0,
        q_current: 0.0,
        q_admittance: 1.0,
        ..Default::default()
    };
    let opts = DynamicOptions {
        loads: LoadModel::Conl(conl),
        ..Default::default()
    };
    let run = |events: &[&str]| {
        let built = build(&case, &dyn_data, &pf, &opts).unwrap();
        let mut sim =
            Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
        for e in events {
            sim.schedule(e.parse::<EventSpec>().unwrap().resolve(&case).unwrap());
        }
        let mut traj = Trajectory::default();
        sim.run_recording(5.0, &mut traj).unwrap();
        traj
    };
    let flat = run(&[]);
    assert!(max_drift(&flat, "omega_") < 1e-8);
    assert!(max_drift(&flat, "V_") < 1e-7);
    // Halving the (constant-current) load at bus 4 speeds the machines up.
    let step = run(&["load:4:1.0:0.5"]);
    let w = step.column_index("omega_31").unwrap();
    let last = step.values[(step.len() - 1) * step.names.len() + w];
    assert!(last > 1.0 + 1e-5, "ω31 after shedding = {last}");
}

//! REGCA1 + REECB1 + REPCA1 against PSS/E's own output: the PowerSimulationsDynamics.jl RENA
//! benchmark (tests/data/psse/RENA, BSD-3-Clause, NREL; README there). Three-bus system, the
//! plant at bus 103, an infinite bus (GENCLS H = 0) at 102; line 101–103 opens at 1 s. The
//! channel mapping follows `test/test_case29_renewablemodels.jl`: the first two CSVs hold
//! t, P, Q (system base = MBASE = 100 MVA) and V of bus 103; the others t, the angle of 103
//! (degrees, bus 102 at 0°) and V of bus 103. PSID compares the no-VFLAG DYR with the same
//! CSV as the VFLAG one (QFLAG = 0 makes VFLAG irrelevant).
//!
//! Tolerances: |ΔV| ≤ 0.002 pu, |ΔP|, |ΔQ| ≤ 0.01 pu on MBASE, angle ≤ 0.01 rad; points
//! within 0.03 s of the switching instant are left out. `-- --nocapture` prints the rows of
//! docs/validation.md.

use std::path::{Path, PathBuf};

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};

mod common;
use common::{check_init_and_jacobians, psse_rows};

const TOL_V: f64 = 0.002;
const TOL_PQ: f64 = 0.01;
const TOL_ANGLE: f64 = 0.01;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/psse/RENA")
}

/// One sample of a run: t, P, Q (MBASE), V103, angle 103 − 102 (degrees).
type Sample = [f64; 5];

/// Runs the RENA system with `dyr` to `t_end`, line 101–103 opened at 1 s, at PSS/E's 5 ms
/// step (`PSSE_H` overrides it); returns the samples and the models built.
fn run(dyr: &str, t_end: f64) -> (Vec<Sample>, Vec<&'static str>) {
    let case = read_raw(&dir().join("ThreeBusRenewable.raw")).unwrap();
    let data = read_dyr(&dir().join(dyr), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &data, &pf, &DynamicOptions::default()).unwrap();
    for w in &built.warnings {
        eprintln!("  warning: {w}");
    }
    check_init_and_jacobians(&built, (1e-10, 1e-10));
    let models: Vec<&'static str> = built.dae.devices().iter().map(|d| d.model()).collect();
    let conv = built
        .dae
        .devices()
        .iter()
        .find_map(|d| d.converter_links())
        .expect("REGCA1 with an electrical control");
    let bus = |n: u32| case.buses.iter().position(|b| b.number == n).unwrap();
    let (b102, b103) = (bus(102), bus(103));
    let h = std::env::var("PSSE_H")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.005);
    let opts = SimOptions {
        h,
        ..SimOptions::default()
    };
    let mut sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, opts).unwrap();
    let trip: EventSpec = "trip:101-103-1:1.0".parse().unwrap();
    sim.schedule(trip.resolve(&case).unwrap());
    let mut out = Vec::new();
    sim.run_until(t_end, |s| {
        let (v2, v3) = (s.bus_voltage_local(b102), s.bus_voltage_local(b103));
        let angle = (v3.arg() - v2.arg()).to_degrees();
        let (p, q) = (s.var(conv.pe), s.var(conv.qe));
        out.push([s.t(), p, q, v3.norm(), angle]);
        true
    })
    .unwrap();
    (out, models)
}

/// Linear interpolation of column `c` of `s` at `t`.
fn interp(s: &[Sample], c: usize, t: f64) -> f64 {
    let i = s.partition_point(|r| r[0] < t);
    if i == 0 {
        return s[0][c];
    }
    if i >= s.len() {
        return s[s.len() - 1][c];
    }
    let (a, b) = (&s[i - 1], &s[i]);
    if b[0] == a[0] {
        return b[c];
    }
    a[c] + (b[c] - a[c]) * (t - a[0]) / (b[0] - a[0])
}

/// Largest `|ours − theirs|` of our column `c` against PSS/E column `theirs`, with the time
/// of the largest gap.
fn gap(s: &[Sample], c: usize, rows: &[Vec<f64>], theirs: usize) -> (f64, f64) {
    let t_end = s[s.len() - 1][0];
    rows.iter()
        .filter(|r| (r[0] - 1.0).abs() > 0.03 && r[0] <= t_end + 1e-9)
        .map(|r| ((interp(s, c, r[0]) - r[theirs]).abs(), r[0]))
        .fold((0.0, 0.0), |m, g| if g.0 > m.0 { g } else { m })
}

fn assert_models(models: &[&str]) {
    for m in ["REGCA1", "REECB1", "REPCA1", "GENCLS"] {
        assert!(models.contains(&m), "{m} not built: {models:?}");
    }
}

/// DEFAULT (REFFLAG 0: plant Q control, FFLAG 0) and FREQ (FFLAG 1) against t, P, Q, V.
#[test]
fn plant_q_control_with_and_without_frequency_flag_matches_psse() {
    for (dyr, csv, label) in [
        (
            "ThreeBus_REN_A_DEFAULT_FLAG.dyr",
            "TEST_RENA_DEFAULT_FLAGS.csv",
            "REFFLAG 0, FFLAG 0",
        ),
        (
            "ThreeBus_REN_A_FREQ_FLAG.dyr",
            "TEST_RENA_FREQ_FLAG.csv",
            "REFFLAG 0, FFLAG 1",
        ),
    ] {
        let rows = psse_rows(&dir().join(csv));
        let (s, models) = run(dyr, 5.0);
        assert_models(&models);
        let (gv, tv) = gap(&s, 3, &rows, 3);
        let (gp, tp) = gap(&s, 1, &rows, 1);
        let (gq, tq) = gap(&s, 2, &rows, 2);
        eprintln!(
            "| REGCA1 + REECB1 + REPCA1 | 3-bus RENA, {label} (QFLAG 0) | 101–103 opened at 1 s | – | {gv:.2e} pu (t {tv}) | P {gp:.2e} (t {tp}), Q {gq:.2e} (t {tq}) pu | – |"
        );
        assert!(gv <= TOL_V, "{dyr}: V gap {gv} at {tv}");
        assert!(gp <= TOL_PQ, "{dyr}: P gap {gp} at {tp}");
        assert!(gq <= TOL_PQ, "{dyr}: Q gap {gq} at {tq}");
    }
}

/// REFFLAG 1 (plant voltage control) with QFLAG 0 (VFLAG 1 and 0) and QFLAG 1 against t,
/// angle, V.
#[test]
fn plant_voltage_control_matches_psse_under_every_local_flag() {
    for (dyr, csv, t_end, label) in [
        (
            "ThreeBus_REN_A_NOFREQFLAG_with_REF_FLAG.dyr",
            "TEST_RENA_NOFREQ_REF_FLAG.csv",
            10.0,
            "REFFLAG 1, VFLAG 1, QFLAG 0",
        ),
        (
            "ThreeBus_REN_A_NOFREQFLAG_with_REF_FLAG_no_V_FLAG.dyr",
            "TEST_RENA_NOFREQ_REF_FLAG.csv",
            10.0,
            "REFFLAG 1, VFLAG 0, QFLAG 0",
        ),
        (
            "ThreeBus_REN_A_NOFREQFLAG_with_REF_FLAG_Q_FLAG.dyr",
            "TEST_RENA_NOFREQ_REF_FLAG_Q_FLAG.csv",
            20.0,
            "REFFLAG 1, VFLAG 1, QFLAG 1",
        ),
    ] {
        let rows = psse_rows(&dir().join(csv));
        let (s, models) = run(dyr, t_end);
        assert_models(&models);
        let (gv, tv) = gap(&s, 3, &rows, 2);
        let (ga, ta) = gap(&s, 4, &rows, 1);
        let ga = ga.to_radians();
        eprintln!(
            "| REGCA1 + REECB1 + REPCA1 | 3-bus RENA, {label} | 101–103 opened at 1 s | angle {ga:.2e} rad (t {ta}) | {gv:.2e} pu (t {tv}) | – | – |"
        );
        assert!(gv <= TOL_V, "{dyr}: V gap {gv} at {tv}");
        assert!(ga <= TOL_ANGLE, "{dyr}: angle gap {ga} rad at {ta}");
    }
}

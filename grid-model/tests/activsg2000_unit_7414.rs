//! The machine at bus 7414 of TAMU ACTIVSg2000 (GENROU + ESST4B + GGOV1 + IEEEST, 102.1 MW
//! on MBASE 102.4) after the trip of 7099: it slips a pole at t ≈ 18.7 s when the run starts
//! from `solve_initial`, whose Q-limit rounds leave it at QMIN = −11.37 Mvar at 1.0196 pu,
//! below its 1.03 pu set-point (the RAW's stored solution: QMAX = 52.12 Mvar at 1.0220 pu).
//! From the stored reactive output it stays in step. See docs/validation.md ("Initial power
//! flow"). Whole-case tests, ignored (seconds in release):
//! `cargo test --release -p grid-model --test activsg2000_unit_7414 -- --ignored --nocapture`.
//! `PIN_Q=1` makes the eigenvalue test start from the stored reactive output too.

use std::path::PathBuf;

use dae_solver::DaeProblem;
use grid_model::case::Case;
use grid_model::dynamics::build::{build, BuiltModel, DynamicOptions};
use grid_model::dynamics::device::Var;
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::initial_pf::solve_initial;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::PfOptions;

const BUS: u32 = 7414;
const NEIGHBOUR: u32 = 7406;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../cases/activsg2000")
}

/// The case, with unit 7414's QMIN raised to QMAX when `pin_q` (its Q fixed at the stored
/// value), its initial power flow and the built model.
fn model(pin_q: bool) -> (Case, BuiltModel) {
    let mut case = read_raw(&dir().join("ACTIVSg2000.RAW")).unwrap();
    let data = read_dyr(&dir().join("ACTIVSg2000_dynamics.dyr"), &case).unwrap();
    let g = unit(&case, BUS);
    if pin_q {
        case.generators[g].qmin = case.generators[g].qmax;
    }
    let pf = solve_initial(&case, &PfOptions::default())
        .unwrap()
        .solution;
    let b = case.generators[g].bus;
    println!(
        "pin_q = {pin_q}: unit {BUS} at Q = {:.2} Mvar (QMIN {:.2}, QMAX {:.2}), {:.4} pu (VS {:.2})",
        pf.qg[g] * case.base_mva,
        case.generators[g].qmin * case.base_mva,
        case.generators[g].qmax * case.base_mva,
        pf.vm[b],
        case.generators[g].vs
    );
    let built = build(&case, &data, &pf, &DynamicOptions::default()).unwrap();
    (case, built)
}

fn unit(case: &Case, bus: u32) -> usize {
    case.generators
        .iter()
        .position(|g| g.in_service && case.buses[g.bus].number == bus)
        .unwrap()
}

/// (δ, ω, bus index) of the machine at `bus`.
fn machine(built: &BuiltModel, bus: u32) -> (Var, Var, usize) {
    built
        .dae
        .devices()
        .iter()
        .find_map(|d| d.machine_links().filter(|m| m.bus_number == bus))
        .map(|m| (m.delta, m.omega, m.bus))
        .unwrap()
}

/// Largest |δ7414 − δ7406| (rad) over a 20 s run with the trip of 7099 at 1 s, and the
/// largest |ω7414 − ω7406| (pu) over its last 2 s.
fn gentrip_run(case: &Case, built: BuiltModel) -> (f64, f64) {
    let (d1, w1, b1) = machine(&built, BUS);
    let (d2, w2, b2) = machine(&built, NEIGHBOUR);
    let mut sim =
        Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    let spec: EventSpec = "gentrip:7099:1.0".parse().unwrap();
    sim.schedule(spec.resolve(case).unwrap());
    let (mut angle, mut slip) = (0.0f64, 0.0f64);
    sim.run_until(20.0, |s| {
        let d = s.machine_angle(d1, b1) - s.machine_angle(d2, b2);
        angle = angle.max(d.abs());
        if s.t() > 18.0 {
            slip = slip.max((s.var(w1) - s.var(w2)).abs());
        }
        true
    })
    .unwrap();
    (angle, slip)
}

#[test]
#[ignore = "two 20 s runs of the 2000-bus case (seconds in release)"]
fn gentrip_7099_keeps_7414_in_step_from_its_stored_reactive_output() {
    let (case, built) = model(false);
    let (angle, slip) = gentrip_run(&case, built);
    println!("from solve_initial: max |δ{BUS} − δ{NEIGHBOUR}| = {angle:.3} rad, |Δω| over 18–20 s = {slip:.2e}");
    let (case, built) = model(true);
    let (angle, slip) = gentrip_run(&case, built);
    println!("Q pinned at QMAX:   max |δ{BUS} − δ{NEIGHBOUR}| = {angle:.3} rad, |Δω| over 18–20 s = {slip:.2e}");
    assert!(angle < 1.0, "{angle}");
    assert!(slip < 1e-4, "{slip:e}");
}

/// A label `MODEL:state` per differential state of the devices at bus `bus` (machine and
/// the controllers writing its Efd/Pm/reading its outputs), else empty.
fn labels_at(built: &BuiltModel, bus: u32) -> Vec<String> {
    let devs = built.dae.devices();
    let m = devs
        .iter()
        .find_map(|d| d.machine_links().filter(|m| m.bus_number == bus))
        .unwrap();
    let mut own = vec![m.efd, m.pm];
    if let Some(o) = m.outputs {
        own.push(o.vs);
    }
    let mut labels = vec![String::new(); built.dae.n_diff()];
    for d in devs {
        let here = d.machine_links().is_some_and(|l| l.bus_number == bus)
            || d.ports().outputs.iter().any(|v| own.contains(v));
        if !here {
            continue;
        }
        let xs = d.ports().outputs.iter().filter_map(|v| match v {
            Var::X(i) => Some(*i),
            Var::Y(_) => None,
        });
        for (k, i) in xs.enumerate() {
            let name = d.state_names().get(k).copied().unwrap_or("?");
            labels[i] = format!("{}:{name}", d.model());
        }
    }
    labels
}

/// The state matrix `A = fx − fy·gy⁻¹·gx` at the initial point (dense).
fn state_matrix(built: &BuiltModel) -> faer::Mat<f64> {
    use faer::linalg::solvers::Solve;
    use faer::sparse::{SparseColMat, Triplet};
    use std::collections::HashMap;
    let dae = &built.dae;
    let (nx, ny) = (dae.n_diff(), dae.n_alg());
    let mut pattern = Vec::new();
    dae.jacobian_pattern(&mut pattern);
    let mut values = vec![0.0; pattern.len()];
    dae.jacobian_values(0.0, &built.x0, &built.y0, &mut values);
    let mut a = faer::Mat::<f64>::zeros(nx, nx);
    let (mut gy, mut fy, mut gx) = (Vec::new(), Vec::new(), Vec::new());
    for (&(r, c), &v) in pattern.iter().zip(&values) {
        match (r < nx, c < nx) {
            (true, true) => a[(r, c)] += v,
            (true, false) => fy.push((r, c - nx, v)),
            (false, true) => gx.push((r - nx, c, v)),
            (false, false) => gy.push(Triplet::new(r - nx, c - nx, v)),
        }
    }
    let mut cols: Vec<usize> = gx.iter().map(|e| e.1).collect();
    cols.sort_unstable();
    cols.dedup();
    let col_of: HashMap<usize, usize> = cols.iter().enumerate().map(|(k, &c)| (c, k)).collect();
    let mut z = faer::Mat::<f64>::zeros(ny, cols.len());
    for (r, c, v) in gx {
        z[(r, col_of[&c])] += v;
    }
    let gy = SparseColMat::<usize, f64>::try_new_from_triplets(ny, ny, &gy).unwrap();
    gy.sp_lu().unwrap().solve_in_place(z.as_mut());
    for (r, j, v) in fy {
        for (k, &c) in cols.iter().enumerate() {
            a[(r, c)] -= v * z[(j, k)];
        }
    }
    a
}

#[test]
#[ignore = "dense eigenvalues and eigenvector inverse of the 2000-bus state matrix (minutes)"]
fn modes_with_the_largest_participation_of_7414() {
    use faer::linalg::solvers::DenseSolveCore;
    let pin = std::env::var("PIN_Q").is_ok_and(|v| v == "1");
    let (_, built) = model(pin);
    let labels = labels_at(&built, BUS);
    let a = state_matrix(&built);
    let n = a.nrows();
    let eig = a.eigen().unwrap();
    let (s, u) = (eig.S(), eig.U());
    let v = u.partial_piv_lu().inverse();
    let amax = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .fold(0.0f64, |m, (i, j)| m.max(a[(i, j)].abs()));
    let mine: Vec<usize> = (0..n).filter(|&i| !labels[i].is_empty()).collect();
    // Participation p_ik = |u_ik·v_ki|, normalised per mode; share of bus 7414's states.
    let mut modes: Vec<(f64, usize)> = (0..n)
        .filter(|&k| s[k].im >= 0.0)
        .map(|k| {
            let p = |i: usize| (u[(i, k)] * v[(k, i)]).norm();
            let total: f64 = (0..n).map(&p).sum();
            (mine.iter().map(|&i| p(i)).sum::<f64>() / total, k)
        })
        .collect();
    modes.sort_by(|x, y| y.0.total_cmp(&x.0));
    for &(share, k) in modes.iter().take(8) {
        let (re, im) = (s[k].re, s[k].im);
        let zeta = -re / (re * re + im * im).sqrt();
        let mut parts: Vec<(f64, usize)> = mine
            .iter()
            .map(|&i| ((u[(i, k)] * v[(k, i)]).norm(), i))
            .collect();
        parts.sort_by(|x, y| y.0.total_cmp(&x.0));
        let top: Vec<String> = parts
            .iter()
            .take(4)
            .map(|&(p, i)| format!("{} {:.2}", labels[i], p / parts[0].0))
            .collect();
        println!(
            "λ = {re:+.4} ± {im:.4}j ({:.3} Hz, ζ = {zeta:.3}): share {share:.2}; {}",
            im / std::f64::consts::TAU,
            top.join(", ")
        );
        let (mut res, mut unorm) = (0.0f64, 0.0f64);
        for i in 0..n {
            unorm = unorm.max(u[(i, k)].norm());
            let mut r = -s[k] * u[(i, k)];
            for j in 0..n {
                r += u[(j, k)] * a[(i, j)];
            }
            res = res.max(r.norm());
        }
        // ‖Au − λu‖∞ relative to max |A|·‖u‖∞.
        assert!(
            res < 1e-6 * amax * unorm,
            "eigenpair residual {res:e} (max |A| {amax:e})"
        );
    }
}

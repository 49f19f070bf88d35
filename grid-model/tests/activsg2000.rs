//! TAMU ACTIVSg2000 with its own dynamics (cases/activsg2000): power flow against the RAW's
//! stored solution, flat run, fault, and a small-signal look at the initial point. All
//! whole-case tests are ignored (seconds in release): run them with
//! `cargo test --release -p grid-model --test activsg2000 -- --ignored --nocapture`.
//! `ACTIVSG_DROP=MODEL,...` drops records; `ACTIVSG_MACHINES=1` keeps only the machine records.

use std::path::PathBuf;

use dae_solver::DaeProblem;
use grid_model::case::Case;
use grid_model::dynamics::build::{build, BuildError, BuiltModel, DynamicOptions};
use grid_model::dynamics::device::Var;
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::initial_pf::{outside_q_limits, solve_initial};
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::{read_dyr, DynamicData};
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions, PowerFlowSolution};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../cases/activsg2000")
}

fn is_machine(m: &str) -> bool {
    matches!(m, "GENROU" | "GENSAL")
}

/// The case and its DYR data (filtered by `ACTIVSG_DROP` / `ACTIVSG_MACHINES`), with a GENCLS for
/// every in-service generator without a machine record.
fn load() -> (Case, DynamicData) {
    let case = read_raw(&dir().join("ACTIVSg2000.RAW")).unwrap();
    let mut data = read_dyr(&dir().join("ACTIVSg2000_dynamics.dyr"), &case).unwrap();
    let drop = std::env::var("ACTIVSG_DROP").unwrap_or_default();
    let machines_only = std::env::var("ACTIVSG_MACHINES").is_ok_and(|v| v == "1");
    data.records.retain(|r| {
        !drop.split(',').any(|o| o == r.model) && (!machines_only || is_machine(&r.model))
    });
    // Generators without a machine record get the builder's REGCA1 stand-in
    // (dynamics/substitute.rs).
    (case, data)
}

/// The initial power flow ([`solve_initial`]); `ACTIVSG_QLIM=0` forces the one without Q limits.
fn initial_pf(case: &Case) -> PowerFlowSolution {
    if std::env::var("ACTIVSG_QLIM").is_ok_and(|v| v == "0") {
        return solve_ac(case, &PfOptions::default()).unwrap();
    }
    solve_initial(case, &PfOptions::default()).unwrap().solution
}

/// Builds, dropping (and listing) controller records that fail to initialise.
fn build_model(case: &Case, data: &mut DynamicData, pf: &PowerFlowSolution) -> BuiltModel {
    let opts = DynamicOptions::default();
    loop {
        match build(case, data, pf, &opts) {
            Ok(built) => return built,
            Err(BuildError::Init(e)) if !is_machine(e.model) && e.id.starts_with("gen#") => {
                let g: usize = e.id.trim_start_matches("gen#").parse().unwrap();
                let k = data
                    .records
                    .iter()
                    .position(|r| r.supported && r.model == e.model && r.generator == Some(g))
                    .unwrap_or_else(|| panic!("no record for {e}"));
                println!("dropped (line {}): {e}", data.records[k].line);
                data.records.remove(k);
            }
            Err(e) => panic!("{e}"),
        }
    }
}

/// Largest |Vm − Vm_raw| (pu) and |Va − Va_raw| (deg) over the buses, with the worst bus.
fn compare_with_raw(case: &Case, pf: &PowerFlowSolution) -> (f64, u32, f64, u32) {
    let va_ref = case.buses[0].va_deg - pf.va[0].to_degrees();
    let mut out = (0.0, 0, 0.0, 0);
    for (b, bus) in case.buses.iter().enumerate() {
        let dv = (pf.vm[b] - bus.vm).abs();
        let da = (pf.va[b].to_degrees() + va_ref - bus.va_deg).abs();
        if dv > out.0 {
            out = (dv, bus.number, out.2, out.3);
        }
        if da > out.2 {
            out = (out.0, out.1, da, bus.number);
        }
    }
    out
}

/// Generators whose power-flow Q is outside [QMIN, QMAX] by more than 0.1 Mvar.
fn q_violations(case: &Case, pf: &PowerFlowSolution) -> Vec<(u32, f64, f64, f64)> {
    let base = case.base_mva;
    case.generators
        .iter()
        .enumerate()
        .filter(|(_, g)| g.in_service)
        .map(|(k, g)| {
            (
                case.buses[g.bus].number,
                pf.qg[k] * base,
                g.qmin * base,
                g.qmax * base,
            )
        })
        .filter(|&(_, q, lo, hi)| q < lo - 0.1 || q > hi + 0.1)
        .collect()
}

#[test]
#[ignore = "solves the 2000-bus power flow twice"]
fn activsg2000_power_flow_matches_the_raw_solution_with_q_limits() {
    let (case, _) = load();
    for (enforce, recovery) in [(false, false), (true, false), (true, true)] {
        let opts = PfOptions {
            enforce_q_limits: enforce,
            q_limit_recovery: recovery,
            ..PfOptions::default()
        };
        let pf = solve_ac(&case, &opts).unwrap();
        let (dv, bv, da, ba) = compare_with_raw(&case, &pf);
        let viol = q_violations(&case, &pf);
        println!(
            "enforce_q_limits = {enforce}, q_limit_recovery = {recovery}: \
             max |ΔVm| = {dv:.2e} pu (bus {bv}), \
             max |ΔVa| = {da:.2e}° (bus {ba}), {} machines outside their Q limits",
            viol.len()
        );
        for k in case
            .generators
            .iter()
            .enumerate()
            .filter(|(_, g)| [1079, 7370, 7414, bv].contains(&case.buses[g.bus].number))
            .map(|(k, _)| k)
        {
            let (g, b) = (&case.generators[k], case.generators[k].bus);
            println!(
                "  bus {}: Q = {:.2} Mvar (RAW {:.2}), Vm = {:.5} (RAW {:.5}), VS = {}",
                case.buses[b].number,
                pf.qg[k] * case.base_mva,
                g.qg * case.base_mva,
                pf.vm[b],
                case.buses[b].vm,
                g.vs
            );
        }
        for v in viol.iter().take(10) {
            println!(
                "  bus {}: Q = {:.2} Mvar, limits [{}, {}]",
                v.0, v.1, v.2, v.3
            );
        }
        let k = case
            .generators
            .iter()
            .position(|g| case.buses[g.bus].number == 1079);
        let k = k.unwrap();
        let (g, b) = (&case.generators[k], case.generators[k].bus);
        if enforce {
            // Bus 1079 at QMIN as stored. Without recovery the rest differs by up to
            // 1.7e-2 pu (bus 7370: held at QMAX at 1.057 pu > VS, never back to PV).
            assert!(viol.is_empty());
            assert!((pf.qg[k] - g.qmin).abs() < 1e-6);
            assert!((pf.vm[b] - case.buses[b].vm).abs() < 1e-3);
            assert!(dv < 0.02 && da < 1.0, "{dv} {da}");
            if recovery {
                assert!(dv < 1e-3, "recovery should reach the stored solution: {dv}");
            }
        } else {
            assert!(pf.qg[k] < g.qmin - 3.0, "{}", pf.qg[k]);
        }
    }
}

/// Largest |ω − 1| over the machines during a run to `t_end` with `events` (whole run, last
/// 2 s), the first machine (time, bus) beyond 1e-6, and the wall time.
fn run(
    built: BuiltModel,
    case: &Case,
    events: &[&str],
    t_end: f64,
) -> ([f64; 2], Option<(f64, u32)>, f64) {
    let omegas: Vec<(Var, u32)> = built
        .dae
        .devices()
        .iter()
        .filter_map(|d| d.machine_links().map(|m| (m.omega, m.bus_number)))
        .collect();
    let mut sim =
        Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    for e in events {
        let spec: EventSpec = e.parse().unwrap();
        sim.schedule(spec.resolve(case).unwrap());
    }
    let (mut dw, mut first) = ([0.0f64; 2], None);
    let t0 = std::time::Instant::now();
    sim.run_until(t_end, |s| {
        for &(w, bus) in &omegas {
            let d = (s.var(w) - 1.0).abs();
            dw[0] = dw[0].max(d);
            if s.t() > t_end - 2.0 {
                dw[1] = dw[1].max(d);
            }
            if d > 1e-6 && first.is_none() {
                first = Some((s.t(), bus));
            }
        }
        true
    })
    .unwrap();
    (dw, first, t0.elapsed().as_secs_f64())
}

#[test]
#[ignore = "builds and runs the 2000-bus case (seconds in release, minutes in debug)"]
fn activsg2000_flat_20s_and_fault() {
    let (case, mut data) = load();
    let pf = initial_pf(&case);
    let built = build_model(&case, &mut data, &pf);
    println!(
        "{} states, {} algebraics",
        built.dae.n_diff(),
        built.dae.n_alg()
    );
    let (dw, first, wall) = run(built.clone(), &case, &[], 20.0);
    if let Some((t, bus)) = first {
        println!("first |Δω| > 1e-6: machine at bus {bus}, t = {t:.3} s");
    }
    println!("flat 20 s: max |Δω| = {:e} ({wall:.2} s)", dw[0]);
    let fault = std::env::var("ACTIVSG_FAULT").unwrap_or("fault:1079:1.0:1.1".into());
    let (dwf, _, wallf) = run(built, &case, &[fault.as_str()], 20.0);
    println!(
        "{fault}, 20 s: max |Δω| = {:e}, over the last 2 s {:e} ({wallf:.2} s)",
        dwf[0], dwf[1]
    );
    assert!(dw[0] < 1e-6, "{:e}", dw[0]);
    assert!(dwf[1] < 0.1 * dwf[0], "{dwf:?}");
}

/// A label `MODEL@bus:state` per differential state.
fn state_labels(built: &BuiltModel) -> Vec<String> {
    let devs = built.dae.devices();
    let mut bus_of_y = std::collections::HashMap::new();
    for d in devs {
        if let Some(m) = d.machine_links() {
            bus_of_y.insert(m.efd, m.bus_number);
            bus_of_y.insert(m.pm, m.bus_number);
            if let Some(o) = m.outputs {
                bus_of_y.insert(o.vs, m.bus_number);
            }
        }
    }
    let mut labels = vec![String::new(); built.dae.n_diff()];
    for d in devs {
        let bus = d.machine_links().map(|m| m.bus_number).or_else(|| {
            d.ports()
                .outputs
                .iter()
                .find_map(|v| bus_of_y.get(v).copied())
        });
        let xs = d.ports().outputs.iter().filter_map(|v| match v {
            Var::X(i) => Some(*i),
            Var::Y(_) => None,
        });
        for (k, i) in xs.enumerate() {
            let name = d.state_names().get(k).copied().unwrap_or("?");
            labels[i] = format!("{}@{}:{name}", d.model(), bus.unwrap_or(0));
        }
    }
    labels
}

/// The state matrix `A = fx − fy·gy⁻¹·gx` at the initial point (dense, row-major by faer).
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
    let mut sum: HashMap<(usize, usize), f64> = HashMap::new();
    for (&(r, c), &v) in pattern.iter().zip(&values) {
        *sum.entry((r, c)).or_default() += v;
    }
    let mut a = faer::Mat::<f64>::zeros(nx, nx);
    let (mut gy, mut fy) = (Vec::new(), Vec::new());
    let mut gx_cols: Vec<usize> = Vec::new();
    let mut gx = Vec::new();
    for (&(r, c), &v) in &sum {
        match (r < nx, c < nx) {
            (true, true) => a[(r, c)] += v,
            (true, false) => fy.push((r, c - nx, v)),
            (false, true) => {
                gx.push((r - nx, c, v));
                gx_cols.push(c);
            }
            (false, false) => gy.push(Triplet::new(r - nx, c - nx, v)),
        }
    }
    gx_cols.sort_unstable();
    gx_cols.dedup();
    let col_of: HashMap<usize, usize> = gx_cols.iter().enumerate().map(|(k, &c)| (c, k)).collect();
    let mut z = faer::Mat::<f64>::zeros(ny, gx_cols.len());
    for (r, c, v) in gx {
        z[(r, col_of[&c])] += v;
    }
    let gy = SparseColMat::<usize, f64>::try_new_from_triplets(ny, ny, &gy).unwrap();
    gy.sp_lu().unwrap().solve_in_place(z.as_mut());
    for (r, j, v) in fy {
        for (k, &c) in gx_cols.iter().enumerate() {
            a[(r, c)] -= v * z[(j, k)];
        }
    }
    a
}

#[test]
#[ignore = "dense eigenvalues of the 2000-bus state matrix (a minute in release)"]
fn activsg2000_small_signal_at_the_initial_point() {
    let (case, mut data) = load();
    let pf = initial_pf(&case);
    let built = build_model(&case, &mut data, &pf);
    let labels = state_labels(&built);
    let t0 = std::time::Instant::now();
    let a = state_matrix(&built);
    println!(
        "A: {} states ({:.1} s)",
        a.nrows(),
        t0.elapsed().as_secs_f64()
    );
    let eig = a.eigen().unwrap();
    println!("eigen ({:.1} s)", t0.elapsed().as_secs_f64());
    let (s, u) = (eig.S(), eig.U());
    let mut order: Vec<usize> = (0..a.nrows()).collect();
    order.sort_by(|&i, &j| s[j].re.total_cmp(&s[i].re));
    let top: usize = std::env::var("ACTIVSG_TOP")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(8);
    for &k in order.iter().take(top) {
        let mut w: Vec<(f64, usize)> = (0..a.nrows()).map(|i| (u[(i, k)].norm(), i)).collect();
        w.sort_by(|p, q| q.0.total_cmp(&p.0));
        let parts: Vec<String> = w
            .iter()
            .take(6)
            .map(|&(m, i)| format!("{} {:.2}", labels[i], m / w[0].0))
            .collect();
        println!("λ = {:+.4} {:+.4}j: {}", s[k].re, s[k].im, parts.join(", "));
    }
}

#[test]
fn ieee39_initial_power_flow_keeps_the_stored_solution_without_q_limits() {
    // The RAW's stored solution has bus 37 at Q = −1.37 Mvar below QMIN = 0.
    let case = read_raw(&dir().join("../ieee39/ieee39.raw")).unwrap();
    let init = solve_initial(&case, &PfOptions::default()).unwrap();
    assert!(!init.q_limited);
    assert!(init.max_dvm < 1e-6, "{}", init.max_dvm);
    assert!(outside_q_limits(&case, &init.solution));
}

#[test]
#[ignore = "solves the 2000-bus power flow twice"]
fn activsg2000_initial_power_flow_enforces_q_limits() {
    let (case, _) = load();
    let init = solve_initial(&case, &PfOptions::default()).unwrap();
    assert!(init.q_limited);
    assert!(!outside_q_limits(&case, &init.solution));
    assert!(init.max_dvm < 0.02, "{}", init.max_dvm);
}

//! AC and DC power flow: MATPOWER/PYPOWER agreement, islands, Q limits, load models.

use std::path::{Path, PathBuf};

use faer::c64;
use grid_model::io::matpower::read_matpower;
use grid_model::network::{Topology, Ybus};
use grid_model::powerflow::{
    solution_branch_flows, solve_ac, solve_ac_report, solve_ac_with, solve_dc, BusRole, PfOptions,
};
use grid_model::{Case, GridError};

fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cases/matpower")
        .join(format!("{name}.m"))
}

fn load(name: &str) -> Case {
    read_matpower(case_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn bus(case: &Case, number: u32) -> usize {
    case.bus_idx(number)
        .unwrap_or_else(|| panic!("no bus {number}"))
}

fn branch(case: &Case, f: u32, t: u32) -> usize {
    let (f, t) = (bus(case, f), bus(case, t));
    case.branches
        .iter()
        .position(|b| (b.from, b.to) == (f, t) || (b.from, b.to) == (t, f))
        .unwrap_or_else(|| panic!("no branch"))
}

/// Largest angle difference in degrees after aligning the angle references.
fn check_against(case: &Case, vm: &[f64], va_deg: &[f64], tol_vm: f64, tol_va: f64, start: bool) {
    let opts = PfOptions {
        flat_start: !start,
        ..Default::default()
    };
    let sol = solve_ac(case, &opts).unwrap_or_else(|e| panic!("{}: {e}", case.name));
    assert!(sol.converged && sol.max_mismatch_pu <= 1e-8);
    let (mut dvm, mut dva) = (0.0f64, 0.0f64);
    for b in 0..case.buses.len() {
        dvm = dvm.max((sol.vm[b] - vm[b]).abs());
        dva = dva.max((sol.va[b].to_degrees() - va_deg[b]).abs());
    }
    assert!(dvm <= tol_vm, "{}: max |ΔVm| = {dvm:.2e}", case.name);
    assert!(dva <= tol_va, "{}: max |ΔVa| = {dva:.2e} deg", case.name);
}

/// PYPOWER reference: `bus,vm,va_deg` lines in the case's bus order.
fn pypower_ref(case: &Case) -> (Vec<f64>, Vec<f64>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/pf")
        .join(format!("{}.pf.csv", case.name));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut vm = vec![f64::NAN; case.buses.len()];
    let mut va = vec![f64::NAN; case.buses.len()];
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("bus"))
    {
        let f: Vec<&str> = line.split(',').collect();
        let b = bus(case, f[0].parse().unwrap());
        vm[b] = f[1].parse().unwrap();
        va[b] = f[2].parse().unwrap();
    }
    (vm, va)
}

#[test]
fn case39_matches_stored_solution() {
    let case = load("case39");
    let vm: Vec<f64> = case.buses.iter().map(|b| b.vm).collect();
    let va: Vec<f64> = case.buses.iter().map(|b| b.va_deg).collect();
    check_against(&case, &vm, &va, 1e-6, 1e-5, true);
    // A flat start reaches the same point.
    check_against(&case, &vm, &va, 1e-6, 1e-5, false);
}

fn check_pypower(name: &str) {
    let case = load(name);
    let (vm, va) = pypower_ref(&case);
    check_against(&case, &vm, &va, 1e-6, 1e-5, true);
}

#[test]
fn case118_matches_pypower() {
    check_pypower("case118");
}

#[test]
fn case300_matches_pypower() {
    check_pypower("case300");
}

#[test]
fn case2383wp_matches_pypower() {
    check_pypower("case2383wp");
}

#[test]
fn activsg2000_matches_pypower() {
    check_pypower("case_ACTIVSg2000");
}

/// 10k buses: 0.08 s in the (optimised) test profile, so it runs with the others.
#[test]
fn activsg10k_matches_pypower() {
    check_pypower("case_ACTIVSg10k");
}

#[test]
fn generator_outputs_follow_matpower_rules() {
    let case = load("case39");
    let sol = solve_ac(&case, &PfOptions::default()).unwrap();
    // Stored Pg/Qg in case39.m are the solved values (MW / MVAr, 6 significant digits).
    for (g, gen) in case.generators.iter().enumerate() {
        assert!(
            (sol.pg[g] - gen.pg).abs() < 2e-5,
            "gen {g}: pg {} vs {}",
            sol.pg[g],
            gen.pg
        );
        assert!(
            (sol.qg[g] - gen.qg).abs() < 2e-5,
            "gen {g}: qg {} vs {}",
            sol.qg[g],
            gen.qg
        );
    }
    // Total generation = load + losses (all positive losses).
    let (pd, _) = case.total_load();
    let pg: f64 = sol.pg.iter().sum();
    let flows = solution_branch_flows(&case, &sol).unwrap();
    let losses: f64 = flows.iter().map(|f| (f.s_from + f.s_to).re).sum();
    assert!(
        (pg - pd - losses).abs() < 1e-7,
        "pg {pg} pd {pd} losses {losses}"
    );
}

#[test]
fn branch_flows_balance_each_bus() {
    let case = load("case118");
    let sol = solve_ac(&case, &PfOptions::default()).unwrap();
    let flows = solution_branch_flows(&case, &sol).unwrap();
    let n = case.buses.len();
    let mut net = vec![c64::new(0.0, 0.0); n];
    for (br, f) in case.branches.iter().zip(&flows) {
        net[br.from] += f.s_from;
        net[br.to] += f.s_to;
    }
    for sh in &case.shunts {
        let v2 = sol.vm[sh.bus] * sol.vm[sh.bus];
        net[sh.bus] += c64::new(sh.g, -sh.b) * v2;
    }
    for l in &case.loads {
        net[l.bus] += c64::new(l.p, l.q);
    }
    for (g, gen) in case.generators.iter().enumerate() {
        net[gen.bus] -= c64::new(sol.pg[g], sol.qg[g]);
    }
    let worst = net.iter().map(|s| s.norm()).fold(0.0, f64::max);
    assert!(worst < 1e-7, "bus balance off by {worst}");
}

#[test]
fn opening_26_28_and_26_29_splits_off_28_29_38() {
    let case = load("case39");
    let topo = Topology::new(&case);
    let (mut br, bus_on) = Topology::case_status(&case);
    assert_eq!(topo.islands(&br, &bus_on).count, 1);
    br[branch(&case, 26, 28)] = false;
    br[branch(&case, 26, 29)] = false;
    let isl = topo.islands(&br, &bus_on);
    assert_eq!(isl.count, 2);
    let k = isl.of_bus[bus(&case, 28)].unwrap();
    let mut members: Vec<u32> = isl.buses_of(k).map(|b| case.buses[b].number).collect();
    members.sort_unstable();
    assert_eq!(members, vec![28, 29, 38]);
    // The same split through a switched Ybus: bus 38's machine becomes that island's slack.
    let mut ybus = Ybus::new(&case).unwrap();
    ybus.set_branch_status(branch(&case, 26, 28), false);
    ybus.set_branch_status(branch(&case, 26, 29), false);
    let rep = solve_ac_with(&case, &ybus, &topo, &PfOptions::default()).unwrap();
    assert_eq!(rep.roles[bus(&case, 38)], BusRole::Slack);
    assert_eq!(rep.roles[bus(&case, 31)], BusRole::Slack);
    let slacks = rep.roles.iter().filter(|r| **r == BusRole::Slack).count();
    assert_eq!(slacks, 2);
    assert!(rep.deenergised.is_empty());
    // Island balance: machine 38 covers loads at 28 and 29 plus the island's losses.
    let g38 = case.generator_idx(38, "1").unwrap();
    let island_load: f64 = case
        .loads
        .iter()
        .filter(|l| [28, 29].contains(&case.buses[l.bus].number))
        .map(|l| l.p)
        .sum();
    let pg = rep.solution.pg[g38];
    assert!(
        pg > island_load && pg < island_load + 0.05,
        "pg38 {pg}, load {island_load}"
    );
}

#[test]
fn island_without_generation_is_deenergised() {
    let case = load("case39");
    let mut ybus = Ybus::new(&case).unwrap();
    for (f, t) in [(26, 28), (26, 29), (29, 38)] {
        assert!(ybus.set_branch_status(branch(&case, f, t), false));
    }
    let rep = solve_ac_with(&case, &ybus, &Topology::new(&case), &PfOptions::default()).unwrap();
    let mut off: Vec<u32> = rep
        .deenergised
        .iter()
        .map(|&b| case.buses[b].number)
        .collect();
    off.sort_unstable();
    assert_eq!(off, vec![28, 29]);
    assert_eq!(rep.solution.vm[bus(&case, 28)], 0.0);
    // Bus 38 alone keeps its machine as slack at its set-point, with zero output.
    let b38 = bus(&case, 38);
    assert_eq!(rep.roles[b38], BusRole::Slack);
    assert!((rep.solution.vm[b38] - 1.0265).abs() < 1e-12);
    let g38 = case.generator_idx(38, "1").unwrap();
    assert!(rep.solution.pg[g38].abs() < 1e-9);
}

#[test]
fn island_slack_is_largest_machine_without_case_slack() {
    let mut case = load("case39");
    // Remove the case slack: bus 31 becomes PV; the largest PMAX (bus 39, 1100 MW) takes over.
    let b31 = bus(&case, 31);
    case.buses[b31].kind = grid_model::BusType::Pv;
    let rep = solve_ac_report(&case, &PfOptions::default()).unwrap();
    assert_eq!(rep.roles[bus(&case, 39)], BusRole::Slack);
    assert_eq!(rep.roles[b31], BusRole::Pv);
    let g31 = case.generator_idx(31, "1").unwrap();
    assert_eq!(rep.solution.pg[g31], case.generators[g31].pg);
}

#[test]
fn q_limit_switches_pv_bus_to_pq_at_the_limit() {
    let mut case = load("case39");
    let g = case.generator_idx(33, "1").unwrap();
    case.generators[g].qmax = 0.8; // 80 MVAr, below the solved 108 MVAr
    let free = solve_ac(&case, &PfOptions::default()).unwrap();
    assert!(free.qg[g] > 1.0);
    let opts = PfOptions {
        enforce_q_limits: true,
        ..Default::default()
    };
    let rep = solve_ac_report(&case, &opts).unwrap();
    let b33 = bus(&case, 33);
    // case39 also binds at 34 (QMAX) and 37 (QMIN), as its header notes.
    let mut limited: Vec<u32> = rep
        .q_limited
        .iter()
        .map(|&b| case.buses[b].number)
        .collect();
    limited.sort_unstable();
    assert_eq!(limited, vec![33, 34, 37]);
    for (gi, gen) in case.generators.iter().enumerate() {
        let q = rep.solution.qg[gi];
        if rep.q_limited.contains(&gen.bus) {
            assert!(
                (q - gen.qmax).abs() < 1e-8 || (q - gen.qmin).abs() < 1e-8,
                "gen {gi}: {q}"
            );
        } else {
            assert!(
                q <= gen.qmax + 1e-7 && q >= gen.qmin - 1e-7,
                "gen {gi}: {q}"
            );
        }
    }
    assert_eq!(rep.roles[b33], BusRole::Pq);
    assert!(
        (rep.solution.qg[g] - 0.8).abs() < 1e-8,
        "qg {}",
        rep.solution.qg[g]
    );
    assert!(rep.solution.vm[b33] < case.generators[g].vs - 1e-3);
    assert!(rep.solution.max_mismatch_pu <= 1e-8);
}

#[test]
fn voltage_dependent_loads_converge_quadratically() {
    let mut case = load("case39");
    // Split every load into 40 % constant power, 30 % constant current, 30 % constant admittance.
    for l in &mut case.loads {
        let (p, q) = (l.p, l.q);
        l.p = 0.4 * p;
        l.q = 0.4 * q;
        l.ip = 0.3 * p;
        l.iq = 0.3 * q;
        l.yp = 0.3 * p;
        l.yq = 0.3 * q;
    }
    let sol = solve_ac(
        &case,
        &PfOptions {
            flat_start: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(sol.iterations <= 6, "{} iterations", sol.iterations);
    // Independent check of the bus balance with the loads evaluated at the solved |V|.
    let flows = solution_branch_flows(&case, &sol).unwrap();
    let mut net = vec![c64::new(0.0, 0.0); case.buses.len()];
    for (br, f) in case.branches.iter().zip(&flows) {
        net[br.from] += f.s_from;
        net[br.to] += f.s_to;
    }
    for sh in &case.shunts {
        net[sh.bus] += c64::new(sh.g, -sh.b) * sol.vm[sh.bus].powi(2);
    }
    for l in &case.loads {
        net[l.bus] += c64::new(l.p_at(sol.vm[l.bus]), l.q_at(sol.vm[l.bus]));
    }
    for (g, gen) in case.generators.iter().enumerate() {
        net[gen.bus] -= c64::new(sol.pg[g], sol.qg[g]);
    }
    let worst = net.iter().map(|s| s.norm()).fold(0.0, f64::max);
    assert!(worst < 1e-7, "bus balance off by {worst}");
}

#[test]
fn overloaded_case_reports_divergence_with_a_bus() {
    let mut case = load("case39");
    for l in &mut case.loads {
        l.p *= 6.0;
        l.q *= 6.0;
    }
    match solve_ac(&case, &PfOptions::default()) {
        Err(GridError::PowerFlowDiverged {
            worst_bus,
            max_mismatch,
            ..
        }) => {
            assert!(case.bus_idx(worst_bus).is_some());
            assert!(max_mismatch.is_nan() || max_mismatch > 1e-8);
        }
        Err(GridError::Singular { .. }) => {}
        other => panic!("expected divergence, got {other:?}"),
    }
}

#[test]
fn ybus_switching_matches_a_rebuild() {
    let mut case = load("case39");
    let k = branch(&case, 29, 38);
    let mut ybus = Ybus::new(&case).unwrap();
    let before = ybus.matrix().val().to_vec();
    assert!(ybus.set_branch_status(k, false));
    assert!(!ybus.set_branch_status(k, false));
    case.branches[k].in_service = false;
    let rebuilt = Ybus::new(&case).unwrap();
    assert_eq!(
        ybus.matrix().symbolic().row_idx(),
        rebuilt.matrix().symbolic().row_idx()
    );
    for (a, b) in ybus.matrix().val().iter().zip(rebuilt.matrix().val()) {
        assert!((a - b).norm() < 1e-12);
    }
    ybus.set_branch_status(k, true);
    for (a, b) in ybus.matrix().val().iter().zip(&before) {
        assert!((a - b).norm() < 1e-12);
    }
    // A fault admittance lands on the diagonal slot only.
    let b = bus(&case, 16);
    ybus.add_diag(b, c64::new(0.0, -1e3));
    assert_eq!(
        ybus.matrix().val()[ybus.diag_slot(b)],
        before[ybus.diag_slot(b)] + c64::new(0.0, -1e3)
    );
}

#[test]
fn ybus_matches_makeybus_formulas_for_a_phase_shifter() {
    let mut case = load("case9");
    let k = 0;
    case.branches[k].tap = 0.95;
    case.branches[k].shift_deg = 10.0;
    let ybus = Ybus::new(&case).unwrap();
    let br = &case.branches[k];
    let ys = c64::new(br.r, br.x).inv();
    let t = c64::from_polar(0.95, 10f64.to_radians());
    let ytt = ys + c64::new(0.0, br.b / 2.0);
    let s = ybus.branch_stamp(k);
    assert!((s.tt - ytt).norm() < 1e-12);
    assert!((s.ff - ytt / (t * t.conj())).norm() < 1e-12);
    assert!((s.ft + ys / t.conj()).norm() < 1e-12);
    assert!((s.tf + ys / t).norm() < 1e-12);
}

#[test]
fn dc_power_flow_balances_and_tracks_ac() {
    let case = load("case39");
    let dc = solve_dc(&case).unwrap();
    let n = case.buses.len();
    let mut net = vec![0.0; n];
    for (br, f) in case.branches.iter().zip(&dc.p_from) {
        net[br.from] += f;
        net[br.to] -= f;
    }
    for l in &case.loads {
        net[l.bus] += l.p;
    }
    for (gen, on) in case.generators.iter().map(|g| (g, g.in_service)) {
        if on {
            net[gen.bus] -= gen.pg;
        }
    }
    for ((net, slack), bus) in net.iter_mut().zip(&dc.p_slack).zip(&case.buses) {
        *net -= slack;
        assert!(net.abs() < 1e-9, "bus {} imbalance {net}", bus.number);
    }
    // Lossless: the slack picks up exactly load − scheduled generation.
    let ac = solve_ac(&case, &PfOptions::default()).unwrap();
    let flows = solution_branch_flows(&case, &ac).unwrap();
    for (k, f) in flows.iter().enumerate() {
        assert!((f.s_from.re - dc.p_from[k]).abs() < 0.5, "branch {k}");
    }
}

/// No in-service generator anywhere (or only on dead buses): a typed error, not a "solution"
/// with every bus at Vm = 0. An island without generation next to one with it is still
/// de-energised and reported, as switching studies need.
#[test]
fn a_network_without_an_in_service_generator_is_an_error() {
    let mut c = load("case9");
    for g in &mut c.generators {
        g.in_service = false;
    }
    let e = solve_ac(&c, &PfOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            GridError::NoGeneration {
                buses: 9,
                in_service: 0
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("no in-service generator or swing bus"),
        "{e}"
    );
    // A one-bus case (a RAW file cut short by Q): same error.
    let mut one = load("case9");
    one.buses.truncate(1);
    one.branches.clear();
    one.generators.clear();
    one.loads.clear();
    one.shunts.clear();
    assert!(matches!(
        solve_ac(&one, &PfOptions::default()),
        Err(GridError::NoGeneration { buses: 1, .. })
    ));
    // Generators only on an isolated bus (IDE 4) count as dead.
    let mut c = load("case9");
    for g in c.generators.clone() {
        c.buses[g.bus].kind = grid_model::BusType::Isolated;
    }
    assert!(matches!(
        solve_ac(&c, &PfOptions::default()),
        Err(GridError::NoGeneration { .. })
    ));
}

//! Policy actions on a running IEEE 39 simulation: load totals after LS(R), islands after I,
//! the I* end, and the no-op.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::event::ActionKind;
use grid_model::dynamics::sim::{SimOptions, Simulation};
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::Case;
use ras_policies::{
    build_policies, operational_load_mva, Decision, Islanding, IslandingLevels, IslandingOptions,
    LoadShedding, Noop, Policy, PolicyError, PolicyInput, PolicyMemory,
};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn ieee39() -> (Case, Simulation) {
    let dir = repo().join("cases/ieee39");
    let case = read_raw(&dir.join("ieee39.raw")).unwrap();
    let dyn_data = read_dyr(&dir.join("ieee39_ref.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let sim = Simulation::new(built.dae, built.x0, built.y0, 0.0, SimOptions::default()).unwrap();
    (case, sim)
}

fn decide(p: &dyn Policy, case: &Case, sim: &Simulation, mem: &mut PolicyMemory) -> Decision {
    p.decide(&PolicyInput { case, sim }, mem).unwrap()
}

fn act(p: &dyn Policy, case: &Case, sim: &mut Simulation, mem: &mut PolicyMemory) -> usize {
    let d = decide(p, case, sim, mem);
    let actions = d.actions().expect("available").to_vec();
    sim.apply_now(&actions).unwrap();
    actions.len()
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn load_shedding_scales_the_operating_total_exactly() {
    let (case, mut sim) = ieee39();
    let l0 = operational_load_mva(&case, sim.dae().status());
    assert!(l0 > 6000.0, "{l0}");
    let ls = LoadShedding::new(0.2).unwrap();
    let mut mem = PolicyMemory::default();
    let n = act(&ls, &case, &mut sim, &mut mem);
    assert_eq!(n, case.loads.iter().filter(|l| l.in_service).count());
    let l1 = operational_load_mva(&case, sim.dae().status());
    assert!(rel_err(l1, l0 * 0.8) < 1e-12, "{l1} vs {}", l0 * 0.8);
    act(&ls, &case, &mut sim, &mut mem);
    let l2 = operational_load_mva(&case, sim.dae().status());
    assert!(rel_err(l2, l0 * 0.64) < 1e-12, "{l2}");
    assert_eq!(mem, PolicyMemory::default());
}

#[test]
fn load_shedding_skips_tripped_and_deenergised_loads() {
    let (case, mut sim) = ieee39();
    let bus4 = case.bus_idx(4).unwrap();
    let bus8 = case.bus_idx(8).unwrap();
    let load_at = |b: usize| case.loads.iter().position(|l| l.bus == b).unwrap();
    let (k4, k8) = (load_at(bus4), load_at(bus8));
    // Bus 4 isolated (no machine: de-energised), load at bus 8 tripped.
    let mut actions: Vec<ActionKind> = case
        .branches
        .iter()
        .enumerate()
        .filter(|(_, br)| br.from == bus4 || br.to == bus4)
        .map(|(branch, _)| ActionKind::Branch {
            branch,
            in_service: false,
        })
        .collect();
    actions.push(ActionKind::LoadScale {
        load: k8,
        scale: 0.0,
    });
    sim.apply_now(&actions).unwrap();
    assert!(!sim.dae().status().bus_live[bus4]);
    let before = operational_load_mva(&case, sim.dae().status());
    let d = decide(
        &LoadShedding::default(),
        &case,
        &sim,
        &mut PolicyMemory::default(),
    );
    let touched: Vec<usize> = d
        .actions()
        .unwrap()
        .iter()
        .map(|a| match a {
            ActionKind::LoadScale { load, scale } => {
                assert!((scale - 0.9).abs() < 1e-15);
                *load
            }
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    assert!(!touched.contains(&k4) && !touched.contains(&k8));
    sim.apply_now(d.actions().unwrap()).unwrap();
    let after = operational_load_mva(&case, sim.dae().status());
    assert!(rel_err(after, before * 0.9) < 1e-12);
    assert_eq!(sim.dae().status().load_scale[k4], 1.0);
}

fn energised_islands(sim: &Simulation) -> usize {
    let st = sim.dae().status();
    let isl = sim.dae().islands();
    let mut live = vec![false; isl.count];
    for (b, i) in isl.of_bus.iter().enumerate() {
        if let (Some(i), true) = (i, st.bus_live[b]) {
            live[*i as usize] = true;
        }
    }
    live.iter().filter(|&&l| l).count()
}

#[test]
fn islanding_applies_each_level_then_is_unavailable() {
    let (case, mut sim) = ieee39();
    let levels = Arc::new(IslandingLevels::compute(&case, &IslandingOptions::default()).unwrap());
    assert_eq!(levels.levels.len(), 2);
    let island = Islanding::new(Arc::clone(&levels));
    let mut mem = PolicyMemory::default();
    assert_eq!(energised_islands(&sim), 1);
    let n1 = act(&island, &case, &mut sim, &mut mem);
    assert_eq!(n1, levels.levels[0].cut_branches.len());
    assert_eq!(mem.islanding_level, 1);
    assert_eq!(energised_islands(&sim), 2);
    act(&island, &case, &mut sim, &mut mem);
    assert_eq!(mem.islanding_level, 2);
    assert_eq!(energised_islands(&sim), 4);
    // Every bus still energised: each island has a machine.
    assert!(sim.dae().status().bus_live.iter().all(|&l| l));
    let before = mem.clone();
    assert_eq!(
        decide(&island, &case, &sim, &mut mem),
        Decision::Unavailable
    );
    assert_eq!(mem, before);
}

#[test]
fn islanding_opens_only_branches_still_in_service() {
    let (case, mut sim) = ieee39();
    let levels = Arc::new(IslandingLevels::compute(&case, &IslandingOptions::default()).unwrap());
    let first = levels.levels[0].cut_branches[0];
    sim.apply_now(&[ActionKind::Branch {
        branch: first,
        in_service: false,
    }])
    .unwrap();
    let mut mem = PolicyMemory::default();
    let d = decide(&Islanding::new(Arc::clone(&levels)), &case, &sim, &mut mem);
    let opened: Vec<usize> = d
        .actions()
        .unwrap()
        .iter()
        .map(|a| match a {
            ActionKind::Branch {
                branch,
                in_service: false,
            } => *branch,
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    assert!(!opened.contains(&first));
    assert_eq!(opened.len(), levels.levels[0].cut_branches.len() - 1);
}

#[test]
fn levels_of_another_case_are_a_mismatch_not_a_panic() {
    let (case, sim) = ieee39();
    let levels = IslandingLevels {
        levels: vec![ras_policies::Level {
            cut_branches: vec![10_000],
            parts: vec![],
            imbalance_mw: vec![],
            cut_flow_mw: 0.0,
        }],
    };
    let r = Islanding::new(Arc::new(levels)).decide(
        &PolicyInput {
            case: &case,
            sim: &sim,
        },
        &mut PolicyMemory::default(),
    );
    assert!(matches!(r, Err(PolicyError::CaseMismatch { .. })));
}

#[test]
fn noop_and_registry_build_boxed_clonable_policies() {
    let (case, sim) = ieee39();
    let levels = Arc::new(IslandingLevels::default());
    let policies = build_policies("noop,LS,LS(0.25),I", Some(&levels)).unwrap();
    let copies = policies.clone();
    let names: Vec<String> = copies.iter().map(|p| p.name()).collect();
    assert_eq!(names, ["noop", "LS", "LS(0.25)", "I"]);
    let mut mem = PolicyMemory::default();
    assert_eq!(decide(&Noop, &case, &sim, &mut mem), Decision::Act(vec![]));
    // No level at all: I is unavailable from the start.
    assert_eq!(
        decide(copies[3].as_ref(), &case, &sim, &mut mem),
        Decision::Unavailable
    );
    assert!(LoadShedding::new(1.0).is_err());
    assert!(LoadShedding::new(f64::NAN).is_err());
    fn assert_send_sync<T: Send + Sync>(_: &T) {}
    assert_send_sync(&policies);
}

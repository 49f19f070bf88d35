//! The paper's N-2 on IEEE 39 through the whole stack.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::sim::SimOptions;
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use policy_switch::{
    replay_states, run_experiments, switch, Exogenous, MdpConfig, SwitchConfig, World, WorldSpec,
};
use ras_policies::{build_policies, IslandingLevels, IslandingOptions};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn world(config: MdpConfig) -> World {
    let case = read_raw(&repo().join("cases/ieee39/ieee39_paper.raw")).unwrap();
    let dyn_data = read_dyr(&repo().join("cases/ieee39/ieee39_paper.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let limits = relays::n1_limits(&case, 0.10, &PfOptions::default()).unwrap();
    let levels = Arc::new(IslandingLevels::compute(&case, &IslandingOptions::default()).unwrap());
    let policies = build_policies("I,LS", Some(&levels)).unwrap();
    World::new(WorldSpec {
        case: case.clone(),
        dyn_data: Some(dyn_data),
        built,
        sim_opts: SimOptions::default(),
        relays: relays::Settings::default(),
        limits: Some(limits),
        policies,
        contingency: vec![
            "trip:19-20:1.0".parse().unwrap(),
            "trip:2-25:1.0".parse().unwrap(),
        ],
        config,
    })
    .unwrap()
}

#[test]
fn paper_n2_experiments() {
    let world = world(MdpConfig::default());
    let mut w = world.worker().unwrap();
    let s0 = world.initial_state(&mut w).unwrap();
    let Some(s0) = s0 else {
        panic!("the band never broke");
    };
    let report = run_experiments(
        &world,
        &s0,
        &[vec![0], vec![1], vec![0, 1]],
        &SwitchConfig::default(),
        true,
    )
    .unwrap();
    assert!(report.theorem1_holds);
    assert_eq!(report.enumeration.len(), 8, "2 policies, 3 stages");
    // Every tabled number comes from the simulation: the served load of a stage that ran is
    // the relays' outcome, and its reward is the table formula of it.
    for seq in &report.enumeration {
        for st in seq.stages.iter().filter(|st| st.status != "ended") {
            let (l, b, r) = (
                st.operational_load_mva.unwrap(),
                st.saved.unwrap(),
                st.reward.unwrap(),
            );
            let expect = l / (2.0 * report.l_total_mva) + if b { 0.5 } else { 0.0 };
            assert!((r - expect).abs() < 1e-12);
        }
    }
    let whole = &report.experiments[2];
    let best_single = report.experiments[..2]
        .iter()
        .map(|e| e.value)
        .fold(f64::MIN, f64::max);
    assert!(whole.value >= best_single);
}

#[test]
fn stochastic_decisions_are_identical_at_one_and_two_threads() {
    let config = MdpConfig {
        stages: 1,
        exogenous: Exogenous { load_noise: 0.02 },
        ..Default::default()
    };
    let world = world(config);
    let mut w = world.worker().unwrap();
    let s0 = world.initial_state(&mut w).unwrap().unwrap();
    let cfg = SwitchConfig {
        rollouts: 2,
        seed: 9,
        ..Default::default()
    };
    let run_in = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut w = world.worker().unwrap();
                switch(&world, &mut w, &s0, &[0, 1], &cfg).unwrap()
            })
    };
    let (a, b) = (run_in(1), run_in(2));
    assert_eq!(a.decisions, b.decisions);
    assert_eq!(a.value.to_bits(), b.value.to_bits());
    assert_eq!(a.decisions[0].estimates[0].rollouts, 2);
}

#[test]
fn every_trajectory_runs_to_the_horizon_and_idle_stages_are_none() {
    let world = world(MdpConfig::default());
    let mut w = world.worker().unwrap();
    let s0 = world.initial_state(&mut w).unwrap().unwrap();
    let horizon = s0.outcome.t + 3.0 * world.config().dispatch_interval;
    let report = run_experiments(
        &world,
        &s0,
        &[vec![0], vec![1], vec![0, 1]],
        &SwitchConfig::default(),
        true,
    )
    .unwrap();
    for e in &report.experiments {
        let stages = &e.run.stages;
        let last = stages.last().expect("at least one stage");
        if last.outcome.collapsed || last.outcome.served_mva <= 0.0 {
            continue;
        }
        assert_eq!(stages.len(), 3, "{:?}: {:?}", e.policies, e.path);
        assert!(
            (last.t_end - horizon).abs() < 1e-6,
            "{} vs {horizon}",
            last.t_end
        );
        for (k, st) in stages.iter().enumerate() {
            // A stage that starts with the band held has no policy acting.
            let band_at_start = if k == 0 {
                s0.outcome.band_ok
            } else {
                stages[k - 1].outcome.band_ok
            };
            if band_at_start {
                assert_eq!(st.policy, policy_switch::NONE);
                assert_eq!(st.action, policy_switch::StageAction::NotNeeded);
                assert_eq!(st.actions, 0);
            }
            assert_eq!(e.path[k], st.policy);
        }
        // The value is read at the horizon.
        let expect = last.terminal_reward;
        assert!((e.value - expect).abs() < 1e-12);
    }
    // The enumeration's constant sequences are the single-policy experiments.
    let check = report.enumeration_check.as_ref().unwrap();
    assert!(
        check.at_least_every_constant && check.at_most_the_best,
        "{check:?}"
    );
    for (p, name) in ["I", "LS"].iter().enumerate() {
        let seq = report
            .enumeration
            .iter()
            .find(|e| e.sequence.iter().all(|s| s == name))
            .unwrap();
        assert_eq!(
            seq.value.to_bits(),
            report.experiments[p].value.to_bits(),
            "{name}"
        );
    }
}

#[test]
fn switching_from_known_rollouts_is_the_simulated_switching_run() {
    use policy_switch::{rollout_states, switch_known};
    let world = world(MdpConfig::default());
    let mut w = world.worker().unwrap();
    let s0 = world.initial_state(&mut w).unwrap().unwrap();
    let cfg = SwitchConfig::default();
    let known: Vec<_> = (0..2)
        .map(|p| rollout_states(&world, &mut w, &s0, p, None).unwrap())
        .collect();
    let a = switch(&world, &mut w, &s0, &[0, 1], &cfg).unwrap();
    let b = switch_known(&world, &mut w, &s0, &[0, 1], &cfg, &known).unwrap();
    assert_eq!(a.path, b.path);
    assert_eq!(a.value.to_bits(), b.value.to_bits());
    assert_eq!(a.stages, b.stages);
}

#[test]
fn replayed_network_states_show_the_contingency_and_the_islands() {
    let world = world(MdpConfig::default());
    let mut w = world.worker().unwrap();
    let s0 = world.initial_state(&mut w).unwrap().unwrap();
    let path = [Some(0), Some(0), Some(0)];
    let (_, states) = replay_states(&world, &s0, &path, true).unwrap();
    assert_eq!(
        states.len(),
        4,
        "the first dispatch and the end of every stage"
    );
    let case = world.case();
    for st in &states {
        assert_eq!(st.bus_island.len(), case.buses.len());
        assert_eq!(st.branch_on.len(), case.branches.len());
        assert_eq!(st.generator_on.len(), case.generators.len());
        assert_eq!(st.load_served.len(), case.loads.len());
    }
    let first = &states[0];
    assert_eq!(first.t, s0.outcome.t);
    let open: Vec<String> = case
        .branches
        .iter()
        .zip(&first.branch_on)
        .filter(|(_, on)| !**on)
        .map(|(b, _)| format!("{}-{}", case.buses[b.from].number, case.buses[b.to].number))
        .collect();
    assert!(
        open.contains(&"19-20".to_string()) && open.contains(&"2-25".to_string()),
        "{open:?}"
    );
    let out = (0..case.buses.len())
        .filter(|&b| first.out_of_band(b))
        .count();
    assert_eq!(out, s0.outcome.buses_out_of_band);
    let islands: std::collections::BTreeSet<u32> =
        states[1].bus_island.iter().flatten().copied().collect();
    assert!(
        islands.len() >= 2,
        "islanding splits the network: {islands:?}"
    );
}

//! The RAS library on a running IEEE 39 simulation: located load shedding near low buses,
//! generator rejection in an over-frequency island, and islanding straight to level k.

use std::collections::BTreeSet;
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
    island_states, load_is_operating, operational_load_mva, Decision, GeneratorRejection,
    Islanding, IslandingLevels, IslandingOptions, IslandingTo, LocatedLoadShedding, Policy,
    PolicyInput, PolicyMemory,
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

fn levels(case: &Case) -> Arc<IslandingLevels> {
    Arc::new(IslandingLevels::compute(case, &IslandingOptions::default()).unwrap())
}

fn decide(p: &dyn Policy, case: &Case, sim: &Simulation, mem: &mut PolicyMemory) -> Decision {
    p.decide(&PolicyInput { case, sim }, mem).unwrap()
}

fn energised_islands(sim: &Simulation) -> usize {
    let st = sim.dae().status();
    let live: BTreeSet<u32> = (0..st.bus_live.len())
        .filter(|&b| st.bus_live[b])
        .filter_map(|b| sim.dae().islands().of_bus[b])
        .collect();
    live.len()
}

fn opened(d: &Decision) -> BTreeSet<usize> {
    d.actions()
        .expect("available")
        .iter()
        .map(|a| match a {
            ActionKind::Branch {
                branch,
                in_service: false,
            } => *branch,
            other => panic!("unexpected {other:?}"),
        })
        .collect()
}

// ---------------------------------------------------------------- LSV

#[test]
fn lsv_does_nothing_in_band() {
    let (case, sim) = ieee39();
    let vm: Vec<f64> = (0..case.buses.len()).map(|b| sim.bus_vm(b)).collect();
    assert!(vm.iter().all(|v| (0.9..=1.12).contains(v)), "{vm:?}");
    let d = decide(
        &LocatedLoadShedding::default(),
        &case,
        &sim,
        &mut PolicyMemory::default(),
    );
    assert_eq!(d, Decision::Act(vec![]));
}

/// A fault at bus 4 through 0.05 pu depresses the voltage around it only.
fn depressed(case: &Case, sim: &mut Simulation) -> BTreeSet<usize> {
    let bus = case.bus_idx(4).unwrap();
    sim.apply_now(&[ActionKind::FaultOn {
        bus,
        r: 0.0,
        x: 0.05,
    }])
    .unwrap();
    (0..case.buses.len())
        .filter(|&b| sim.bus_vm(b) < 0.9)
        .collect()
}

#[test]
fn lsv_sheds_only_near_low_buses_and_at_most_r_of_the_load() {
    let (case, mut sim) = ieee39();
    let low = depressed(&case, &mut sim);
    assert!(
        !low.is_empty() && low.len() < case.buses.len() / 2,
        "{low:?}"
    );
    let st = sim.dae().status().clone();
    // Low buses and their neighbours over in-service branches.
    let mut near = low.clone();
    for (k, br) in case.branches.iter().enumerate() {
        if st.branch_on[k] && (low.contains(&br.from) || low.contains(&br.to)) {
            near.insert(br.from);
            near.insert(br.to);
        }
    }
    let lsv = LocatedLoadShedding::new(0.2).unwrap();
    let d = decide(&lsv, &case, &sim, &mut PolicyMemory::default());
    let shed: BTreeSet<usize> = d
        .actions()
        .unwrap()
        .iter()
        .map(|a| match a {
            ActionKind::LoadScale { load, scale } => {
                assert!((scale - 0.8 * st.load_scale[*load]).abs() < 1e-15);
                *load
            }
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    let operating: BTreeSet<usize> = (0..case.loads.len())
        .filter(|&k| load_is_operating(&case, &st, k))
        .collect();
    let expected: BTreeSet<usize> = operating
        .iter()
        .copied()
        .filter(|&k| near.contains(&case.loads[k].bus))
        .collect();
    assert!(!shed.is_empty());
    assert_eq!(shed, expected, "low buses {low:?}");
    assert!(shed.len() < operating.len(), "shedding is not local");
    let before = operational_load_mva(&case, &st);
    sim.apply_now(d.actions().unwrap()).unwrap();
    let after = operational_load_mva(&case, sim.dae().status());
    let local: f64 = shed
        .iter()
        .map(|&k| {
            let l = &case.loads[k];
            l.p_at(1.0).hypot(l.q_at(1.0)) * case.base_mva * st.load_scale[k]
        })
        .sum();
    assert!(((before - after) - 0.2 * local).abs() < 1e-9 * before);
    assert!(before - after < 0.2 * before * 0.5, "{before} → {after}");
}

#[test]
fn lsv_neighbourhood_grows_with_hops_and_zero_hops_is_the_low_buses() {
    let (case, mut sim) = ieee39();
    let low = depressed(&case, &mut sim);
    let marked = |h: usize| -> BTreeSet<usize> {
        let p = LocatedLoadShedding::default().with_hops(h);
        let v = p.shed_buses(&case, &sim).unwrap();
        (0..v.len()).filter(|&b| v[b]).collect()
    };
    assert_eq!(marked(0), low);
    let (one, two) = (marked(1), marked(2));
    assert!(low.is_subset(&one) && one.is_subset(&two));
    assert!(one.len() > low.len() && two.len() > one.len());
    assert!(LocatedLoadShedding::default()
        .with_band(relays::settings::BandSettings {
            vmin_pu: 1.2,
            vmax_pu: 1.1
        })
        .is_err());
}

// ---------------------------------------------------------------- GR

#[test]
fn gr_is_unavailable_in_a_balanced_grid() {
    let (case, sim) = ieee39();
    let states = island_states(&case, &sim).unwrap();
    assert_eq!(states.len(), 1);
    assert!(states[0].excess_hz.abs() < 1e-6, "{:?}", states[0]);
    assert_eq!(states[0].units.len(), 10);
    let d = decide(
        &GeneratorRejection::default(),
        &case,
        &sim,
        &mut PolicyMemory::default(),
    );
    assert_eq!(d, Decision::Unavailable);
}

/// Level-1 islands, then 40 % of the load shed in the island of bus 16 and 1 s run:
/// that island is over-frequency.
fn over_frequency_island(case: &Case, sim: &mut Simulation) -> u32 {
    let lv = levels(case);
    let d = decide(&Islanding::new(lv), case, sim, &mut PolicyMemory::default());
    sim.apply_now(d.actions().unwrap()).unwrap();
    let island = sim.dae().islands().of_bus[case.bus_idx(16).unwrap()].unwrap();
    let shed: Vec<ActionKind> = (0..case.loads.len())
        .filter(|&k| sim.dae().islands().of_bus[case.loads[k].bus] == Some(island))
        .map(|load| ActionKind::LoadScale { load, scale: 0.6 })
        .collect();
    sim.apply_now(&shed).unwrap();
    let t = sim.t();
    assert!(sim.run_until(t + 1.0, |_| true).unwrap());
    island
}

#[test]
fn gr_trips_the_unit_closest_to_the_surplus_of_the_over_frequency_island() {
    let (case, mut sim) = ieee39();
    let island = over_frequency_island(&case, &mut sim);
    let states = island_states(&case, &sim).unwrap();
    assert_eq!(states.len(), 2);
    let hot = states.iter().find(|s| s.island == island).unwrap();
    let cold = states.iter().find(|s| s.island != island).unwrap();
    assert!(hot.excess_hz > 0.5, "{hot:?}");
    assert!(cold.excess_hz < 0.5, "{cold:?}");
    assert!(hot.surplus_mw > 100.0, "{hot:?}");
    let gr = GeneratorRejection::default();
    let d = decide(&gr, &case, &sim, &mut PolicyMemory::default());
    let [ActionKind::GenTrip { generator }] = d.actions().unwrap() else {
        panic!("{d:?}");
    };
    let g = *generator;
    assert_eq!(
        sim.dae().islands().of_bus[case.generators[g].bus],
        Some(island)
    );
    let pm = |g: usize| hot.units.iter().find(|u| u.0 == g).unwrap().1;
    for &(other, p) in &hot.units {
        assert!(
            (pm(g) - hot.surplus_mw).abs() <= (p - hot.surplus_mw).abs(),
            "unit {g} ({} MW) vs {other} ({p} MW), surplus {}",
            pm(g),
            hot.surplus_mw
        );
    }
    // The trip relieves the over-frequency: 1 s later the island is slower than without it.
    let snap = sim.snapshot();
    let t = sim.t();
    let excess_after = |sim: &mut Simulation| {
        assert!(sim.run_until(t + 1.0, |_| true).unwrap());
        let s = island_states(&case, sim).unwrap();
        s.iter()
            .find(|s| s.units.iter().any(|u| hot.units.iter().any(|h| h.0 == u.0)))
            .unwrap()
            .excess_hz
    };
    let without = excess_after(&mut sim);
    sim.restore(&snap);
    sim.apply_now(d.actions().unwrap()).unwrap();
    let with = excess_after(&mut sim);
    assert!(
        with < without - 0.1,
        "with trip {with} Hz, without {without} Hz"
    );
}

#[test]
fn gr_rejects_bad_parameters() {
    let band = relays::settings::BandSettings::default();
    assert!(GeneratorRejection::new(0.0, band.clone()).is_err());
    assert!(GeneratorRejection::new(f64::NAN, band.clone()).is_err());
    assert!(GeneratorRejection::new(0.3, band).is_ok());
}

// ---------------------------------------------------------------- I<k>

#[test]
fn i2_from_level_0_opens_both_cut_sets() {
    let (case, mut sim) = ieee39();
    let lv = levels(&case);
    assert_eq!(lv.levels.len(), 2);
    let all: BTreeSet<usize> = lv.cumulative_cut(2).into_iter().collect();
    assert_eq!(all.len(), 6);
    let mut mem = PolicyMemory::default();
    let i2 = IslandingTo::new(Arc::clone(&lv), 2).unwrap();
    assert_eq!(i2.name(), "I2");
    let d = decide(&i2, &case, &sim, &mut mem);
    assert_eq!(opened(&d), all);
    assert_eq!(mem.islanding_level, 2);
    sim.apply_now(d.actions().unwrap()).unwrap();
    assert_eq!(energised_islands(&sim), 4);
    // Already at level 2: I2 and I1 are unavailable, memory unchanged.
    for k in [1, 2] {
        let p = IslandingTo::new(Arc::clone(&lv), k).unwrap();
        assert_eq!(decide(&p, &case, &sim, &mut mem), Decision::Unavailable);
        assert_eq!(mem.islanding_level, 2);
    }
}

#[test]
fn i1_after_level_1_is_unavailable_and_i2_adds_only_level_2() {
    let (case, mut sim) = ieee39();
    let lv = levels(&case);
    let mut mem = PolicyMemory::default();
    let i1 = IslandingTo::new(Arc::clone(&lv), 1).unwrap();
    let first = decide(&i1, &case, &sim, &mut mem);
    // From level 0, I1 is the same step as I.
    let same = decide(
        &Islanding::new(Arc::clone(&lv)),
        &case,
        &sim,
        &mut PolicyMemory::default(),
    );
    assert_eq!(first, same);
    assert_eq!(mem.islanding_level, 1);
    sim.apply_now(first.actions().unwrap()).unwrap();
    assert_eq!(energised_islands(&sim), 2);
    assert_eq!(decide(&i1, &case, &sim, &mut mem), Decision::Unavailable);
    assert_eq!(mem.islanding_level, 1);
    let i2 = IslandingTo::new(Arc::clone(&lv), 2).unwrap();
    let d = decide(&i2, &case, &sim, &mut mem);
    let level2: BTreeSet<usize> = lv.levels[1].cut_branches.iter().copied().collect();
    assert_eq!(opened(&d), level2);
    assert_eq!(mem.islanding_level, 2);
}

#[test]
fn levels_beyond_the_last_are_rejected() {
    let (case, _) = ieee39();
    let lv = levels(&case);
    assert!(IslandingTo::new(Arc::clone(&lv), 3).is_err());
    assert!(IslandingTo::new(lv, 0).is_err());
}

/// With a narrow band (1.0–1.03 pu) the initial state has buses on both sides of it: buses
/// above the band are never shed, even next to a low bus.
#[test]
fn lsv_never_sheds_above_the_band() {
    let (case, sim) = ieee39();
    let band = relays::settings::BandSettings {
        vmin_pu: 1.0,
        vmax_pu: 1.03,
    };
    let lsv = LocatedLoadShedding::default().with_band(band).unwrap();
    let vm: Vec<f64> = (0..case.buses.len()).map(|b| sim.bus_vm(b)).collect();
    let low: BTreeSet<usize> = (0..vm.len()).filter(|&b| vm[b] < 1.0).collect();
    let high_next_to_low: BTreeSet<usize> = case
        .branches
        .iter()
        .flat_map(|br| [(br.from, br.to), (br.to, br.from)])
        .filter(|&(a, b)| low.contains(&a) && vm[b] > 1.03)
        .map(|(_, b)| b)
        .collect();
    assert!(!low.is_empty() && !high_next_to_low.is_empty(), "{vm:?}");
    let marked = lsv.shed_buses(&case, &sim).unwrap();
    assert!(low.iter().all(|&b| marked[b]));
    assert!(high_next_to_low.iter().all(|&b| !marked[b]));
    let d = decide(&lsv, &case, &sim, &mut PolicyMemory::default());
    for a in d.actions().unwrap() {
        let ActionKind::LoadScale { load, .. } = a else {
            panic!("{a:?}");
        };
        assert!(vm[case.loads[*load].bus] <= 1.03);
    }
    assert!(!d.actions().unwrap().is_empty());
}

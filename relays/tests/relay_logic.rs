//! Relay logic on synthetic signals: pickup, reset, timing on the relay grid and points of
//! the inverse-time curve.

use faer::c64;
use grid_model::BranchKind;
use relays::distance::inside_mho;
use relays::generator::{GeneratorProtection, MachineSignals};
use relays::load_shedding::{Ufls, Uvls};
use relays::overcurrent::Overcurrent;
use relays::relay::PickupTimer;
use relays::sample::{BranchInfo, LoadInfo, MachineInfo};
use relays::settings::{GeneratorSettings, OvercurrentSettings, UflsSettings, UvlsSettings};
use relays::{GridInfo, Relay, RelayKind, Sample, Settings, TripTarget};

const DT: f64 = 0.1;

/// A two-bus grid: one line 1–2 (limit 100 MVA), a load at bus 2, a machine at bus 1.
fn grid() -> GridInfo {
    GridInfo {
        base_mva: 100.0,
        freq_hz: 60.0,
        bus_number: vec![1, 2],
        branches: vec![BranchInfo {
            from: 0,
            to: 1,
            name: "1-2(1)".into(),
            kind: BranchKind::Line,
            z: c64::new(0.01, 0.1),
            rates: [100.0, 120.0, 150.0],
        }],
        loads: vec![LoadInfo {
            bus: 1,
            name: "2(1)".into(),
            s_mva: 50.0,
        }],
        machines: vec![MachineInfo {
            device: 0,
            generator: 0,
            bus: 0,
            name: "1(1)".into(),
            delta: grid_model::dynamics::device::Var::X(0),
            omega: grid_model::dynamics::device::Var::X(1),
            weight: 300.0,
        }],
        bus_live0: vec![true, true],
        branch_on0: vec![true],
    }
}

/// Steps a relay-grid element until it operates; returns the number of steps.
fn steps_to_trip(mut step: impl FnMut() -> bool, max: usize) -> Option<usize> {
    (1..=max).find(|_| step())
}

#[test]
fn inverse_time_curve_points() {
    let g = grid();
    let st = OvercurrentSettings::default();
    // t = K / (M − 1) with K = 2.5 s, rounded up to the 0.1 s grid.
    for (m, expected_s) in [(1.5, 5.0), (2.0, 2.5), (1.25, 10.0), (1.3, 8.4)] {
        let mut oc = Overcurrent::new(&st, &g, &[100.0]);
        let n = steps_to_trip(|| oc.step(0, m, DT).is_some(), 1000).unwrap();
        assert!(
            (n as f64 * DT - expected_s).abs() < 1e-9,
            "M = {m}: tripped after {} s, expected {expected_s}",
            n as f64 * DT
        );
    }
}

#[test]
fn overcurrent_never_trips_at_or_below_the_limit() {
    let mut oc = Overcurrent::new(&OvercurrentSettings::default(), &grid(), &[100.0]);
    for _ in 0..10_000 {
        assert!(oc.step(0, 1.0, DT).is_none());
    }
    assert_eq!(oc.integral(0), 0.0);
}

#[test]
fn instantaneous_element_trips_at_the_first_grid_point() {
    let mut oc = Overcurrent::new(&OvercurrentSettings::default(), &grid(), &[100.0]);
    assert!(oc.step(0, 2.99, DT).is_none());
    let (kind, m) = oc.step(0, 3.0, DT).unwrap();
    assert_eq!(kind, RelayKind::InstantaneousOvercurrent);
    assert_eq!(m, 3.0);
}

#[test]
fn overcurrent_integral_cools_below_the_limit() {
    let mut oc = Overcurrent::new(&OvercurrentSettings::default(), &grid(), &[100.0]);
    for _ in 0..20 {
        assert!(oc.step(0, 2.0, DT).is_none()); // 2.0 s accumulated
    }
    for _ in 0..10 {
        assert!(oc.step(0, 0.5, DT).is_none()); // cools by 0.5 s
    }
    assert!((oc.integral(0) - 1.5).abs() < 1e-9);
    let n = steps_to_trip(|| oc.step(0, 2.0, DT).is_some(), 100).unwrap();
    assert_eq!(n, 10);
}

#[test]
fn overcurrent_relay_reads_the_larger_end_current_and_skips_open_branches() {
    let g = grid();
    let mut oc = Overcurrent::new(&OvercurrentSettings::default(), &g, &[100.0]);
    let mut s = Sample::default();
    s.branch_on = vec![true];
    s.branch_i = vec![(c64::new(0.5, 0.0), c64::new(0.0, -3.5))];
    let mut trips = Vec::new();
    oc.evaluate(&g, &s, DT, &mut trips);
    assert_eq!(trips.len(), 1);
    assert_eq!(trips[0].target, TripTarget::Branch(0));
    assert_eq!(trips[0].relay, RelayKind::InstantaneousOvercurrent);
    s.branch_on = vec![false];
    trips.clear();
    oc.evaluate(&g, &s, DT, &mut trips);
    assert!(trips.is_empty());
}

#[test]
fn pickup_timer_operates_after_its_delay_and_resets() {
    let mut t = PickupTimer::default();
    // Seen at the first point: operates 0.5 s later, at the sixth point.
    let n = steps_to_trip(|| t.update(true, DT, 0.5), 100).unwrap();
    assert_eq!(n, 6);
    let mut t = PickupTimer::default();
    for _ in 0..5 {
        assert!(!t.update(true, DT, 0.5));
    }
    assert!(!t.update(false, DT, 0.5));
    assert_eq!(t.elapsed, None);
    assert!(!t.update(true, DT, 0.5));
    let mut t = PickupTimer::default();
    assert!(t.update(true, DT, 0.0), "zero delay operates at once");
}

#[test]
fn uvls_sheds_steps_after_each_delay() {
    let g = grid();
    let mut uv = Uvls::new(&UvlsSettings::default(), &g);
    let mut shed_at = Vec::new();
    let mut scale = 1.0;
    for n in 0..30 {
        if scale <= 1e-9 {
            break; // the relay bank skips loads that serve nothing
        }
        if let Some(f) = uv.step(0, 0.85, scale, DT) {
            shed_at.push(n);
            scale -= f;
        }
    }
    // Seen at point 0, operations at 0.5 s, then every 0.6 s (a full new delay).
    assert_eq!(shed_at, vec![5, 11, 17, 23]);
    assert!(scale.abs() < 1e-12);
    // No operation at the threshold itself.
    let mut uv = Uvls::new(&UvlsSettings::default(), &g);
    assert!((0..20).all(|_| uv.step(0, 0.9, 1.0, DT).is_none()));
}

#[test]
fn uvls_whole_load_and_reset_on_recovery() {
    let g = grid();
    let st = UvlsSettings {
        whole_load: true,
        ..UvlsSettings::default()
    };
    let mut uv = Uvls::new(&st, &g);
    for _ in 0..4 {
        assert!(uv.step(0, 0.8, 0.7, DT).is_none());
    }
    assert!(uv.step(0, 0.95, 0.7, DT).is_none()); // recovery resets
    let n = steps_to_trip(|| uv.step(0, 0.8, 0.7, DT).is_some(), 20).unwrap();
    assert_eq!(n, 6);
    let mut uv = Uvls::new(&st, &g);
    let f = (0..10).find_map(|_| uv.step(0, 0.8, 0.7, DT)).unwrap();
    assert_eq!(f, 0.7);
}

#[test]
fn ufls_stages_operate_once_each() {
    let g = grid();
    let mut uf = Ufls::new(&UflsSettings::default(), &g);
    let mut total = 0.0;
    let mut ops = Vec::new();
    for n in 0..10 {
        if let Some(f) = uf.step(0, 59.1, 1.0 - total, DT) {
            ops.push((n, f));
            total += f;
        }
    }
    assert_eq!(ops, vec![(2, 0.1)], "stage 59.3 Hz after 0.2 s");
    for n in 0..10 {
        if let Some(f) = uf.step(0, 58.6, 1.0 - total, DT) {
            ops.push((n, f));
            total += f;
        }
    }
    assert_eq!(ops.len(), 2);
    assert_eq!(ops[1].0, 2);
    assert!((ops[1].1 - 0.2).abs() < 1e-12, "two stages at once");
    assert!((0..50).all(|_| uf.step(0, 50.0, 1.0 - total, DT).is_none()));
}

#[test]
fn generator_protection_elements() {
    let g = grid();
    let st = GeneratorSettings::default();
    let ok = MachineSignals {
        hz: 60.0,
        angle_from_coi: 0.3,
        vt: 1.0,
    };
    let mut gp = GeneratorProtection::new(&st, &g);
    assert!((0..100).all(|_| gp.step(0, ok, DT).is_none()));
    let los = MachineSignals {
        angle_from_coi: -3.2,
        ..ok
    };
    assert_eq!(
        gp.step(0, los, DT).map(|r| r.0),
        Some(RelayKind::LossOfSync)
    );
    let fast = MachineSignals { hz: 62.0, ..ok };
    let mut gp = GeneratorProtection::new(&st, &g);
    let n = steps_to_trip(|| gp.step(0, fast, DT).is_some(), 20).unwrap();
    assert_eq!(n, 3, "speed delay 0.2 s from the first point");
    let low = MachineSignals { vt: 0.7, ..ok };
    let mut gp = GeneratorProtection::new(&st, &g);
    let mut kind = None;
    let n = steps_to_trip(
        || {
            kind = gp.step(0, low, DT).map(|r| r.0);
            kind.is_some()
        },
        30,
    )
    .unwrap();
    assert_eq!((n, kind), (11, Some(RelayKind::GenUndervoltage)));
}

#[test]
fn generator_relay_uses_the_island_centre_of_inertia() {
    let g = grid();
    let mut s = Sample::default();
    s.bus_vm = vec![1.0, 1.0];
    s.bus_live = vec![true, true];
    s.island = vec![Some(0), Some(0)];
    s.machine_on = vec![true];
    s.machine_omega = vec![1.0];
    s.machine_delta = vec![10.0]; // one machine: it is its own centre of inertia
    s.compute_coi(&g, 1);
    assert_eq!(s.coi_of_bus(1), Some((1.0, 10.0)));
    let mut gp = GeneratorProtection::new(&GeneratorSettings::default(), &g);
    let mut trips = Vec::new();
    gp.evaluate(&g, &s, DT, &mut trips);
    assert!(trips.is_empty());
}

#[test]
fn mho_characteristic() {
    let zl = c64::new(0.01, 0.1);
    let reach = zl * 0.9;
    assert!(inside_mho(zl * 0.5, reach));
    assert!(inside_mho(zl * 0.89, reach));
    assert!(!inside_mho(zl * 0.95, reach));
    assert!(!inside_mho(-zl * 0.1, reach), "reverse faults are outside");
    assert!(
        !inside_mho(c64::new(1.0, 0.2), reach),
        "load impedance is outside"
    );
}

#[test]
fn settings_defaults_round_trip_and_errors() {
    let d = Settings::default();
    assert_eq!(Settings::from_toml("").unwrap(), d);
    assert_eq!(Settings::from_toml(&d.to_toml()).unwrap(), d);
    let s = Settings::from_toml("[uvls]\nenabled = false\n[distance]\nenabled = true\n").unwrap();
    assert!(!s.uvls.enabled && s.distance.enabled && s.ufls.enabled);
    assert!(Settings::from_toml("[uvls]\nthreshold = 0.9\n").is_err());
    assert!(Settings::from_toml("interval_s = 0.0\n").is_err());
    assert!(Settings::from_toml(
        "[ufls]\nsteps = [{ hz = 59.0, fraction = 1.5, delay_s = 0.1 }]\n"
    )
    .is_err());
}

//! MATPOWER reader on the shipped cases, format detection, and RAW/MATPOWER agreement.

use std::path::{Path, PathBuf};

use grid_model::io::matpower::{parse_matpower, read_matpower};
use grid_model::io::read_case;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::{BranchKind, BusType, GridError};

fn cases() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases")
}

#[test]
fn reads_every_shipped_case() {
    // (file, buses, generators, branches)
    let expect = [
        ("case9", 9, 3, 9),
        ("case14", 14, 5, 20),
        ("case39", 39, 10, 46),
        ("case118", 118, 54, 186),
        ("case300", 300, 69, 411),
        ("case2383wp", 2383, 327, 2896),
        ("case_ACTIVSg2000", 2000, 544, 3206),
    ];
    for (name, nb, ng, nbr) in expect {
        let case = read_matpower(cases().join("matpower").join(format!("{name}.m")))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            (case.buses.len(), case.generators.len(), case.branches.len()),
            (nb, ng, nbr),
            "{name}"
        );
        assert_eq!(case.base_mva, 100.0);
        assert_eq!(
            case.buses
                .iter()
                .filter(|b| b.kind == BusType::Slack)
                .count(),
            1,
            "{name}"
        );
    }
}

#[test]
fn case39_conventions() {
    let case = read_matpower(cases().join("matpower/case39.m")).unwrap();
    let b39 = case.bus_idx(39).unwrap();
    let load39 = case.loads.iter().find(|l| l.bus == b39).unwrap();
    assert!((load39.p - 11.04).abs() < 1e-12 && (load39.q - 2.5).abs() < 1e-12);
    assert_eq!(load39.id, "1");
    // Bus 2 has no load: no Load record.
    assert!(case.loads.iter().all(|l| l.bus != case.bus_idx(2).unwrap()));
    let tr = case
        .branches
        .iter()
        .find(|b| case.buses[b.from].number == 29 && case.buses[b.to].number == 38)
        .unwrap();
    assert_eq!(tr.kind, BranchKind::Transformer);
    assert_eq!(tr.tap, 1.025);
    let line = &case.branches[0];
    assert_eq!((line.kind, line.tap), (BranchKind::Line, 1.0));
    assert!(case.warnings.is_empty(), "{:?}", case.warnings);
    assert_eq!(
        case.areas.iter().map(|a| a.number).collect::<Vec<_>>(),
        vec![1, 2, 3]
    );
}

#[test]
fn bus_names_are_read_when_present() {
    let case = read_matpower(cases().join("matpower/case14.m")).unwrap();
    assert_eq!(case.buses[0].name, "Bus 1     HV");
}

#[test]
fn missing_table_and_bad_type_are_errors() {
    let e = parse_matpower(
        "mpc.baseMVA = 100;\nmpc.bus = [1 3 0 0 0 0 1 1 0 1 1 1 1];",
        Path::new("x.m"),
    )
    .unwrap_err();
    assert_eq!(e.field, "mpc.gen");
    let e = parse_matpower(
        "mpc.baseMVA = 100;\nmpc.bus = [1 7 0 0 0 0 1 1 0 1 1 1 1];",
        Path::new("x.m"),
    )
    .unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (2, "bus.BUS_TYPE"));
    let e = parse_matpower(
        "mpc.baseMVA = 100;\nmpc.bus = [1 3 0 0 0 0 1 1 0 1 1 1 1;\n 1 1 0 0 0 0 1 1 0 1 1 1 1];",
        Path::new("x.m"),
    )
    .unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (3, "bus.BUS_I"));
}

#[test]
fn read_case_detects_formats() {
    let m = read_case(cases().join("matpower/case9.m")).unwrap();
    assert_eq!(m.buses.len(), 9);
    let e = read_case(cases().join("matpower/nonexistent.m")).expect_err("a missing file");
    let GridError::Io { path, error } = &e else {
        panic!("expected an I/O error, got {e:?}");
    };
    assert!(path.ends_with("nonexistent.m"));
    // The reason is in the message once: not also a source that a chain would repeat.
    assert_eq!(e.to_string(), format!("{}: {error}", path.display()));
    assert!(std::error::Error::source(&e).is_none());
}

#[test]
fn ieee39_raw_and_case39_m_give_the_same_power_flow() {
    let m = read_case(cases().join("matpower/case39.m")).unwrap();
    let raw = read_case(cases().join("ieee39/ieee39.raw")).unwrap_or_else(|e| panic!("{e}"));
    let opts = PfOptions::default();
    let (sm, sr) = (solve_ac(&m, &opts).unwrap(), solve_ac(&raw, &opts).unwrap());
    for (b, bus) in m.buses.iter().enumerate() {
        let r = raw.bus_idx(bus.number).unwrap();
        assert!((sm.vm[b] - sr.vm[r]).abs() < 1e-6, "bus {}", bus.number);
        assert!(
            (sm.va[b] - sr.va[r]).to_degrees().abs() < 1e-5,
            "bus {}",
            bus.number
        );
    }
}

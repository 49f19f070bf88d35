//! PSS/E RAW and DYR parsers: real cases, conversions, the malformed-file corpus and mutation tests.

use std::path::{Path, PathBuf};

use grid_model::io::dyr::{parse_dyr, read_dyr};
use grid_model::io::matpower::{parse_matpower, read_matpower};
use grid_model::io::psse_raw::{parse_raw, read_raw};
use grid_model::{BranchKind, BusType, Case};
use proptest::prelude::*;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}
fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}
fn ieee39() -> Case {
    read_raw(&root().join("cases/ieee39/ieee39.raw")).expect("ieee39.raw parses")
}
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn ieee39_raw_known_values() {
    let c = ieee39();
    assert_eq!(
        (c.buses.len(), c.loads.len(), c.generators.len()),
        (39, 21, 10)
    );
    assert_eq!(c.branches.len(), 46);
    assert_eq!(
        c.branches
            .iter()
            .filter(|b| b.kind == BranchKind::Transformer)
            .count(),
        12
    );
    assert_eq!(c.base_mva, 100.0);
    let b31 = c.bus_idx(31).unwrap();
    assert_eq!(c.buses[b31].kind, BusType::Slack);
    let l4 = c.loads.iter().find(|l| c.buses[l.bus].number == 4).unwrap();
    assert!(close(l4.p, 5.0) && close(l4.q, 1.84));
    let g30 = &c.generators[c.generator_idx(30, "1").unwrap()];
    assert!(close(g30.pg, 2.5) && close(g30.vs, 1.0499) && close(g30.mbase, 1040.0));
    assert!(close(g30.x_source, 0.217) && g30.in_service);
    let t = c
        .branches
        .iter()
        .find(|b| c.buses[b.from].number == 12 && c.buses[b.to].number == 11)
        .unwrap();
    assert!(close(t.tap, 1.006) && close(t.r, 0.0016) && close(t.x, 0.0435));
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
}

/// ieee39.raw is case39.m written as RAW: same buses, loads, branches, taps, set-points.
#[test]
fn ieee39_raw_matches_case39_m() {
    let raw = ieee39();
    let m = read_matpower(root().join("cases/matpower/case39.m")).expect("case39.m parses");
    assert_eq!(raw.buses.len(), m.buses.len());
    for b in &m.buses {
        let r = &raw.buses[raw.bus_idx(b.number).unwrap()];
        assert_eq!((r.kind, r.area), (b.kind, b.area), "bus {}", b.number);
        assert!(close(r.base_kv, b.base_kv), "bus {} kV", b.number);
    }
    let (pr, qr) = raw.total_load();
    let (pm, qm) = m.total_load();
    assert!(
        close(pr, pm) && close(qr, qm),
        "load {pr} {qr} vs {pm} {qm}"
    );
    for g in &m.generators {
        let n = m.buses[g.bus].number;
        let r = &raw.generators[raw.generator_idx(n, "1").unwrap()];
        assert!(close(r.pg, g.pg) && close(r.vs, g.vs), "gen {n}");
        assert!(
            close(r.qmax, g.qmax) && close(r.qmin, g.qmin),
            "gen {n} Q limits"
        );
    }
    assert_eq!(raw.branches.len(), m.branches.len());
    for b in &m.branches {
        let (f, t) = (m.buses[b.from].number, m.buses[b.to].number);
        let r = raw
            .branches
            .iter()
            .find(|r| raw.buses[r.from].number == f && raw.buses[r.to].number == t)
            .unwrap_or_else(|| panic!("branch {f}-{t} missing in RAW"));
        let tap = |x: f64| if x == 0.0 { 1.0 } else { x };
        assert!(
            close(r.r, b.r) && close(r.x, b.x) && close(r.b, b.b),
            "branch {f}-{t}"
        );
        assert!(
            close(tap(r.tap), tap(b.tap)) && close(r.shift_deg, b.shift_deg),
            "tap {f}-{t}"
        );
        assert!(close(r.rate_a, b.rate_a), "rating {f}-{t}");
    }
}

#[test]
fn activsg2000_raw() {
    let c = read_raw(&root().join("cases/activsg2000/ACTIVSg2000.RAW")).unwrap();
    assert_eq!(c.buses.len(), 2000);
    assert_eq!((c.loads.len(), c.generators.len()), (1350, 544));
    // 2345 lines and 861 two-winding transformers (no three-winding ones in this file).
    assert_eq!(c.branches.len(), 2345 + 861);
    assert_eq!(c.shunts.iter().filter(|s| s.id == "SW").count(), 153);
    assert_eq!(c.areas.len(), 8);
    assert_eq!(c.areas[1].name, "North");
    assert!(
        c.warnings
            .iter()
            .any(|w| w.contains("zone data not modelled: 28 records")),
        "{:?}",
        c.warnings
    );
    let (p, _) = c.total_load();
    assert!(p > 600.0 && p < 700.0, "total load {p} pu");
}

#[test]
fn ieee39_paper_raw() {
    let c = read_raw(&root().join("cases/ieee39/ieee39_paper.raw")).unwrap();
    assert_eq!(
        (c.buses.len(), c.generators.len(), c.branches.len()),
        (39, 10, 46)
    );
    assert!(c
        .generators
        .iter()
        .all(|g| g.mbase == 100.0 && close(g.x_source, 0.05)));
}

/// NPCC 140-bus v32 RAW from ANDES (see tests/data/README.md).
#[test]
fn npcc_v32_raw() {
    let c = read_raw(&root().join("cases/npcc/npcc.raw")).unwrap();
    assert_eq!(c.buses.len(), 140);
    assert_eq!(c.generators.len(), 48);
    assert_eq!(c.areas.len(), 6);
    // v32 buses carry no NVHI/NVLO: defaults.
    assert_eq!((c.buses[0].vmax, c.buses[0].vmin), (1.1, 0.9));
}

/// A transformer with off-nominal ratios on both sides, a phase shift and CZ = 2, CW = 2:
/// the MATPOWER branch must give PSS/E's admittances Yff = y/t1², Yft = −y/(t1 t2 e^{-jφ}), Ytt = y/t2².
#[test]
fn transformer_conversion_matches_psse_model() {
    let text = std::fs::read_to_string(data("bad/ok_base.raw")).unwrap();
    // Winding base 200 MVA, WINDV in kV (CW = 2): t1 = 355.35/345, t2 = 131.1/138.
    let text = text
        .replace(
            "2,3,0,'1 ',1,1,1,0.0,0.0,2,'T',1,1,1.0",
            "2,3,0,'1 ',2,2,1,0.0,-0.01,2,'T',1,1,1.0",
        )
        .replace("0.0,0.05,100.0", "0.004,0.1,200.0")
        .replace("1.0,345.0,0.0,100.0", "355.35,345.0,30.0,100.0")
        .replace("1.0,138.0\n", "131.1,138.0\n");
    let c = parse_raw(&text, Path::new("x.raw")).unwrap();
    let t = c
        .branches
        .iter()
        .find(|b| b.kind == BranchKind::Transformer)
        .unwrap();
    let (t1, t2) = (355.35 / 345.0, 131.1 / 138.0);
    // PSS/E: z on system base = (0.004 + j0.1)·100/200.
    let (zr, zx) = (0.002, 0.05);
    let y = |r: f64, x: f64| (r / (r * r + x * x), -x / (r * r + x * x));
    let (g, b) = y(zr, zx);
    // MATPOWER Ytt = y' and Yff = y'/τ².
    let (gm, bm) = y(t.r, t.x);
    assert!(close(gm, g / (t2 * t2)) && close(bm, b / (t2 * t2)), "Ytt");
    assert!(close(gm / (t.tap * t.tap), g / (t1 * t1)), "Yff");
    assert!(close(t.shift_deg, 30.0));
    // MAG2 = −0.01 at the bus-I terminal: Ybus divides b_from by tap².
    assert!(close(t.b_from / (t.tap * t.tap), -0.01));
}

#[test]
fn three_winding_transformer_star_bus() {
    let text = std::fs::read_to_string(data("bad/ok_base.raw")).unwrap();
    let three = "1,2,3,'1 ',1,1,1,0.0,0.0,2,'T3',1,1,1.0\n\
                 0.0,0.10,100.0,0.0,0.20,100.0,0.0,0.16,100.0,1.01,-2.0\n\
                 1.05,0.0,0.0,300.0,0.0,0.0,0,0,1.1,0.9,1.1,0.9,33,0,0.0,0.0,0.0\n\
                 1.0,0.0,0.0,200.0,0.0,0.0,0,0,1.1,0.9,1.1,0.9,33,0,0.0,0.0,0.0\n\
                 0.98,0.0,0.0,100.0,0.0,0.0,0,0,1.1,0.9,1.1,0.9,33,0,0.0,0.0,0.0\n\
                 0 / END OF TRANSFORMER DATA";
    let text = text.replace("0 / END OF TRANSFORMER DATA, BEGIN AREA DATA", three);
    let c = parse_raw(&text, Path::new("x.raw")).unwrap();
    assert_eq!(c.buses.len(), 4);
    let star = c
        .bus_idx(4)
        .expect("star bus numbered above the largest bus");
    assert!(close(c.buses[star].vm, 1.01));
    let legs: Vec<_> = c.branches.iter().filter(|b| b.to == star).collect();
    assert_eq!(legs.len(), 3);
    // Z1 = (0.10 + 0.16 − 0.20)/2, Z2 = (0.10 + 0.20 − 0.16)/2, Z3 = (0.20 + 0.16 − 0.10)/2.
    for (leg, (x, tap, rate)) in
        legs.iter()
            .zip([(0.03, 1.05, 300.0), (0.07, 1.0, 200.0), (0.13, 0.98, 100.0)])
    {
        assert!(
            close(leg.x, x) && close(leg.tap, tap) && close(leg.rate_a, rate),
            "{leg:?}"
        );
    }
    assert!(
        c.warnings.iter().any(|w| w.contains("star bus 4")),
        "{:?}",
        c.warnings
    );
}

/// Load sign conventions, generator at a PQ bus, switched shunt and v35 layout details.
#[test]
fn v35_layout_and_conventions() {
    let text = "@!IC,SBASE,REV,XFRRAT,NXFRAT,BASFRQ\n\
        0, 100.0, 35, 0, 1, 50.0\n\
        t1\nt2\n\
        GENERAL, THRSHZ=0.0001, PQBRAK=0.7\n\
        0 / END OF SYSTEM-WIDE DATA, BEGIN BUS DATA\n\
        @!   I,'NAME        ', BASKV, IDE,AREA,ZONE,OWNER, VM,  VA, NVHI, NVLO, EVHI, EVLO\n\
        1,'A, B',345.0,3,1,1,1,1.0,0.0,1.1,0.9,1.1,0.9\n\
        2,'C',345.0,1,1,1,1,1.0,0.0,1.1,0.9,1.1,0.9\n\
        0 / END OF BUS DATA\n\
        2,'1',1,1,1,10.0,5.0,2.0,1.0,3.0,-4.0,1,1,0,0,0,0,0,1\n\
        0 / END OF LOAD DATA\n\
        0 / END OF FIXED SHUNT DATA\n\
        1,'1',20.0,0.0,50.0,-50.0,1.02,0,0,250.0,0.0,0.3,0.0,0.0,1.0,1,100.0,80.0,0.0,0,1,1.0\n\
        2,'1',5.0,0.0,50.0,-50.0,1.0,0,0,100.0,0.0,0.3,0.0,0.0,1.0,1,100.0,80.0,0.0,0,1,1.0\n\
        0 / END OF GENERATOR DATA\n\
        1,2,'1',0.01,0.1,0.0,'LINE 1',111.0,222.0,333.0,0,0,0,0,0,0,0,0,0,0.0,0.0,0.0,0.0,1\n\
        0 / END OF BRANCH DATA\n\
        0 / END OF SYSTEM SWITCHING DEVICE DATA\n\
        0 / END OF TRANSFORMER DATA\n\
        0 / END OF AREA DATA\n0\n0\n0\n0\n0\n0\n0\n0\n0 / END OF FACTS\n\
        2,'1',1,0,1,1.05,0.95,0,0,100.0,'',25.0,1,1,25.0\n\
        0 / END OF SWITCHED SHUNT DATA\n0\n0\n\
        0 / END OF SUBSTATION DATA\nQ\n";
    let c = parse_raw(text, Path::new("v35.raw")).unwrap();
    assert_eq!(c.freq_hz, 50.0);
    assert_eq!(c.buses[0].name, "A, B");
    let l = &c.loads[0];
    assert!(close(l.ip, 0.02) && close(l.iq, 0.01) && close(l.yp, 0.03));
    assert!(
        close(l.yq, 0.04),
        "YQ = −4 Mvar (inductive) is +0.04 pu consumption"
    );
    assert!(close(c.generators[0].mbase, 250.0) && c.generators[0].in_service);
    assert!(!c.generators[1].in_service, "generator at an IDE 1 bus");
    assert!(close(c.branches[0].rate_a, 111.0) && close(c.branches[0].rate_c, 333.0));
    assert_eq!(c.shunts.len(), 1, "{:?}", c.warnings);
    assert!(close(c.shunts[0].b, 0.25) && c.shunts[0].id == "SW");
    assert!(c.warnings.iter().any(|w| w.contains("system-wide")));
}

#[test]
fn dyr_ieee39_ref() {
    let c = ieee39();
    let d = read_dyr(&root().join("cases/ieee39/ieee39_ref.dyr"), &c).unwrap();
    assert_eq!(d.records.len(), 30);
    assert!(d
        .records
        .iter()
        .all(|r| r.supported && r.generator.is_some()));
    assert!(d.warnings.is_empty());
    let g30 = d.of_model("GENROU").next().unwrap();
    assert_eq!((g30.bus, g30.line), (30, 1));
    assert_eq!(g30.con(4, "H").unwrap(), 4.2);
    assert_eq!(c.generators[g30.generator.unwrap()].mbase, 1040.0);
    let e = g30.con(14, "X").unwrap_err().to_string();
    assert!(e.contains("ieee39_ref.dyr:1: GENROU.X:"), "{e}");
}

#[test]
fn dyr_ieee39_paper() {
    let c = read_raw(&root().join("cases/ieee39/ieee39_paper.raw")).unwrap();
    let d = read_dyr(&root().join("cases/ieee39/ieee39_paper.dyr"), &c).unwrap();
    assert_eq!(d.of_model("IEEEG2").count(), 10);
    assert_eq!(d.of_model("GENROU").count(), 10);
    assert!(d.unsupported.is_empty());
}

#[test]
fn dyr_activsg2000_unsupported_summary() {
    let c = read_raw(&root().join("cases/activsg2000/ACTIVSg2000.RAW")).unwrap();
    let d = read_dyr(
        &root().join("cases/activsg2000/ACTIVSg2000_dynamics.dyr"),
        &c,
    )
    .unwrap();
    let count = |m: &str| d.records.iter().filter(|r| r.model == m).count();
    assert_eq!(
        (
            count("GENROU"),
            count("GENSAL"),
            count("IEEET1"),
            count("IEEEG1")
        ),
        (410, 25, 23, 43)
    );
    // GGOV1 (2 ICONs, 33 CONs) is read with its layout from the registry.
    assert_eq!(count("GGOV1"), 367);
    assert!(d
        .of_model("GGOV1")
        .all(|r| r.n_icons == 2 && r.cons().len() == 33));
    // Every model without a registry entry is summarised once, with its record count.
    let mut unknown: Vec<&str> = d
        .records
        .iter()
        .map(|r| r.model.as_str())
        .filter(|m| grid_model::dynamics::registry::model(m).is_none())
        .collect();
    unknown.sort_unstable();
    unknown.dedup();
    assert_eq!(d.unsupported.len(), unknown.len());
    for u in &d.unsupported {
        assert_eq!(u.count, count(&u.model), "{}", u.model);
        let head = format!(
            "{} records of model {} not supported: listed in",
            u.count, u.model
        );
        assert!(d.warnings.iter().any(|w| w.starts_with(&head)), "{head}");
    }
    assert!(d
        .of_model("IEEEG1")
        .all(|r| r.icon(0, "JBUS").is_ok() && r.cons().len() == 20));
}

#[test]
fn dyr_npcc_multiline() {
    let c = read_raw(&root().join("cases/npcc/npcc.raw")).unwrap();
    let d = read_dyr(&root().join("cases/npcc/npcc_full.dyr"), &c).unwrap();
    let genrou: Vec<_> = d.of_model("GENROU").collect();
    assert!(genrou.len() > 20);
    let g23 = genrou.iter().find(|r| r.bus == 23 && r.id == "2").unwrap();
    assert_eq!(g23.con(4, "H").unwrap(), 6.2);
    assert_eq!(g23.con(13, "S(1.2)").unwrap(), 0.0);
}

#[test]
fn dyr_syntax_variants() {
    let c = parse_raw(
        &std::fs::read_to_string(data("bad/ok_base.raw")).unwrap(),
        Path::new("b.raw"),
    )
    .unwrap();
    let text = "@! header\n// comment line\n1 gencls '1' 5.0, 0.0 / trailing\n2 'XYZ' 1 1 2 'str' 3 /\n2 'XYZ' 1 /\n";
    let d = parse_dyr(text, Path::new("t.dyr"), &c).unwrap();
    assert_eq!(d.records[0].model, "GENCLS");
    assert_eq!(d.records[0].line, 3);
    assert_eq!(d.records[1].values, vec![1.0, 2.0, 3.0]);
    assert_eq!(
        d.warnings,
        vec!["2 records of model XYZ not supported: listed in t.dyr lines 4, 5"]
    );
}

/// Every malformed file gives `file:line: field:` as listed.
#[test]
fn bad_corpus_errors_name_file_line_field() {
    let ok = parse_raw(
        &std::fs::read_to_string(data("bad/ok_base.raw")).unwrap(),
        Path::new("ok_base.raw"),
    )
    .unwrap();
    let raw = [
        ("raw_branch_x_not_number.raw", 14, "branch.X"),
        ("raw_load_unknown_bus.raw", 8, "load.I"),
        ("raw_bus_bad_ide.raw", 5, "bus.IDE"),
        ("raw_header_bad_rev.raw", 1, "header.REV"),
        ("raw_bus_duplicate.raw", 5, "bus.I"),
        ("raw_truncated_in_branch.raw", 13, "file"),
        ("raw_unterminated_transformer.raw", 17, "file"),
        ("raw_missing_end.raw", 24, "file"),
        ("raw_gen_ireg_unknown.raw", 11, "generator.IREG"),
        ("raw_xfmr_zero_impedance.raw", 17, "transformer.X1-2"),
        ("raw_xfmr_bad_cw.raw", 16, "transformer.CW"),
    ];
    let dyr = [
        ("dyr_gencls_wrong_count.dyr", 1, "GENCLS.values"),
        ("dyr_unknown_generator.dyr", 1, "GENCLS.ID"),
        ("dyr_unterminated.dyr", 3, "record"),
        ("dyr_ieeet1_bad_number.dyr", 4, "IEEET1.CON"),
        ("dyr_bad_bus.dyr", 2, "IBUS"),
    ];
    let m = [
        ("m_bus_pd_not_number.m", 13, "bus.PD"),
        ("m_bus_bad_type.m", 12, "bus.BUS_TYPE"),
        ("m_branch_unknown_bus.m", 28, "branch.T_BUS"),
        ("m_gen_unknown_bus.m", 22, "gen.GEN_BUS"),
        ("m_truncated_in_branch.m", 26, "branch"),
    ];
    let check = |name: &str, line: usize, field: &str, e: Option<String>| {
        let e = e.unwrap_or_else(|| panic!("{name} parsed without error"));
        let want = format!("{}:{line}: {field}: ", data("bad").join(name).display());
        assert!(
            e.starts_with(&want),
            "{name}: got `{e}`, want prefix `{want}`"
        );
    };
    for (name, line, field) in raw {
        let p = data("bad").join(name);
        check(name, line, field, read_raw(&p).err().map(|e| e.to_string()));
    }
    for (name, line, field) in dyr {
        let p = data("bad").join(name);
        check(
            name,
            line,
            field,
            read_dyr(&p, &ok).err().map(|e| e.to_string()),
        );
    }
    for (name, line, field) in m {
        let p = data("bad").join(name);
        let text = std::fs::read_to_string(&p).unwrap();
        check(
            name,
            line,
            field,
            parse_matpower(&text, &p).err().map(|e| e.to_string()),
        );
    }
    assert!(read_dyr(&data("bad/ok_base.dyr"), &ok).is_ok());
    assert!(parse_matpower(
        &std::fs::read_to_string(data("bad/ok_case9.m")).unwrap(),
        Path::new("ok_case9.m")
    )
    .is_ok());
}

/// A mutation of a valid file's lines.
#[derive(Debug, Clone)]
enum Mutation {
    Truncate(usize),
    DeleteLine(usize),
    DuplicateLine(usize),
    Garble(usize, usize, &'static str),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let junk = prop::sample::select(vec![
        "abc",
        "'",
        "/",
        "0",
        "Q",
        "-1",
        "1e999",
        ",,",
        "NaN",
        "9999999999",
    ]);
    prop_oneof![
        any::<usize>().prop_map(Mutation::Truncate),
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), any::<usize>(), junk).prop_map(|(l, t, j)| Mutation::Garble(l, t, j)),
    ]
}

fn mutate(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let n = lines.len();
    match *m {
        Mutation::Truncate(b) => {
            let mut b = b % (text.len() + 1);
            while !text.is_char_boundary(b) {
                b -= 1;
            }
            return text[..b].to_string();
        }
        Mutation::DeleteLine(l) => {
            lines.remove(l % n);
        }
        Mutation::DuplicateLine(l) => {
            let l = l % n;
            lines.insert(l, lines[l].clone());
        }
        Mutation::Garble(l, t, junk) => {
            let l = l % n;
            let mut toks: Vec<String> = lines[l].split(',').map(String::from).collect();
            let k = t % toks.len();
            toks[k] = junk.to_string();
            lines[l] = toks.join(",");
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn mutated_raw_never_panics(m in mutation()) {
        let text = std::fs::read_to_string(root().join("cases/ieee39/ieee39.raw")).unwrap();
        let bad = mutate(&text, &m);
        if let Err(e) = parse_raw(&bad, Path::new("m.raw")) {
            prop_assert!(e.line >= 1, "{e}");
            prop_assert!(!e.field.is_empty());
        }
    }

    #[test]
    fn mutated_dyr_never_panics(m in mutation()) {
        let case = ieee39();
        let text = std::fs::read_to_string(root().join("cases/ieee39/ieee39_ref.dyr")).unwrap();
        let bad = mutate(&text, &m);
        if let Err(e) = parse_dyr(&bad, Path::new("m.dyr"), &case) {
            prop_assert!(e.line >= 1, "{e}");
        }
    }
}

/// `Q` (end of data) inside the bus section: the file is read as ending there, with a
/// warning naming file and line, and the power flow of what is left is an error (no
/// generator), not a "converged" one-bus case at Vm = 0.
#[test]
fn q_inside_the_bus_section_warns_and_the_power_flow_refuses() {
    use grid_model::powerflow::{solve_ac, PfOptions};
    use grid_model::GridError;
    let text = std::fs::read_to_string(data("bad/ok_base.raw")).unwrap();
    let cut = text.replacen("2,'TWO'", "Q\n2,'TWO'", 1);
    let c = parse_raw(&cut, Path::new("cut.raw")).unwrap();
    assert_eq!(c.buses.len(), 1);
    let w = c
        .warnings
        .iter()
        .find(|w| w.starts_with("cut.raw:5: Q (end of data) inside the bus section"))
        .unwrap_or_else(|| panic!("{:?}", c.warnings));
    assert!(w.contains("generator, branch sections are not read"), "{w}");
    let e = solve_ac(&c, &PfOptions::default()).unwrap_err();
    assert!(matches!(e, GridError::NoGeneration { .. }), "{e}");
    // Inside the generator section: the branch section is missing.
    let cut = text.replacen("2,'1 ',50.0", "Q\n2,'1 ',50.0", 1);
    let c = parse_raw(&cut, Path::new("cut.raw")).unwrap();
    assert!(
        c.warnings
            .iter()
            .any(|w| w.contains("inside the generator section; the branch section is not read")),
        "{:?}",
        c.warnings
    );
    // After the branch section (an early but complete network): no warning.
    let cut = text.replacen("2,3,0,'1 '", "Q\n2,3,0,'1 '", 1);
    let c = parse_raw(&cut, Path::new("cut.raw")).unwrap();
    assert!(
        c.warnings.iter().all(|w| !w.contains("end of data")),
        "{:?}",
        c.warnings
    );
    // The complete file: no warning.
    let c = parse_raw(&text, Path::new("ok.raw")).unwrap();
    assert!(c.warnings.iter().all(|w| !w.contains("end of data")));
}

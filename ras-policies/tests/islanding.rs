//! Islanding levels: structure on several cases, the cut sets really separate the parts,
//! JSON round trip and rejection of invalid user cut sets.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use grid_model::io::read_case;
use grid_model::network::Topology;
use grid_model::Case;
use ras_policies::{BranchRef, IslandingError, IslandingLevels, IslandingOptions};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn case(rel: &str) -> Case {
    read_case(repo().join(rel)).unwrap()
}

fn machines(case: &Case, part: &[usize]) -> usize {
    case.generators
        .iter()
        .filter(|g| g.in_service && part.contains(&g.bus))
        .count()
}

/// Islands (with a machine) after opening the cumulative cut of `level`.
fn islands_after(case: &Case, levels: &IslandingLevels, level: usize) -> BTreeSet<Vec<usize>> {
    let (mut branch_on, bus_on) = Topology::case_status(case);
    for k in levels.cumulative_cut(level) {
        branch_on[k] = false;
    }
    let isl = Topology::new(case).islands(&branch_on, &bus_on);
    (0..isl.count as u32)
        .map(|i| isl.buses_of(i).collect::<Vec<_>>())
        .filter(|p| machines(case, p) > 0)
        .collect()
}

/// Every level's parts are exactly the islands its cumulative cut leaves, each has a
/// machine, and each part refines a part of the level before.
fn check_structure(case: &Case, levels: &IslandingLevels) {
    let mut previous: Vec<Vec<usize>> = islands_after(case, levels, 0).into_iter().collect();
    for (i, lv) in levels.levels.iter().enumerate() {
        let stated: BTreeSet<Vec<usize>> = lv.parts.iter().cloned().collect();
        assert_eq!(
            stated,
            islands_after(case, levels, i + 1),
            "level {}",
            i + 1
        );
        assert!(
            lv.parts.len() > previous.len(),
            "level {} splits nothing",
            i + 1
        );
        for part in &lv.parts {
            assert!(
                machines(case, part) >= 1,
                "level {} part without machine",
                i + 1
            );
            assert!(
                previous.iter().any(|p| part.iter().all(|b| p.contains(b))),
                "level {} part crosses a parent",
                i + 1
            );
        }
        for &k in &lv.cut_branches {
            assert!(case.branches[k].in_service);
        }
        previous = lv.parts.clone();
    }
}

fn total_load_mw(case: &Case, part: &[usize]) -> f64 {
    case.loads
        .iter()
        .filter(|l| l.in_service && part.contains(&l.bus))
        .map(|l| l.p_at(1.0) * case.base_mva)
        .sum()
}

#[test]
fn ieee39_two_halves_then_four_balanced() {
    let case = case("cases/matpower/case39.m");
    let opts = IslandingOptions::default();
    let levels = IslandingLevels::compute(&case, &opts).unwrap();
    assert_eq!(levels.levels.len(), 2);
    assert_eq!(levels.levels[0].parts.len(), 2);
    assert_eq!(levels.levels[1].parts.len(), 4);
    check_structure(&case, &levels);
    let lv1 = &levels.levels[0];
    for (part, imb) in lv1.parts.iter().zip(&lv1.imbalance_mw) {
        let size = total_load_mw(&case, part) + imb.max(0.0);
        let bound = opts.max_imbalance_fraction * size;
        assert!(imb.abs() <= bound + 1e-6, "{imb} > {bound}");
        assert!(part.len() as f64 >= opts.min_share * 39.0);
    }
    let lv2 = &levels.levels[1];
    for (part, imb) in lv2.parts.iter().zip(&lv2.imbalance_mw) {
        let (_, parent_imb) = lv1
            .parts
            .iter()
            .zip(&lv1.imbalance_mw)
            .find(|(p, _)| p.contains(&part[0]))
            .unwrap();
        let size = total_load_mw(&case, part) + imb.max(0.0);
        let bound = opts.max_imbalance_fraction * size + parent_imb.abs() / 2.0;
        assert!(imb.abs() <= bound + 1e-6, "{imb} > {bound}");
    }
    // As in the paper, a third level is not viable (I*) even when asked for.
    let more = IslandingOptions {
        max_levels: 4,
        ..Default::default()
    };
    assert_eq!(IslandingLevels::compute(&case, &more).unwrap(), levels);
    // The summary names every island with external numbers.
    let s = levels.summary(&case);
    assert!(s.contains("level 2: 4 islands"), "{s}");
}

#[test]
fn levels_are_consistent_on_other_cases() {
    for rel in [
        "cases/matpower/case9.m",
        "cases/matpower/case14.m",
        "cases/ieee39/ieee39.raw",
        "cases/matpower/case118.m",
    ] {
        let case = case(rel);
        let levels = IslandingLevels::compute(
            &case,
            &IslandingOptions {
                max_levels: 3,
                ..Default::default()
            },
        )
        .unwrap();
        check_structure(&case, &levels);
    }
}

#[test]
fn too_small_case_has_no_level() {
    let case =
        read_case(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tiny3.raw")).unwrap();
    let levels = IslandingLevels::compute(&case, &IslandingOptions::default()).unwrap();
    assert!(levels.levels.is_empty());
    // With the size limits lifted the two machines can be separated.
    let loose = IslandingOptions {
        min_split_buses: 2,
        max_imbalance_fraction: 10.0,
        min_share: 0.0,
        ..Default::default()
    };
    let levels = IslandingLevels::compute(&case, &loose).unwrap();
    assert_eq!(levels.levels.len(), 1);
    check_structure(&case, &levels);
}

#[test]
fn json_round_trip() {
    let case = case("cases/matpower/case39.m");
    let levels = IslandingLevels::compute(&case, &IslandingOptions::default()).unwrap();
    let json = levels.to_json(&case).unwrap();
    assert!(json.contains("\"cut_branches\""));
    let back = IslandingLevels::from_json(&json, &case).unwrap();
    assert_eq!(back, levels);
}

fn user_file(case: &Case) -> ras_policies::IslandingFile {
    let levels = IslandingLevels::compute(case, &IslandingOptions::default()).unwrap();
    levels.to_file(case).unwrap()
}

#[test]
fn invalid_user_cut_sets_are_rejected() {
    let case = case("cases/matpower/case39.m");
    let good = user_file(&case);
    let load = |f: &ras_policies::IslandingFile| IslandingLevels::from_file(f, &case);
    assert!(load(&good).is_ok());

    let mut f = good.clone();
    f.levels[0].cut_branches.push(BranchRef {
        from: 1,
        to: 30,
        ckt: None,
    });
    let e = load(&f).unwrap_err();
    assert!(
        matches!(
            e,
            IslandingError::UnknownBranch {
                level: 1,
                from: 1,
                to: 30,
                ..
            }
        ),
        "{e}"
    );

    let mut f = good.clone();
    f.levels[0].cut_branches[0].ckt = Some("7".into());
    assert!(matches!(
        load(&f),
        Err(IslandingError::UnknownBranch { .. })
    ));

    // A cut with one branch missing leaves the two halves joined.
    let mut f = good.clone();
    f.levels[0].cut_branches.pop();
    let e = load(&f).unwrap_err();
    assert!(
        matches!(e, IslandingError::PartsMismatch { level: 1, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("still connected"), "{e}");

    let mut f = good.clone();
    f.levels[1].parts[0].push(9999);
    assert!(matches!(
        load(&f),
        Err(IslandingError::UnknownBus {
            level: 2,
            bus: 9999
        })
    ));

    let mut f = good.clone();
    let twice = f.levels[0].parts[0][0];
    f.levels[0].parts[0].push(twice);
    let e = load(&f).unwrap_err();
    assert!(e.to_string().contains("listed twice"), "{e}");

    let mut f = good.clone();
    f.levels[0].parts[1].remove(0);
    let e = load(&f).unwrap_err();
    assert!(matches!(e, IslandingError::PartsMismatch { .. }), "{e}");

    let mut f = good.clone();
    f.levels[0].parts = vec![f.levels[0].parts.concat()];
    let e = load(&f).unwrap_err();
    assert!(e.to_string().contains("separated"), "{e}");

    // A part of load buses only.
    let mut f = good.clone();
    f.levels[0].parts.push(vec![]);
    assert!(matches!(
        load(&f),
        Err(IslandingError::PartsMismatch { .. })
    ));
    let mut f = good;
    let gen_buses: Vec<u32> = case
        .generators
        .iter()
        .map(|g| case.buses[g.bus].number)
        .collect();
    let part = f.levels[0].parts[0].clone();
    f.levels[0].parts[0] = part
        .iter()
        .copied()
        .filter(|b| !gen_buses.contains(b))
        .collect();
    assert!(matches!(
        load(&f),
        Err(IslandingError::PartWithoutMachine { level: 1, .. })
    ));

    assert!(matches!(
        IslandingLevels::from_json("{\"levels\": 3}", &case),
        Err(IslandingError::Json(_))
    ));
}

#[test]
fn ambiguous_parallel_branch_needs_ckt() {
    let mut case = case("cases/matpower/case39.m");
    let mut twin = case.branches[0].clone();
    twin.ckt = "2".into();
    case.branches.push(twin);
    let (f, t) = (case.branches[0].from, case.branches[0].to);
    let file = ras_policies::IslandingFile {
        case: String::new(),
        levels: vec![ras_policies::LevelFile {
            cut_branches: vec![BranchRef {
                from: case.buses[f].number,
                to: case.buses[t].number,
                ckt: None,
            }],
            parts: vec![],
            imbalance_mw: vec![],
            cut_flow_mw: 0.0,
        }],
    };
    assert!(matches!(
        IslandingLevels::from_file(&file, &case),
        Err(IslandingError::AmbiguousBranch { level: 1, .. })
    ));
}

#[test]
fn invalid_options_are_rejected() {
    let case = case("cases/matpower/case9.m");
    let bad = IslandingOptions {
        min_share: 0.8,
        ..Default::default()
    };
    assert!(matches!(
        IslandingLevels::compute(&case, &bad),
        Err(IslandingError::InvalidOptions(_))
    ));
}

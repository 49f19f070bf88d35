//! Sweep records are byte-identical (JSON text, `wall_s` aside) at any thread count and any
//! shard split once written, read back and merged (docs/sweeps.md). Issue 14 item 1: 3 of
//! these 24 records differed in the last digit of `value` between a single run and three
//! merged shards. The shard files held the same digits as the single run; `merge` read them
//! with serde_json's default float parser, which may land one ulp off, and wrote that
//! back. The workspace now enables serde_json's `float_roundtrip`.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::dynamics::sim::SimOptions;
use grid_model::io::dyr::read_dyr;
use grid_model::io::psse_raw::read_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use policy_switch::{
    contingency_list, merge_records, read_records, run_sweep, Contingency, ContingencySet,
    JsonlWriter, MdpConfig, Shard, SweepBase, SweepConfig, SweepRecord, SwitchConfig,
};
use ras_policies::{build_policies, IslandingLevels, IslandingOptions};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The list: 24 random N-2 pairs of the paper data drawn with seed 7 (islanding by
/// the I policy, load shedding by LS, relay cascades that delay the first dispatch to
/// 1.6–9.5 s in 2-25/12-11, 16-17/25-37, 21-22/26-29 and others).
fn base(raw: &str, relays: relays::Settings) -> (SweepBase, Vec<Contingency>, Vec<usize>) {
    let case = read_raw(&repo().join(raw)).unwrap();
    let dyn_data = read_dyr(&repo().join("cases/ieee39/ieee39_paper.dyr"), &case).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let built = build(&case, &dyn_data, &pf, &DynamicOptions::default()).unwrap();
    let limits = relays::n1_limits(&case, 0.10, &PfOptions::default()).unwrap();
    let levels = Arc::new(IslandingLevels::compute(&case, &IslandingOptions::default()).unwrap());
    let list = contingency_list(&case, ContingencySet::Random(24), 7).unwrap();
    let todo: Vec<usize> = (0..list.len()).collect();
    let base = SweepBase {
        case,
        dyn_data: Some(dyn_data),
        built,
        sim_opts: SimOptions::default(),
        relays,
        limits: Some(limits),
        policies: build_policies("I,LS", Some(&levels)).unwrap(),
        config: MdpConfig::default(),
    };
    (base, list, todo)
}

/// Runs `todo` split into `shards` shards on `jobs` threads. With `via_files`, the way
/// `gridswitch sweep --shard i/k` and `gridswitch merge` do: every shard writes its JSONL
/// file, the files are read back and merged; otherwise the records as `run_sweep` hands
/// them over. Returns `(index, JSON text without wall_s)` in list order.
fn run(
    base: &SweepBase,
    list: &[Contingency],
    todo: &[usize],
    jobs: usize,
    shards: usize,
    via_files: bool,
) -> Vec<(usize, String)> {
    let cfg = SweepConfig {
        switch: SwitchConfig {
            seed: 7,
            ..SwitchConfig::default()
        },
        t_trip: 1.0,
        jobs,
    };
    let dir = std::env::temp_dir().join(format!("gridswitch-determinism-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut read: Vec<SweepRecord> = Vec::new();
    for i in 0..shards {
        let shard = Shard {
            index: i,
            count: shards,
        };
        let path = dir.join(format!("j{jobs}-shard-{i}-of-{shards}.jsonl"));
        let _ = std::fs::remove_file(&path);
        let (writer, done) = JsonlWriter::open(&path, false).unwrap();
        assert!(done.is_empty());
        let mine: Vec<usize> = todo
            .iter()
            .copied()
            .filter(|&k| shard.contains(k))
            .collect();
        let direct = Mutex::new(Vec::new());
        run_sweep(base, list, &mine, &cfg, |r| {
            writer.write(&r)?;
            direct.lock().unwrap().push(r);
            Ok(())
        })
        .unwrap();
        drop(writer);
        if via_files {
            read.extend(read_records(&path).unwrap());
        } else {
            read.extend(direct.into_inner().unwrap());
        }
        let _ = std::fs::remove_file(&path);
    }
    let (merged, check) = merge_records(read).unwrap();
    assert!(check.conflicts.is_empty() && check.duplicates.is_empty());
    merged
        .iter()
        .filter(|r| todo.contains(&r.index))
        .map(|r| {
            let text = serde_json::to_string(&r.without_timing()).unwrap();
            (r.index, text)
        })
        .collect()
}

#[test]
fn records_are_byte_identical_across_jobs_and_shard_splits() {
    let (base, list, todo) = base("cases/ieee39/ieee39_paper.raw", relays::Settings::default());
    let reference = run(&base, &list, &todo, 1, 1, false);
    assert_eq!(reference.len(), todo.len());
    // The same contingency alone and after others on one worker thread.
    let one = run(&base, &list, &[18], 1, 1, false);
    let after = run(&base, &list, &[0, 3, 6, 9, 12, 15, 18], 1, 1, false);
    assert_eq!(one[0].1, reference[18].1, "alone vs in the full list");
    assert_eq!(after[6].1, reference[18].1, "after shard 0's predecessors");
    // Through the files and the merge, as in the issue (`sweep --shard`, `merge`).
    for (jobs, shards) in [(2, 1), (1, 1), (1, 3), (2, 7)] {
        let other = run(&base, &list, &todo, jobs, shards, true);
        assert_eq!(other.len(), reference.len());
        for (a, b) in reference.iter().zip(&other) {
            assert!(
                a.1 == b.1,
                "jobs {jobs}, {shards} shards: record {} differs\n{}\n{}",
                a.0,
                a.1,
                b.1
            );
        }
    }
}

/// The same list on the paper data with load and generation ×1.10 and generator protection
/// off (issue 14 item 6), where 4 of the 24 collapse (declared by the collapse criteria).
#[test]
fn collapsing_contingencies_are_byte_identical_across_shard_splits() {
    let settings = relays::Settings::read(&repo().join("tests/data/relays_no_generator.toml"));
    let (base, list, todo) = base("tests/data/ieee39_paper_x110.raw", settings.unwrap());
    let reference = run(&base, &list, &todo, 1, 1, false);
    let collapsed = reference
        .iter()
        .filter(|r| r.1.contains("\"outcome\":\"collapsed\""))
        .count();
    assert!(collapsed >= 1, "the list has collapses");
    let other = run(&base, &list, &todo, 2, 3, true);
    assert_eq!(other.len(), reference.len());
    for (a, b) in reference.iter().zip(&other) {
        assert!(a.1 == b.1, "record {} differs\n{}\n{}", a.0, a.1, b.1);
    }
}

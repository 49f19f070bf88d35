//! `gridswitch simulate` end to end.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The IEEE 39 RAW and DYR files the ANDES references were made from.
fn ieee39() -> (PathBuf, PathBuf) {
    let dir = repo().join("cases/ieee39");
    (dir.join("ieee39.raw"), dir.join("ieee39_ref.dyr"))
}

fn gridswitch(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gridswitch"))
        .args(args)
        .output()
        .expect("gridswitch runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gridswitch-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn writes_the_trajectory_columns_and_summary() {
    let (raw, dyr) = ieee39();
    let (csv, json) = (tmp("n2.csv"), tmp("n2.json"));
    let out = gridswitch(&[
        "simulate",
        raw.to_str().unwrap(),
        "--dyr",
        dyr.to_str().unwrap(),
        "--event",
        "trip:19-20:1",
        "--event",
        "trip:2-25:1",
        "--tf",
        "2",
        "--out",
        csv.to_str().unwrap(),
        "--summary",
        json.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    for col in [
        "t", "delta_30", "omega_39", "efd_31", "pm_38", "V_1", "V_39",
    ] {
        assert!(header.split(',').any(|c| c == col), "missing column {col}");
    }
    // One row per step plus the event instant twice (before and after).
    assert_eq!(text.lines().count(), 1 + 1 + 240 + 1);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(summary["outcome"], "completed");
    assert_eq!(summary["steps"], 240);
}

#[test]
fn a_collapse_is_a_typed_outcome_with_the_last_state_written() {
    let (raw, dyr) = ieee39();
    let (csv, json) = (tmp("collapse.csv"), tmp("collapse.json"));
    // All loads constant power, then five times as large at three buses: the network has no
    // solution after the event (×3 still has one, at 0.13–0.24 pu, which the damped
    // re-initialisation Newton finds).
    let out = gridswitch(&[
        "simulate",
        raw.to_str().unwrap(),
        "--dyr",
        dyr.to_str().unwrap(),
        "--conl",
        "0,0,0,0",
        "--event",
        "load:4:1:5",
        "--event",
        "load:7:1:5",
        "--event",
        "load:8:1:5",
        "--tf",
        "3",
        "--out",
        csv.to_str().unwrap(),
        "--summary",
        json.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(summary["outcome"], "collapsed");
    assert!(summary["cause"].as_str().unwrap().contains("Newton"));
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert!(
        rows > 100,
        "the trajectory up to the collapse is written ({rows} rows)"
    );
}

#[test]
fn bad_events_and_files_are_clear_errors() {
    let (raw, dyr) = ieee39();
    let (raw, dyr) = (raw.to_str().unwrap(), dyr.to_str().unwrap());
    for (event, message) in [("trip:19:1", "FROM-TO"), ("trip:1-99:1", "no branch 1-99")] {
        let out = gridswitch(&["simulate", raw, "--dyr", dyr, "--event", event]);
        assert!(!out.status.success(), "{event}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(message),
            "{event}"
        );
    }
    let out = gridswitch(&["simulate", raw, "--dyr", "/nonexistent.dyr"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent.dyr"));
}

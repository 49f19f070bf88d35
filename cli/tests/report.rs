//! `gridswitch report` end to end on a synthetic sweep file with known values: the gain
//! summary (`summary.json`) per load level, the Markdown tables and the plots.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{json, Value};

fn gridswitch() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gridswitch"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gridswitch-report-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// One experiment: value, final served load and path.
fn exp(value: f64, served: f64, path: &[&str]) -> Value {
    let rollouts = if path.len() > 1 { 12 } else { 0 };
    json!({
        "value": value,
        "served_mva": served,
        "band_ok": served > 0.0,
        "collapsed": served == 0.0,
        "buses_lost": 0,
        "generators_lost": 0,
        "full_loads_lost": 0,
        "lines_lost": 0,
        "path": path,
        "rollouts": rollouts,
    })
}

/// A record with experiments `I`, `LS` and `I+LS` as `(value, served)` and the switching
/// path; the Theorem-1 statistic is computed here.
#[allow(clippy::too_many_arguments)]
fn record(
    index: usize,
    load_scale: f64,
    op_sample: usize,
    outcome: &str,
    i: (f64, f64),
    ls: (f64, f64),
    ps: (f64, f64),
    path: &[&str],
    gap: Option<f64>,
) -> Value {
    json!({
        "index": index,
        "total": 6,
        "contingency": [format!("{}-{}-1", index + 1, index + 2), "3-4-1"],
        "load_scale": load_scale,
        "op_sample": op_sample,
        "outcome": outcome,
        "t_first_dispatch": gap.map(|_| 5.0),
        "experiments": {
            "I": exp(i.0, i.1, &["I", "none", "none"]),
            "LS": exp(ls.0, ls.1, &["LS", "none", "none"]),
            "I+LS": exp(ps.0, ps.1, path),
        },
        "theorem1_gap": gap,
        "rollouts": 24,
        "budget": "uniform",
        "error": null,
        "wall_s": 1.5 + index as f64,
    })
}

fn records() -> Vec<Value> {
    let mut v = vec![
        // λ = 1.00: a gain below the strict threshold, no gain, a stable record.
        record(
            0,
            1.0,
            0,
            "saved",
            (0.8, 5000.0),
            (0.9, 5500.0),
            (0.9000005, 5500.0),
            &["LS", "LS", "none"],
            Some(5e-7),
        ),
        record(
            1,
            1.0,
            0,
            "not_saved",
            (0.7, 4000.0),
            (0.6, 3000.0),
            (0.7, 4000.0),
            &["I", "none", "none"],
            Some(0.0),
        ),
        record(
            2,
            1.0,
            0,
            "stable",
            (1.0, 6000.0),
            (1.0, 6000.0),
            (1.0, 6000.0),
            &["none"],
            None,
        ),
        // λ = 1.05 (two operating-point samples): a loss, a strict gain along a mixed path,
        // a failed power flow.
        record(
            3,
            1.05,
            0,
            "saved",
            (0.5, 3000.0),
            (0.65, 3500.0),
            (0.6, 3400.0),
            &["LS", "none", "none"],
            Some(-0.05),
        ),
        record(
            4,
            1.05,
            1,
            "collapsed",
            (0.2, 0.0),
            (0.3, 1000.0),
            (0.4, 2000.0),
            &["I", "LS", "LS"],
            Some(0.1),
        ),
    ];
    v.push(json!({
        "index": 5,
        "total": 6,
        "contingency": ["6-7-1", "3-4-1"],
        "load_scale": 1.05,
        "op_sample": 0,
        "outcome": "power_flow_failed",
        "t_first_dispatch": null,
        "experiments": {},
        "theorem1_gap": null,
        "rollouts": 0,
        "budget": "uniform",
        "error": "power flow did not converge",
        "wall_s": 0.0,
    }));
    v
}

fn write_jsonl(path: &Path, lines: &[Value]) {
    let text: String = lines.iter().map(|v| format!("{v}\n")).collect();
    std::fs::write(path, text).unwrap();
}

fn report(results: &Path, out: &Path) -> std::process::Output {
    gridswitch()
        .arg("report")
        .arg(results)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn close(v: &Value, want: f64) -> bool {
    v.as_f64().is_some_and(|x| (x - want).abs() < 1e-9)
}

#[test]
fn summary_json_per_load_level_matches_the_known_records() {
    let results = tmp("synthetic.jsonl");
    write_jsonl(&results, &records());
    let out = tmp("rep");
    let r = report(&results, &out);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));

    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: Value = serde_json::from_str(&text).expect("summary.json is valid JSON");
    let levels = s["by_load_scale"].as_array().unwrap();
    assert_eq!(levels.len(), 2);

    let a = &levels[0];
    assert!(close(&a["load_scale"], 1.0));
    assert_eq!(a["op_samples"], 1);
    assert_eq!(a["contingencies"], 3);
    assert_eq!(a["decisions"], 2);
    assert_eq!(
        a["outcomes"],
        json!({"saved": 1, "not_saved": 1, "stable": 1})
    );
    // 5e-7 is below the strict threshold 1e-6.
    assert_eq!(a["strict_gain"], 0);
    assert!(close(&a["strict_gain_share"], 0.0));
    assert!(close(&a["gain_mean"], 2.5e-7));
    assert!(close(&a["gain_max"], 5e-7));
    assert!(a["strict_gain_mean"].is_null(), "NaN is written as null");
    assert_eq!(a["paths"], json!({"LS-LS-none": 1, "I-none-none": 1}));
    assert_eq!(a["path_lengths"], json!({"1": 1, "2": 1}));
    assert_eq!(a["mixed_paths"], 0);
    let (vi, vls) = (&a["vs_fixed"]["I"], &a["vs_fixed"]["LS"]);
    assert_eq!(
        (&vi["better"], &vi["worse"], &vi["equal"]),
        (&json!(1), &json!(0), &json!(1))
    );
    assert!(close(&vi["value_gain_mean"], 0.05000025));
    assert!(close(&vi["served_mva_gain_mean"], 250.0));
    assert_eq!(
        (&vls["better"], &vls["worse"], &vls["equal"]),
        (&json!(1), &json!(0), &json!(1))
    );
    assert!(close(&vls["served_mva_gain_mean"], 500.0));
    assert_eq!(
        a["vs_fixed"].as_object().unwrap().len(),
        2,
        "only single policies"
    );

    let b = &levels[1];
    assert!(close(&b["load_scale"], 1.05));
    assert_eq!(b["op_samples"], 2);
    assert_eq!(b["contingencies"], 3);
    assert_eq!(b["decisions"], 2, "a failed power flow is no decision");
    assert_eq!(b["outcomes"]["power_flow_failed"], 1);
    assert_eq!(b["strict_gain"], 1);
    assert!(close(&b["strict_gain_share"], 0.5));
    assert!(close(&b["gain_mean"], 0.025));
    assert!(close(&b["gain_max"], 0.1));
    assert!(close(&b["strict_gain_mean"], 0.1));
    assert_eq!(b["paths"], json!({"LS-none-none": 1, "I-LS-LS": 1}));
    assert_eq!(b["path_lengths"], json!({"1": 1, "3": 1}));
    assert_eq!(b["mixed_paths"], 1);
    let (vi, vls) = (&b["vs_fixed"]["I"], &b["vs_fixed"]["LS"]);
    assert_eq!(
        (&vi["better"], &vi["worse"], &vi["equal"]),
        (&json!(2), &json!(0), &json!(0))
    );
    assert!(close(&vi["value_gain_mean"], 0.15));
    assert!(close(&vi["served_mva_gain_mean"], 1200.0));
    assert_eq!(
        (&vls["better"], &vls["worse"], &vls["equal"]),
        (&json!(1), &json!(1), &json!(0))
    );
    assert!(close(&vls["value_gain_mean"], 0.025));
    assert!(close(&vls["served_mva_gain_mean"], 450.0));

    for png in [
        "strict_gain_share.png",
        "gain_hist.png",
        "vs_fixed.png",
        "runtime.png",
        "theorem1.png",
        "served.png",
        "win_rates.png",
    ] {
        let bytes = std::fs::read(out.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert!(bytes.starts_with(b"\x89PNG"), "{png} is a PNG");
    }
}

#[test]
fn report_md_has_per_level_gain_tables() {
    let results = tmp("synthetic-md.jsonl");
    write_jsonl(&results, &records());
    let out = tmp("rep-md");
    let r = report(&results, &out);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    // Within-contingency gain: λ | op samples | records | decisions | strict | share | …
    assert!(
        md.contains("| 1.00 | 1 | 3 | 2 | 0 | 0.0 % | 0.0000 | 0.0000 | — |"),
        "{md}"
    );
    assert!(
        md.contains("| 1.05 | 2 | 3 | 2 | 1 | 50.0 % | 0.0250 | 0.1000 | 0.1000 |"),
        "{md}"
    );
    // Against fixed policies.
    assert!(
        md.contains("| 1.05 | LS | 2 | 1 | 1 | 0 | 0.0250 | 450.0 |"),
        "{md}"
    );
    assert!(
        md.contains("| 1.05 | I | 2 | 2 | 0 | 0 | 0.1500 | 1200.0 |"),
        "{md}"
    );
    // Paths and path lengths (1, 2 and 3 acted; mixed).
    assert!(md.contains("| 1.05 | `I-LS-LS` | 1 | 50.0 % |"), "{md}");
    assert!(md.contains("| 1.05 | 2 | 1 | 0 | 1 | 1 (50.0 %) |"), "{md}");
    assert!(md.contains("| 1.00 | 2 | 1 | 1 | 0 | 0 (0.0 %) |"), "{md}");
    // Pooled rows say so.
    assert!(md.contains("all levels (pooled)"), "{md}");
    for png in ["strict_gain_share.png", "gain_hist.png", "vs_fixed.png"] {
        assert!(md.contains(&format!("]({png})")), "{png} linked");
    }
}

#[test]
fn one_level_one_decision_still_plots() {
    let results = tmp("one.jsonl");
    write_jsonl(&results, &records()[4..5]);
    let out = tmp("rep-one");
    let r = report(&results, &out);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["by_load_scale"][0]["strict_gain"], 1);
    assert!(out.join("strict_gain_share.png").is_file());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        !md.contains("all levels (pooled)"),
        "one level: nothing pooled"
    );
    assert!(md.contains("operating-point sample"), "op samples noted");
}

#[test]
fn bad_input_fails_with_the_file_named() {
    let out = tmp("rep-bad");
    let missing = tmp("does-not-exist.jsonl");
    let r = report(&missing, &out);
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("does-not-exist.jsonl"));

    let broken = tmp("broken.jsonl");
    let mut text = format!("{}\n", records()[0]);
    text.push_str("{\"index\": 1, \"oops\": true}\n");
    std::fs::write(&broken, text).unwrap();
    let r = report(&broken, &out);
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("broken.jsonl") && err.contains(":2"), "{err}");

    let empty = tmp("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    let r = report(&empty, &out);
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("no records"));
}

#[test]
fn report_html_is_self_contained_with_the_sweep_maps() {
    let results = tmp("maps.jsonl");
    write_jsonl(&results, &records());
    let out = tmp("rep-maps");
    let r = report(&results, &out);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for f in ["gain_by_load.svg", "outcome_shares.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Sweep maps"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    let images = md.matches("![").count();
    assert_eq!(
        html.matches("<img ").count() + html.matches("<svg ").count(),
        images,
        "every image of report.md is in report.html"
    );
    assert_eq!(
        html.matches("src=\"").count(),
        html.matches("src=\"data:image/png;base64,").count(),
        "no image is loaded from a file or the network"
    );
    assert_eq!(
        html.matches("http").count(),
        html.matches("http://www.w3.org/2000/svg").count(),
        "nothing but the SVG namespace names a network address"
    );
}

#[test]
fn with_the_case_the_branches_are_drawn_on_the_network() {
    let results = tmp("branches.jsonl");
    write_jsonl(&results, &records());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/matpower");
    let out = tmp("rep-branches");
    let r = gridswitch()
        .arg("report")
        .arg(&results)
        .arg("--out")
        .arg(&out)
        .arg("--case")
        .arg(root.join("case39.m"))
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for f in ["branch_failures.svg", "branch_gain.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert_eq!(svg.matches("class=\"branch\"").count(), 46, "{f}");
        assert_eq!(svg.matches("class=\"bus\"").count(), 39, "{f}");
    }
    let failures = std::fs::read_to_string(out.join("branch_failures.svg")).unwrap();
    assert!(
        failures.contains("2-3(1): 1.0000"),
        "2-3 is only in the not-saved record"
    );
    let r = gridswitch()
        .arg("report")
        .arg(&results)
        .arg("--out")
        .arg(&out)
        .arg("--case")
        .arg(root.join("case9.m"))
        .output()
        .unwrap();
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("give the sweep's case"));
}

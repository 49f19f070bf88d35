//! Operating points end to end: `sweep --load-scale` keys its records on the load level and
//! records a level without a power flow; `switch --enumerate` checks V_switch by brute force;
//! bad operating-point arguments are refused.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn paper() -> (String, String) {
    let dir = repo().join("cases/ieee39");
    (
        dir.join("ieee39_paper.raw").display().to_string(),
        dir.join("ieee39_paper.dyr").display().to_string(),
    )
}

fn gridswitch(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gridswitch"))
        .args(args)
        .output()
        .expect("gridswitch runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gridswitch-op-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

#[test]
fn sweep_records_carry_their_load_level_and_a_level_without_power_flow_goes_on() {
    let (raw, dyr) = paper();
    let out = tmp("levels.jsonl");
    let o = gridswitch(&[
        "sweep",
        &raw,
        "--dyr",
        &dyr,
        "--contingencies",
        "random:2",
        "--load-scale",
        "1.0,3.0",
        "--stages",
        "1",
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let recs: Vec<serde_json::Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(recs.len(), 4);
    for r in &recs {
        let l = r["load_scale"].as_f64().unwrap();
        assert_eq!(r["total"], 4);
        if l == 3.0 {
            assert_eq!(r["outcome"], "power_flow_failed");
            assert!(r["error"].as_str().unwrap().contains("PMAX"), "{r}");
        } else {
            assert_eq!(l, 1.0);
            assert_ne!(r["outcome"], "power_flow_failed");
        }
        assert!(r.get("op_sample").is_none());
    }
}

#[test]
fn bad_operating_point_arguments_are_refused() {
    let (raw, dyr) = paper();
    let out = tmp("bad.jsonl");
    let out = out.to_str().unwrap();
    let base = ["sweep", &raw, "--dyr", &dyr, "--contingencies", "random:1"];
    for (extra, msg) in [
        (&["--load-scale", "1.0,x"][..], "not a number"),
        (&["--load-scale", "0"][..], "factor > 0"),
        (&["--load-scale", "1.1,1.1"][..], "twice"),
        (&["--op-noise", "0.05"][..], "go together"),
        (&["--op-samples", "3"][..], "go together"),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        let o = gridswitch(&args);
        assert!(!o.status.success(), "{extra:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(msg), "{extra:?}: {err}");
    }
    let o = gridswitch(&[
        "switch",
        &raw,
        "--dyr",
        &dyr,
        "--event",
        "trip:2-25:1",
        "--load-scale",
        "1.0,1.1",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("one factor"));
}

#[test]
fn switch_enumerate_brackets_the_switching_value() {
    let (raw, dyr) = paper();
    let dir = tmp("switch");
    let o = gridswitch(&[
        "switch",
        &raw,
        "--dyr",
        &dyr,
        "--event",
        "trip:19-20:1",
        "--event",
        "trip:2-25:1",
        "--stages",
        "2",
        "--enumerate",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("enumeration.json")).unwrap();
    let e: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        e["enumeration"].as_array().unwrap().len(),
        4,
        "2 policies, 2 stages"
    );
    let c = &e["check"];
    let (v, lo, hi) = (
        c["switching"].as_f64().unwrap(),
        c["best_constant"].as_f64().unwrap(),
        c["best"].as_f64().unwrap(),
    );
    assert!(lo <= v + 1e-12 && v <= hi + 1e-12, "{c}");
    assert_eq!(c["at_least_every_constant"], true);
    assert_eq!(c["at_most_the_best"], true);
}

#[test]
fn sweep_records_carry_their_renewable_share_and_resume_keys_on_it() {
    let dir = repo().join("cases/ieee39");
    let (raw, dyr) = (
        dir.join("ieee39.raw").display().to_string(),
        dir.join("ieee39_ref.dyr").display().to_string(),
    );
    let out = tmp("shares.jsonl");
    let run = |shares: &str, resume: bool| {
        let mut args = vec![
            "sweep",
            &raw,
            "--dyr",
            &dyr,
            "--contingencies",
            "random:1",
            "--renewable-share",
            shares,
            "--policies",
            "I",
            "--stages",
            "1",
            "--jobs",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        if resume {
            args.push("--resume");
        }
        gridswitch(&args)
    };
    let o = run("0,0.4", false);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("converter share 39.4 %")
            && stderr.contains("at buses 39 (1000 MW), 38 (830 MW), 32 (650 MW)"),
        "{stderr}"
    );
    let recs: Vec<serde_json::Value> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let mut shares: Vec<f64> = recs
        .iter()
        .map(|r| r["renewable_share"].as_f64().unwrap())
        .collect();
    shares.sort_by(f64::total_cmp);
    assert_eq!(shares, [0.0, 0.4]);
    // The same list resumes with nothing to do; another share list is another task list.
    let o = run("0,0.4", true);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run("0,0.2", true);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not belong"));
    for bad in ["1.5", "0,1.2", "0.2,0.2", "x"] {
        let o = run(bad, false);
        assert!(!o.status.success(), "--renewable-share {bad} accepted");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--renewable-share"),
            "{bad}"
        );
    }
}

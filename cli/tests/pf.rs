//! `gridswitch pf` end to end.

use std::path::Path;
use std::process::Command;

fn gridswitch() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gridswitch"))
}

#[test]
fn embedded_case39_json_matches_the_case_file() {
    let out = gridswitch()
        .args(["pf", "--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["converged"], true);
    assert!(v["max_mismatch_pu"].as_f64().unwrap() <= 1e-8);
    let buses = v["buses"].as_array().unwrap();
    assert_eq!(buses.len(), 39);
    assert_eq!(buses[0]["bus"], 1);
    // case39.m stores the solved bus 1 as 1.0393836 pu, −13.536602°.
    assert!((buses[0]["vm"].as_f64().unwrap() - 1.0393836).abs() < 1e-6);
    assert!((buses[0]["va_deg"].as_f64().unwrap() + 13.536602).abs() < 1e-5);
    let branches = v["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 46);
    let b0 = &branches[0];
    assert_eq!((b0["from"].as_u64(), b0["to"].as_u64()), (Some(1), Some(2)));
    assert_eq!(b0["ckt"], "1");
    for key in ["p_from_mw", "q_from_mvar", "p_to_mw", "q_to_mvar"] {
        assert!(b0[key].is_f64(), "{key}");
    }
    // Losses are positive: p_from + p_to > 0 on a resistive line.
    assert!(b0["p_from_mw"].as_f64().unwrap() + b0["p_to_mw"].as_f64().unwrap() > 0.0);
}

#[test]
fn case_file_text_output_has_a_summary() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/matpower/case14.m");
    let out = gridswitch()
        .arg("pf")
        .arg(&case)
        .args(["--flat-start", "--enforce-q-limits"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("converged in"), "{text}");
    assert_eq!(
        text.lines()
            .filter(|l| l.trim_start().starts_with(char::is_numeric))
            .count(),
        14
    );
}

#[test]
fn missing_file_is_a_clear_error() {
    let out = gridswitch()
        .args(["pf", "no/such/case.m"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no/such/case.m"), "{err}");
}

#[test]
fn diverging_case_exits_nonzero_with_json() {
    let dir = std::env::temp_dir().join(format!("gridswitch-pf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/matpower/case9.m");
    let text = std::fs::read_to_string(src).unwrap();
    // Multiply the three loads by 8: no operating point exists.
    let heavy = text
        .replace("\t90\t30\t", "\t720\t240\t")
        .replace("\t100\t35\t", "\t800\t280\t")
        .replace("\t125\t50\t", "\t1000\t400\t");
    assert_ne!(heavy, text);
    let path = dir.join("heavy9.m");
    std::fs::write(&path, heavy).unwrap();
    let out = gridswitch()
        .arg("pf")
        .arg(&path)
        .args(["--format", "json"])
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert!(!out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["converged"], false);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bus"), "{err}");
}

/// A RAW file whose bus section holds a `Q` (end of data): a warning naming file:line, and
/// the power flow of the one bus left is an error (exit ≠ 0), not a converged case at
/// Vm = 0. `simulate` fails the same way.
#[test]
fn q_inside_the_bus_section_warns_and_pf_fails() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("grid-model/tests/data/bad/ok_base.raw")).unwrap();
    let dir = std::env::temp_dir().join(format!("gridswitch-q-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let raw = dir.join("cut.raw");
    std::fs::write(&raw, text.replacen("2,'TWO'", "Q\n2,'TWO'", 1)).unwrap();
    let out = gridswitch().arg("pf").arg(&raw).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("cut.raw:5: Q (end of data) inside the bus section"),
        "{err}"
    );
    assert!(
        err.contains("no in-service generator or swing bus"),
        "{err}"
    );
    let dyr = dir.join("empty.dyr");
    std::fs::write(&dyr, "").unwrap();
    let out = gridswitch()
        .arg("simulate")
        .arg(&raw)
        .arg("--dyr")
        .arg(&dyr)
        .args(["--tf", "0.1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("no in-service generator or swing bus"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

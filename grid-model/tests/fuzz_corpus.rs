//! Replays the fuzz corpus and every input a fuzz campaign found (docs/fuzzing.md) through the
//! same pipelines as the `fuzz/` targets, on stable `cargo test`: reader, then Ybus and the
//! power flow (RAW, MATPOWER) or the dynamic build (DYR). None may panic; the inputs in
//! `fuzz/regressions/` are the crashes and hangs found, kept with their fix.

use std::path::{Path, PathBuf};

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::io::dyr::parse_dyr;
use grid_model::io::matpower::parse_matpower;
use grid_model::io::psse_raw::parse_raw;
use grid_model::powerflow::{solve_ac, PfOptions};
use grid_model::Case;

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz")
}

/// Every file of `corpus/<target>` and `regressions/<target>`.
fn inputs(target: &str) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    for dir in ["corpus", "regressions"] {
        let Ok(entries) = std::fs::read_dir(fuzz_dir().join(dir).join(target)) else {
            continue;
        };
        for e in entries.flatten() {
            let bytes = std::fs::read(e.path()).unwrap();
            out.push((e.path(), String::from_utf8_lossy(&bytes).into_owned()));
        }
    }
    out.sort();
    out
}

fn network(case: &Case) {
    if case.buses.len() > 64 {
        return;
    }
    let opts = PfOptions {
        max_iterations: 20,
        ..Default::default()
    };
    let _ = solve_ac(case, &opts);
}

#[test]
fn raw_inputs_never_panic() {
    let all = inputs("raw");
    assert!(!all.is_empty());
    for (path, text) in all {
        if let Ok(case) = parse_raw(&text, &path) {
            network(&case);
        }
    }
}

#[test]
fn matpower_inputs_never_panic() {
    for (path, text) in inputs("matpower") {
        if let Ok(case) = parse_matpower(&text, &path) {
            network(&case);
        }
    }
}

#[test]
fn dyr_inputs_never_panic() {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad/ok_base.raw");
    let case = grid_model::io::psse_raw::read_raw(&base).unwrap();
    let pf = solve_ac(&case, &PfOptions::default()).unwrap();
    let all = inputs("dyr");
    assert!(!all.is_empty());
    for (path, text) in all {
        let result = parse_dyr(&text, &path, &case)
            .map_err(|e| e.to_string())
            .and_then(|d| {
                build(&case, &d, &pf, &DynamicOptions::default()).map_err(|e| e.to_string())
            });
        // FUZZ_CORPUS_VERBOSE=1 shows which seeds reach the end of the build.
        if std::env::var_os("FUZZ_CORPUS_VERBOSE").is_some() {
            eprintln!("{}: {:?}", path.display(), result.map(|b| b.warnings));
        }
    }
}

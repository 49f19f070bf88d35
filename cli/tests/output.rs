//! `simulate --out` streams: a CSV and a Parquet file of one run hold the same values bit
//! for bit, `--out-every` keeps event instants, and bad channel specs are clear errors.

use std::path::{Path, PathBuf};
use std::process::Command;

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gridswitch-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn simulate(extra: &[&str]) -> std::process::Output {
    let dir = repo().join("cases/ieee39");
    Command::new(env!("CARGO_BIN_EXE_gridswitch"))
        .arg("simulate")
        .arg(dir.join("ieee39.raw"))
        .arg("--dyr")
        .arg(dir.join("ieee39_ref.dyr"))
        .args(["--event", "fault:16:0.5:0.6", "--tf", "1.5"])
        .args(extra)
        .output()
        .expect("gridswitch runs")
}

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let names = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (names, rows)
}

#[test]
fn csv_and_parquet_hold_the_same_values() {
    let (csv, pq) = (tmp("a.csv"), tmp("a.parquet"));
    let out = simulate(&[
        "--channels",
        "omega,V:16-19,theta:16,pe,qe:30,p_branch:16-19,f:16",
        "--out",
        csv.to_str().unwrap(),
        "--out",
        pq.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (names, rows) = read_csv(&csv);
    assert_eq!(names[..3], ["t", "omega_30", "omega_31"]);
    assert!(names.contains(&"p_branch_16_19_1".to_string()));
    let reader = SerializedFileReader::new(std::fs::File::open(&pq).unwrap()).unwrap();
    let meta = reader.metadata().file_metadata();
    let cols: Vec<&str> = meta
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name())
        .collect();
    assert_eq!(cols, names);
    let kv = meta.key_value_metadata().unwrap();
    for key in ["case", "dyr", "events", "gridswitch_version", "channels"] {
        assert!(kv.iter().any(|k| k.key == key), "metadata {key}");
    }
    let events = kv.iter().find(|k| k.key == "events").unwrap();
    assert_eq!(events.value.as_deref(), Some("fault:16:0.5:0.6:0.0001"));
    let mut n = 0;
    for (r, rec) in reader.get_row_iter(None).unwrap().enumerate() {
        let rec = rec.unwrap();
        for (c, (_, f)) in rec.get_column_iter().enumerate() {
            let Field::Double(v) = f else { panic!("{f:?}") };
            assert_eq!(
                v.to_bits(),
                rows[r][c].to_bits(),
                "row {r} column {}",
                names[c]
            );
        }
        n += 1;
    }
    assert_eq!(n, rows.len());
}

#[test]
fn f32_output_holds_the_f64_run_rounded_to_f32() {
    let (csv64, csv32, pq32) = (tmp("d.csv"), tmp("s.csv"), tmp("s.parquet"));
    let channels = ["--channels", "omega,V:16-19,pe:30"];
    let run = |extra: &[&str]| {
        let out = simulate(&[&channels[..], extra].concat());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&["--out", csv64.to_str().unwrap()]);
    let (p32, c32) = (pq32.to_str().unwrap(), csv32.to_str().unwrap());
    run(&["--out-precision", "f32", "--out", p32, "--out", c32]);
    let (names, exact) = read_csv(&csv64);
    let text = std::fs::read_to_string(&csv32).unwrap();
    let reader = SerializedFileReader::new(std::fs::File::open(&pq32).unwrap()).unwrap();
    let kv = reader
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap();
    let precision = kv.iter().find(|k| k.key == "precision").unwrap();
    assert_eq!(precision.value.as_deref(), Some("f32"));
    assert_eq!(
        reader.metadata().file_metadata().num_rows() as usize,
        exact.len()
    );
    assert_eq!(text.lines().count(), exact.len() + 1);
    let rows = reader.get_row_iter(None).unwrap();
    for ((r, rec), line) in rows.enumerate().zip(text.lines().skip(1)) {
        let cells: Vec<&str> = line.split(',').collect();
        for (c, (_, f)) in rec.unwrap().get_column_iter().enumerate() {
            let want = exact[r][c];
            match f {
                Field::Double(t) if c == 0 => assert_eq!(t.to_bits(), want.to_bits()),
                Field::Float(v) => {
                    let cell: f32 = cells[c].parse().unwrap();
                    assert_eq!(v.to_bits(), (want as f32).to_bits(), "{}", names[c]);
                    assert_eq!(cell.to_bits(), v.to_bits(), "CSV {}", names[c]);
                }
                other => panic!("{}: {other:?}", names[c]),
            }
        }
    }
}

#[test]
fn out_every_keeps_event_instants() {
    let csv = tmp("thin.csv");
    let out = simulate(&[
        "--channels",
        "V:16",
        "--out-every",
        "10",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, rows) = read_csv(&csv);
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    for te in [0.5, 0.6] {
        assert_eq!(
            t.iter().filter(|&&x| x == te).count(),
            2,
            "event at {te}: {t:?}"
        );
    }
    assert_eq!(t.first(), Some(&0.0));
    assert_eq!(t.last(), Some(&1.5));
    assert!(t.len() < 30, "{}", t.len());
}

#[test]
fn bad_channels_are_reported() {
    let out = simulate(&["--channels", "omega,speed"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown channel `speed`"), "{err}");
    let out = simulate(&["--channels", "delta:1"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no machine at bus 1"));
    let out = simulate(&["--out-dt", "0.01"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("multiple of the step"));
}

//! `gridswitch draw` end to end on IEEE 39: the case as given to SVG and PNG, bus
//! coordinates from a file, and the errors of a bad selection.

use std::path::{Path, PathBuf};
use std::process::Command;

fn gridswitch() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gridswitch"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gridswitch-draw-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn case39() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/ieee39/ieee39_paper.raw")
}

#[test]
fn the_case_is_drawn_to_svg_and_png_the_same_way_every_time() {
    let (a, b, png) = (tmp("a.svg"), tmp("b.svg"), tmp("a.png"));
    for out in [&a, &b, &png] {
        let r = gridswitch()
            .arg("draw")
            .arg(case39())
            .arg("--out")
            .arg(out)
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    let text = std::fs::read_to_string(&a).unwrap();
    assert_eq!(
        text,
        std::fs::read_to_string(&b).unwrap(),
        "deterministic layout"
    );
    assert_eq!(text.matches("class=\"bus\"").count(), 39);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
}

#[test]
fn coordinates_place_the_buses() {
    let coords = tmp("coords.csv");
    let mut csv = String::from("bus,x,y\n");
    for b in 1..=39 {
        csv.push_str(&format!("{b},{},{}\n", b % 7, b / 7));
    }
    std::fs::write(&coords, &csv).unwrap();
    let out = tmp("c.svg");
    let r = gridswitch()
        .arg("draw")
        .arg(case39())
        .arg("--coords")
        .arg(&coords)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    std::fs::write(&coords, "bus,x,y\n1,0,0\n").unwrap();
    let r = gridswitch()
        .arg("draw")
        .arg(case39())
        .arg("--coords")
        .arg(&coords)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("38 buses"));
}

#[test]
fn a_stage_needs_a_state_and_a_state_needs_network_states() {
    let out = tmp("x.svg");
    let r = gridswitch()
        .args(["draw", "--stage", "1"])
        .arg(case39())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!r.status.success());
    let old = tmp("old-results.json");
    std::fs::write(&old, "{\"experiments\": []}").unwrap();
    let r = gridswitch()
        .arg("draw")
        .arg(case39())
        .arg("--state")
        .arg(&old)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("no `network` states"));
}

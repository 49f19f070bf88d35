//! Parse times of RAW, DYR and MATPOWER files.

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};
use grid_model::io::{dyr, matpower, psse_raw};

fn case(rel: &str) -> (PathBuf, String) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    let text = std::fs::read_to_string(&p).expect("case file readable");
    (p, text)
}

fn bench(c: &mut Criterion) {
    for rel in [
        "cases/ieee39/ieee39.raw",
        "cases/activsg2000/ACTIVSg2000.RAW",
    ] {
        let (p, text) = case(rel);
        c.bench_function(&format!("raw {rel}"), |b| {
            b.iter(|| psse_raw::parse_raw(&text, &p).expect("parses"))
        });
    }
    let (rp, rtext) = case("cases/activsg2000/ACTIVSg2000.RAW");
    let net = psse_raw::parse_raw(&rtext, &rp).expect("parses");
    let (dp, dtext) = case("cases/activsg2000/ACTIVSg2000_dynamics.dyr");
    c.bench_function("dyr ACTIVSg2000_dynamics.dyr", |b| {
        b.iter(|| dyr::parse_dyr(&dtext, &dp, &net).expect("parses"))
    });
    for rel in [
        "cases/matpower/case39.m",
        "cases/matpower/case2383wp.m",
        "cases/matpower/case_ACTIVSg10k.m",
    ] {
        let (p, text) = case(rel);
        c.bench_function(&format!("matpower {rel}"), |b| {
            b.iter(|| matpower::parse_matpower(&text, &p).expect("parses"))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

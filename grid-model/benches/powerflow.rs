//! Newton AC power flow (case start, no Q limits) and DC power flow, after parsing.
//! `pf_solve` includes the Ybus build, bus roles, ordering, symbolic and numeric
//! factorisations. `static` is the default solver (static-pivot LU in AMD order);
//! `pivoting_*` forces faer's partially pivoted LU (COLAMD order). `pf_cpu` is the
//! default solve timed by this thread's CPU time (Linux `/proc/thread-self/schedstat`),
//! which stays meaningful when other processes share the cores.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use grid_model::io::matpower::read_matpower;
use grid_model::network::{Topology, Ybus};
use grid_model::powerflow::{solve_ac, solve_ac_with, solve_dc, PfOptions};

fn case(name: &str) -> grid_model::Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../cases/matpower")
        .join(format!("{name}.m"));
    match read_matpower(&path) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    }
}

/// CPU time this thread has run, in ns (None where schedstat is unavailable).
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("powerflow");
    for name in ["case39", "case2383wp", "case_ACTIVSg10k"] {
        let case = case(name);
        group.sample_size(if name == "case_ACTIVSg10k" { 20 } else { 100 });
        let variants = [
            ("static", false, false),
            ("pivoting_simplicial", true, false),
            ("pivoting_supernodal", true, true),
        ];
        for (label, pivoting, supernodal) in variants {
            let opts = PfOptions {
                pivoting,
                supernodal,
                ..Default::default()
            };
            group.bench_function(format!("pf_solve/{name}/{label}"), |b| {
                b.iter(|| solve_ac(black_box(&case), &opts).map(|s| s.iterations))
            });
        }
        let opts = PfOptions::default();
        group.bench_function(format!("pf_cpu/{name}"), |b| {
            b.iter_custom(|iters| {
                let (cpu0, wall0) = (thread_cpu_ns(), Instant::now());
                for _ in 0..iters {
                    let _ = black_box(solve_ac(black_box(&case), &opts).map(|s| s.iterations));
                }
                match (cpu0, thread_cpu_ns()) {
                    (Some(a), Some(b)) => Duration::from_nanos(b.saturating_sub(a)),
                    _ => wall0.elapsed(),
                }
            })
        });
        let (ybus, topo) = match Ybus::new(&case) {
            Ok(y) => (y, Topology::new(&case)),
            Err(e) => panic!("{e}"),
        };
        group.bench_function(format!("pf_prebuilt_ybus/{name}"), |b| {
            b.iter(|| {
                solve_ac_with(black_box(&case), &ybus, &topo, &opts).map(|r| r.solution.iterations)
            })
        });
        group.bench_function(format!("dc_solve/{name}"), |b| {
            b.iter(|| solve_dc(black_box(&case)).map(|s| s.va.len()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

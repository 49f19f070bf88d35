//! Helpers shared by the PSS/E benchmark tests (`psse_benchmarks.rs`, `psse_rena.rs`,
//! `psse_reference.rs`). Each test file uses a part of them.
#![allow(dead_code)]

use std::path::Path;

use dae_solver::DaeProblem;
use grid_model::dynamics::build::BuiltModel;
use grid_model::dynamics::device::fd_jacobian;
use grid_model::dynamics::Var;

/// The numeric rows of a PSS/E result CSV: blank lines and a header line, if any, skipped.
pub fn psse_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter_map(|l| {
            l.split(',')
                .map(|v| v.trim().parse().ok())
                .collect::<Option<Vec<f64>>>()
        })
        .filter(|r| !r.is_empty())
        .collect()
}

/// The whole DAE is at rest at the initial point (`|f| < rest.0`, `|g| < rest.1`), and every
/// device's analytic local Jacobian matches finite differences at a point moved off
/// equilibrium (so limits and gates sit on one side).
pub fn check_init_and_jacobians(built: &BuiltModel, rest: (f64, f64)) {
    let dae = &built.dae;
    let (mut f, mut g) = (vec![0.0; dae.n_diff()], vec![0.0; dae.n_alg()]);
    dae.residual(0.0, &built.x0, &built.y0, &mut f, &mut g);
    let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        fmax < rest.0 && gmax < rest.1,
        "residual at init: |f| {fmax:e}, |g| {gmax:e}"
    );
    for d in dae.devices() {
        let ports = d.ports();
        let z: Vec<f64> = ports
            .inputs
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let base = match *v {
                    Var::X(i) => built.x0[i],
                    Var::Y(i) => built.y0[i],
                };
                base + 1e-3 * (1.0 + 0.37 * k as f64) * if k % 2 == 0 { 1.0 } else { -1.0 }
            })
            .collect();
        let n = z.len() * ports.outputs.len();
        let (mut ana, mut fd) = (vec![f64::NAN; n], vec![0.0; n]);
        d.jacobian(0.0, &z, &mut ana);
        fd_jacobian(d.as_ref(), 0.0, &z, &mut fd);
        let gap = ana
            .iter()
            .zip(&fd)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / (1.0 + b.abs())));
        assert!(gap < 1e-4, "{}: Jacobian vs FD gap {gap:e}", d.model());
    }
}

//! `cargo xtask validate`: the release simulate against every ANDES reference.

use anyhow::Context;
use grid_model::dynamics::trajectory::{compare, Trajectory};

use crate::runner;
use crate::scenarios::{REFERENCES, STEP};

/// Options of `cargo xtask validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Tolerance on |Δω|, pu.
    #[arg(long, default_value_t = 5e-4)]
    tol_omega: f64,
    /// Tolerance on |ΔV|, pu.
    #[arg(long, default_value_t = 0.01)]
    tol_v: f64,
    /// Tolerance on |Δ(δ − δ_COI)|, rad.
    #[arg(long, default_value_t = 0.05)]
    tol_delta: f64,
}

/// Runs every comparison and prints a Markdown table; returns whether all passed.
pub fn run(args: &ValidateArgs) -> anyhow::Result<bool> {
    let exe = runner::build_gridswitch()?;
    let scratch = runner::scratch_dir("validate")?;
    let dir = runner::repo().join("tests/data/reference/andes");
    println!(
        "| reference | scenario | max abs dω pu | max abs dV pu | max abs d(δ−δ_COI) rad | points | result |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut all = true;
    for r in REFERENCES {
        let csv = scratch.join("ours.csv");
        let run = runner::simulate(&exe, &r.scenario, Some(&csv), &scratch)?;
        let ours = Trajectory::read_csv(&csv).context("our trajectory")?;
        let reference = Trajectory::read_csv(&dir.join(r.file))
            .with_context(|| format!("reference {}", r.file))?;
        let cmp = compare(&reference, &ours, r.event_times, 2.5 * STEP, r.skip);
        let ok = run.outcome == "completed"
            && if r.omega_only {
                cmp.missing.is_empty() && cmp.omega.0 <= args.tol_omega
            } else {
                cmp.within(args.tol_omega, args.tol_v, args.tol_delta)
            };
        all &= ok;
        let (v, d) = if r.omega_only {
            ("–".to_string(), "–".to_string())
        } else {
            (
                at(cmp.voltage.0, &format!("V_{}", cmp.voltage.1)),
                at(cmp.delta_coi.0, &cmp.delta_coi.1),
            )
        };
        let missing = if cmp.missing.is_empty() {
            String::new()
        } else {
            format!(", missing {}", cmp.missing.join(" "))
        };
        println!(
            "| {} | {} | {} | {v} | {d} | {} | {}{missing} |",
            r.file,
            r.scenario.name,
            at(cmp.omega.0, &cmp.omega.1),
            cmp.points,
            if ok { "pass" } else { "FAIL" },
        );
    }
    std::fs::remove_dir_all(&scratch).ok();
    println!(
        "\ntolerances: |dω| ≤ {:e} pu, |dV| ≤ {} pu, |d(δ−δ_COI)| ≤ {} rad; {}",
        args.tol_omega,
        args.tol_v,
        args.tol_delta,
        if all { "all passed" } else { "FAILURES" }
    );
    Ok(all)
}

/// A gap and where it occurs (nowhere when it is zero).
fn at(gap: f64, place: &str) -> String {
    if gap > 0.0 {
        format!("{gap:.2e} ({place})")
    } else {
        "0".into()
    }
}

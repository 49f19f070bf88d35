//! `cargo xtask`: project automation for gridswitch.
//!
//! - `cargo xtask bench [--runs N] [--andes-runs M] [--no-andes] [--write]`: whole-run
//!   figures of the release `gridswitch simulate` on the standard scenarios (median wall
//!   time, solver counters) and, when `python3 -c "import andes"` works, ANDES on the same
//!   scenarios with the time ratio. Prints a Markdown table; `--write` also appends it to
//!   `docs/BENCHMARKS.md`.
//! - `cargo xtask bench-output [--runs N] [--large N] [--pf N] [--write]`: the cost of
//!   `simulate --out` (CSV, Parquet, writer thread or inline) on IEEE 39 and ACTIVSg2000,
//!   and `pf case2383wp.m` against PYPOWER, on whole processes (wall and CPU); PYPOWER
//!   runs back to back after ours, then paired with ours round by round.
//! - `cargo xtask validate`: runs the release simulate on every ANDES reference in
//!   `tests/data/reference/andes` and compares with
//!   `grid_model::dynamics::trajectory::compare`; exits non-zero on a failure.
//! - `cargo xtask slurm-demo [--set all-n1] [--horizon 20] [--tasks 4] [--extra ARGS]`:
//!   installs Slurm if missing, starts a single-node cluster on localhost, runs
//!   `examples/slurm/sweep.sbatch` as a job array, merges the shards and compares them with
//!   a single-process sweep (PASS/FAIL); stops the daemons at the end.
//! - `cargo xtask report-check [--exe PATH] [--out DIR]`: runs `gridswitch reproduce`,
//!   opens its `report.html` in headless Chromium (installed with apt-get when missing),
//!   saves a screenshot and fails on a console message or an image that did not load.

#![deny(missing_docs)]

mod bench;
mod bench_output;
mod report_check;
mod runner;
mod scenarios;
mod slurm;
mod validate;

use clap::{Parser, Subcommand};

/// Command line of `cargo xtask`.
#[derive(Debug, Parser)]
#[command(name = "xtask", about = "gridswitch project automation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Whole-run benchmarks of `gridswitch simulate` (and ANDES when available).
    Bench(bench::BenchArgs),
    /// What trajectory output and power-flow printing cost, on whole processes.
    BenchOutput(bench_output::BenchOutputArgs),
    /// Compare `gridswitch simulate` with every ANDES reference trajectory.
    Validate(validate::ValidateArgs),
    /// Run a sweep as a Slurm job array on a single-node localhost cluster and compare it
    /// with a single-process sweep.
    SlurmDemo(slurm::SlurmDemoArgs),
    /// Build the reproduce report and check report.html in headless Chromium.
    ReportCheck(report_check::ReportCheckArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Bench(a) => bench::run(&a),
        Command::BenchOutput(a) => bench_output::run(&a),
        Command::Validate(a) => validate::run(&a),
        Command::SlurmDemo(a) => slurm::run(&a),
        Command::ReportCheck(a) => report_check::run(&a),
    };
    match result {
        Ok(true) => std::process::ExitCode::SUCCESS,
        Ok(false) => std::process::ExitCode::FAILURE,
        Err(e) => {
            eprintln!("xtask: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

//! The `gridswitch` binary: parses arguments, dispatches, maps errors to exit codes.

mod args;
mod cmd;
mod engine;
mod html;
mod netdraw;
mod output;
mod plot;
mod progress;
mod results_parquet;
mod svg;
mod sweepmap;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};

/// Exit code of a power flow that did not converge.
pub const EXIT_NOT_CONVERGED: u8 = 2;
/// Exit code of a simulation that collapsed before its end time.
pub const EXIT_COLLAPSED: u8 = 3;
/// Exit code of any other failure (unreadable case, bad arguments to the library).
pub const EXIT_ERROR: u8 = 1;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Pf(a) => cmd::pf::run(&a),
        Command::Simulate(a) => cmd::simulate::run(&a),
        Command::Reproduce(a) => cmd::reproduce::run_reproduce(&a),
        Command::Switch(a) => cmd::reproduce::run_switch(&a),
        Command::Islands(a) => cmd::islands::run(&a),
        Command::N1Limits(a) => cmd::n1_limits::run(&a),
        Command::Sweep(a) => cmd::sweep::run(&a),
        Command::Merge(a) => cmd::merge::run(&a),
        Command::Report(a) => cmd::report::run(&a),
        Command::SynthDyr(a) => cmd::synth_dyr::run(&a),
        Command::Draw(a) => cmd::draw::run(&a),
    };
    match result {
        Ok(cmd::Outcome::Success) => ExitCode::SUCCESS,
        Ok(cmd::Outcome::NotConverged) => ExitCode::from(EXIT_NOT_CONVERGED),
        Ok(cmd::Outcome::Collapsed) => ExitCode::from(EXIT_COLLAPSED),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

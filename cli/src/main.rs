//! The `gridswitch` binary: parses arguments, dispatches, maps errors to exit codes.

mod args;
mod cmd;

use std::process::ExitCode;

use clap::Parser;

use args::{Cli, Command};

/// Exit code of a power flow that did not converge.
pub const EXIT_NOT_CONVERGED: u8 = 2;
/// Exit code of any other failure (unreadable case, bad arguments to the library).
pub const EXIT_ERROR: u8 = 1;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Pf(a) => cmd::pf::run(&a),
    };
    match result {
        Ok(cmd::Outcome::Success) => ExitCode::SUCCESS,
        Ok(cmd::Outcome::NotConverged) => ExitCode::from(EXIT_NOT_CONVERGED),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_ERROR)
        }
    }
}

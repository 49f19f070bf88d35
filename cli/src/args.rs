//! Command-line arguments (clap derive; no I/O here).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

/// gridswitch: power-system dynamics, protection and remedial-action policy switching.
#[derive(Debug, Parser)]
#[command(name = "gridswitch", version, about)]
pub struct Cli {
    /// What to run.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve an AC power flow (Newton–Raphson) and print bus voltages and branch flows.
    Pf(PfArgs),
}

/// Arguments of `gridswitch pf`.
#[derive(Debug, clap::Args)]
pub struct PfArgs {
    /// Case file (MATPOWER `.m` or PSS/E `.raw`); the embedded IEEE 39-bus case if omitted.
    pub case: Option<PathBuf>,
    /// Switch PV buses to PQ at their reactive limits (MATPOWER `pf.enforce_q_lims`).
    #[arg(long)]
    pub enforce_q_limits: bool,
    /// Start from Vm = 1 pu, Va = 0 instead of the case's voltages.
    #[arg(long)]
    pub flat_start: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A readable table.
    Text,
    /// JSON on one document.
    Json,
}

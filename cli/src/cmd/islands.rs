//! `gridswitch islands`: compute (or validate) the islanding levels of a case, print a
//! summary and optionally write the cut-set JSON.

use std::path::PathBuf;

use anyhow::Context;
use grid_model::io::read_case;
use ras_policies::{IslandingLevels, IslandingOptions};

use super::Outcome;

/// Arguments of `gridswitch islands`.
#[derive(Debug, clap::Args)]
pub struct IslandsArgs {
    /// Case file (MATPOWER `.m` or PSS/E `.raw`).
    pub case: PathBuf,
    /// Levels to compute at most (level 1: 2 islands, level 2: 4, …).
    #[arg(long, default_value_t = 2)]
    pub levels: usize,
    /// Imbalance bound of a new island as a fraction of its parent's load.
    #[arg(long, default_value_t = IslandingOptions::default().max_imbalance_fraction)]
    pub max_imbalance: f64,
    /// Least share of its parent's buses each new island must hold.
    #[arg(long, default_value_t = IslandingOptions::default().min_share)]
    pub min_share: f64,
    /// Validate this cut-set JSON against the case instead of computing levels.
    #[arg(long)]
    pub cuts: Option<PathBuf>,
    /// Write the cut sets as JSON here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: &IslandsArgs) -> anyhow::Result<Outcome> {
    let case = read_case(&args.case)
        .with_context(|| format!("cannot read case {}", args.case.display()))?;
    let levels = match &args.cuts {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            IslandingLevels::from_json(&text, &case)
                .with_context(|| format!("invalid cut sets in {}", path.display()))?
        }
        None => {
            let opts = IslandingOptions {
                max_levels: args.levels,
                max_imbalance_fraction: args.max_imbalance,
                min_share: args.min_share,
                ..Default::default()
            };
            IslandingLevels::compute(&case, &opts).context("islanding levels")?
        }
    };
    print!("{}", levels.summary(&case));
    if let Some(out) = &args.out {
        std::fs::write(out, levels.to_json(&case)?)
            .with_context(|| format!("cannot write {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    Ok(Outcome::Success)
}

//! `gridswitch islands`: compute (or validate) the islanding levels of a case, print a
//! summary and optionally write the cut-set JSON.

use anyhow::Context;
use grid_model::io::read_case;
use ras_policies::{IslandingLevels, IslandingOptions};

use super::Outcome;
use crate::args::IslandsArgs;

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

//! `gridswitch synth-dyr CASE --out CASE.dyr`: plausible GENROU + exciter + governor data
//! for every in-service generator of a static case (rules: docs/models/synth-dyr.md).

use std::collections::BTreeMap;

use anyhow::Context;
use grid_model::io::read_case;
use grid_model::synth::{read_genfuel, synthesize};

use super::Outcome;
use crate::args::SynthDyrArgs;

/// Runs the subcommand.
pub fn run(args: &SynthDyrArgs) -> anyhow::Result<Outcome> {
    let case = read_case(&args.case)
        .with_context(|| format!("cannot read case {}", args.case.display()))?;
    let fuels = read_genfuel(&args.case)
        .with_context(|| format!("cannot read the fuel list of {}", args.case.display()))?;
    let synth = synthesize(&case, fuels.as_deref())
        .with_context(|| format!("cannot synthesise dynamic data for {}", case.name))?;
    for w in &synth.warnings {
        eprintln!("warning: {w}");
    }
    std::fs::write(&args.out, &synth.dyr)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let mut kinds: BTreeMap<(&str, &str, &str), usize> = BTreeMap::new();
    for u in &synth.units {
        *kinds
            .entry((u.kind.name(), u.exciter, u.governor.unwrap_or("-")))
            .or_default() += 1;
    }
    println!(
        "{}: {} machines written to {}",
        case.name,
        synth.units.len(),
        args.out.display()
    );
    println!(
        "{:<12} {:<8} {:<8} {:>6}",
        "type", "exciter", "governor", "units"
    );
    for ((kind, exc, gov), n) in kinds {
        println!("{kind:<12} {exc:<8} {gov:<8} {n:>6}");
    }
    Ok(Outcome::Success)
}

//! `gridswitch merge`: combines the results files of a sweep's shards into one, in list
//! order, checking for duplicates, conflicts and gaps.

use std::io::Write;

use anyhow::{bail, Context};
use policy_switch::{merge_records, read_records};

use super::Outcome;
use crate::args::MergeArgs;

fn preview(v: &[usize]) -> String {
    let head: Vec<String> = v.iter().take(10).map(|k| k.to_string()).collect();
    let more = if v.len() > 10 { ", …" } else { "" };
    format!("{}{more}", head.join(", "))
}

/// Runs `gridswitch merge`.
pub fn run(args: &MergeArgs) -> anyhow::Result<Outcome> {
    if args.inputs.iter().any(|p| p == &args.out) {
        bail!("--out {} is also an input", args.out.display());
    }
    let mut all = Vec::new();
    for p in &args.inputs {
        all.extend(read_records(p)?);
    }
    let n_in = all.len();
    let (merged, check) = merge_records(all)?;
    if !check.conflicts.is_empty() {
        bail!(
            "{} contingencies appear with different results (positions {}): inputs from different sweeps?",
            check.conflicts.len(),
            preview(&check.conflicts)
        );
    }
    if !check.duplicates.is_empty() {
        eprintln!(
            "warning: {} contingencies appear more than once with identical results (kept once): {}",
            check.duplicates.len(),
            preview(&check.duplicates)
        );
    }
    if !check.gaps.is_empty() {
        let msg = format!(
            "{} of {} contingencies are missing (positions {})",
            check.gaps.len(),
            merged.len() + check.gaps.len(),
            preview(&check.gaps)
        );
        if !args.allow_gaps {
            bail!("{msg}; pass --allow-gaps to write the partial merge");
        }
        eprintln!("warning: {msg}");
    }
    let mut text = String::new();
    for r in &merged {
        text.push_str(&serde_json::to_string(r)?);
        text.push('\n');
    }
    std::fs::File::create(&args.out)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!(
        "merged {n_in} records from {} files into {} ({} contingencies)",
        args.inputs.len(),
        args.out.display(),
        merged.len()
    );
    Ok(Outcome::Success)
}

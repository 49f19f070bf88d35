//! `gridswitch n1-limits CASE [--margin 0.10] --out limits.json`: N-1-secure branch limits
//! (the largest AC flow over every N-1 branch outage, plus a margin).

use anyhow::Context;
use grid_model::io::read_case;
use grid_model::powerflow::PfOptions;

use super::Outcome;
use crate::args::N1LimitsArgs;
use crate::progress::Progress;

/// Runs the command.
pub fn run(a: &N1LimitsArgs) -> anyhow::Result<Outcome> {
    let case = read_case(&a.case).with_context(|| format!("reading {}", a.case.display()))?;
    let meter = Progress::new(case.branches.len(), "outages");
    let limits =
        relays::n1_limits_observed(&case, a.margin, &PfOptions::default(), &|n, total| {
            if n == 1 {
                meter.set_total(total);
            }
            meter.set_done(n, "");
        })?;
    meter.finish();
    limits.write(&a.out)?;
    println!(
        "{}: {} outages studied, {} skipped (islanding), {} skipped (power flow failed)",
        case.name,
        limits.outages,
        limits.skipped_islanding.len(),
        limits.skipped_diverged.len()
    );
    println!(
        "{:<16} {:>10} {:>10} {:>10}  worst outage",
        "branch", "base MVA", "worst MVA", "limit MVA"
    );
    for b in &limits.branches {
        let name = format!("{}-{}({})", b.from, b.to, b.ckt);
        let worst = b.worst_outage.as_deref().unwrap_or("base case");
        println!(
            "{name:<16} {:>10.1} {:>10.1} {:>10.1}  {worst}",
            b.base_mva, b.worst_mva, b.limit_mva
        );
    }
    println!("limits written to {}", a.out.display());
    Ok(Outcome::Success)
}

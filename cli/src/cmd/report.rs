//! `gridswitch report`: summary tables (Markdown), the gain summary (`summary.json`) and plots
//! (PNG) of a sweep's results, grouped by load level: the within-contingency gain of policy
//! switching `V_switch − max_i V_i` (the Theorem-1 statistic), switching against each fixed
//! policy over the population, the switching paths, win rates per policy set, served load
//! and runtime per contingency; with `--baseline`, the rollouts a budget saved against another
//! sweep of the same list and how often the two made the same decisions.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use anyhow::{bail, Context};
use policy_switch::{
    is_decision, read_records, summarise, whole_set, ExperimentRecord, GainSummary, LevelGain,
    OutcomeType, SweepRecord, STRICT_GAIN,
};

use super::Outcome;
use crate::args::ReportArgs;
use crate::plot::{save, BarPanel, GroupedBars, Histograms, MarkedLine};
use crate::sweepmap;

/// Two values within this are a tie.
const TIE: f64 = 1e-9;

/// Switching paths listed per load level in report.md (the rest are counted together).
const TOP_PATHS: usize = 10;

/// Runs `gridswitch report`.
pub fn run(args: &ReportArgs) -> anyhow::Result<Outcome> {
    let records = read_records(&args.results)
        .with_context(|| format!("reading {}", args.results.display()))?;
    if records.is_empty() {
        bail!("{} holds no records", args.results.display());
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let summary = summarise(&records);
    let json = serde_json::to_string_pretty(&summary).context("serialising the gain summary")?;
    let summary_path = args.out.join("summary.json");
    std::fs::write(&summary_path, json + "\n")
        .with_context(|| format!("writing {}", summary_path.display()))?;

    let mut md = format!(
        "# Sweep report\n\n{} records from `{}`: {}.\n\n",
        records.len(),
        args.results.display(),
        population(&records, &summary)
    );
    md.push_str(&format!("Rollout budget: `{}`.\n\n", budgets(&records)));
    if summary.by_load_scale.len() > 1 {
        md.push_str(
            "Every table below is per load level λ; a row marked *all levels (pooled)* mixes the levels and says so.\n\n",
        );
    }
    md.push_str(&outcome_table(&records, &summary));
    md.push_str(&gain_section(&summary));
    md.push_str(&theorem1_section(&records, &summary));
    md.push_str(&experiment_table(&records, &summary));
    md.push_str(&runtime_table(&records, &summary));
    if let Some(path) = &args.baseline {
        let base =
            read_records(path).with_context(|| format!("reading baseline {}", path.display()))?;
        md.push_str(&budget_section(&records, &base, path)?);
    }
    plots(&records, &summary, &args.out, &mut md)?;
    maps(&records, &summary, &args.out, &mut md)?;
    if let Some(case) = &args.case {
        network_maps(&records, case, &args.out, &mut md)?;
    }
    let md_path = args.out.join("report.md");
    std::fs::write(&md_path, &md).with_context(|| format!("writing {}", md_path.display()))?;
    let html = crate::html::from_markdown("Sweep report", &md, &args.out)?;
    let html_path = args.out.join("report.html");
    std::fs::write(&html_path, html).with_context(|| format!("writing {}", html_path.display()))?;
    print!("{md}");
    Ok(Outcome::Success)
}

/// The sweep maps (SVG): N-2 matrices per load level, the gain against the load level and
/// the share of outcomes per policy set.
fn maps(
    records: &[SweepRecord],
    summary: &GainSummary,
    out: &Path,
    md: &mut String,
) -> anyhow::Result<()> {
    md.push_str("## Sweep maps\n\n");
    let levels = &summary.by_load_scale;
    let mut skipped = 0;
    for g in levels {
        // One operating point per level: the first sample (or the only point).
        let level = at_level(records, g);
        let first = level.iter().map(|r| r.op_sample).min().flatten();
        let at: Vec<&SweepRecord> = level.into_iter().filter(|r| r.op_sample == first).collect();
        let title = format!("N-2 matrix at load scale λ = {}", lvl(g));
        match sweepmap::n2_matrix(&at, &title) {
            Some(svg) => {
                let file = format!("n2_matrix_{}.svg", file_tag(g));
                svg.save(&out.join(&file))?;
                emit(&file, &title, md);
            }
            None => skipped += 1,
        }
    }
    if skipped > 0 {
        md.push_str(&format!(
            "No N-2 matrix for {skipped} load level(s): the contingencies are not branch pairs, \
             or they name more than {} branches.\n\n",
            sweepmap::MATRIX_BRANCHES
        ));
    }
    let gains: Vec<(String, Vec<f64>)> = levels
        .iter()
        .map(|g| (lvl(g), gains_at(records, g)))
        .collect();
    if gains.iter().any(|(_, g)| !g.is_empty()) {
        sweepmap::gain_by_load(&gains, STRICT_GAIN).save(&out.join("gain_by_load.svg"))?;
        emit(
            "gain_by_load.svg",
            "Gain of switching against the load level",
            md,
        );
    }
    let several = levels.len() > 1;
    let mut rows = Vec::new();
    for g in levels {
        let at = at_level(records, g);
        let mut by: BTreeMap<String, BTreeMap<&'static str, usize>> = BTreeMap::new();
        for r in &at {
            for (k, e) in &r.experiments {
                *by.entry(k.clone())
                    .or_default()
                    .entry(sweepmap::experiment_outcome(r, e))
                    .or_default() += 1;
            }
        }
        // A contingency that needed nothing (or failed) ran no experiment: it counts for all.
        for r in at.iter().filter(|r| r.experiments.is_empty()) {
            for counts in by.values_mut() {
                *counts
                    .entry(policy_switch::outcome_key(r.outcome))
                    .or_default() += 1;
            }
        }
        for (k, counts) in by {
            let label = if several {
                format!("λ = {}: {k}", scale(g.load_scale))
            } else {
                k
            };
            rows.push((label, counts));
        }
    }
    if !rows.is_empty() {
        sweepmap::outcome_shares(&rows).save(&out.join("outcome_shares.svg"))?;
        emit("outcome_shares.svg", "Share of outcomes per policy set", md);
    }
    Ok(())
}

/// Per branch of the case, over every record (all load levels pooled): the share of the
/// contingencies containing it that ended not saved or collapsed, and the mean gain of the
/// decisions containing it, drawn on the network.
fn network_maps(
    records: &[SweepRecord],
    case_path: &Path,
    out: &Path,
    md: &mut String,
) -> anyhow::Result<()> {
    let case = grid_model::io::read_case(case_path)
        .with_context(|| format!("reading {}", case_path.display()))?;
    let ids: BTreeMap<String, usize> = (0..case.branches.len())
        .map(|k| (policy_switch::branch_id(&case, k), k))
        .collect();
    let nb = case.branches.len();
    let (mut seen, mut bad, mut gains) = (vec![0usize; nb], vec![0usize; nb], vec![Vec::new(); nb]);
    let mut unknown = BTreeSet::new();
    for r in records {
        let failed = matches!(r.outcome, OutcomeType::NotSaved | OutcomeType::Collapsed);
        for id in &r.contingency {
            let Some(&k) = ids.get(id) else {
                unknown.insert(id.clone());
                continue;
            };
            seen[k] += 1;
            bad[k] += usize::from(failed);
            if is_decision(r) {
                gains[k].push(r.theorem1_gap.unwrap_or(0.0));
            }
        }
    }
    if !unknown.is_empty() {
        bail!(
            "{} branches of the results are not in {} (first: {}): give the sweep's case",
            unknown.len(),
            case_path.display(),
            unknown.iter().next().map_or("", String::as_str)
        );
    }
    let layout = crate::netdraw::layout_for(&case, None, 1)?;
    let share: Vec<Option<f64>> = (0..nb)
        .map(|k| (seen[k] > 0).then(|| bad[k] as f64 / seen[k] as f64))
        .collect();
    let gain: Vec<Option<f64>> = gains
        .iter()
        .map(|g| (!g.is_empty()).then(|| g.iter().sum::<f64>() / g.len() as f64))
        .collect();
    md.push_str("## Branches on the network\n\n");
    let pooled = if summary_levels(records) > 1 {
        " (all load levels pooled)"
    } else {
        ""
    };
    for (file, title, sub, values, colour) in [
        (
            "branch_failures.svg",
            format!("Share of each branch's contingencies not saved or collapsed{pooled}"),
            "thicker and redder: more of the contingencies that trip the branch end not saved or collapsed",
            &share,
            crate::svg::Rgb(203, 24, 29),
        ),
        (
            "branch_gain.svg",
            format!("Mean switching gain of the decisions that trip each branch{pooled}"),
            "thicker and greener: policy switching gains more over the best single policy",
            &gain,
            crate::svg::Rgb(0, 109, 44),
        ),
    ] {
        crate::netdraw::branch_map(&case, &layout, &title, sub, values, colour)
            .save(&out.join(file))?;
        emit(file, &title, md);
    }
    Ok(())
}

fn summary_levels(records: &[SweepRecord]) -> usize {
    records
        .iter()
        .map(|r| r.load_scale.to_bits())
        .collect::<BTreeSet<_>>()
        .len()
}

/// A load level for tables and plots: two decimals unless it needs more.
fn scale(l: f64) -> String {
    let two = format!("{l:.2}");
    if two.parse::<f64>().is_ok_and(|x| (x - l).abs() < 1e-12) {
        two
    } else {
        format!("{l}")
    }
}

/// A number with `prec` decimals, `—` when undefined (NaN: nothing to average).
fn num(x: f64, prec: usize) -> String {
    if x.is_finite() {
        format!("{x:.prec$}")
    } else {
        "—".into()
    }
}

fn pct(a: usize, b: usize) -> String {
    if b == 0 {
        "—".into()
    } else {
        format!("{:.1} %", 100.0 * a as f64 / b as f64)
    }
}

/// The records at level `g`.
fn at_level<'a>(records: &'a [SweepRecord], g: &LevelGain) -> Vec<&'a SweepRecord> {
    records.iter().filter(|r| g.holds(r)).collect()
}

/// A level for tables and plots: its load scale, with its converter share when the sweep
/// has shares (`1.00, s = 0.20`).
/// [`lvl`] as a file-name part (`1_00`, `1_00_s0_20`).
fn file_tag(g: &LevelGain) -> String {
    let tag = match g.renewable_share {
        Some(s) => format!("{}_s{}", scale(g.load_scale), scale(s)),
        None => scale(g.load_scale),
    };
    tag.replace('.', "_")
}

fn lvl(g: &LevelGain) -> String {
    match g.renewable_share {
        Some(s) => format!("{}, s = {}", scale(g.load_scale), scale(s)),
        None => scale(g.load_scale),
    }
}

/// Contingencies, load levels and operating-point samples of the file, in words.
fn population(records: &[SweepRecord], summary: &GainSummary) -> String {
    let lists: BTreeSet<&[String]> = records.iter().map(|r| r.contingency.as_slice()).collect();
    let levels: Vec<String> = summary.by_load_scale.iter().map(lvl).collect();
    let shares = summary
        .by_load_scale
        .iter()
        .any(|g| g.renewable_share.is_some());
    let (what, sep) = if shares {
        ("operating point", "; ")
    } else {
        ("load level", ", ")
    };
    let mut s = format!(
        "{} distinct contingencies at {} {what}{} (λ = {})",
        lists.len(),
        levels.len(),
        if levels.len() == 1 { "" } else { "s" },
        levels.join(sep)
    );
    let samples: BTreeSet<usize> = summary.by_load_scale.iter().map(|g| g.op_samples).collect();
    if records.iter().any(|r| r.op_sample.is_some()) {
        let samples: Vec<String> = samples.iter().map(usize::to_string).collect();
        s.push_str(&format!(
            ", {} operating-point sample(s) per level (every sample of a level is one record per contingency, pooled within the level)",
            samples.join("/")
        ));
    }
    s
}

fn outcome_name(o: OutcomeType) -> &'static str {
    policy_switch::outcome_key(o)
}

fn outcome_table(records: &[SweepRecord], summary: &GainSummary) -> String {
    let levels = &summary.by_load_scale;
    let mut names: BTreeSet<&str> = BTreeSet::new();
    for g in levels {
        names.extend(g.outcomes.keys().map(String::as_str));
    }
    let mut s = String::from("## Outcomes (switching over the whole set)\n\n| Outcome |");
    for g in levels {
        s.push_str(&format!(" λ = {} |", lvl(g)));
    }
    let pooled = levels.len() > 1;
    if pooled {
        s.push_str(" all levels (pooled) |");
    }
    s.push_str(&format!(
        "\n|---|{}\n",
        "---|".repeat(levels.len() + usize::from(pooled))
    ));
    for name in &names {
        s.push_str(&format!("| {name} |"));
        let mut total = 0;
        for g in levels {
            let n = g.outcomes.get(*name).copied().unwrap_or(0);
            total += n;
            s.push_str(&format!(" {n} ({}) |", pct(n, g.contingencies)));
        }
        if pooled {
            s.push_str(&format!(" {total} ({}) |", pct(total, records.len())));
        }
        s.push('\n');
    }
    s.push_str("| records |");
    for g in levels {
        s.push_str(&format!(" {} |", g.contingencies));
    }
    if pooled {
        s.push_str(&format!(" {} |", records.len()));
    }
    s.push_str("\n\n");
    s
}

/// The policy-switching gain per load level: within each contingency, against each fixed
/// policy, and the switching paths (the numbers of `summary.json`).
fn gain_section(summary: &GainSummary) -> String {
    let levels = &summary.by_load_scale;
    let mut s = String::from(
        "## Policy-switching gain per load level\n\n\
         The numbers of `summary.json`. A *decision* is a record where the band broke and no failure intervened, with a switching experiment over the whole policy set.\n\n\
         ### Within each contingency: V_switch − max_i V_i\n\n",
    );
    s.push_str(&format!(
        "Against the best single policy *for that contingency* (hindsight). Strict gain: V_switch > max_i V_i + {STRICT_GAIN:e}.\n\n\
         | λ | op samples | records | decisions | strict gain | share | mean gain | max gain | mean strict gain |\n\
         |---|---|---|---|---|---|---|---|---|\n"
    ));
    for g in levels {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            lvl(g),
            g.op_samples,
            g.contingencies,
            g.decisions,
            g.strict_gain,
            pct(g.strict_gain, g.decisions),
            num(g.gain_mean, 4),
            num(g.gain_max, 4),
            num(g.strict_gain_mean, 4),
        ));
    }
    s.push_str(
        "\n### Against each fixed policy (the operator's choice of one scheme for every contingency)\n\n\
         Over the decisions of the level: better / worse / equal by more than 1e-6 in value; gains are means of switching − fixed.\n\n\
         | λ | fixed policy | decisions | better | worse | equal | mean value gain | mean served-load gain [MVA] |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    let mut any = false;
    for g in levels {
        for (p, v) in &g.vs_fixed {
            any = true;
            s.push_str(&format!(
                "| {} | {p} | {} | {} | {} | {} | {} | {} |\n",
                lvl(g),
                v.better + v.worse + v.equal,
                v.better,
                v.worse,
                v.equal,
                num(v.value_gain_mean, 4),
                num(v.served_mva_gain_mean, 1),
            ));
        }
    }
    if !any {
        s.push_str("| — | — | 0 | | | | | |\n");
    }
    s.push_str(&format!(
        "\n### Switching paths\n\n\
         One entry per stage to the horizon, `none` where nothing acted; the {TOP_PATHS} most common per level.\n\n\
         | λ | path | decisions | share |\n|---|---|---|---|\n"
    ));
    for g in levels {
        let mut paths: Vec<(&String, &usize)> = g.paths.iter().collect();
        paths.sort_by(|a, b| b.1.cmp(a.1).then_with(|| a.0.cmp(b.0)));
        for (p, n) in paths.iter().take(TOP_PATHS) {
            s.push_str(&format!(
                "| {} | `{p}` | {n} | {} |\n",
                lvl(g),
                pct(**n, g.decisions)
            ));
        }
        if paths.len() > TOP_PATHS {
            let rest: usize = paths[TOP_PATHS..].iter().map(|(_, n)| **n).sum();
            s.push_str(&format!(
                "| {} | {} other paths | {rest} | {} |\n",
                lvl(g),
                paths.len() - TOP_PATHS,
                pct(rest, g.decisions)
            ));
        }
    }
    let lengths: BTreeSet<usize> = levels
        .iter()
        .flat_map(|g| g.path_lengths.keys().copied())
        .collect();
    s.push_str("\nPath lengths: the number of stages in which a RAS acted. Mixed: two or more distinct policies along the path.\n\n| λ | decisions |");
    for k in &lengths {
        s.push_str(&format!(" {k} acted |"));
    }
    s.push_str(" mixed paths |\n|---|---|");
    s.push_str(&"---|".repeat(lengths.len() + 1));
    s.push('\n');
    for g in levels {
        s.push_str(&format!("| {} | {} |", lvl(g), g.decisions));
        for k in &lengths {
            s.push_str(&format!(
                " {} |",
                g.path_lengths.get(k).copied().unwrap_or(0)
            ));
        }
        s.push_str(&format!(
            " {} ({}) |\n",
            g.mixed_paths,
            pct(g.mixed_paths, g.decisions)
        ));
    }
    s.push('\n');
    s
}

/// Quantile `q` of sorted `v` (nearest rank).
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    v[k.min(v.len() - 1)]
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    v
}

/// One row of quantiles of the Theorem-1 statistic, or `None` without a statistic.
fn theorem1_row(label: &str, records: &[&SweepRecord]) -> Option<String> {
    let gaps = sorted(records.iter().filter_map(|r| r.theorem1_gap).collect());
    if gaps.is_empty() {
        return None;
    }
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let below = gaps.iter().filter(|&&g| g < -TIE).count();
    let above = gaps.iter().filter(|&&g| g > TIE).count();
    Some(format!(
        "| {label} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {below} | {above} |\n",
        gaps.len(),
        gaps[0],
        quantile(&gaps, 0.05),
        quantile(&gaps, 0.5),
        mean,
        quantile(&gaps, 0.95),
        gaps[gaps.len() - 1],
    ))
}

fn theorem1_section(records: &[SweepRecord], summary: &GainSummary) -> String {
    let mut s = String::from("## Theorem 1: V_PS − max_i V_i\n\n");
    let mut rows: Vec<String> = summary
        .by_load_scale
        .iter()
        .filter_map(|g| theorem1_row(&lvl(g), &at_level(records, g)))
        .collect();
    if rows.is_empty() {
        s.push_str("No contingency needed a decision (or the policy set has one policy).\n\n");
        return s;
    }
    if summary.by_load_scale.len() > 1 {
        let all: Vec<&SweepRecord> = records.iter().collect();
        rows.extend(theorem1_row("all levels (pooled)", &all));
    }
    s.push_str("| λ | records with the statistic | min | 5 % | median | mean | 95 % | max | < 0 | > 0 |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        s.push_str(&r);
    }
    s.push_str("\nTheorem 1 says the statistic is ≥ 0 with exact values (a deterministic MDP: one rollout is exact) and ≥ −2ε with ε-accurate estimates.\n\n");
    s
}

/// Whether a decision was made (the band broke and nothing failed); unlike
/// [`is_decision`], also for a sweep of one policy (no switching experiment).
fn decided(r: &SweepRecord) -> bool {
    policy_switch::band_broke(r)
}

fn experiment_table(records: &[SweepRecord], summary: &GainSummary) -> String {
    #[derive(Default)]
    struct Acc {
        n: usize,
        value: f64,
        served: f64,
        saved: usize,
        wins: usize,
        sole: usize,
    }
    let mut s = String::from(
        "## Experiments over the contingencies with a decision\n\n\
         A win: the experiment's value is the best of the contingency's experiments (ties count for each); sole: strictly best. Means are within each load level.\n\n\
         | λ | Policy set | Decisions | Mean V | Mean final served load [MVA] | Saved | Win rate | Sole best |\n|---|---|---|---|---|---|---|---|\n",
    );
    for g in &summary.by_load_scale {
        let mut acc: BTreeMap<String, Acc> = BTreeMap::new();
        for r in at_level(records, g).into_iter().filter(|r| decided(r)) {
            let best = best_value(r);
            let n_best = r
                .experiments
                .values()
                .filter(|e| e.value >= best - TIE)
                .count();
            for (k, e) in &r.experiments {
                let a = acc.entry(k.clone()).or_default();
                a.n += 1;
                a.value += e.value;
                a.served += e.served_mva;
                a.saved += usize::from(e.band_ok && !e.collapsed);
                let win = e.value >= best - TIE;
                a.wins += usize::from(win);
                a.sole += usize::from(win && n_best == 1);
            }
        }
        for (k, a) in &acc {
            let n = a.n.max(1) as f64;
            s.push_str(&format!(
                "| {} | {k} | {} | {:.4} | {:.0} | {} | {} | {} |\n",
                lvl(g),
                a.n,
                a.value / n,
                a.served / n,
                pct(a.saved, a.n),
                pct(a.wins, a.n),
                pct(a.sole, a.n)
            ));
        }
    }
    s.push('\n');
    s
}

fn best_value(r: &SweepRecord) -> f64 {
    r.experiments
        .values()
        .map(|e| e.value)
        .fold(f64::NEG_INFINITY, f64::max)
}

fn runtime_table(records: &[SweepRecord], summary: &GainSummary) -> String {
    let mut s = String::from("## Runtime per contingency [s]\n\n| Outcome | n | total | mean | median | 95 % | max | rollouts (mean) |\n|---|---|---|---|---|---|---|---|\n");
    let mut groups: BTreeMap<String, Vec<&SweepRecord>> = BTreeMap::new();
    let several = summary.by_load_scale.len() > 1;
    for r in records {
        groups
            .entry(outcome_name(r.outcome).to_string())
            .or_default()
            .push(r);
        groups.entry("all".into()).or_default().push(r);
        if several {
            let at = match summary.by_load_scale.iter().find(|g| g.holds(r)) {
                Some(g) => lvl(g),
                None => scale(r.load_scale),
            };
            groups
                .entry(format!("all at λ = {at}"))
                .or_default()
                .push(r);
        }
    }
    for (k, rs) in groups {
        let t = sorted(rs.iter().map(|r| r.wall_s).collect());
        let total: f64 = t.iter().sum();
        let rollouts = rs.iter().map(|r| r.rollouts).sum::<usize>() as f64 / rs.len() as f64;
        s.push_str(&format!(
            "| {k} | {} | {total:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {rollouts:.1} |\n",
            rs.len(),
            total / t.len().max(1) as f64,
            quantile(&t, 0.5),
            quantile(&t, 0.95),
            t.last().copied().unwrap_or(f64::NAN),
        ));
    }
    s.push_str("\nWall times are per contingency on one thread of the pool; the sweep's elapsed time is about total / threads.");
    if several {
        s.push_str(" Rows by outcome pool every load level.");
    }
    s.push_str("\n\n");
    s
}

/// The budgets of the records (one, unless the file mixes sweeps).
fn budgets(records: &[SweepRecord]) -> String {
    let mut seen: Vec<String> = records.iter().map(|r| r.budget.to_string()).collect();
    seen.sort();
    seen.dedup();
    seen.join(", ")
}

/// The experiment over the whole policy set (the key with the most policies, ≥ 2).
fn whole(r: &SweepRecord) -> Option<&ExperimentRecord> {
    whole_set(r).map(|(_, e)| e)
}

/// Decisions compared and decisions equal along two switching paths from the same state:
/// equal decisions lead to the same state, so the comparison ends at the first difference.
fn agreement(a: &[String], b: &[String]) -> (usize, usize) {
    let same = a.iter().zip(b).take_while(|(x, y)| x == y).count();
    if same == a.len().max(b.len()) {
        (same, same)
    } else {
        (same + 1, same)
    }
}

fn budget_section(
    records: &[SweepRecord],
    baseline: &[SweepRecord],
    path: &Path,
) -> anyhow::Result<String> {
    let by_index: BTreeMap<usize, &SweepRecord> = baseline.iter().map(|r| (r.index, r)).collect();
    let (mut n, mut same_path, mut compared, mut equal) = (0, 0, 0, 0);
    let (mut used, mut used_base, mut used_eq, mut used_base_eq) = (0, 0, 0, 0);
    let mut dv = Vec::new();
    for r in records.iter().filter(|r| decided(r)) {
        let Some(b) = by_index.get(&r.index) else {
            bail!(
                "{}: no record {} of the report's list",
                path.display(),
                r.index
            );
        };
        if b.total != r.total
            || b.contingency != r.contingency
            || b.load_scale != r.load_scale
            || b.op_sample != r.op_sample
            || b.renewable_share != r.renewable_share
        {
            bail!(
                "{}: record {} is another task ({} at λ = {} vs {} at λ = {}): not the same list",
                path.display(),
                r.index,
                b.contingency.join(", "),
                b.load_scale,
                r.contingency.join(", "),
                r.load_scale
            );
        }
        let (Some(e), Some(eb)) = (whole(r), whole(b)) else {
            continue;
        };
        n += 1;
        let (c, q) = agreement(&e.path, &eb.path);
        compared += c;
        equal += q;
        used += e.rollouts;
        used_base += eb.rollouts;
        if e.path == eb.path {
            same_path += 1;
            used_eq += e.rollouts;
            used_base_eq += eb.rollouts;
        } else {
            dv.push(e.value - eb.value);
        }
    }
    let saved = |a: usize, b: usize| 100.0 * (1.0 - a as f64 / b.max(1) as f64);
    let mut s = format!(
        "## Rollout budget `{}` against `{}` (`{}`)\n\n\
         Look-ahead rollouts of the switching experiment over the {n} records with a decision in both (every load level pooled).\n\n\
         | measure | value |\n|---|---|\n",
        budgets(records),
        budgets(baseline),
        path.display()
    );
    s.push_str(&format!(
        "| same switching path (every decision equal) | {same_path} of {n} ({}) |\n\
         | decisions equal / compared | {equal} / {compared} ({}) |\n\
         | rollouts, all contingencies | {used} vs {used_base} (saved {:.1} %) |\n\
         | rollouts, contingencies with the same path | {used_eq} vs {used_base_eq} (saved {:.1} %) |\n",
        pct(same_path, n),
        pct(equal, compared),
        saved(used, used_base),
        saved(used_eq, used_base_eq),
    ));
    if !dv.is_empty() {
        let dv = sorted(dv);
        s.push_str(&format!(
            "| V − V_baseline where the paths differ | mean {:.4}, min {:.4}, max {:.4} |\n",
            dv.iter().sum::<f64>() / dv.len() as f64,
            dv[0],
            dv[dv.len() - 1]
        ));
    }
    s.push('\n');
    Ok(s)
}

/// The within-contingency gains of the decisions at level `g`, as `summarise` counts them.
fn gains_at(records: &[SweepRecord], g: &LevelGain) -> Vec<f64> {
    at_level(records, g)
        .into_iter()
        .filter(|r| is_decision(r))
        .map(|r| r.theorem1_gap.unwrap_or(0.0))
        .collect()
}

fn emit(file: &str, alt: &str, md: &mut String) {
    md.push_str(&format!("![{alt}]({file})\n\n"));
}

fn level_label(g: &LevelGain, several: bool) -> String {
    if several {
        format!("λ = {}: ", lvl(g))
    } else {
        String::new()
    }
}

fn plots(
    records: &[SweepRecord],
    summary: &GainSummary,
    out: &Path,
    md: &mut String,
) -> anyhow::Result<()> {
    let levels = &summary.by_load_scale;
    let several = levels.len() > 1;
    md.push_str("## Plots\n\n");
    // A sweep over converter shares at one load scale is plotted against the share.
    let by_share = levels.iter().all(|g| g.renewable_share.is_some())
        && levels.iter().all(|g| g.load_scale == levels[0].load_scale);
    let x_of = |g: &LevelGain| match (by_share, g.renewable_share) {
        (true, Some(s)) => s,
        _ => g.load_scale,
    };
    let x_desc = if by_share {
        "renewable share s"
    } else if levels.iter().any(|g| g.renewable_share.is_some()) {
        "load scale λ, renewable share s"
    } else {
        "load scale λ"
    };

    // Gain plots.
    let share = MarkedLine {
        title: "Decisions with a strict gain of switching (V_switch > max_i V_i)".into(),
        x_desc: x_desc.into(),
        y_desc: "strict-gain share of decisions [%]".into(),
        y_range: Some((0.0, 105.0)),
        points: levels
            .iter()
            .filter(|g| g.decisions > 0)
            .map(|g| {
                (
                    x_of(g),
                    100.0 * g.strict_gain_share,
                    format!("{}/{}", g.strict_gain, g.decisions),
                )
            })
            .collect(),
    };
    save(&out.join("strict_gain_share.png"), &share)?;
    emit(
        "strict_gain_share.png",
        "Strict-gain share against the load scale",
        md,
    );
    let panels: Vec<(String, Vec<f64>)> = levels
        .iter()
        .filter(|g| g.decisions > 0)
        .map(|g| {
            (
                format!(
                    "λ = {}: V_switch − max_i V_i ({} decisions)",
                    lvl(g),
                    g.decisions
                ),
                gains_at(records, g),
            )
        })
        .collect();
    if !panels.is_empty() {
        save(
            &out.join("gain_hist.png"),
            &Histograms {
                title: "Within-contingency gain of switching, per load level".into(),
                y_desc: "decisions".into(),
                panels,
            },
        )?;
        emit("gain_hist.png", "Within-contingency gain histogram", md);
    }
    let fixed: Vec<String> = levels
        .iter()
        .flat_map(|g| g.vs_fixed.keys().cloned())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    if !fixed.is_empty() {
        let with = |f: fn(&policy_switch::VersusFixed) -> f64| -> Vec<Vec<f64>> {
            levels
                .iter()
                .map(|g| {
                    fixed
                        .iter()
                        .map(|p| g.vs_fixed.get(p).map_or(f64::NAN, f))
                        .collect()
                })
                .collect()
        };
        let fig = GroupedBars {
            title: "Switching against each fixed policy (mean over the decisions of a level)"
                .into(),
            x_desc: x_desc.into(),
            groups: levels.iter().map(lvl).collect(),
            series: fixed.iter().map(|p| format!("vs always {p}")).collect(),
            panels: vec![
                BarPanel {
                    y_desc: "V_switch − V_fixed".into(),
                    values: with(|v| v.value_gain_mean),
                    decimals: 3,
                },
                BarPanel {
                    y_desc: "served load gain [MVA]".into(),
                    values: with(|v| v.served_mva_gain_mean),
                    decimals: 0,
                },
            ],
        };
        save(&out.join("vs_fixed.png"), &fig)?;
        emit("vs_fixed.png", "Population gain against fixed policies", md);
    }

    // The plots of every report.
    let mut theorem1_title = "Theorem 1: V_PS − max_i V_i per contingency".to_string();
    if several {
        theorem1_title.push_str(" (all load levels pooled)");
    }
    let gaps: Vec<f64> = records.iter().filter_map(|r| r.theorem1_gap).collect();
    let wall: Vec<f64> = records.iter().map(|r| r.wall_s).collect();
    let mut served: BTreeMap<String, Vec<(String, Vec<f64>)>> = BTreeMap::new();
    let mut wins: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for (j, g) in levels.iter().enumerate() {
        let at: Vec<&SweepRecord> = at_level(records, g)
            .into_iter()
            .filter(|r| decided(r))
            .collect();
        let mut level_served: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for r in &at {
            let best = best_value(r);
            for (k, e) in &r.experiments {
                level_served
                    .entry(k.clone())
                    .or_default()
                    .push(e.served_mva);
                let w = wins
                    .entry(k.clone())
                    .or_insert_with(|| vec![f64::NAN; levels.len()]);
                if w[j].is_nan() {
                    w[j] = 0.0;
                }
                w[j] += 100.0 * f64::from(u8::from(e.value >= best - TIE)) / at.len() as f64;
            }
        }
        for (k, v) in level_served {
            let label = format!("{}{k}: final served load [MVA]", level_label(g, several));
            served.entry(k).or_default().push((label, v));
        }
    }
    let runtime = Histograms {
        title: "Runtime per contingency".into(),
        y_desc: "contingencies".into(),
        panels: vec![("wall time [s]".into(), wall)],
    };
    save(&out.join("runtime.png"), &runtime)?;
    emit("runtime.png", "Runtime per contingency", md);
    if !gaps.is_empty() {
        save(
            &out.join("theorem1.png"),
            &Histograms {
                title: theorem1_title,
                y_desc: "contingencies".into(),
                panels: vec![("V_PS − max_i V_i".into(), gaps)],
            },
        )?;
        emit("theorem1.png", "Theorem 1 statistic", md);
    }
    if !served.is_empty() {
        save(
            &out.join("served.png"),
            &Histograms {
                title: "Final served load per experiment (contingencies with a decision)".into(),
                y_desc: "contingencies".into(),
                panels: served.into_values().flatten().collect(),
            },
        )?;
        emit("served.png", "Final served load", md);
    }
    if !wins.is_empty() {
        let (series, rows): (Vec<String>, Vec<Vec<f64>>) = wins.into_iter().unzip();
        let values = (0..levels.len())
            .map(|j| rows.iter().map(|r| r[j]).collect())
            .collect();
        let fig = GroupedBars {
            title: "Win rate per policy set (ties count for each)".into(),
            x_desc: x_desc.into(),
            groups: levels.iter().map(lvl).collect(),
            series,
            panels: vec![BarPanel {
                y_desc: "win rate [%]".into(),
                values,
                decimals: 1,
            }],
        };
        save(&out.join("win_rates.png"), &fig)?;
        emit("win_rates.png", "Win rates", md);
    }
    Ok(())
}

//! `gridswitch report`: summary tables (Markdown) and plots (PNG) of a sweep's results: the
//! Theorem-1 statistic `V_PS − max_i V_i`, win rates per policy set, served load and runtime
//! per contingency; with `--baseline`, the rollouts a budget saved against another sweep of
//! the same list and how often the two made the same decisions.

use std::collections::BTreeMap;

use anyhow::{bail, Context};
use plotters::coord::Shift;
use plotters::prelude::*;
use policy_switch::{read_records, ExperimentRecord, OutcomeType, SweepRecord};

use super::Outcome;
use crate::args::ReportArgs;
use crate::plot::{save, Figure, PlotError};

/// Two values within this are a tie.
const TIE: f64 = 1e-9;

/// Runs `gridswitch report`.
pub fn run(args: &ReportArgs) -> anyhow::Result<Outcome> {
    let records = read_records(&args.results)?;
    if records.is_empty() {
        bail!("{} holds no records", args.results.display());
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut md = format!(
        "# Sweep report\n\n{} contingencies from `{}`.\n\n",
        records.len(),
        args.results.display()
    );
    md.push_str(&format!("Rollout budget: `{}`.\n\n", budgets(&records)));
    md.push_str(&outcome_table(&records));
    md.push_str(&theorem1_section(&records));
    md.push_str(&experiment_table(&records));
    md.push_str(&runtime_table(&records));
    if let Some(path) = &args.baseline {
        let base = read_records(path)?;
        md.push_str(&budget_section(&records, &base, path)?);
    }
    plots(&records, &args.out, &mut md)?;
    std::fs::write(args.out.join("report.md"), &md)
        .with_context(|| format!("writing {}", args.out.display()))?;
    print!("{md}");
    Ok(Outcome::Success)
}

fn outcome_name(o: OutcomeType) -> &'static str {
    policy_switch::outcome_key(o)
}

fn outcome_table(records: &[SweepRecord]) -> String {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for r in records {
        *counts.entry(outcome_name(r.outcome)).or_default() += 1;
    }
    let mut s = String::from("## Outcomes (switching over the whole set)\n\n| Outcome | Contingencies | Share |\n|---|---|---|\n");
    for (k, n) in counts {
        s.push_str(&format!(
            "| {k} | {n} | {:.1} % |\n",
            100.0 * n as f64 / records.len() as f64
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

fn theorem1_section(records: &[SweepRecord]) -> String {
    let gaps = sorted(records.iter().filter_map(|r| r.theorem1_gap).collect());
    let mut s = String::from("## Theorem 1: V_PS − max_i V_i\n\n");
    if gaps.is_empty() {
        s.push_str("No contingency needed a decision (or the policy set has one policy).\n\n");
        return s;
    }
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let below = gaps.iter().filter(|&&g| g < -TIE).count();
    let above = gaps.iter().filter(|&&g| g > TIE).count();
    s.push_str("| Contingencies with a decision | min | 5 % | median | mean | 95 % | max | < 0 | > 0 |\n|---|---|---|---|---|---|---|---|---|\n");
    s.push_str(&format!(
        "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {below} | {above} |\n\n",
        gaps.len(),
        gaps[0],
        quantile(&gaps, 0.05),
        quantile(&gaps, 0.5),
        mean,
        quantile(&gaps, 0.95),
        gaps[gaps.len() - 1],
    ));
    s.push_str("Theorem 1 says the statistic is ≥ 0 with exact values (a deterministic MDP: one rollout is exact) and ≥ −2ε with ε-accurate estimates.\n\n");
    s
}

/// Records where a decision was made (the band broke and nothing failed).
fn decided(records: &[SweepRecord]) -> impl Iterator<Item = &SweepRecord> {
    records.iter().filter(|r| {
        !matches!(
            r.outcome,
            OutcomeType::Stable | OutcomeType::NumericalFailure
        )
    })
}

fn experiment_table(records: &[SweepRecord]) -> String {
    #[derive(Default)]
    struct Acc {
        n: usize,
        value: f64,
        served: f64,
        saved: usize,
        wins: usize,
        sole: usize,
    }
    let mut acc: BTreeMap<String, Acc> = BTreeMap::new();
    let mut n_decided = 0;
    for r in decided(records) {
        n_decided += 1;
        let best = r
            .experiments
            .values()
            .map(|e| e.value)
            .fold(f64::NEG_INFINITY, f64::max);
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
    let mut s = format!(
        "## Experiments over the {n_decided} contingencies with a decision\n\n\
         A win: the experiment's value is the best of the contingency's experiments (ties count for each); sole: strictly best.\n\n\
         | Policy set | Mean V | Mean final served load [MVA] | Saved | Win rate | Sole best |\n|---|---|---|---|---|---|\n"
    );
    for (k, a) in &acc {
        let n = a.n.max(1) as f64;
        s.push_str(&format!(
            "| {k} | {:.4} | {:.0} | {:.1} % | {:.1} % | {:.1} % |\n",
            a.value / n,
            a.served / n,
            100.0 * a.saved as f64 / n,
            100.0 * a.wins as f64 / n,
            100.0 * a.sole as f64 / n
        ));
    }
    s.push('\n');
    s
}

fn runtime_table(records: &[SweepRecord]) -> String {
    let mut s = String::from("## Runtime per contingency [s]\n\n| Outcome | n | total | mean | median | 95 % | max | rollouts (mean) |\n|---|---|---|---|---|---|---|---|\n");
    let mut groups: BTreeMap<&str, Vec<&SweepRecord>> = BTreeMap::new();
    for r in records {
        groups.entry(outcome_name(r.outcome)).or_default().push(r);
        groups.entry("all").or_default().push(r);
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
    s.push_str("\nWall times are per contingency on one thread of the pool; the sweep's elapsed time is about total / threads.\n\n");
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
    r.experiments
        .iter()
        .filter(|(k, _)| k.contains('+'))
        .max_by_key(|(k, _)| k.split('+').count())
        .map(|(_, e)| e)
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
    path: &std::path::Path,
) -> anyhow::Result<String> {
    let by_index: BTreeMap<usize, &SweepRecord> = baseline.iter().map(|r| (r.index, r)).collect();
    let (mut n, mut same_path, mut compared, mut equal) = (0, 0, 0, 0);
    let (mut used, mut used_base, mut used_eq, mut used_base_eq) = (0, 0, 0, 0);
    let mut dv = Vec::new();
    for r in decided(records) {
        let Some(b) = by_index.get(&r.index) else {
            bail!(
                "{}: no record {} of the report's list",
                path.display(),
                r.index
            );
        };
        if b.total != r.total || b.contingency != r.contingency {
            bail!(
                "{}: record {} is another contingency ({} vs {}): not the same list",
                path.display(),
                r.index,
                b.contingency.join(", "),
                r.contingency.join(", ")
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
    let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
    let saved = |a: usize, b: usize| 100.0 * (1.0 - a as f64 / b.max(1) as f64);
    let mut s = format!(
        "## Rollout budget `{}` against `{}` (`{}`)\n\n\
         Look-ahead rollouts of the switching experiment over the {n} contingencies with a decision in both.\n\n\
         | measure | value |\n|---|---|\n",
        budgets(records),
        budgets(baseline),
        path.display()
    );
    s.push_str(&format!(
        "| same switching path (every decision equal) | {same_path} of {n} ({:.1} %) |\n\
         | decisions equal / compared | {equal} / {compared} ({:.1} %) |\n\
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

fn plots(records: &[SweepRecord], out: &std::path::Path, md: &mut String) -> anyhow::Result<()> {
    let gaps: Vec<f64> = records.iter().filter_map(|r| r.theorem1_gap).collect();
    let wall: Vec<f64> = records.iter().map(|r| r.wall_s).collect();
    let mut served: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut wins: BTreeMap<String, f64> = BTreeMap::new();
    let n_decided = decided(records).count().max(1) as f64;
    for r in decided(records) {
        let best = r
            .experiments
            .values()
            .map(|e| e.value)
            .fold(f64::NEG_INFINITY, f64::max);
        for (k, e) in &r.experiments {
            served.entry(k.clone()).or_default().push(e.served_mva);
            *wins.entry(k.clone()).or_default() +=
                f64::from(u8::from(e.value >= best - TIE)) / n_decided;
        }
    }
    let mut figs: Vec<(&str, &str, Histograms)> = vec![(
        "runtime.png",
        "Runtime per contingency",
        Histograms {
            title: "Runtime per contingency".into(),
            panels: vec![("wall time [s]".into(), wall)],
        },
    )];
    if !gaps.is_empty() {
        figs.push((
            "theorem1.png",
            "Theorem 1 statistic",
            Histograms {
                title: "Theorem 1: V_PS − max_i V_i per contingency".into(),
                panels: vec![("V_PS − max_i V_i".into(), gaps)],
            },
        ));
    }
    if !served.is_empty() {
        figs.push((
            "served.png",
            "Final served load",
            Histograms {
                title: "Final served load per experiment (contingencies with a decision)".into(),
                panels: served
                    .into_iter()
                    .map(|(k, v)| (format!("{k}: served load [MVA]"), v))
                    .collect(),
            },
        ));
    }
    for (file, alt, fig) in &figs {
        save(&out.join(file), fig)?;
        md.push_str(&format!("![{alt}]({file})\n\n"));
    }
    if !wins.is_empty() {
        let bars = Bars {
            title: "Win rate per policy set (ties count for each)".into(),
            bars: wins.into_iter().collect(),
        };
        save(&out.join("win_rates.png"), &bars)?;
        md.push_str("![Win rates](win_rates.png)\n\n");
    }
    Ok(())
}

/// Stacked histograms, one panel per series.
struct Histograms {
    title: String,
    panels: Vec<(String, Vec<f64>)>,
}

impl Figure for Histograms {
    fn size(&self) -> (u32, u32) {
        (900, 60 + 320 * self.panels.len().max(1) as u32)
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, ("sans-serif", 22))?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (area, (label, values)) in areas.iter().zip(&self.panels) {
            histogram(area, label, values)?;
        }
        Ok(())
    }
}

fn histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    label: &str,
    values: &[f64],
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let v = sorted(values.to_vec());
    let (mut lo, mut hi) = (
        v.first().copied().unwrap_or(0.0),
        v.last().copied().unwrap_or(1.0),
    );
    if hi - lo < 1e-12 {
        let pad = (lo.abs() * 0.05).max(1e-3);
        lo -= pad;
        hi += pad;
    }
    let bins = 40usize;
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in &v {
        let k = (((x - lo) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(lo..hi, 0.0..top)?;
    chart
        .configure_mesh()
        .x_desc(label)
        .y_desc("contingencies")
        .label_style(("sans-serif", 14))
        .draw()?;
    chart.draw_series(counts.iter().enumerate().map(|(k, &c)| {
        let x0 = lo + k as f64 * width;
        Rectangle::new([(x0, 0.0), (x0 + width, c as f64)], BLUE.mix(0.6).filled())
    }))?;
    Ok(())
}

/// A bar chart of fractions.
struct Bars {
    title: String,
    bars: Vec<(String, f64)>,
}

impl Figure for Bars {
    fn size(&self) -> (u32, u32) {
        (700, 420)
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let root = root.titled(&self.title, ("sans-serif", 20))?;
        let n = self.bars.len().max(1);
        let mut chart = ChartBuilder::on(&root)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..n as f64, 0.0..100.0)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_label_formatter(&|_| String::new())
            .y_desc("win rate [%]")
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(self.bars.iter().enumerate().map(|(k, (_, f))| {
            let x = k as f64;
            Rectangle::new(
                [(x + 0.2, 0.0), (x + 0.8, 100.0 * f)],
                BLUE.mix(0.6).filled(),
            )
        }))?;
        chart.draw_series(self.bars.iter().enumerate().map(|(k, (name, f))| {
            Text::new(
                format!("{name}: {:.1} %", 100.0 * f),
                (k as f64 + 0.22, (100.0 * f + 3.0).min(97.0)),
                ("sans-serif", 15),
            )
        }))?;
        Ok(())
    }
}

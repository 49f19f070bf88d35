//! Sweep maps for `gridswitch report` (SVG): the N-2 matrix of a load level (branch ×
//! branch, outcome above the diagonal and switching gain below), the gain against the
//! load scale, and the share of outcomes per policy set.

use std::collections::BTreeMap;

use policy_switch::{is_decision, outcome_key, ExperimentRecord, OutcomeType, SweepRecord};

use crate::svg::{Anchor, Meta, Rgb, Style, Svg};

/// The N-2 matrix is drawn for at most this many branches (the rest is too fine to read).
pub const MATRIX_BRANCHES: usize = 200;

const INK: Rgb = Rgb(40, 40, 40);
const EMPTY: Rgb = Rgb(242, 242, 242);
const GAIN: Rgb = Rgb(0, 109, 44);

/// Outcome names in drawing order, with their colours.
pub const OUTCOMES: [(&str, Rgb); 6] = [
    ("stable", Rgb(255, 230, 150)),
    ("saved", Rgb(49, 130, 189)),
    ("not_saved", Rgb(253, 141, 60)),
    ("collapsed", Rgb(203, 24, 29)),
    ("numerical_failure", Rgb(60, 60, 60)),
    ("power_flow_failed", Rgb(150, 150, 150)),
];

fn outcome_colour(key: &str) -> Rgb {
    OUTCOMES
        .iter()
        .find(|(k, _)| *k == key)
        .map_or(EMPTY, |(_, c)| *c)
}

/// What one experiment ended in: the record's outcome when nothing was decided, else the
/// experiment's own end state.
pub fn experiment_outcome(r: &SweepRecord, e: &ExperimentRecord) -> &'static str {
    match r.outcome {
        OutcomeType::Stable | OutcomeType::NumericalFailure | OutcomeType::PowerFlowFailed => {
            outcome_key(r.outcome)
        }
        _ if e.collapsed || e.served_mva <= 0.0 => "collapsed",
        _ if e.band_ok => "saved",
        _ => "not_saved",
    }
}

/// The N-2 matrix of `records` (one load level, one operating point each): `None` when the
/// records are not pairs or name more than [`MATRIX_BRANCHES`] branches.
pub fn n2_matrix(records: &[&SweepRecord], title: &str) -> Option<Svg> {
    let mut sorted: Vec<&&SweepRecord> = records.iter().collect();
    sorted.sort_by_key(|r| r.index);
    let mut branches: Vec<&str> = Vec::new();
    for r in &sorted {
        if r.contingency.len() != 2 {
            return None;
        }
        for b in &r.contingency {
            if !branches.contains(&b.as_str()) {
                branches.push(b);
            }
        }
    }
    let nb = branches.len();
    if !(2..=MATRIX_BRANCHES).contains(&nb) {
        return None;
    }
    let at: BTreeMap<&str, usize> = branches.iter().enumerate().map(|(k, b)| (*b, k)).collect();
    let cell = (640.0 / nb as f64).clamp(3.0, 16.0);
    let labels = nb <= 60;
    let left = if labels { 90.0 } else { 30.0 };
    let top = if labels { 120.0 } else { 60.0 };
    let side = cell * nb as f64;
    let legend_w = 230.0;
    let mut svg = Svg::new(left + side + legend_w, (top + side + 30.0).max(360.0));
    svg.text([10.0, 20.0], title, 14.0, Rgb(0, 0, 0), Anchor::Start);
    svg.text(
        [10.0, 38.0],
        "above the diagonal: outcome of switching; below: gain V_switch − max_i V_i",
        10.5,
        INK,
        Anchor::Start,
    );
    svg.rect(
        [left, top],
        [side, side],
        &Style::fill(EMPTY),
        Meta::default(),
    );
    let gmax = sorted
        .iter()
        .filter(|r| is_decision(r))
        .filter_map(|r| r.theorem1_gap)
        .fold(0.0, f64::max);
    for r in &sorted {
        let (i, j) = (at[r.contingency[0].as_str()], at[r.contingency[1].as_str()]);
        let (i, j) = (i.min(j), i.max(j));
        let key = outcome_key(r.outcome);
        let name = r.contingency.join(" + ");
        let t = format!("{name}: {key}");
        svg.rect(
            [left + j as f64 * cell, top + i as f64 * cell],
            [cell, cell],
            &Style::fill(outcome_colour(key)),
            Meta {
                class: Some("outcome"),
                title: Some(&t),
                extra: None,
            },
        );
        let gain = r.theorem1_gap.filter(|_| is_decision(r));
        let colour = match gain {
            Some(g) if g > 1e-9 && gmax > 0.0 => Rgb(229, 245, 224).mix(GAIN, g / gmax),
            Some(g) if g < -1e-9 => Rgb(203, 24, 29),
            Some(_) => Rgb(255, 255, 255),
            None => EMPTY,
        };
        let t = match gain {
            Some(g) => format!("{name}: gain {g:.4}"),
            None => format!("{name}: no decision ({key})"),
        };
        svg.rect(
            [left + i as f64 * cell, top + j as f64 * cell],
            [cell, cell],
            &Style::fill(colour),
            Meta {
                class: Some("gain"),
                title: Some(&t),
                extra: None,
            },
        );
    }
    if labels {
        for (k, b) in branches.iter().enumerate() {
            let c = k as f64 * cell + cell * 0.75;
            svg.text([left - 3.0, top + c], b, 8.0, INK, Anchor::End);
            svg.text_rotated([left + c, top - 3.0], b, 8.0, INK, Anchor::Start, -90.0);
        }
    }
    let lx = left + side + 20.0;
    let mut y = top + 10.0;
    svg.text([lx, y], "outcome", 11.0, INK, Anchor::Start);
    for (k, c) in OUTCOMES {
        y += 18.0;
        svg.rect(
            [lx, y - 10.0],
            [12.0, 12.0],
            &Style::fill(c),
            Meta::default(),
        );
        svg.text([lx + 18.0, y], k, 10.5, INK, Anchor::Start);
    }
    y += 34.0;
    svg.text([lx, y], "gain of switching", 11.0, INK, Anchor::Start);
    for (k, label) in [
        (0.0, "0 (white)".to_string()),
        (0.5, format!("{:.3}", gmax / 2.0)),
        (1.0, format!("{gmax:.3} (max)")),
    ] {
        y += 18.0;
        let c = if k == 0.0 {
            Rgb(255, 255, 255)
        } else {
            Rgb(229, 245, 224).mix(GAIN, k)
        };
        svg.rect(
            [lx, y - 10.0],
            [12.0, 12.0],
            &Style {
                fill: Some(c),
                stroke: Some((INK, 0.5)),
                ..Style::default()
            },
            Meta::default(),
        );
        svg.text([lx + 18.0, y], &label, 10.5, INK, Anchor::Start);
    }
    y += 18.0;
    svg.rect(
        [lx, y - 10.0],
        [12.0, 12.0],
        &Style::fill(EMPTY),
        Meta::default(),
    );
    svg.text([lx + 18.0, y], "no decision", 10.5, INK, Anchor::Start);
    Some(svg)
}

/// Every decision's gain against its load level (dots), with the mean (bar) and the share
/// of strict gains above each level.
pub fn gain_by_load(levels: &[(String, Vec<f64>)], strict: f64) -> Svg {
    let (w, h) = (760.0, 380.0);
    let (left, right, top, bottom) = (70.0, 20.0, 50.0, 50.0);
    let mut svg = Svg::new(w, h);
    svg.text(
        [10.0, 20.0],
        "Gain of switching V_switch − max_i V_i against the load level",
        14.0,
        Rgb(0, 0, 0),
        Anchor::Start,
    );
    let gmax = levels
        .iter()
        .flat_map(|(_, g)| g)
        .fold(0.0f64, |a, &b| a.max(b))
        .max(1e-3)
        * 1.08;
    let gmin = levels
        .iter()
        .flat_map(|(_, g)| g)
        .fold(0.0f64, |a, &b| a.min(b));
    let n = levels.len().max(1) as f64;
    let x = |k: usize| left + (k as f64 + 0.5) * (w - left - right) / n;
    let y = |g: f64| top + (gmax - g) / (gmax - gmin) * (h - top - bottom);
    svg.line(
        [left, top],
        [left, h - bottom],
        &Style::stroke(INK, 1.0),
        Meta::default(),
    );
    svg.line(
        [left, y(0.0)],
        [w - right, y(0.0)],
        &Style::stroke(INK, 1.0),
        Meta::default(),
    );
    for k in 0..=4 {
        let g = gmin + (gmax - gmin) * f64::from(k) / 4.0;
        svg.line(
            [left - 4.0, y(g)],
            [left, y(g)],
            &Style::stroke(INK, 1.0),
            Meta::default(),
        );
        svg.text(
            [left - 6.0, y(g) + 4.0],
            &format!("{g:.3}"),
            10.0,
            INK,
            Anchor::End,
        );
    }
    svg.text_rotated(
        [16.0, top + (h - top - bottom) / 2.0],
        "gain",
        11.0,
        INK,
        Anchor::Middle,
        -90.0,
    );
    let span = 0.35 * (w - left - right) / n;
    for (k, (l, gains)) in levels.iter().enumerate() {
        let cx = x(k);
        for (i, &g) in gains.iter().enumerate() {
            // A fixed spread (golden-ratio sequence) so that equal gains do not hide each other.
            let dx = ((i as f64 * 0.618_034).fract() - 0.5) * 2.0 * span;
            let t = format!("λ = {l}: gain {g:.4}");
            let c = if g > strict { GAIN } else { Rgb(150, 150, 150) };
            svg.circle(
                [cx + dx, y(g)],
                2.2,
                &Style {
                    fill: Some(c),
                    opacity: Some(0.7),
                    ..Style::default()
                },
                Meta {
                    class: Some("decision"),
                    title: Some(&t),
                    extra: None,
                },
            );
        }
        if !gains.is_empty() {
            let mean = gains.iter().sum::<f64>() / gains.len() as f64;
            svg.line(
                [cx - span, y(mean)],
                [cx + span, y(mean)],
                &Style::stroke(Rgb(203, 24, 29), 2.0),
                Meta::default(),
            );
            let strict_n = gains.iter().filter(|&&g| g > strict).count();
            svg.text(
                [cx, top - 8.0],
                &format!("{strict_n}/{} > 0, mean {mean:.4}", gains.len()),
                9.5,
                INK,
                Anchor::Middle,
            );
        }
        svg.text(
            [cx, h - bottom + 18.0],
            &format!("λ = {l}"),
            11.0,
            INK,
            Anchor::Middle,
        );
    }
    svg.text(
        [w - right, h - 10.0],
        "dots: decisions (green: strict gain); red bar: mean",
        10.0,
        INK,
        Anchor::End,
    );
    svg
}

/// Stacked bars of the share of outcomes, one row per `(label, counts by outcome)`.
pub fn outcome_shares(rows: &[(String, BTreeMap<&'static str, usize>)]) -> Svg {
    let bar_h = 18.0;
    let (left, right, top) = (170.0, 20.0, 60.0);
    let w = 820.0;
    let h = top + rows.len() as f64 * (bar_h + 6.0) + 50.0;
    let mut svg = Svg::new(w, h);
    svg.text(
        [10.0, 20.0],
        "Share of outcomes per policy set",
        14.0,
        Rgb(0, 0, 0),
        Anchor::Start,
    );
    let mut lx = 10.0;
    for (k, c) in OUTCOMES {
        svg.rect([lx, 32.0], [12.0, 12.0], &Style::fill(c), Meta::default());
        svg.text([lx + 16.0, 42.0], k, 10.0, INK, Anchor::Start);
        lx += 30.0 + 6.0 * k.len() as f64;
    }
    let span = w - left - right;
    for (r, (label, counts)) in rows.iter().enumerate() {
        let y = top + r as f64 * (bar_h + 6.0);
        svg.text([left - 6.0, y + bar_h - 5.0], label, 10.5, INK, Anchor::End);
        let total: usize = counts.values().sum();
        let mut x = left;
        for (k, c) in OUTCOMES {
            let n = counts.get(k).copied().unwrap_or(0);
            if n == 0 || total == 0 {
                continue;
            }
            let share = n as f64 / total as f64;
            let t = format!("{label}: {k} {n} of {total} ({:.1} %)", 100.0 * share);
            svg.rect(
                [x, y],
                [share * span, bar_h],
                &Style::fill(c),
                Meta {
                    class: Some("share"),
                    title: Some(&t),
                    extra: None,
                },
            );
            if share * span > 34.0 {
                let ink = if matches!(k, "stable" | "power_flow_failed") {
                    INK
                } else {
                    Rgb(255, 255, 255)
                };
                svg.text(
                    [x + share * span / 2.0, y + bar_h - 5.0],
                    &format!("{:.0} %", 100.0 * share),
                    9.5,
                    ink,
                    Anchor::Middle,
                );
            }
            x += share * span;
        }
    }
    svg
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(
        index: usize,
        a: &str,
        b: &str,
        outcome: OutcomeType,
        gap: Option<f64>,
    ) -> SweepRecord {
        let exp = ExperimentRecord {
            value: 0.5,
            served_mva: 100.0,
            band_ok: outcome == OutcomeType::Saved,
            collapsed: outcome == OutcomeType::Collapsed,
            collapse_cause: None,
            buses_lost: 0,
            generators_lost: 0,
            full_loads_lost: 0,
            lines_lost: 0,
            path: vec!["I".into()],
            stages: Vec::new(),
            rollouts: 0,
        };
        SweepRecord {
            index,
            total: 3,
            contingency: vec![a.into(), b.into()],
            load_scale: 1.0,
            op_sample: None,
            renewable_share: 0.0,
            outcome,
            t_first_dispatch: gap.map(|_| 2.0),
            experiments: [("I".to_string(), exp.clone()), ("I+LS".to_string(), exp)].into(),
            theorem1_gap: gap,
            rollouts: 0,
            budget: Default::default(),
            error: None,
            wall_s: 0.0,
        }
    }

    #[test]
    fn the_matrix_has_one_outcome_and_one_gain_cell_per_pair() {
        let rs = [
            record(0, "1-2-1", "2-3-1", OutcomeType::Saved, Some(0.1)),
            record(1, "1-2-1", "3-4-1", OutcomeType::Collapsed, Some(0.0)),
            record(2, "2-3-1", "3-4-1", OutcomeType::Stable, None),
        ];
        let refs: Vec<&SweepRecord> = rs.iter().collect();
        let text = n2_matrix(&refs, "m").unwrap().finish();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let class = |c: &str| {
            doc.descendants()
                .filter(|n| n.attribute("class") == Some(c))
                .count()
        };
        assert_eq!(class("outcome"), 3);
        assert_eq!(class("gain"), 3);
        assert!(text.contains("1-2-1 + 3-4-1: collapsed"));
        let singles = [record(0, "1-2-1", "2-3-1", OutcomeType::Saved, None)];
        let mut one = singles[0].clone();
        one.contingency.pop();
        assert!(
            n2_matrix(&[&one], "m").is_none(),
            "N-1 records make no matrix"
        );
    }

    #[test]
    fn shares_and_gains_parse_and_count_their_marks() {
        let rows = vec![("I".to_string(), [("saved", 3), ("collapsed", 1)].into())];
        let doc_text = outcome_shares(&rows).finish();
        let doc = roxmltree::Document::parse(&doc_text).unwrap();
        assert_eq!(
            doc.descendants()
                .filter(|n| n.attribute("class") == Some("share"))
                .count(),
            2
        );
        assert!(doc_text.contains("saved 3 of 4 (75.0 %)"));
        let text = gain_by_load(
            &[("1.00".into(), vec![0.0, 0.2]), ("1.10".into(), vec![0.05])],
            1e-9,
        )
        .finish();
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert_eq!(
            doc.descendants()
                .filter(|n| n.attribute("class") == Some("decision"))
                .count(),
            3
        );
        assert!(text.contains("1/2 &gt; 0, mean 0.1000"));
    }

    #[test]
    fn an_experiment_outcome_follows_its_own_end_state() {
        let r = record(0, "a", "b", OutcomeType::Saved, Some(0.1));
        let mut e = r.experiments["I"].clone();
        assert_eq!(experiment_outcome(&r, &e), "saved");
        e.band_ok = false;
        assert_eq!(experiment_outcome(&r, &e), "not_saved");
        e.collapsed = true;
        assert_eq!(experiment_outcome(&r, &e), "collapsed");
        let stable = record(0, "a", "b", OutcomeType::Stable, None);
        assert_eq!(experiment_outcome(&stable, &e), "stable");
    }
}

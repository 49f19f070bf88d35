//! Reward and value (paper Eq. 4–5).
//!
//! Eq. 4: `R(s_t) = (L_t − L_{t−1}) / (2·L_total) + B_t/2`, where `L` is the operational
//! (served) load, `L_total` the case's total demand and `B` whether every energised bus is
//! inside the 0.9–1.12 pu band. Eq. 5: `V = Σ_t R(s_t)` (β = 1, finite horizon).
//!
//! Every reward the paper's Table 2 prints equals `L_t/(2·L_total) + B_t/2` at the end of its
//! stage, and Table 1's V is that value at the final stage. [`ValueKind::Terminal`] is that
//! table-consistent value; [`ValueKind::Sum`] is the literal Eq. 4–5 sum.

/// Served load the reward counts, MVA: the relays' operational load, or zero once the
/// simulation has collapsed numerically (a collapse is a blackout).
pub fn counted_load_mva(o: &relays::Outcome) -> f64 {
    if o.collapsed {
        0.0
    } else {
        o.served_mva
    }
}

/// How a trajectory of stages is valued.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ValueKind {
    /// `L_T/(2·L_total) + B_T/2` at the last stage (the paper's tables). The default.
    #[default]
    Terminal,
    /// `Σ_t (L_t − L_{t−1})/(2·L_total) + B_t/2` (Eq. 4–5 literally).
    Sum,
}

/// Eq. 4: the reward of one stage that ends with served load `l_t` (MVA) after starting
/// from `l_prev`, with band flag `band_ok`.
pub fn stage_reward(l_t: f64, l_prev: f64, l_total: f64, band_ok: bool) -> f64 {
    (l_t - l_prev) / (2.0 * l_total) + if band_ok { 0.5 } else { 0.0 }
}

/// The table-consistent reward of a stage: `L_t/(2·L_total) + B_t/2`.
pub fn terminal_reward(l_t: f64, l_total: f64, band_ok: bool) -> f64 {
    l_t / (2.0 * l_total) + if band_ok { 0.5 } else { 0.0 }
}

/// The value of a sequence of stage ends `(L_t, B_t)` started from served load `l_start`.
/// An empty sequence has the value of its starting state (terminal) or zero (sum).
pub fn value(
    kind: ValueKind,
    l_start: f64,
    start_band: bool,
    stages: &[(f64, bool)],
    l_total: f64,
) -> f64 {
    match kind {
        ValueKind::Terminal => {
            let (l, b) = stages.last().copied().unwrap_or((l_start, start_band));
            terminal_reward(l, l_total, b)
        }
        ValueKind::Sum => {
            let mut prev = l_start;
            stages
                .iter()
                .map(|&(l, b)| {
                    let r = stage_reward(l, prev, l_total, b);
                    prev = l;
                    r
                })
                .sum()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_rewards_are_terminal_values() {
        // Paper, Table 2, with L_total = 6501 MVA (printed to 3 decimals, some truncated:
        // 5224/13002 = 0.4018 is printed 0.401).
        assert!((terminal_reward(4749.0, 6501.0, true) - 0.865).abs() < 5e-4);
        assert!((terminal_reward(3848.0, 6501.0, false) - 0.296).abs() < 5e-4);
        assert!((terminal_reward(2922.0, 6501.0, true) - 0.725).abs() < 5e-4);
        assert!((terminal_reward(5224.0, 6501.0, false) - 0.401).abs() < 1e-3);
    }

    #[test]
    fn sum_telescopes_to_the_load_change_plus_band_terms() {
        let stages = [(5224.0, false), (4749.0, true)];
        let v = value(ValueKind::Sum, 6000.0, false, &stages, 6501.0);
        let expect = (4749.0 - 6000.0) / (2.0 * 6501.0) + 0.5;
        assert!((v - expect).abs() < 1e-12);
        let t = value(ValueKind::Terminal, 6000.0, false, &stages, 6501.0);
        assert!((t - terminal_reward(4749.0, 6501.0, true)).abs() < 1e-12);
    }

    #[test]
    fn empty_sequences() {
        assert_eq!(value(ValueKind::Sum, 10.0, true, &[], 20.0), 0.0);
        assert_eq!(value(ValueKind::Terminal, 10.0, true, &[], 20.0), 0.75);
    }
}

//! Islanding levels computed offline for any case.
//!
//! Level 1 splits every energised island of the base case in two, level 2 splits each of
//! those parts again, and so on. One bisection:
//! 1. picks two generator buses far apart in electrical distance (shortest paths weighted
//!    by |z| of each branch) and grows two regions from them, each bus joining the
//!    electrically nearer seed (the parts start connected, each with a machine);
//! 2. refines the boundary by Fiduccia–Mattheyses moves that minimise the cut power flow
//!    (base-case DC power flow with the earlier levels' cuts open) plus penalties for a
//!    part's imbalance |P_gen − P_load| above the bound or a part smaller than its share,
//!    never disconnecting a part or leaving it without an in-service machine;
//! 3. repeats from a few seed pairs and keeps the feasible split with least cut flow.
//!
//! A part with fewer than [`IslandingOptions::min_split_machines`] machines or
//! [`IslandingOptions::min_split_buses`] buses, or with no feasible split, is kept whole;
//! when no part of a level splits, the level does not exist.

mod bisect;
mod file;
mod network;

pub use file::{BranchRef, IslandingFile, LevelFile};

use grid_model::Case;

use crate::error::IslandingError;
use bisect::Bisector;
use network::{dc_flows_mw, Network};

/// Settings of the islanding computation.
#[derive(Debug, Clone, PartialEq)]
pub struct IslandingOptions {
    /// Levels to compute at most. Default 2 (the paper's two levels).
    pub max_levels: usize,
    /// Imbalance bound of a new part, as a fraction of its own load (or generation, if
    /// larger); half the parent's own
    /// imbalance is added on top, since the two children share it. Default 0.15.
    pub max_imbalance_fraction: f64,
    /// Least share of the parent's buses each new part must hold ("split in half").
    /// Default 0.25.
    pub min_share: f64,
    /// A part with fewer in-service machines is not split. Default 2.
    pub min_split_machines: usize,
    /// A part with fewer buses is not split. Default 6.
    pub min_split_buses: usize,
    /// Seed pairs tried per bisection. Default 5.
    pub seed_pairs: usize,
}

impl Default for IslandingOptions {
    fn default() -> Self {
        IslandingOptions {
            max_levels: 2,
            max_imbalance_fraction: 0.15,
            min_share: 0.25,
            min_split_machines: 2,
            min_split_buses: 6,
            seed_pairs: 5,
        }
    }
}

impl IslandingOptions {
    fn check(&self) -> Result<(), IslandingError> {
        let bad = |m: &str| Err(IslandingError::InvalidOptions(m.into()));
        if !(self.max_imbalance_fraction.is_finite() && self.max_imbalance_fraction >= 0.0) {
            return bad("max_imbalance_fraction must be ≥ 0");
        }
        if !(self.min_share >= 0.0 && self.min_share <= 0.5) {
            return bad("min_share must be in [0, 0.5]");
        }
        if self.seed_pairs == 0 {
            return bad("seed_pairs must be ≥ 1");
        }
        Ok(())
    }
}

/// One islanding level.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// Branches this level opens (those of earlier levels are not repeated).
    pub cut_branches: Vec<usize>,
    /// The islands once this and every earlier level are applied: bus indices, sorted.
    pub parts: Vec<Vec<usize>>,
    /// Generation − load − shunt G of each part at the base-case DC dispatch, MW.
    pub imbalance_mw: Vec<f64>,
    /// Σ |P| over `cut_branches` (DC power flow with the earlier levels applied), MW.
    pub cut_flow_mw: f64,
}

/// The pre-computed islanding levels of a case, in order of application.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IslandingLevels {
    /// Level 1, 2, ….
    pub levels: Vec<Level>,
}

impl IslandingLevels {
    /// Computes the levels of `case` by recursive bisection.
    pub fn compute(case: &Case, opts: &IslandingOptions) -> Result<Self, IslandingError> {
        opts.check()?;
        let net = Network::new(case)?;
        let mut parts = net.base_parts.clone();
        let mut opened: Vec<usize> = Vec::new();
        let mut levels = Vec::new();
        for _ in 0..opts.max_levels {
            let flows = dc_flows_mw(case, &opened)?;
            let mut bis = Bisector::new(&net, &flows, opts);
            let mut next = Vec::new();
            let mut split_any = false;
            for part in &parts {
                match bis.bisect(part) {
                    Some((a, b)) => {
                        split_any = true;
                        next.extend([a, b]);
                    }
                    None => next.push(part.clone()),
                }
            }
            if !split_any {
                break;
            }
            next.sort();
            let cut = new_cut(&net, &next, &opened);
            levels.push(evaluate(&net, &flows, cut.clone(), next.clone()));
            opened.extend(cut);
            parts = next;
        }
        Ok(IslandingLevels { levels })
    }

    /// Every branch opened by levels `1..=level` (1-based).
    pub fn cumulative_cut(&self, level: usize) -> Vec<usize> {
        self.levels
            .iter()
            .take(level)
            .flat_map(|l| l.cut_branches.iter().copied())
            .collect()
    }

    /// A readable summary with external bus numbers.
    pub fn summary(&self, case: &Case) -> String {
        let mut out = String::new();
        if self.levels.is_empty() {
            out.push_str("no islanding level: no part can be split viably\n");
        }
        for (i, lv) in self.levels.iter().enumerate() {
            out.push_str(&format!(
                "level {}: {} islands, {} branches cut, cut flow {:.1} MW\n",
                i + 1,
                lv.parts.len(),
                lv.cut_branches.len(),
                lv.cut_flow_mw
            ));
            let names: Vec<String> = lv
                .cut_branches
                .iter()
                .filter_map(|&k| case.branches.get(k))
                .map(|br| file::branch_name(case, br))
                .collect();
            out.push_str(&format!("  cut: {}\n", names.join(", ")));
            for (p, (part, imb)) in lv.parts.iter().zip(&lv.imbalance_mw).enumerate() {
                let buses: Vec<String> = part
                    .iter()
                    .filter_map(|&b| case.buses.get(b))
                    .map(|b| b.number.to_string())
                    .collect();
                out.push_str(&format!(
                    "  island {}: {} buses, {} machine(s), imbalance {:+.1} MW: {}\n",
                    p + 1,
                    part.len(),
                    part.iter()
                        .filter(|&&b| case.generators.iter().any(|g| g.in_service && g.bus == b))
                        .count(),
                    imb,
                    buses.join(" ")
                ));
            }
        }
        out
    }
}

/// In-service branches joining different parts that are not already open.
fn new_cut(net: &Network, parts: &[Vec<usize>], opened: &[usize]) -> Vec<usize> {
    let mut of = vec![usize::MAX; net.n_bus()];
    for (p, part) in parts.iter().enumerate() {
        for &b in part {
            of[b] = p;
        }
    }
    let mut cut = Vec::new();
    for (p, part) in parts.iter().enumerate() {
        for &u in part {
            for &(v, k) in net.neighbours(u) {
                if of[v] != p && of[v] != usize::MAX && !opened.contains(&k) {
                    cut.push(k);
                }
            }
        }
    }
    cut.sort_unstable();
    cut.dedup();
    cut
}

/// Builds a level's record from its cut, parts and the flows before it.
fn evaluate(net: &Network, flows: &[f64], cut: Vec<usize>, parts: Vec<Vec<usize>>) -> Level {
    let imbalance_mw = parts.iter().map(|p| Network::sum(&net.inj_mw, p)).collect();
    let cut_flow_mw = cut.iter().map(|&k| flows[k].abs()).sum();
    Level {
        cut_branches: cut,
        parts,
        imbalance_mw,
        cut_flow_mw,
    }
}

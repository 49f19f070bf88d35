//! N-1-secure branch limits as the paper defines them: each branch's limit is the largest
//! apparent power flow (MVA, either end) it carries in the base case or in any N-1 branch
//! outage (AC power flow), plus a margin (10 %). Outages that island the network or whose
//! power flow fails are skipped and counted.

use std::path::Path;

use grid_model::network::{Topology, Ybus};
use grid_model::powerflow::{OutageSolver, PfOptions, PowerFlowSolution};
use grid_model::Case;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::RelayError;

/// The limit of one branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchLimit {
    /// From bus number.
    pub from: u32,
    /// To bus number.
    pub to: u32,
    /// Circuit identifier.
    pub ckt: String,
    /// Base-case flow, MVA.
    pub base_mva: f64,
    /// Largest flow over the base case and the N-1 outages, MVA.
    pub worst_mva: f64,
    /// The outage giving `worst_mva` (`from-to(ckt)`), or `None` for the base case.
    pub worst_outage: Option<String>,
    /// The limit: `worst_mva · (1 + margin)`, MVA (0 for a branch out of service).
    pub limit_mva: f64,
}

/// N-1-secure limits of every branch of a case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineLimits {
    /// Case name.
    pub case: String,
    /// Margin added to the worst flow.
    pub margin: f64,
    /// Outages studied (in-service branches).
    pub outages: usize,
    /// Outages skipped because they split the network.
    pub skipped_islanding: Vec<String>,
    /// Outages skipped because the power flow failed.
    pub skipped_diverged: Vec<String>,
    /// One entry per branch of the case, in case order.
    pub branches: Vec<BranchLimit>,
}

fn branch_name(case: &Case, k: usize) -> String {
    let br = &case.branches[k];
    let num = |b: usize| case.buses.get(b).map_or(0, |x| x.number);
    format!("{}-{}({})", num(br.from), num(br.to), br.ckt.trim())
}

/// Per-branch MVA flows (larger end) of a solution with branch `out` out of service.
fn mva(
    case: &Case,
    solver: &OutageSolver,
    out: Option<usize>,
    sol: &PowerFlowSolution,
) -> Vec<f64> {
    let v: Vec<_> = sol
        .vm
        .iter()
        .zip(&sol.va)
        .map(|(&m, &a)| faer::c64::from_polar(m, a))
        .collect();
    solver
        .flows_without(out.unwrap_or(usize::MAX), &v)
        .iter()
        .map(|f| f.s_from.norm().max(f.s_to.norm()) * case.base_mva)
        .collect()
}

/// Computes the N-1-secure limits of `case` (outages solved in parallel with rayon, each
/// from the base solution with the base case's symbolic work: [`OutageSolver`]).
pub fn n1_limits(case: &Case, margin: f64, opts: &PfOptions) -> Result<LineLimits, RelayError> {
    n1_limits_observed(case, margin, opts, &|_, _| {})
}

/// [`n1_limits`], calling `progress(done, total)` after every outage studied (from the
/// worker threads, in completion order).
pub fn n1_limits_observed(
    case: &Case,
    margin: f64,
    opts: &PfOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<LineLimits, RelayError> {
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(RelayError::Limits(format!("margin {margin} must be >= 0")));
    }
    let ybus = Ybus::new(case)?;
    let topo = Topology::new(case);
    let n_br = case.branches.len();
    let solver = OutageSolver::new(case, &ybus, &topo, opts).map_err(|e| {
        RelayError::Limits(format!("the base-case power flow does not converge: {e}"))
    })?;
    let base = mva(case, &solver, None, &solver.base().solution);
    let candidates: Vec<usize> = (0..n_br).filter(|&k| ybus.branch_status(k)).collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = candidates.len();
    // Per outage: Ok(flows), Err(true) = islanding, Err(false) = diverged.
    let results: Vec<Result<Vec<f64>, bool>> = candidates
        .par_iter()
        .map_init(
            || solver.clone(),
            |s, &k| {
                let r = (|| {
                    if s.splits(k).map_err(|_| false)? {
                        return Err(true);
                    }
                    let report = s.solve_without(k).map_err(|_| false)?;
                    Ok(mva(case, s, Some(k), &report.solution))
                })();
                progress(
                    done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                    total,
                );
                r
            },
        )
        .collect();
    let mut worst: Vec<(f64, Option<usize>)> = base.iter().map(|&f| (f, None)).collect();
    let (mut islanding, mut diverged) = (Vec::new(), Vec::new());
    for (&k, r) in candidates.iter().zip(&results) {
        match r {
            Ok(f) => {
                for (w, &fl) in worst.iter_mut().zip(f) {
                    if fl > w.0 {
                        *w = (fl, Some(k));
                    }
                }
            }
            Err(true) => islanding.push(branch_name(case, k)),
            Err(false) => diverged.push(branch_name(case, k)),
        }
    }
    let branches = (0..n_br)
        .map(|k| {
            let num = |b: usize| case.buses.get(b).map_or(0, |x| x.number);
            let br = &case.branches[k];
            BranchLimit {
                from: num(br.from),
                to: num(br.to),
                ckt: br.ckt.trim().to_string(),
                base_mva: base[k],
                worst_mva: worst[k].0,
                worst_outage: worst[k].1.map(|o| branch_name(case, o)),
                limit_mva: worst[k].0 * (1.0 + margin),
            }
        })
        .collect();
    Ok(LineLimits {
        case: case.name.clone(),
        margin,
        outages: candidates.len(),
        skipped_islanding: islanding,
        skipped_diverged: diverged,
        branches,
    })
}

impl LineLimits {
    /// The limits as pretty JSON.
    pub fn to_json(&self) -> String {
        // Plain data of numbers and strings: serialisation cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses limits from JSON.
    pub fn from_json(text: &str) -> Result<Self, RelayError> {
        serde_json::from_str(text).map_err(|e| RelayError::Limits(e.to_string()))
    }

    /// Reads a limits file.
    pub fn read(path: &Path) -> Result<Self, RelayError> {
        let text = std::fs::read_to_string(path).map_err(|error| RelayError::Io {
            path: path.display().to_string(),
            error,
        })?;
        Self::from_json(&text)
    }

    /// Writes the limits as JSON.
    pub fn write(&self, path: &Path) -> Result<(), RelayError> {
        std::fs::write(path, self.to_json()).map_err(|error| RelayError::Io {
            path: path.display().to_string(),
            error,
        })
    }

    /// The limit of every branch of `case`, MVA, matched by (from, to, ckt); errors when
    /// the file describes another network.
    pub fn mva_for(&self, case: &Case) -> Result<Vec<f64>, RelayError> {
        if self.branches.len() != case.branches.len() {
            return Err(RelayError::Limits(format!(
                "{} branch limits for a case with {} branches",
                self.branches.len(),
                case.branches.len()
            )));
        }
        let num = |b: usize| case.buses.get(b).map_or(0, |x| x.number);
        case.branches
            .iter()
            .zip(&self.branches)
            .map(|(br, l)| {
                let same = l.from == num(br.from) && l.to == num(br.to) && l.ckt == br.ckt.trim();
                if !same {
                    return Err(RelayError::Limits(format!(
                        "limit {}-{}({}) does not match the case's branch {}-{}({})",
                        l.from,
                        l.to,
                        l.ckt,
                        num(br.from),
                        num(br.to),
                        br.ckt.trim()
                    )));
                }
                if !(l.limit_mva.is_finite() && l.limit_mva >= 0.0) {
                    return Err(RelayError::Limits(format!(
                        "limit of {}-{}({}) is {}",
                        l.from, l.to, l.ckt, l.limit_mva
                    )));
                }
                Ok(l.limit_mva)
            })
            .collect()
    }
}

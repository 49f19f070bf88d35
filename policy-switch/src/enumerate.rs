//! Full enumeration of policy sequences (the paper's Table 2): every sequence of the policy
//! set to the horizon depth, simulated stage by stage from one state.

use rayon::prelude::*;

use crate::error::SwitchError;
use crate::mdp::{MdpState, StageRecord, Step, World};

/// One stage of an enumerated sequence.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Cell {
    /// The stage ran.
    Ran(StageRecord),
    /// The band held at the dispatch time: no action needed (the paper's `**`).
    NotNeeded {
        /// Policy of this position.
        policy: String,
    },
    /// The policy had no action left (the paper's `I*`), or an earlier stage ended the
    /// sequence that way.
    Unavailable {
        /// Policy of this position.
        policy: String,
    },
    /// The system had already collapsed or blacked out: nothing left to act on.
    Ended {
        /// Policy of this position.
        policy: String,
    },
}

impl Cell {
    /// The policy at this position.
    pub fn policy(&self) -> &str {
        match self {
            Cell::Ran(r) => &r.policy,
            Cell::NotNeeded { policy } | Cell::Unavailable { policy } | Cell::Ended { policy } => {
                policy
            }
        }
    }
}

/// An enumerated sequence.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Sequence {
    /// One cell per stage.
    pub cells: Vec<Cell>,
    /// Value of the stages that ran.
    pub value: f64,
}

impl Sequence {
    /// Policy names, one per stage.
    pub fn names(&self) -> Vec<String> {
        self.cells.iter().map(|c| c.policy().to_string()).collect()
    }

    /// The stages that ran.
    pub fn ran(&self) -> Vec<StageRecord> {
        self.cells
            .iter()
            .filter_map(|c| match c {
                Cell::Ran(r) => Some(r.clone()),
                _ => None,
            })
            .collect()
    }
}

/// Every sequence over `set` (indices into the world's policies) to the horizon, in
/// lexicographic order of the set, simulated deterministically from `s0`.
pub fn enumerate(
    world: &World,
    s0: &MdpState,
    set: &[usize],
) -> Result<Vec<Sequence>, SwitchError> {
    let depth = world.config().stages.saturating_sub(s0.stage);
    let prefixes: Vec<Vec<Cell>> = set
        .par_iter()
        .map(|&p| -> Result<Vec<Vec<Cell>>, SwitchError> {
            let mut w = world.worker()?;
            let mut out = Vec::new();
            expand(
                world,
                &mut w,
                s0,
                set,
                Some(p),
                depth,
                &mut Vec::new(),
                &mut out,
            )?;
            Ok(out)
        })
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .flatten()
        .collect();
    Ok(prefixes
        .into_iter()
        .map(|cells| {
            let ran: Vec<StageRecord> = cells
                .iter()
                .filter_map(|c| match c {
                    Cell::Ran(r) => Some(r.clone()),
                    _ => None,
                })
                .collect();
            Sequence {
                value: world.value_of(s0, &ran),
                cells,
            }
        })
        .collect())
}

/// Depth-first expansion. `only` restricts the first choice (for the parallel split).
#[allow(clippy::too_many_arguments)]
fn expand(
    world: &World,
    w: &mut crate::mdp::Worker,
    s: &MdpState,
    set: &[usize],
    only: Option<usize>,
    depth: usize,
    prefix: &mut Vec<Cell>,
    out: &mut Vec<Vec<Cell>>,
) -> Result<(), SwitchError> {
    if depth == 0 {
        out.push(prefix.clone());
        return Ok(());
    }
    for &p in set.iter().filter(|&&p| only.is_none_or(|o| o == p)) {
        let name = world.policies()[p].name();
        match world.step(w, s, p, None)? {
            Step::Advanced(next, record) => {
                prefix.push(Cell::Ran(record));
                expand(world, w, &next, set, None, depth - 1, prefix, out)?;
            }
            Step::NotNeeded => {
                prefix.push(Cell::NotNeeded { policy: name });
                fill(
                    world,
                    set,
                    depth - 1,
                    |policy| Cell::NotNeeded { policy },
                    prefix,
                    out,
                );
            }
            Step::Unavailable => {
                prefix.push(Cell::Unavailable { policy: name });
                fill(
                    world,
                    set,
                    depth - 1,
                    |policy| Cell::Unavailable { policy },
                    prefix,
                    out,
                );
            }
            Step::Collapsed => {
                prefix.push(Cell::Ended { policy: name });
                fill(
                    world,
                    set,
                    depth - 1,
                    |policy| Cell::Ended { policy },
                    prefix,
                    out,
                );
            }
        }
        prefix.pop();
    }
    Ok(())
}

/// Completes every continuation of a sequence that stopped simulating.
fn fill(
    world: &World,
    set: &[usize],
    depth: usize,
    cell: fn(String) -> Cell,
    prefix: &mut Vec<Cell>,
    out: &mut Vec<Vec<Cell>>,
) {
    if depth == 0 {
        out.push(prefix.clone());
        return;
    }
    for &p in set {
        prefix.push(cell(world.policies()[p].name()));
        fill(world, set, depth - 1, cell, prefix, out);
        prefix.pop();
    }
}

//! Full enumeration of policy sequences (the paper's Table 2): every sequence of the policy
//! set to the horizon depth, simulated stage by stage from one state. Every sequence runs
//! to the horizon: a position where the band holds, or where its policy has no action left,
//! runs under protection alone, and the band may break again later.

use rayon::prelude::*;

use crate::error::SwitchError;
use crate::mdp::{MdpState, StageRecord, Step, Worker, World, NONE};

/// One stage of an enumerated sequence.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Cell {
    /// The position's policy acted.
    Ran(StageRecord),
    /// The band held at the dispatch time: no RAS acted (the paper's `**`); the stage ran
    /// under protection alone.
    NotNeeded {
        /// Policy of this position.
        policy: String,
        /// The stage as it ran.
        stage: StageRecord,
    },
    /// The policy had no action left (the paper's `I*`); the stage ran under protection
    /// alone.
    Unavailable {
        /// Policy of this position.
        policy: String,
        /// The stage as it ran.
        stage: StageRecord,
    },
    /// The system had already collapsed or blacked out: nothing left to simulate.
    Ended {
        /// Policy of this position.
        policy: String,
    },
}

impl Cell {
    /// The policy of this position.
    pub fn policy(&self) -> &str {
        match self {
            Cell::Ran(r) => &r.policy,
            Cell::NotNeeded { policy, .. }
            | Cell::Unavailable { policy, .. }
            | Cell::Ended { policy } => policy,
        }
    }

    /// The stage that ran at this position (none after a collapse).
    pub fn stage(&self) -> Option<&StageRecord> {
        match self {
            Cell::Ran(r)
            | Cell::NotNeeded { stage: r, .. }
            | Cell::Unavailable { stage: r, .. } => Some(r),
            Cell::Ended { .. } => None,
        }
    }

    /// What acted: the policy name for [`Cell::Ran`], `"none"` otherwise.
    pub fn acted(&self) -> &str {
        match self {
            Cell::Ran(r) => &r.policy,
            _ => NONE,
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

    /// What acted at each stage (`"none"` where nothing did, and after a collapse): the
    /// path a switching run of the same actions records.
    pub fn acted(&self) -> Vec<String> {
        self.cells
            .iter()
            .filter(|c| c.stage().is_some())
            .map(|c| c.acted().to_string())
            .collect()
    }

    /// The stages that ran.
    pub fn ran(&self) -> Vec<StageRecord> {
        self.cells
            .iter()
            .filter_map(|c| c.stage().cloned())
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
    if depth == 0 {
        return Ok(vec![Sequence {
            cells: Vec::new(),
            value: world.value_of(s0, &[]),
        }]);
    }
    let heads: Vec<Vec<Vec<Cell>>> = set
        .par_iter()
        .map(|&p| -> Result<Vec<Vec<Cell>>, SwitchError> {
            let mut w = world.worker()?;
            let mut idle = None;
            let (head, next) = first_cell(world, &mut w, s0, p, &mut idle)?;
            let tails = match next {
                Some(next) => expand(world, &mut w, &next, set, depth - 1)?,
                None => ended(world, set, depth - 1),
            };
            Ok(prepend(&head, tails))
        })
        .collect::<Result<_, _>>()?;
    Ok(heads
        .into_iter()
        .flatten()
        .map(|cells| {
            let ran: Vec<StageRecord> = cells.iter().filter_map(|c| c.stage().cloned()).collect();
            Sequence {
                value: world.value_of(s0, &ran),
                cells,
            }
        })
        .collect())
}

/// The idle stage from a state, computed once and shared by every policy that needs it.
type Idle = Option<(StageRecord, Option<MdpState>)>;

/// The cell of policy `p` at `s` and the state after it (`None` after a collapse).
fn first_cell(
    world: &World,
    w: &mut Worker,
    s: &MdpState,
    p: usize,
    idle: &mut Idle,
) -> Result<(Cell, Option<MdpState>), SwitchError> {
    let policy = world.policies()[p].name();
    if s.outcome.collapsed || s.served_mva() <= 0.0 {
        return Ok((Cell::Ended { policy }, None));
    }
    if !s.outcome.band_ok {
        match world.step(w, s, p, None)? {
            Step::Advanced(next, record) => return Ok((Cell::Ran(record), Some(*next))),
            Step::Unavailable => {}
            Step::NotNeeded | Step::Collapsed => return Ok((Cell::Ended { policy }, None)),
        }
    }
    if idle.is_none() {
        *idle = match world.idle(w, s, None)? {
            Step::Advanced(next, record) => Some((record, Some(*next))),
            _ => return Ok((Cell::Ended { policy }, None)),
        };
    }
    let Some((stage, next)) = idle.clone() else {
        return Ok((Cell::Ended { policy }, None));
    };
    let cell = if s.outcome.band_ok {
        Cell::NotNeeded { policy, stage }
    } else {
        Cell::Unavailable { policy, stage }
    };
    Ok((cell, next))
}

/// Every continuation of length `depth` from `s`. Positions that share a state after an
/// idle stage are expanded once.
fn expand(
    world: &World,
    w: &mut Worker,
    s: &MdpState,
    set: &[usize],
    depth: usize,
) -> Result<Vec<Vec<Cell>>, SwitchError> {
    if depth == 0 {
        return Ok(vec![Vec::new()]);
    }
    let mut idle: Idle = None;
    let mut idle_tails: Option<Vec<Vec<Cell>>> = None;
    let mut out = Vec::new();
    for &p in set {
        let (head, next) = first_cell(world, w, s, p, &mut idle)?;
        let tails = match (&head, next) {
            (_, None) => ended(world, set, depth - 1),
            (Cell::Ran(_), Some(next)) => expand(world, w, &next, set, depth - 1)?,
            (_, Some(next)) => match &idle_tails {
                Some(t) => t.clone(),
                None => {
                    let t = expand(world, w, &next, set, depth - 1)?;
                    idle_tails = Some(t.clone());
                    t
                }
            },
        };
        out.extend(prepend(&head, tails));
    }
    Ok(out)
}

fn prepend(head: &Cell, tails: Vec<Vec<Cell>>) -> Vec<Vec<Cell>> {
    tails
        .into_iter()
        .map(|t| std::iter::once(head.clone()).chain(t).collect())
        .collect()
}

/// Every continuation after a collapse: nothing runs.
fn ended(world: &World, set: &[usize], depth: usize) -> Vec<Vec<Cell>> {
    let mut out = vec![Vec::new()];
    for _ in 0..depth {
        out = out
            .into_iter()
            .flat_map(|prefix: Vec<Cell>| {
                set.iter().map(move |&p| {
                    let mut v = prefix.clone();
                    v.push(Cell::Ended {
                        policy: world.policies()[p].name(),
                    });
                    v
                })
            })
            .collect();
    }
    out
}

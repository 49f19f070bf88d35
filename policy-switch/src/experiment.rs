//! The paper's experiments: policy switching restricted to each single policy and to the
//! whole set (Table 1), and the full enumeration of sequences (Table 2), from one
//! contingency state, with the results in the JSON layout scripts read.

use crate::enumerate::{enumerate, Cell, Sequence};
use crate::error::SwitchError;
use crate::mdp::{MdpState, World};
use crate::reward::{counted_load_mva, ValueKind};
use crate::switching::{switch, SwitchConfig, SwitchRun};

/// One experiment: switching over a subset Π of the policies.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Experiment {
    /// Policies available (Π).
    pub policies: Vec<String>,
    /// Value of the trajectory the engine produced.
    pub value: f64,
    /// Operational (served) load at the end, MVA.
    pub operational_load_mva: f64,
    /// Policies applied, one per stage.
    pub path: Vec<String>,
    /// The full run (decisions and estimates).
    #[serde(skip)]
    pub run: SwitchRun,
}

/// One stage row of an enumerated sequence, as Table 2 prints it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageRow {
    /// Policy of this stage.
    pub policy: String,
    /// `ran`, `not_needed` (band held, protection only), `unavailable` (no action left,
    /// protection only) or `ended` (after a blackout or collapse: nothing ran).
    pub status: &'static str,
    /// Operational load at the end of the stage, MVA.
    pub operational_load_mva: Option<f64>,
    /// System saved (B).
    pub saved: Option<bool>,
    /// Reward as the tables print it (the terminal reward with `--value terminal`, the
    /// Eq. 4 stage reward with `--value sum`).
    pub reward: Option<f64>,
    /// Buses lost.
    pub buses_lost: Option<usize>,
    /// Generators lost.
    pub generators_lost: Option<usize>,
    /// Loads fully lost.
    pub full_loads_lost: Option<usize>,
    /// Lines (and transformers) lost.
    pub lines_lost: Option<usize>,
}

/// One enumerated sequence.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EnumeratedSequence {
    /// Policy names, one per position.
    pub sequence: Vec<String>,
    /// What acted at each stage that ran (`"none"` where the band held or the policy had
    /// no action left): comparable with a switching path.
    pub acted: Vec<String>,
    /// One row per stage.
    pub stages: Vec<StageRow>,
    /// Value of the sequence.
    pub value: f64,
}

/// Everything the reproduction reports.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// Dispatch time of the first decision (the band first broken), s.
    pub t_first_dispatch: f64,
    /// State at the first dispatch time.
    pub initial: relays::Outcome,
    /// `L_total` used in the rewards, MVA.
    pub l_total_mva: f64,
    /// Value definition.
    pub value_kind: ValueKind,
    /// Experiments, in the order asked.
    pub experiments: Vec<Experiment>,
    /// Full enumeration over the whole policy set.
    pub enumeration: Vec<EnumeratedSequence>,
    /// The path of the experiment over the whole set.
    pub chosen_path: Vec<String>,
    /// Whether the whole-set experiment is at least as good as every single-policy one
    /// (Theorem 1).
    pub theorem1_holds: bool,
    /// Best value in the enumeration (`None` without one).
    pub best_enumerated_value: Option<f64>,
    /// Sequences with the best value.
    pub best_sequences: Vec<Vec<String>>,
    /// Whether the switching path acts as one of the best sequences does (stage by stage,
    /// `"none"` where nothing acted).
    pub chosen_is_best: bool,
    /// The brute-force check of the switching experiment (with an enumeration).
    pub enumeration_check: Option<EnumerationCheck>,
}

/// What the full enumeration says of the switching experiment: in a deterministic process
/// V_switch is at least every constant sequence's value (Theorem 1) and at most the best
/// sequence's.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EnumerationCheck {
    /// Value of the switching experiment over the whole set.
    pub switching: f64,
    /// Best value among the constant sequences (one policy at every stage).
    pub best_constant: f64,
    /// Best value among all sequences.
    pub best: f64,
    /// `switching ≥ best_constant` (to 1e-12).
    pub at_least_every_constant: bool,
    /// `switching ≤ best` (to 1e-12).
    pub at_most_the_best: bool,
}

/// Runs the experiments `subsets` (each a list of indices into the world's policies) from
/// `s0`, then, with `enumerate`, the enumeration over every policy.
pub fn run_experiments(
    world: &World,
    s0: &MdpState,
    subsets: &[Vec<usize>],
    cfg: &SwitchConfig,
    enumerate_all: bool,
) -> Result<Report, SwitchError> {
    let mut w = world.worker()?;
    let mut experiments = Vec::with_capacity(subsets.len());
    for set in subsets {
        let run = switch(world, &mut w, s0, set, cfg)?;
        let end_load = run
            .stages
            .last()
            .map_or(s0.served_mva(), |r| counted_load_mva(&r.outcome));
        experiments.push(Experiment {
            policies: set.iter().map(|&p| world.policies()[p].name()).collect(),
            value: run.value,
            operational_load_mva: end_load,
            path: run.path.clone(),
            run,
        });
    }
    let all: Vec<usize> = (0..world.policies().len()).collect();
    let sequences = if enumerate_all {
        enumerate(world, s0, &all)?
    } else {
        Vec::new()
    };
    let enumeration: Vec<EnumeratedSequence> = sequences
        .iter()
        .map(|s| table_row(world.config().value, s))
        .collect();
    let best = enumeration.iter().map(|e| e.value).reduce(f64::max);
    let best_rows = || {
        enumeration
            .iter()
            .filter(move |e| best.is_some_and(|b| e.value >= b - 1e-12))
    };
    let best_sequences: Vec<Vec<String>> = best_rows().map(|e| e.sequence.clone()).collect();
    let whole = experiments.iter().find(|e| e.policies.len() == all.len());
    let chosen_path = whole.map(|e| e.path.clone()).unwrap_or_default();
    let theorem1_holds = whole.is_some_and(|wh| {
        experiments
            .iter()
            .filter(|e| e.policies.len() == 1)
            .all(|e| wh.value >= e.value - 1e-12)
    });
    let chosen_is_best = best_rows().any(|e| e.acted == chosen_path);
    let check = match (whole, best) {
        (Some(wh), Some(best)) => {
            let best_constant = enumeration
                .iter()
                .filter(|e| e.sequence.iter().all(|p| *p == e.sequence[0]))
                .map(|e| e.value)
                .fold(f64::NEG_INFINITY, f64::max);
            Some(EnumerationCheck {
                switching: wh.value,
                best_constant,
                best,
                at_least_every_constant: wh.value >= best_constant - 1e-12,
                at_most_the_best: wh.value <= best + 1e-12,
            })
        }
        _ => None,
    };
    Ok(Report {
        t_first_dispatch: s0.outcome.t,
        initial: s0.outcome.clone(),
        l_total_mva: world.l_total(),
        value_kind: world.config().value,
        experiments,
        enumeration,
        chosen_path,
        theorem1_holds,
        best_enumerated_value: best,
        best_sequences,
        chosen_is_best,
        enumeration_check: check,
    })
}

fn table_row(kind: ValueKind, s: &Sequence) -> EnumeratedSequence {
    let stages = s
        .cells
        .iter()
        .map(|c| {
            let status = match c {
                Cell::Ran(_) => "ran",
                Cell::NotNeeded { .. } => "not_needed",
                Cell::Unavailable { .. } => "unavailable",
                Cell::Ended { .. } => "ended",
            };
            let r = c.stage();
            StageRow {
                policy: c.policy().to_string(),
                status,
                operational_load_mva: r.map(|r| counted_load_mva(&r.outcome)),
                saved: r.map(|r| r.outcome.band_ok),
                reward: r.map(|r| match kind {
                    ValueKind::Terminal => r.terminal_reward,
                    ValueKind::Sum => r.reward,
                }),
                buses_lost: r.map(|r| r.outcome.buses_lost),
                generators_lost: r.map(|r| r.outcome.generators_lost),
                full_loads_lost: r.map(|r| r.outcome.full_loads_lost),
                lines_lost: r.map(|r| r.outcome.lines_lost + r.outcome.transformers_lost),
            }
        })
        .collect();
    EnumeratedSequence {
        sequence: s.names(),
        acted: s.acted(),
        stages,
        value: s.value,
    }
}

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
    /// `ran`, `not_needed`, `unavailable` or `ended` (after a blackout or collapse).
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
    /// Policy names.
    pub sequence: Vec<String>,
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
    /// Best value in the enumeration and the sequences that reach it.
    pub best_enumerated_value: f64,
    /// Sequences with the best value.
    pub best_sequences: Vec<Vec<String>>,
    /// Whether the switching path is one of the best sequences (ignoring positions after the
    /// run stopped because no action was needed).
    pub chosen_is_best: bool,
}

/// Runs the experiments `subsets` (each a list of indices into the world's policies), then
/// the enumeration over every policy, from `s0`.
pub fn run_experiments(
    world: &World,
    s0: &MdpState,
    subsets: &[Vec<usize>],
    cfg: &SwitchConfig,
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
    let sequences = enumerate(world, s0, &all)?;
    let enumeration: Vec<EnumeratedSequence> = sequences
        .iter()
        .map(|s| table_row(world.config().value, s))
        .collect();
    let best = enumeration
        .iter()
        .map(|e| e.value)
        .fold(f64::NEG_INFINITY, f64::max);
    let best_sequences: Vec<Vec<String>> = enumeration
        .iter()
        .filter(|e| e.value >= best - 1e-12)
        .map(|e| e.sequence.clone())
        .collect();
    let whole = experiments.iter().find(|e| e.policies.len() == all.len());
    let chosen_path = whole.map(|e| e.path.clone()).unwrap_or_default();
    let theorem1_holds = whole.is_some_and(|wh| {
        experiments
            .iter()
            .filter(|e| e.policies.len() == 1)
            .all(|e| wh.value >= e.value - 1e-12)
    });
    let chosen_is_best = best_sequences
        .iter()
        .any(|s| s.len() >= chosen_path.len() && s[..chosen_path.len()] == chosen_path[..]);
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
    })
}

fn table_row(kind: ValueKind, s: &Sequence) -> EnumeratedSequence {
    let stages = s
        .cells
        .iter()
        .map(|c| match c {
            Cell::Ran(r) => StageRow {
                policy: r.policy.clone(),
                status: "ran",
                operational_load_mva: Some(counted_load_mva(&r.outcome)),
                saved: Some(r.outcome.band_ok),
                reward: Some(match kind {
                    ValueKind::Terminal => r.terminal_reward,
                    ValueKind::Sum => r.reward,
                }),
                buses_lost: Some(r.outcome.buses_lost),
                generators_lost: Some(r.outcome.generators_lost),
                full_loads_lost: Some(r.outcome.full_loads_lost),
                lines_lost: Some(r.outcome.lines_lost + r.outcome.transformers_lost),
            },
            Cell::NotNeeded { policy } | Cell::Unavailable { policy } | Cell::Ended { policy } => {
                StageRow {
                    policy: policy.clone(),
                    status: match c {
                        Cell::NotNeeded { .. } => "not_needed",
                        Cell::Unavailable { .. } => "unavailable",
                        _ => "ended",
                    },
                    operational_load_mva: None,
                    saved: None,
                    reward: None,
                    buses_lost: None,
                    generators_lost: None,
                    full_loads_lost: None,
                    lines_lost: None,
                }
            }
        })
        .collect();
    EnumeratedSequence {
        sequence: s.names(),
        stages,
        value: s.value,
    }
}

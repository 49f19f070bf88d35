//! The [`Policy`] trait and the base policies: [`Noop`], [`LoadShedding`], [`Islanding`]
//! (next level) and [`IslandingTo`] (straight to level k).

use std::fmt;
use std::sync::Arc;

use grid_model::dynamics::event::ActionKind;
use grid_model::dynamics::grid::NetworkStatus;
use grid_model::dynamics::sim::Simulation;
use grid_model::Case;

use crate::error::PolicyError;
use crate::islanding::IslandingLevels;

/// What a policy sees: the case the simulation was built from and the running simulation.
#[derive(Clone, Copy)]
pub struct PolicyInput<'a> {
    /// The steady-state case (load buses and demands, branch list).
    pub case: &'a Case,
    /// The simulation, read-only.
    pub sim: &'a Simulation,
}

/// Memory the policies keep between dispatch times. Small and `Clone`: it belongs in every
/// MDP state snapshot, and one value is shared by all policies of a run, so that switching
/// between `LS` and `I` keeps the islanding level reached.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PolicyMemory {
    /// Islanding levels applied so far (0 = none).
    pub islanding_level: usize,
}

/// A policy's answer at a dispatch time.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// Apply these actions now. Empty means no action is needed (the no-op, nothing left to
    /// shed, or every branch of the next cut set already open).
    Act(Vec<ActionKind>),
    /// The policy has nothing it could do at all (no further islanding level: the paper's
    /// I*). The memory is left unchanged; a policy-switching engine treats the policy as
    /// inadmissible here.
    Unavailable,
}

impl Decision {
    /// The actions, or `None` when unavailable.
    pub fn actions(&self) -> Option<&[ActionKind]> {
        match self {
            Decision::Act(a) => Some(a),
            Decision::Unavailable => None,
        }
    }
}

/// A remedial action policy: maps the current simulation state (and the shared
/// [`PolicyMemory`]) to actions. Object-safe; `Box<dyn Policy>` is `Clone`.
pub trait Policy: Send + Sync + fmt::Debug {
    /// Display name: `noop`, `LS`, `LS(0.2)`, `I`.
    fn name(&self) -> String;

    /// The decision in the current state. Updates `memory` when it acts.
    fn decide(
        &self,
        input: &PolicyInput<'_>,
        memory: &mut PolicyMemory,
    ) -> Result<Decision, PolicyError>;

    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn Policy>;
}

impl Clone for Box<dyn Policy> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Protection only: never acts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Noop;

impl Policy for Noop {
    fn name(&self) -> String {
        "noop".into()
    }

    fn decide(&self, _: &PolicyInput<'_>, _: &mut PolicyMemory) -> Result<Decision, PolicyError> {
        Ok(Decision::Act(Vec::new()))
    }

    fn clone_box(&self) -> Box<dyn Policy> {
        Box::new(*self)
    }
}

/// Traditional under-voltage load shedding (paper Eq. 1): every operating, controllable
/// load is reduced by the ratio R of its current demand, so the operating total becomes
/// `Σ L_k · (1 − R)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadShedding {
    ratio: f64,
}

impl LoadShedding {
    /// Default shedding ratio R = 0.10 (see docs/ras-policies.md: with the paper's Table 2,
    /// the first LS stage keeps 5224 MVA of the ≈5865 MVA left after bus 20's load is lost,
    /// i.e. R ≈ 0.11; 0.10 is also the usual size of one UVLS step).
    pub const DEFAULT_RATIO: f64 = 0.10;

    /// Load shedding by `ratio`; errors unless 0 < ratio < 1.
    pub fn new(ratio: f64) -> Result<Self, PolicyError> {
        if ratio.is_finite() && ratio > 0.0 && ratio < 1.0 {
            Ok(LoadShedding { ratio })
        } else {
            Err(PolicyError::InvalidParameter {
                policy: "LS".into(),
                message: format!("ratio R = {ratio} must satisfy 0 < R < 1"),
            })
        }
    }

    /// The shedding ratio R.
    pub fn ratio(&self) -> f64 {
        self.ratio
    }
}

impl Default for LoadShedding {
    fn default() -> Self {
        LoadShedding {
            ratio: Self::DEFAULT_RATIO,
        }
    }
}

/// Name of load shedding at `ratio`: `LS` at the default ratio, `LS(R)` otherwise.
pub(crate) fn ls_name(ratio: f64) -> String {
    if ratio == LoadShedding::DEFAULT_RATIO {
        "LS".into()
    } else {
        format!("LS({ratio})")
    }
}

/// Checks that the simulation's status has one entry per case load, bus and branch.
pub(crate) fn check_shapes(
    policy: &str,
    case: &Case,
    st: &NetworkStatus,
) -> Result<(), PolicyError> {
    if st.load_scale.len() != case.loads.len()
        || st.bus_live.len() != case.buses.len()
        || st.branch_on.len() != case.branches.len()
    {
        return Err(PolicyError::CaseMismatch {
            policy: policy.into(),
            message: format!(
                "simulation has {} loads, {} buses, {} branches; case has {}, {}, {}",
                st.load_scale.len(),
                st.bus_live.len(),
                st.branch_on.len(),
                case.loads.len(),
                case.buses.len(),
                case.branches.len()
            ),
        });
    }
    Ok(())
}

/// Whether case load `k` is operating: in service, scale > 0, on an energised bus, with
/// non-zero demand. Every load counts as controllable (the case data carry no flag).
pub fn load_is_operating(case: &Case, status: &NetworkStatus, k: usize) -> bool {
    let Some(load) = case.loads.get(k) else {
        return false;
    };
    let scale = status.load_scale.get(k).copied().unwrap_or(0.0);
    load.in_service
        && scale > 0.0
        && status.bus_live.get(load.bus).copied().unwrap_or(false)
        && nominal_mva(case, k) > 0.0
}

/// Nominal apparent demand of case load `k` at 1 pu voltage and scale 1, MVA.
pub(crate) fn nominal_mva(case: &Case, k: usize) -> f64 {
    let l = &case.loads[k];
    l.p_at(1.0).hypot(l.q_at(1.0)) * case.base_mva
}

/// Operational load: Σ over operating loads of |S_k(1 pu)| × scale, MVA (the paper's L).
pub fn operational_load_mva(case: &Case, status: &NetworkStatus) -> f64 {
    (0..case.loads.len())
        .filter(|&k| load_is_operating(case, status, k))
        .map(|k| nominal_mva(case, k) * status.load_scale[k])
        .sum()
}

impl Policy for LoadShedding {
    fn name(&self) -> String {
        ls_name(self.ratio)
    }

    fn decide(
        &self,
        input: &PolicyInput<'_>,
        _: &mut PolicyMemory,
    ) -> Result<Decision, PolicyError> {
        let st = input.sim.dae().status();
        check_shapes(&self.name(), input.case, st)?;
        let actions = (0..input.case.loads.len())
            .filter(|&k| load_is_operating(input.case, st, k))
            .map(|k| ActionKind::LoadScale {
                load: k,
                scale: st.load_scale[k] * (1.0 - self.ratio),
            })
            .collect();
        Ok(Decision::Act(actions))
    }

    fn clone_box(&self) -> Box<dyn Policy> {
        Box::new(*self)
    }
}

/// Islanding to the next pre-computed level: opens every branch of the cut sets up to that
/// level that is still in service. Beyond the last level it is [`Decision::Unavailable`].
#[derive(Debug, Clone)]
pub struct Islanding {
    levels: Arc<IslandingLevels>,
}

impl Islanding {
    /// Islanding with these levels (shared, so clones are cheap).
    pub fn new(levels: Arc<IslandingLevels>) -> Self {
        Islanding { levels }
    }

    /// The levels.
    pub fn levels(&self) -> &IslandingLevels {
        &self.levels
    }
}

impl Policy for Islanding {
    fn name(&self) -> String {
        "I".into()
    }

    fn decide(
        &self,
        input: &PolicyInput<'_>,
        memory: &mut PolicyMemory,
    ) -> Result<Decision, PolicyError> {
        let level = memory.islanding_level;
        if level >= self.levels.levels.len() {
            return Ok(Decision::Unavailable);
        }
        let st = input.sim.dae().status();
        check_shapes("I", input.case, st)?;
        let actions = open_levels("I", &self.levels, level + 1, st)?;
        memory.islanding_level = level + 1;
        Ok(Decision::Act(actions))
    }

    fn clone_box(&self) -> Box<dyn Policy> {
        Box::new(self.clone())
    }
}

/// `Branch` opening actions for every still-in-service branch of the cut sets of levels
/// `1..=upto`; a cut branch the simulation does not have is a [`PolicyError::CaseMismatch`].
fn open_levels(
    policy: &str,
    levels: &IslandingLevels,
    upto: usize,
    st: &NetworkStatus,
) -> Result<Vec<ActionKind>, PolicyError> {
    let mut actions = Vec::new();
    for lv in &levels.levels[..upto.min(levels.levels.len())] {
        for &k in &lv.cut_branches {
            match st.branch_on.get(k) {
                Some(true) => actions.push(ActionKind::Branch {
                    branch: k,
                    in_service: false,
                }),
                Some(false) => {}
                None => {
                    return Err(PolicyError::CaseMismatch {
                        policy: policy.into(),
                        message: format!("cut branch index {k} is not in the simulation"),
                    })
                }
            }
        }
    }
    Ok(actions)
}

/// Islanding straight to level k (`I1`, `I2`, …): opens every still-in-service branch of the
/// cut sets of levels 1..=k and sets the memory's level to k. [`Decision::Unavailable`] once
/// the memory's level is k or more (the islands are already that fine or finer).
#[derive(Debug, Clone)]
pub struct IslandingTo {
    levels: Arc<IslandingLevels>,
    level: usize,
}

impl IslandingTo {
    /// Islanding to `level` (1-based); errors unless 1 ≤ level ≤ the number of levels.
    pub fn new(levels: Arc<IslandingLevels>, level: usize) -> Result<Self, PolicyError> {
        let n = levels.levels.len();
        if level == 0 || level > n {
            return Err(PolicyError::InvalidParameter {
                policy: format!("I{level}"),
                message: format!("level {level} does not exist: the case has {n} level(s)"),
            });
        }
        Ok(IslandingTo { levels, level })
    }

    /// The target level k (1-based).
    pub fn level(&self) -> usize {
        self.level
    }
}

impl Policy for IslandingTo {
    fn name(&self) -> String {
        format!("I{}", self.level)
    }

    fn decide(
        &self,
        input: &PolicyInput<'_>,
        memory: &mut PolicyMemory,
    ) -> Result<Decision, PolicyError> {
        if memory.islanding_level >= self.level {
            return Ok(Decision::Unavailable);
        }
        let st = input.sim.dae().status();
        check_shapes(&self.name(), input.case, st)?;
        let actions = open_levels(&self.name(), &self.levels, self.level, st)?;
        memory.islanding_level = self.level;
        Ok(Decision::Act(actions))
    }

    fn clone_box(&self) -> Box<dyn Policy> {
        Box::new(self.clone())
    }
}

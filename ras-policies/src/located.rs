//! [`LocatedLoadShedding`] (`LSV(R)`): load shedding only where the voltage is low.

use grid_model::dynamics::event::ActionKind;
use grid_model::dynamics::grid::NetworkStatus;
use grid_model::dynamics::sim::Simulation;
use grid_model::Case;
use relays::settings::BandSettings;

use crate::error::PolicyError;
use crate::policy::{check_shapes, load_is_operating, Decision, Policy, PolicyInput, PolicyMemory};

/// Located under-voltage load shedding: every operating load on an energised bus that is
/// below the band (|V| < `vmin`) or within `hops` in-service branches of such a bus has its
/// demand cut by the ratio R (`scale ← scale·(1 − R)`). Buses above the band are never shed
/// (shedding load raises voltage), and the neighbourhood never crosses an open branch, so it
/// stays inside the violating island. With no bus below the band it acts with no actions.
#[derive(Debug, Clone, PartialEq)]
pub struct LocatedLoadShedding {
    ratio: f64,
    band: BandSettings,
    hops: usize,
}

impl LocatedLoadShedding {
    /// Default ratio R = 0.10: one stage of a local UVLS relay (utility schedules shed
    /// 5–10 % of the local load per stage), the same step as `LS`.
    pub const DEFAULT_RATIO: f64 = 0.10;
    /// Default neighbourhood: buses one in-service branch away from a low bus.
    pub const DEFAULT_HOPS: usize = 1;

    /// Located shedding by `ratio` on the default band (0.9–1.12 pu) and neighbourhood;
    /// errors unless 0 < ratio < 1.
    pub fn new(ratio: f64) -> Result<Self, PolicyError> {
        if !(ratio.is_finite() && ratio > 0.0 && ratio < 1.0) {
            return Err(PolicyError::InvalidParameter {
                policy: "LSV".into(),
                message: format!("ratio R = {ratio} must satisfy 0 < R < 1"),
            });
        }
        Ok(LocatedLoadShedding {
            ratio,
            band: BandSettings::default(),
            hops: Self::DEFAULT_HOPS,
        })
    }

    /// The same policy on another voltage band (the engine's, e.g. from relay settings);
    /// errors unless 0 ≤ vmin < vmax, both finite.
    pub fn with_band(mut self, band: BandSettings) -> Result<Self, PolicyError> {
        let ok = band.vmin_pu.is_finite()
            && band.vmax_pu.is_finite()
            && band.vmin_pu >= 0.0
            && band.vmin_pu < band.vmax_pu;
        if !ok {
            return Err(PolicyError::InvalidParameter {
                policy: self.name(),
                message: format!(
                    "band {}–{} pu must satisfy 0 ≤ vmin < vmax",
                    band.vmin_pu, band.vmax_pu
                ),
            });
        }
        self.band = band;
        Ok(self)
    }

    /// The same policy with a neighbourhood of `hops` branches (0 = the low buses only).
    pub fn with_hops(mut self, hops: usize) -> Self {
        self.hops = hops;
        self
    }

    /// The shedding ratio R.
    pub fn ratio(&self) -> f64 {
        self.ratio
    }

    /// The voltage band.
    pub fn band(&self) -> &BandSettings {
        &self.band
    }

    /// The neighbourhood size in branches.
    pub fn hops(&self) -> usize {
        self.hops
    }

    /// Per bus: whether its loads are shed (energised, not above the band, and within
    /// `hops` in-service branches of an energised bus below the band). A simulation of
    /// another case is [`PolicyError::CaseMismatch`].
    pub fn shed_buses(&self, case: &Case, sim: &Simulation) -> Result<Vec<bool>, PolicyError> {
        let st = sim.dae().status();
        check_shapes(&self.name(), case, st)?;
        let vm: Vec<f64> = (0..st.bus_live.len()).map(|b| sim.bus_vm(b)).collect();
        let mut near: Vec<bool> = (0..vm.len())
            .map(|b| st.bus_live[b] && vm[b].is_finite() && vm[b] < self.band.vmin_pu)
            .collect();
        for _ in 0..self.hops {
            near = widen(case, st, &near);
        }
        for (b, n) in near.iter_mut().enumerate() {
            *n &= st.bus_live[b] && vm[b].is_finite() && vm[b] <= self.band.vmax_pu;
        }
        Ok(near)
    }
}

/// `near` plus every bus one in-service branch (both ends connected) away from it.
fn widen(case: &Case, st: &NetworkStatus, near: &[bool]) -> Vec<bool> {
    let mut out = near.to_vec();
    for (k, br) in case.branches.iter().enumerate() {
        let (f, t) = (br.from, br.to);
        if !(st.branch_on[k] && st.bus_on[f] && st.bus_on[t]) {
            continue;
        }
        out[t] |= near[f];
        out[f] |= near[t];
    }
    out
}

impl Default for LocatedLoadShedding {
    fn default() -> Self {
        LocatedLoadShedding {
            ratio: Self::DEFAULT_RATIO,
            band: BandSettings::default(),
            hops: Self::DEFAULT_HOPS,
        }
    }
}

/// Whether case load `k` sits on a bus marked in `shed`.
fn on_shed_bus(case: &Case, shed: &[bool], k: usize) -> bool {
    case.loads
        .get(k)
        .and_then(|l| shed.get(l.bus))
        .copied()
        .unwrap_or(false)
}

/// Name of located shedding at `ratio`: `LSV` at the default ratio, `LSV(R)` otherwise.
pub(crate) fn lsv_name(ratio: f64) -> String {
    if ratio == LocatedLoadShedding::DEFAULT_RATIO {
        "LSV".into()
    } else {
        format!("LSV({ratio})")
    }
}

impl Policy for LocatedLoadShedding {
    fn name(&self) -> String {
        lsv_name(self.ratio)
    }

    fn decide(
        &self,
        input: &PolicyInput<'_>,
        _: &mut PolicyMemory,
    ) -> Result<Decision, PolicyError> {
        let st = input.sim.dae().status();
        let shed = self.shed_buses(input.case, input.sim)?;
        let actions = (0..input.case.loads.len())
            .filter(|&k| on_shed_bus(input.case, &shed, k) && load_is_operating(input.case, st, k))
            .map(|k| ActionKind::LoadScale {
                load: k,
                scale: st.load_scale[k] * (1.0 - self.ratio),
            })
            .collect();
        Ok(Decision::Act(actions))
    }

    fn clone_box(&self) -> Box<dyn Policy> {
        Box::new(self.clone())
    }
}

//! [`GeneratorRejection`] (`GR`): trips one unit in an over-frequency or over-voltage island.

use grid_model::dynamics::event::ActionKind;
use grid_model::dynamics::sim::Simulation;
use grid_model::Case;
use relays::settings::BandSettings;

use crate::error::PolicyError;
use crate::policy::{check_shapes, load_is_operating, Decision, Policy, PolicyInput, PolicyMemory};

/// What [`GeneratorRejection`] measures in one energised island.
#[derive(Debug, Clone, PartialEq)]
pub struct IslandState {
    /// Island number (as in `sim.dae().islands()`).
    pub island: u32,
    /// Centre-of-inertia frequency minus nominal, Hz (MBASE-weighted rotor speeds).
    pub excess_hz: f64,
    /// Highest energised bus voltage, pu.
    pub max_vm: f64,
    /// Σ Pm of the in-service units minus Σ P of the operating loads at their present
    /// voltage, MW.
    pub surplus_mw: f64,
    /// In-service units: (generator index, Pm in MW), by generator index.
    pub units: Vec<(usize, f64)>,
}

/// Generator rejection: in the island with the largest over-frequency (COI frequency more
/// than `overfrequency_hz` above nominal) or, when none is over-frequency, the largest
/// over-voltage (a bus above `band.vmax_pu`), trips the in-service unit whose mechanical
/// power Pm is closest to the island's surplus Σ Pm − Σ P_load. An island's last unit is
/// never tripped, nor a unit with Pm ≤ 0. [`Decision::Unavailable`] when no island
/// qualifies: tripping a unit in a balanced island is never a remedy.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratorRejection {
    overfrequency_hz: f64,
    band: BandSettings,
}

impl GeneratorRejection {
    /// Default over-frequency threshold above nominal, Hz (60.5 Hz on a 60 Hz system: above
    /// governor dead bands and normal excursions, well below the 61.8 Hz over-speed trip).
    pub const DEFAULT_OVERFREQUENCY_HZ: f64 = 0.5;

    /// Generator rejection with an over-frequency threshold (Hz above nominal, > 0) and an
    /// over-voltage bound (`band.vmax_pu`, > 0).
    pub fn new(overfrequency_hz: f64, band: BandSettings) -> Result<Self, PolicyError> {
        let bad = |message: String| PolicyError::InvalidParameter {
            policy: "GR".into(),
            message,
        };
        if !(overfrequency_hz.is_finite() && overfrequency_hz > 0.0) {
            return Err(bad(format!(
                "over-frequency threshold {overfrequency_hz} Hz must be > 0"
            )));
        }
        if !(band.vmax_pu.is_finite() && band.vmax_pu > 0.0) {
            return Err(bad(format!("vmax {} pu must be > 0", band.vmax_pu)));
        }
        Ok(GeneratorRejection {
            overfrequency_hz,
            band,
        })
    }

    /// The over-frequency threshold above nominal, Hz.
    pub fn overfrequency_hz(&self) -> f64 {
        self.overfrequency_hz
    }

    /// The band whose upper bound is the over-voltage threshold.
    pub fn band(&self) -> &BandSettings {
        &self.band
    }

    /// The island GR acts on and the unit it trips, if any, in the simulation's state.
    pub fn choose(
        &self,
        case: &Case,
        sim: &Simulation,
    ) -> Result<Option<(IslandState, usize)>, PolicyError> {
        let states = island_states(case, sim)?;
        Ok(self.pick(&states).map(|(s, g)| (s.clone(), g)))
    }

    /// The selection rule on measured island states: the island (largest over-frequency,
    /// else largest over-voltage, among islands with two or more units and one with Pm > 0)
    /// and the generator index of its unit with Pm > 0 closest to the surplus.
    pub fn pick<'a>(&self, states: &'a [IslandState]) -> Option<(&'a IslandState, usize)> {
        let candidates = || {
            states
                .iter()
                .filter(|s| s.units.len() >= 2 && s.units.iter().any(|&(_, pm)| pm > 0.0))
        };
        let over_f = candidates()
            .filter(|s| s.excess_hz > self.overfrequency_hz)
            .max_by(|a, b| a.excess_hz.total_cmp(&b.excess_hz));
        let over_v = || {
            candidates()
                .filter(|s| s.max_vm > self.band.vmax_pu)
                .max_by(|a, b| a.max_vm.total_cmp(&b.max_vm))
        };
        let island = over_f.or_else(over_v)?;
        // `min_by` keeps the first of equals: the lowest generator index.
        let unit = island
            .units
            .iter()
            .filter(|&&(_, pm)| pm > 0.0)
            .min_by(|a, b| {
                let da = (a.1 - island.surplus_mw).abs();
                let db = (b.1 - island.surplus_mw).abs();
                da.total_cmp(&db)
            })?;
        Some((island, unit.0))
    }
}

impl Default for GeneratorRejection {
    fn default() -> Self {
        GeneratorRejection {
            overfrequency_hz: Self::DEFAULT_OVERFREQUENCY_HZ,
            band: BandSettings::default(),
        }
    }
}

/// Running sums of one island while [`island_states`] scans the simulation.
#[derive(Debug, Clone)]
struct Acc {
    /// Σ MBASE of the units.
    mbase: f64,
    /// Σ MBASE·ω.
    mbase_omega: f64,
    /// Highest bus |V|, pu.
    max_vm: f64,
    /// Σ P of the operating loads, MW.
    load_mw: f64,
    /// (generator, Pm MW).
    units: Vec<(usize, f64)>,
}

/// Per energised island with at least one in-service unit: frequency excess, highest
/// voltage, surplus and units. Machines with a non-finite speed or Pm and buses with a
/// non-finite voltage are skipped. A simulation of another case is
/// [`PolicyError::CaseMismatch`].
pub fn island_states(case: &Case, sim: &Simulation) -> Result<Vec<IslandState>, PolicyError> {
    let dae = sim.dae();
    let st = dae.status();
    check_shapes("GR", case, st)?;
    let of_bus = &dae.islands().of_bus;
    let island_of = |b: usize| of_bus.get(b).copied().flatten().map(|i| i as usize);
    let live = |b: usize| st.bus_live.get(b).copied().unwrap_or(false);
    let empty = Acc {
        mbase: 0.0,
        mbase_omega: 0.0,
        max_vm: f64::NEG_INFINITY,
        load_mw: 0.0,
        units: Vec::new(),
    };
    let mut acc = vec![empty; dae.islands().count];
    for (d, m) in sim.machines() {
        let (omega, pm) = (sim.var(m.omega), sim.var(m.pm) * m.mbase);
        let Some(i) = island_of(m.bus).filter(|_| sim.device_on(d) && live(m.bus)) else {
            continue;
        };
        if omega.is_finite() && pm.is_finite() && m.mbase > 0.0 {
            acc[i].mbase += m.mbase;
            acc[i].mbase_omega += m.mbase * omega;
            acc[i].units.push((m.generator, pm));
        }
    }
    for b in (0..st.bus_live.len()).filter(|&b| live(b)) {
        let vm = sim.bus_vm(b);
        if let (Some(i), true) = (island_of(b), vm.is_finite()) {
            acc[i].max_vm = acc[i].max_vm.max(vm);
        }
    }
    for (k, load) in case.loads.iter().enumerate() {
        let vm = sim.bus_vm(load.bus);
        let operating = load_is_operating(case, st, k) && vm.is_finite();
        if let (true, Some(i)) = (operating, island_of(load.bus)) {
            acc[i].load_mw += load.p_at(vm) * st.load_scale[k] * case.base_mva;
        }
    }
    for a in &mut acc {
        a.units.sort_by_key(|u| u.0);
    }
    let f0 = nominal_hz(sim, case);
    let states = acc
        .into_iter()
        .enumerate()
        .filter(|(_, a)| a.mbase > 0.0)
        .map(|(i, a)| IslandState {
            island: i as u32,
            excess_hz: (a.mbase_omega / a.mbase - 1.0) * f0,
            max_vm: a.max_vm,
            surplus_mw: a.units.iter().map(|u| u.1).sum::<f64>() - a.load_mw,
            units: a.units,
        })
        .collect();
    Ok(states)
}

/// Nominal frequency, Hz: the simulation's, else the case's, else 60.
fn nominal_hz(sim: &Simulation, case: &Case) -> f64 {
    [sim.dae().meta().f_nominal, case.freq_hz]
        .into_iter()
        .find(|f| f.is_finite() && *f > 0.0)
        .unwrap_or(60.0)
}

impl Policy for GeneratorRejection {
    fn name(&self) -> String {
        "GR".into()
    }

    fn decide(
        &self,
        input: &PolicyInput<'_>,
        _: &mut PolicyMemory,
    ) -> Result<Decision, PolicyError> {
        Ok(match self.choose(input.case, input.sim)? {
            Some((_, generator)) => Decision::Act(vec![ActionKind::GenTrip { generator }]),
            None => Decision::Unavailable,
        })
    }

    fn clone_box(&self) -> Box<dyn Policy> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn island(island: u32, excess_hz: f64, max_vm: f64, surplus_mw: f64) -> IslandState {
        IslandState {
            island,
            excess_hz,
            max_vm,
            surplus_mw,
            units: vec![
                (10 * island as usize, 100.0),
                (10 * island as usize + 1, 300.0),
            ],
        }
    }

    fn pick(states: &[IslandState]) -> Option<(u32, usize)> {
        GeneratorRejection::default()
            .pick(states)
            .map(|(s, g)| (s.island, g))
    }

    #[test]
    fn over_frequency_comes_first_then_over_voltage() {
        let hot = island(1, 0.8, 1.0, 250.0);
        let hotter = island(2, 1.2, 1.0, 50.0);
        let high_v = island(3, 0.0, 1.2, 0.0);
        assert_eq!(
            pick(&[hot.clone(), hotter.clone(), high_v.clone()]),
            Some((2, 20))
        );
        assert_eq!(pick(&[hot.clone(), high_v.clone()]), Some((1, 11)));
        assert_eq!(
            pick(&[high_v.clone(), island(4, 0.0, 1.15, 0.0)]),
            Some((3, 30))
        );
        // Within the band and below 0.5 Hz: nothing to do.
        assert_eq!(pick(&[island(5, 0.4, 1.1, 500.0)]), None);
    }

    #[test]
    fn unit_closest_to_the_surplus_never_the_last_nor_a_condenser() {
        // Surplus 190 MW: 100 MW (90 off) beats 300 MW (110 off); surplus ≤ 0: smallest.
        assert_eq!(pick(&[island(1, 1.0, 1.0, 190.0)]), Some((1, 10)));
        assert_eq!(pick(&[island(1, 1.0, 1.0, 210.0)]), Some((1, 11)));
        assert_eq!(pick(&[island(1, 1.0, 1.0, -50.0)]), Some((1, 10)));
        let mut alone = island(1, 2.0, 1.3, 500.0);
        alone.units.truncate(1);
        assert_eq!(pick(&[alone]), None);
        let mut condenser = island(1, 1.0, 1.0, 0.0);
        condenser.units[0].1 = 0.0;
        assert_eq!(pick(&[condenser]), Some((1, 11)));
    }
}

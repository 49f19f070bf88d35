//! Load shedding relays: under-voltage (per load, on its bus voltage) and under-frequency
//! (per load, in stages, on its island's centre-of-inertia frequency).

use crate::relay::{PickupTimer, Relay, RelayKind, Trip, TripTarget};
use crate::sample::{GridInfo, Sample};
use crate::settings::{UflsSettings, UvlsSettings};

/// Smallest load scale still counted as connected.
const SCALE_EPS: f64 = 1e-9;

/// Whether load `k` still draws power on an energised bus.
fn load_alive(grid: &GridInfo, s: &Sample, k: usize) -> bool {
    let l = &grid.loads[k];
    l.s_mva > 0.0 && s.bus_live[l.bus] && s.load_scale[k] > SCALE_EPS
}

/// Under-voltage load shedding.
#[derive(Debug, Clone, PartialEq)]
pub struct Uvls {
    settings: UvlsSettings,
    timers: Vec<PickupTimer>,
}

impl Uvls {
    /// One relay per load of `grid`.
    pub fn new(settings: &UvlsSettings, grid: &GridInfo) -> Self {
        Uvls {
            settings: settings.clone(),
            timers: vec![PickupTimer::default(); grid.loads.len()],
        }
    }

    /// One step of load `k`'s relay at voltage `vm` with remaining scale `scale`: the
    /// fraction of the initial demand to shed, if it operates.
    pub fn step(&mut self, k: usize, vm: f64, scale: f64, dt: f64) -> Option<f64> {
        let st = &self.settings;
        let below = vm < st.threshold_pu;
        if !self.timers[k].update(below, dt, st.delay_s) {
            return None;
        }
        self.timers[k].reset();
        Some(if st.whole_load {
            scale
        } else {
            st.step_fraction.min(scale)
        })
    }
}

impl Relay for Uvls {
    fn evaluate(&mut self, grid: &GridInfo, s: &Sample, dt: f64, trips: &mut Vec<Trip>) {
        for k in 0..self.timers.len() {
            if !load_alive(grid, s, k) {
                self.timers[k].reset();
                continue;
            }
            let vm = s.bus_vm[grid.loads[k].bus];
            if let Some(fraction) = self.step(k, vm, s.load_scale[k], dt) {
                trips.push(Trip {
                    target: TripTarget::ShedLoad { load: k, fraction },
                    relay: RelayKind::Uvls,
                    value: vm,
                });
            }
        }
    }
}

/// Under-frequency load shedding.
#[derive(Debug, Clone, PartialEq)]
pub struct Ufls {
    settings: UflsSettings,
    /// Per (load, stage): timer.
    timers: Vec<PickupTimer>,
    /// Per (load, stage): the stage has operated.
    fired: Vec<bool>,
}

impl Ufls {
    /// One relay per load of `grid`, each with every stage.
    pub fn new(settings: &UflsSettings, grid: &GridInfo) -> Self {
        let n = grid.loads.len() * settings.steps.len();
        Ufls {
            settings: settings.clone(),
            timers: vec![PickupTimer::default(); n],
            fired: vec![false; n],
        }
    }

    /// One step of load `k`'s relay at frequency `hz` with remaining scale `scale`:
    /// the fraction of the initial demand to shed (sum over stages operating now).
    pub fn step(&mut self, k: usize, hz: f64, scale: f64, dt: f64) -> Option<f64> {
        let n_st = self.settings.steps.len();
        let mut shed = 0.0;
        for (j, st) in self.settings.steps.iter().enumerate() {
            let i = k * n_st + j;
            if self.fired[i] {
                continue;
            }
            if self.timers[i].update(hz < st.hz, dt, st.delay_s) {
                self.fired[i] = true;
                shed += st.fraction;
            }
        }
        (shed > 0.0).then(|| shed.min(scale))
    }
}

impl Relay for Ufls {
    fn evaluate(&mut self, grid: &GridInfo, s: &Sample, dt: f64, trips: &mut Vec<Trip>) {
        for k in 0..grid.loads.len() {
            let coi = s.coi_of_bus(grid.loads[k].bus);
            let (true, Some((omega, _))) = (load_alive(grid, s, k), coi) else {
                continue;
            };
            let hz = omega * grid.freq_hz;
            if let Some(fraction) = self.step(k, hz, s.load_scale[k], dt) {
                trips.push(Trip {
                    target: TripTarget::ShedLoad { load: k, fraction },
                    relay: RelayKind::Ufls,
                    value: hz,
                });
            }
        }
    }
}

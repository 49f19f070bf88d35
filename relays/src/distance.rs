//! Distance zone 1 (mho) at both ends of every line: the apparent impedance `V/I` seen at an
//! end lies inside the circle whose diameter is `reach·Z_line` from the origin.

use faer::c64;
use grid_model::BranchKind;

use crate::relay::{PickupTimer, Relay, RelayKind, Trip, TripTarget};
use crate::sample::{GridInfo, Sample};
use crate::settings::DistanceSettings;

/// Currents below this (pu) give no impedance measurement.
const MIN_CURRENT: f64 = 1e-6;

/// Zone-1 relays of every line.
#[derive(Debug, Clone, PartialEq)]
pub struct Distance {
    settings: DistanceSettings,
    timers: Vec<PickupTimer>,
}

/// Whether apparent impedance `z` lies inside the mho circle of diameter `reach_z`.
pub fn inside_mho(z: c64, reach_z: c64) -> bool {
    (z - reach_z * 0.5).norm() <= reach_z.norm() * 0.5
}

impl Distance {
    /// One relay pair per line of `grid`.
    pub fn new(settings: &DistanceSettings, grid: &GridInfo) -> Self {
        Distance {
            settings: settings.clone(),
            timers: vec![PickupTimer::default(); grid.branches.len()],
        }
    }

    /// Apparent impedance `V/I` of one end, pu, if the current is measurable.
    fn apparent(v: c64, i: c64) -> Option<c64> {
        (i.norm() > MIN_CURRENT).then(|| v / i)
    }
}

impl Relay for Distance {
    fn evaluate(&mut self, grid: &GridInfo, s: &Sample, dt: f64, trips: &mut Vec<Trip>) {
        for (k, br) in grid.branches.iter().enumerate() {
            if br.kind != BranchKind::Line || !s.branch_on[k] || br.z.norm() == 0.0 {
                self.timers[k].reset();
                continue;
            }
            let reach = br.z * self.settings.reach;
            let (i_f, i_t) = s.branch_i[k];
            let seen = [(s.bus_v[br.from], i_f), (s.bus_v[br.to], i_t)]
                .into_iter()
                .filter_map(|(v, i)| Self::apparent(v, i))
                .filter(|&z| inside_mho(z, reach))
                .map(|z| z.norm() / br.z.norm())
                .reduce(f64::min);
            if self.timers[k].update(seen.is_some(), dt, self.settings.delay_s) {
                self.timers[k].reset();
                trips.push(Trip {
                    target: TripTarget::Branch(k),
                    relay: RelayKind::Distance,
                    value: seen.unwrap_or(0.0),
                });
            }
        }
    }
}

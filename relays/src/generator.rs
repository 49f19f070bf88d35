//! Generator protection: loss of synchronism (|δ − δ_COI| of the machine's island beyond a
//! bound, instantaneous), over/under-speed and terminal under-voltage (definite time).

use crate::relay::{PickupTimer, Relay, RelayKind, Trip, TripTarget};
use crate::sample::{GridInfo, Sample};
use crate::settings::GeneratorSettings;

/// Protection of every machine.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratorProtection {
    settings: GeneratorSettings,
    speed: Vec<PickupTimer>,
    undervoltage: Vec<PickupTimer>,
}

/// What one machine's protection sees at a grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MachineSignals {
    /// Electrical frequency of the rotor, Hz.
    pub hz: f64,
    /// Rotor angle from the island's centre of inertia, rad.
    pub angle_from_coi: f64,
    /// Terminal voltage, pu.
    pub vt: f64,
}

impl GeneratorProtection {
    /// One relay set per machine of `grid`.
    pub fn new(settings: &GeneratorSettings, grid: &GridInfo) -> Self {
        let n = grid.machines.len();
        GeneratorProtection {
            settings: settings.clone(),
            speed: vec![PickupTimer::default(); n],
            undervoltage: vec![PickupTimer::default(); n],
        }
    }

    /// One step of machine `i`: the element that operated and its measured value.
    pub fn step(&mut self, i: usize, m: MachineSignals, dt: f64) -> Option<(RelayKind, f64)> {
        let st = &self.settings;
        let off_speed = m.hz < st.underspeed_hz || m.hz > st.overspeed_hz;
        let speed = self.speed[i].update(off_speed, dt, st.speed_delay_s);
        let uv =
            self.undervoltage[i].update(m.vt < st.undervoltage_pu, dt, st.undervoltage_delay_s);
        if m.angle_from_coi.abs() > st.loss_of_sync_rad {
            Some((RelayKind::LossOfSync, m.angle_from_coi))
        } else if speed {
            Some((RelayKind::GenSpeed, m.hz))
        } else if uv {
            Some((RelayKind::GenUndervoltage, m.vt))
        } else {
            None
        }
    }
}

impl Relay for GeneratorProtection {
    fn evaluate(&mut self, grid: &GridInfo, s: &Sample, dt: f64, trips: &mut Vec<Trip>) {
        for (i, m) in grid.machines.iter().enumerate() {
            let coi = s.coi_of_bus(m.bus);
            let (true, Some((_, delta_coi))) = (s.machine_on[i], coi) else {
                self.speed[i].reset();
                self.undervoltage[i].reset();
                continue;
            };
            let signals = MachineSignals {
                hz: s.machine_omega[i] * grid.freq_hz,
                angle_from_coi: s.machine_delta[i] - delta_coi,
                vt: s.bus_vm[m.bus],
            };
            if let Some((relay, value)) = self.step(i, signals, dt) {
                trips.push(Trip {
                    target: TripTarget::Generator(m.generator),
                    relay,
                    value,
                });
            }
        }
    }
}

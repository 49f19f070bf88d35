//! The state of the network at one instant, element by element, for drawing: which
//! branches are in the network, which buses are energised and in which island, bus
//! voltages, machines in service and the share of each load still served.

use crate::error::SwitchError;
use crate::mdp::{MdpState, World};

/// The network at one instant, per element in the case's order.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NetworkState {
    /// Time, s.
    pub t: f64,
    /// External bus numbers (to check that a drawing uses the same case).
    pub bus_number: Vec<u32>,
    /// Island of each energised bus; `None` for a de-energised bus.
    pub bus_island: Vec<Option<u32>>,
    /// Voltage magnitude of each bus, pu (0 where de-energised or not finite).
    pub bus_vm: Vec<f64>,
    /// Branch in the network (in service with both ends connected).
    pub branch_on: Vec<bool>,
    /// Generator in service on an energised bus.
    pub generator_on: Vec<bool>,
    /// Share of each load's initial demand still served (0 on a de-energised bus).
    pub load_served: Vec<f64>,
    /// The acceptable voltage band `[vmin, vmax]`, pu.
    pub band: [f64; 2],
}

impl NetworkState {
    /// Whether energised bus `b` is outside the band.
    pub fn out_of_band(&self, b: usize) -> bool {
        self.bus_island.get(b).is_some_and(Option::is_some)
            && !(self.band[0]..=self.band[1]).contains(&self.bus_vm[b])
    }
}

impl World {
    /// The network at state `s`.
    pub fn network_state(&self, s: &MdpState) -> Result<NetworkState, SwitchError> {
        let mut w = self.worker()?;
        self.restore(&mut w, s);
        let (sim, protection) = w.parts();
        let grid = protection.grid();
        let mut sample = relays::Sample::default();
        sample.fill(grid, sim);
        let case = self.case();
        let live = |b: usize| sample.bus_live.get(b).copied().unwrap_or(false);
        let generator_on = (0..case.generators.len())
            .map(
                |g| match grid.machines.iter().position(|m| m.generator == g) {
                    Some(m) => sample.machine_on[m],
                    None => case.generators[g].in_service && live(case.generators[g].bus),
                },
            )
            .collect();
        let band = &protection.settings().band;
        Ok(NetworkState {
            t: sample.t,
            bus_number: case.buses.iter().map(|b| b.number).collect(),
            bus_island: (0..case.buses.len())
                .map(|b| {
                    if live(b) {
                        sample.island.get(b).copied().flatten()
                    } else {
                        None
                    }
                })
                .collect(),
            bus_vm: (0..case.buses.len())
                .map(|b| match sample.bus_vm[b] {
                    v if live(b) && v.is_finite() => v,
                    _ => 0.0,
                })
                .collect(),
            branch_on: sample.branch_on.clone(),
            generator_on,
            load_served: case
                .loads
                .iter()
                .zip(&sample.load_scale)
                .map(|(l, &k)| {
                    if l.in_service && live(l.bus) {
                        k.max(0.0)
                    } else {
                        0.0
                    }
                })
                .collect(),
            band: [band.vmin_pu, band.vmax_pu],
        })
    }
}

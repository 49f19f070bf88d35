//! Port layouts shared by exciters and governors.

use crate::dynamics::{bus_vi, bus_vr, InitError, MachineLinks, Placement, Ports, Var};

/// Exciter ports: inputs = own states, terminal bus `Vr`, `Vi`; outputs = own `f` rows, the
/// machine's `Efd` row.
pub fn exciter_ports(n_states: usize, machine: &MachineLinks, place: Placement) -> Ports {
    let own = (0..n_states).map(|i| Var::X(place.x0 + i));
    Ports {
        inputs: own
            .clone()
            .chain([bus_vr(machine.bus), bus_vi(machine.bus)])
            .collect(),
        outputs: own.chain([machine.efd]).collect(),
    }
}

/// Governor ports: inputs = own states, the machine's `ω`; outputs = own `f` rows, the
/// machine's `Pm` row, then `extra_pm` (a second machine's `Pm` row, IEEEG1 LP shaft).
pub fn governor_ports(
    n_states: usize,
    machine: &MachineLinks,
    extra_pm: Option<Var>,
    place: Placement,
) -> Ports {
    let own = (0..n_states).map(|i| Var::X(place.x0 + i));
    Ports {
        inputs: own.clone().chain([machine.omega]).collect(),
        outputs: own.chain([machine.pm]).chain(extra_pm).collect(),
    }
}

/// An [`InitError`] for a controller of `machine`; the id is the generator index.
pub fn init_error(model: &'static str, machine: &MachineLinks, message: String) -> InitError {
    InitError {
        model,
        bus: machine.bus_number,
        id: format!("gen#{}", machine.generator),
        message,
    }
}

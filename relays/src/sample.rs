//! What relays see: static grid data ([`GridInfo`]) and the measurements of one relay-grid
//! point ([`Sample`]), filled from a simulation into reused buffers.

use faer::c64;
use grid_model::dynamics::device::Var;
use grid_model::dynamics::sim::Simulation;
use grid_model::io::dyr::DynamicData;
use grid_model::{BranchKind, Case};

/// Static data of one branch.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchInfo {
    /// From bus index.
    pub from: usize,
    /// To bus index.
    pub to: usize,
    /// Readable name `from-to(ckt)` with external bus numbers.
    pub name: String,
    /// Line or transformer.
    pub kind: BranchKind,
    /// Series impedance, pu.
    pub z: c64,
    /// Ratings A, B, C, MVA (0 = none).
    pub rates: [f64; 3],
}

/// Static data of one load.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadInfo {
    /// Bus index.
    pub bus: usize,
    /// Readable name `bus(id)`.
    pub name: String,
    /// Nominal apparent demand |P + jQ| at 1 pu, MVA (0 when out of service in the case).
    pub s_mva: f64,
}

/// Static data of one machine.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineInfo {
    /// Device index in the grid DAE.
    pub device: usize,
    /// Generator index in the case.
    pub generator: usize,
    /// Terminal bus index.
    pub bus: usize,
    /// Readable name `bus(id)`.
    pub name: String,
    /// Rotor angle variable.
    pub delta: Var,
    /// Rotor speed variable.
    pub omega: Var,
    /// Centre-of-inertia weight H·MBASE (MW·s), or MBASE when H is unknown.
    pub weight: f64,
}

/// Static data every relay and metric needs, built once per simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct GridInfo {
    /// System base, MVA.
    pub base_mva: f64,
    /// Nominal frequency, Hz.
    pub freq_hz: f64,
    /// External bus numbers.
    pub bus_number: Vec<u32>,
    /// Branches.
    pub branches: Vec<BranchInfo>,
    /// Loads.
    pub loads: Vec<LoadInfo>,
    /// Machines.
    pub machines: Vec<MachineInfo>,
    /// Energised buses at the start.
    pub bus_live0: Vec<bool>,
    /// Branches in the network at the start.
    pub branch_on0: Vec<bool>,
}

impl GridInfo {
    /// Collects the static data of `case` simulated by `sim`. `dyn_data` supplies the
    /// machines' inertia H for the centre of inertia (MBASE weights without it).
    pub fn new(case: &Case, sim: &Simulation, dyn_data: Option<&DynamicData>) -> Self {
        let num = |b: usize| case.buses.get(b).map_or(0, |bus| bus.number);
        let branches = case
            .branches
            .iter()
            .map(|br| BranchInfo {
                from: br.from,
                to: br.to,
                name: format!("{}-{}({})", num(br.from), num(br.to), br.ckt.trim()),
                kind: br.kind,
                z: c64::new(br.r, br.x),
                rates: [br.rate_a, br.rate_b, br.rate_c],
            })
            .collect();
        let loads = case
            .loads
            .iter()
            .map(|l| {
                let (p, q) = (l.p_at(1.0), l.q_at(1.0));
                LoadInfo {
                    bus: l.bus,
                    name: format!("{}({})", num(l.bus), l.id.trim()),
                    s_mva: if l.in_service {
                        p.hypot(q) * case.base_mva
                    } else {
                        0.0
                    },
                }
            })
            .collect();
        let machines = sim
            .machines()
            .map(|(device, m)| {
                let h = dyn_data.and_then(|d| inertia(d, m.generator));
                let id = case.generators.get(m.generator).map_or("", |g| g.id.trim());
                MachineInfo {
                    device,
                    generator: m.generator,
                    bus: m.bus,
                    name: format!("{}({id})", m.bus_number),
                    delta: m.delta,
                    omega: m.omega,
                    weight: h.map_or(m.mbase, |h| h * m.mbase),
                }
            })
            .collect();
        let n_br = case.branches.len();
        GridInfo {
            base_mva: case.base_mva,
            freq_hz: if case.freq_hz > 0.0 {
                case.freq_hz
            } else {
                60.0
            },
            bus_number: case.buses.iter().map(|b| b.number).collect(),
            branches,
            loads,
            machines,
            bus_live0: sim.dae().status().bus_live.clone(),
            branch_on0: (0..n_br)
                .map(|k| sim.dae().ybus().branch_status(k))
                .collect(),
        }
    }

    /// Total nominal demand of the loads in service at the start, MVA.
    pub fn total_load_mva(&self) -> f64 {
        self.loads.iter().map(|l| l.s_mva).sum()
    }
}

/// Inertia constant H (s, on MBASE) of generator `g`'s machine record, if any
/// (CON positions of PSS/E GENROU, GENSAL and GENCLS).
fn inertia(d: &DynamicData, g: usize) -> Option<f64> {
    d.records
        .iter()
        .filter(|r| r.supported && r.generator == Some(g))
        .find_map(|r| {
            let pos = match r.model.as_str() {
                "GENROU" => 4,
                "GENSAL" => 3,
                "GENCLS" => 0,
                _ => return None,
            };
            r.cons().get(pos).copied().filter(|h| *h > 0.0)
        })
}

/// Measurements at one relay-grid point. Public fields so that relay logic can be tested
/// on synthetic signals.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Bus voltage magnitudes, pu.
    pub bus_vm: Vec<f64>,
    /// Bus voltage phasors, pu.
    pub bus_v: Vec<c64>,
    /// Bus energised.
    pub bus_live: Vec<bool>,
    /// Island of each bus.
    pub island: Vec<Option<u32>>,
    /// Branch in the network (in service with both ends connected).
    pub branch_on: Vec<bool>,
    /// Currents into each branch at its (from, to) ends, pu.
    pub branch_i: Vec<(c64, c64)>,
    /// Per machine (order of [`GridInfo::machines`]): in service on an energised bus.
    pub machine_on: Vec<bool>,
    /// Per machine: rotor speed, pu.
    pub machine_omega: Vec<f64>,
    /// Per machine: rotor angle δ, rad.
    pub machine_delta: Vec<f64>,
    /// Per island: centre-of-inertia (speed pu, angle rad); `None` without machines.
    pub island_coi: Vec<Option<(f64, f64)>>,
    /// Per load: scale relative to the initial demand.
    pub load_scale: Vec<f64>,
    /// Per island: (Σ weight, Σ weight·ω, Σ weight·δ).
    coi_sum: Vec<[f64; 3]>,
}

impl Sample {
    /// Fills the sample from the simulation's current state (buffers are reused).
    pub fn fill(&mut self, grid: &GridInfo, sim: &Simulation) {
        let status = sim.dae().status();
        let n_bus = grid.bus_number.len();
        self.t = sim.t();
        self.bus_v.resize(n_bus, c64::new(0.0, 0.0));
        self.bus_vm.resize(n_bus, 0.0);
        for b in 0..n_bus {
            self.bus_v[b] = sim.bus_voltage(b);
            self.bus_vm[b] = self.bus_v[b].norm();
        }
        self.bus_live.clone_from(&status.bus_live);
        self.island.clone_from(&sim.dae().islands().of_bus);
        let n_br = grid.branches.len();
        self.branch_on.resize(n_br, false);
        self.branch_i
            .resize(n_br, (c64::new(0.0, 0.0), c64::new(0.0, 0.0)));
        for k in 0..n_br {
            self.branch_on[k] = sim.dae().ybus().branch_status(k);
            self.branch_i[k] = sim.branch_currents(k);
        }
        let n_m = grid.machines.len();
        self.machine_on.resize(n_m, false);
        self.machine_omega.resize(n_m, 1.0);
        self.machine_delta.resize(n_m, 0.0);
        for (i, m) in grid.machines.iter().enumerate() {
            self.machine_on[i] = status.device_on[m.device] && status.bus_live[m.bus];
            self.machine_omega[i] = sim.var(m.omega);
            self.machine_delta[i] = sim.var(m.delta);
        }
        self.load_scale.clone_from(&status.load_scale);
        self.compute_coi(grid, sim.dae().islands().count);
    }

    /// Recomputes [`Sample::island_coi`] from the machine fields and islands.
    pub fn compute_coi(&mut self, grid: &GridInfo, n_islands: usize) {
        self.coi_sum.clear();
        self.coi_sum.resize(n_islands, [0.0; 3]);
        for (i, m) in grid.machines.iter().enumerate() {
            let isl = self.island.get(m.bus).copied().flatten();
            if let (true, Some(isl)) = (self.machine_on[i], isl) {
                let acc = &mut self.coi_sum[isl as usize];
                acc[0] += m.weight;
                acc[1] += m.weight * self.machine_omega[i];
                acc[2] += m.weight * self.machine_delta[i];
            }
        }
        self.island_coi.clear();
        self.island_coi.extend(
            self.coi_sum
                .iter()
                .map(|&[w, sw, sd]| (w > 0.0).then(|| (sw / w, sd / w))),
        );
    }

    /// Centre-of-inertia (speed pu, angle rad) of the island of bus `b`.
    pub fn coi_of_bus(&self, b: usize) -> Option<(f64, f64)> {
        let isl = self.island.get(b).copied().flatten()?;
        self.island_coi.get(isl as usize).copied().flatten()
    }
}

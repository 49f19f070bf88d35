//! Building the grid DAE from a case, its dynamic data and a solved power flow, and
//! initialising every device so that the run starts in equilibrium.

use faer::c64;

use super::device::{
    bus_vi, bus_vr, ConverterLinks, Device, ElectricalLinks, InitError, InitVars, MachineLinks,
    Placement,
};
use super::grid::{GridDae, GridMeta};
use super::models::genrou::{MachineInput, SwingForm};
use super::models::load::{LoadConversion, ZipLoad};
use super::registry::{self, Constructor};
use super::substitute;
use crate::case::Case;
use crate::error::GridError;
use crate::io::dyr::{DynamicData, DyrRecord};
use crate::io::ParseError;
use crate::network::{Topology, Ybus};
use crate::powerflow::PowerFlowSolution;

/// How power-flow loads are represented in dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LoadModel {
    /// Every part of every load becomes a constant admittance at its power-flow voltage
    /// (the default, as ANDES and PSS/E without CONL do).
    #[default]
    ConstantImpedance,
    /// PSS/E CONL-style split of the constant-power part into constant current, constant
    /// admittance and constant power, with low-voltage blending below PQBRAK.
    Conl(LoadConversion),
}

/// Options of the dynamic model.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicOptions {
    /// Swing-equation form of every machine. Default PSS/E (`Pm/ω`).
    pub swing: SwingForm,
    /// Load representation. Default constant impedance.
    pub loads: LoadModel,
    /// Replace unsupported DYR models by supported ones ([`super::substitute`]). Default on.
    pub substitute: bool,
}

impl Default for DynamicOptions {
    fn default() -> Self {
        DynamicOptions {
            swing: SwingForm::default(),
            loads: LoadModel::default(),
            substitute: true,
        }
    }
}

/// Errors while building or initialising the dynamic model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A DYR record is invalid.
    #[error(transparent)]
    Record(#[from] ParseError),
    /// A device could not be initialised from the power flow.
    #[error(transparent)]
    Init(#[from] InitError),
    /// The network is unusable.
    #[error(transparent)]
    Grid(#[from] GridError),
    /// The data are inconsistent.
    #[error("{0}")]
    Invalid(String),
}

/// A built and initialised grid DAE with its starting point.
#[derive(Debug, Clone)]
pub struct BuiltModel {
    /// The DAE.
    pub dae: GridDae,
    /// Initial differential states.
    pub x0: Vec<f64>,
    /// Initial algebraic variables.
    pub y0: Vec<f64>,
    /// Notes gathered while building (skipped records, data substitutions).
    pub warnings: Vec<String>,
}

struct Builder<'a> {
    case: &'a Case,
    devices: Vec<Box<dyn Device>>,
    machine_of_gen: Vec<Option<usize>>,
    /// Per generator: its electrical control (REECA1/REECB1), if any.
    electrical_of_gen: Vec<Option<usize>>,
    dependents: Vec<Vec<usize>>,
    /// Per generator: has an exciter, a governor, a stabilizer.
    attached: Vec<[bool; 3]>,
    /// Per generator: a controller reads the machine's outputs.
    needs_outputs: Vec<bool>,
    n_x: usize,
    n_y: usize,
    warnings: Vec<String>,
    /// Per device: the record it was built from (`file:line: MODEL at bus B id ID`), which
    /// prefixes its build notes.
    origins: Vec<Option<String>>,
}

/// Builds the grid DAE for `case` with the models of `dyn_data`, initialised at `pf`.
/// Every in-service generator needs a machine model; controllers of machines that are out
/// of service are skipped with a warning. Loads become constant admittances at their
/// power-flow voltage.
pub fn build(
    case: &Case,
    dyn_data: &DynamicData,
    pf: &PowerFlowSolution,
    opts: &DynamicOptions,
) -> Result<BuiltModel, BuildError> {
    let n_bus = case.buses.len();
    if pf.vm.len() != n_bus || pf.pg.len() != case.generators.len() {
        return Err(BuildError::Invalid(
            "power-flow solution does not match the case".into(),
        ));
    }
    let mut b = Builder {
        case,
        devices: Vec::new(),
        machine_of_gen: vec![None; case.generators.len()],
        electrical_of_gen: vec![None; case.generators.len()],
        dependents: Vec::new(),
        attached: vec![[false; 3]; case.generators.len()],
        needs_outputs: vec![false; case.generators.len()],
        n_x: 0,
        n_y: 2 * n_bus,
        warnings: Vec::new(),
        origins: Vec::new(),
    };
    let subs = match opts.substitute {
        true => substitute::substitutes(dyn_data, case),
        false => substitute::Substitutes::default(),
    };
    b.warnings.extend(subs.warnings);
    let mut records: Vec<(&DyrRecord, &registry::Model)> = dyn_data
        .records
        .iter()
        .filter(|r| r.supported)
        .chain(&subs.records)
        .filter_map(|r| registry::model(&r.model).map(|m| (r, m)))
        .collect();
    records.sort_by_key(|(_, m)| registry::stage(&m.ctor));
    for (rec, m) in &records {
        if let (true, Some(g)) = (m.machine_outputs, rec.generator) {
            b.needs_outputs[g] = true;
        }
    }
    let records = records.into_iter().map(|(r, m)| (r, m.ctor));
    for (rec, ctor) in records {
        b.add(rec, ctor, pf, opts)?;
    }
    b.check_machines()?;
    let (load_y, zip_of_load) = b.add_loads(pf, &opts.loads)?;
    let Builder {
        devices,
        machine_of_gen,
        dependents,
        n_x,
        n_y,
        mut warnings,
        origins,
        ..
    } = b;

    let mut ybus = Ybus::new(case)?;
    for (k, &(bus, y)) in load_y.iter().enumerate() {
        if case.loads[k].in_service {
            ybus.add_diag(bus, y);
        }
    }
    for d in &devices {
        if let Some((bus, y)) = d.norton_admittance() {
            ybus.add_diag(bus, y);
        }
    }
    let topology = Topology::new(case);
    let (branch_on, bus_on) = Topology::case_status(case);
    let ends = case.branches.iter().map(|br| (br.from, br.to)).collect();
    let mut dae = GridDae::new(
        ybus,
        topology,
        ends,
        devices,
        machine_of_gen,
        dependents,
        load_y,
        zip_of_load,
        n_x,
        n_y,
        branch_on,
        bus_on,
        GridMeta {
            base_mva: case.base_mva,
            bus_number: case.buses.iter().map(|b| b.number).collect(),
            gen_id: case.generators.iter().map(|g| g.id.clone()).collect(),
            f_nominal: case.freq_hz,
        },
    );
    for (k, load) in case.loads.iter().enumerate() {
        if !load.in_service {
            dae.set_load_scale(k, 0.0);
        }
    }
    let (x0, y0) = initialise(&mut dae, pf)?;
    for (d, origin) in dae.devices_mut().iter().zip(&origins) {
        warnings.extend(
            d.warnings()
                .iter()
                .map(|w| located(origin.as_deref(), d.model(), w)),
        );
    }
    Ok(BuiltModel {
        dae,
        x0,
        y0,
        warnings,
    })
}

impl Builder<'_> {
    fn place(&self) -> Placement {
        Placement {
            x0: self.n_x,
            y0: self.n_y,
        }
    }

    fn push(&mut self, dev: Box<dyn Device>, rec: Option<&DyrRecord>) -> usize {
        self.origins.push(rec.map(|r| {
            format!(
                "{}:{}: {} at bus {} id {}",
                r.file.display(),
                r.line,
                r.model,
                r.bus,
                r.id
            )
        }));
        self.n_x += dev.state_names().len();
        self.n_y += dev.algeb_names().len();
        self.devices.push(dev);
        self.dependents.push(Vec::new());
        self.devices.len() - 1
    }

    fn add(
        &mut self,
        rec: &DyrRecord,
        ctor: Constructor,
        pf: &PowerFlowSolution,
        opts: &DynamicOptions,
    ) -> Result<(), BuildError> {
        let Some(g) = rec.generator else {
            return Err(rec.error("IBUS", "matches no generator in the case").into());
        };
        let gen = &self.case.generators[g];
        let param_err = |e: super::device::ParamError| rec.error(e.field, e.message);
        match ctor {
            Constructor::Machine(make) => {
                if !gen.in_service {
                    self.warnings.push(format!(
                        "{}:{}: {} of out-of-service generator at bus {} id {} skipped",
                        rec.file.display(),
                        rec.line,
                        rec.model,
                        rec.bus,
                        rec.id
                    ));
                    return Ok(());
                }
                if self.machine_of_gen[g].is_some() {
                    return Err(rec
                        .error("ID", "a second machine model for this generator")
                        .into());
                }
                // Non-physical case data would only show later as a controller's
                // "initial value outside its limits" (MBASE < 0 flips every per-unit power).
                if !(gen.mbase.is_finite() && gen.mbase > 0.0) {
                    return Err(rec
                        .error(
                            "MBASE",
                            format!(
                                "the case gives generator {} at bus {} MBASE = {} MVA: a machine base must be positive",
                                rec.id, rec.bus, gen.mbase
                            ),
                        )
                        .into());
                }
                let v = pf.vm[gen.bus];
                if !(pf.pg[g].is_finite() && pf.qg[g].is_finite() && v.is_finite() && v > 0.0) {
                    return Err(rec
                        .error(
                            "IBUS",
                            format!(
                                "the power flow gives this generator P = {}, Q = {} at Vm = {v}: no operating point to start from",
                                pf.pg[g], pf.qg[g]
                            ),
                        )
                        .into());
                }
                let mut input = MachineInput::from_case(self.case, g, pf.pg[g], pf.qg[g])
                    .ok_or_else(|| rec.error("IBUS", "generator index out of range"))?;
                input.swing = opts.swing;
                input.outputs = self.needs_outputs[g];
                let dev = make(&rec.values, input, self.place()).map_err(param_err)?;
                let d = self.push(dev, Some(rec));
                self.machine_of_gen[g] = Some(d);
            }
            Constructor::Exciter(make)
            | Constructor::Governor(make)
            | Constructor::Stabilizer(make) => {
                let slot = registry::stage(&ctor) - 1;
                let Some(m) = self.machine_of_gen[g] else {
                    self.warnings.push(format!(
                        "{}:{}: {} at bus {} id {} skipped: its generator has no in-service machine",
                        rec.file.display(), rec.line, rec.model, rec.bus, rec.id
                    ));
                    return Ok(());
                };
                if self.attached[g][slot] {
                    return Err(rec
                        .error("ID", "a second controller of this kind for this generator")
                        .into());
                }
                let links = self.links(m)?;
                let lp = self.second_machine(rec)?;
                let dev =
                    make(&rec.values, &links, lp.as_ref(), self.place()).map_err(param_err)?;
                let d = self.push(dev, Some(rec));
                self.dependents[m].push(d);
                if let Some(lp) = lp {
                    if let Some(m2) = self.machine_of_gen[lp.generator] {
                        self.dependents[m2].push(d);
                    }
                }
                self.attached[g][slot] = true;
            }
            Constructor::Electrical(make) => {
                let Some(m) = self.machine_of_gen[g] else {
                    self.skip_controller(rec);
                    return Ok(());
                };
                if self.electrical_of_gen[g].is_some() {
                    return Err(rec
                        .error("ID", "a second electrical control for this converter")
                        .into());
                }
                let links = self.converter_links(m, rec)?;
                let case = self.case;
                let lookup = move |n: i64| bus_index(case, n);
                let dev = make(&rec.values, &links, &lookup, self.place()).map_err(param_err)?;
                let d = self.push(dev, Some(rec));
                self.dependents[m].push(d);
                self.electrical_of_gen[g] = Some(d);
            }
            Constructor::Plant(make) => {
                let Some(e) = self.electrical_of_gen[g] else {
                    if self.machine_of_gen[g].is_none() {
                        self.skip_controller(rec);
                        return Ok(());
                    }
                    return Err(rec
                        .error("IBUS", "a plant control needs an electrical control (REECA1 or REECB1) of the same converter")
                        .into());
                };
                if self.attached[g][1] {
                    return Err(rec
                        .error("ID", "a second plant control for this converter")
                        .into());
                }
                let links: ElectricalLinks =
                    self.devices[e].electrical_links().ok_or_else(|| {
                        BuildError::Invalid("electrical control without links".into())
                    })?;
                let case = self.case;
                let lookup = move |n: i64| bus_index(case, n);
                let branches = move |f: i64, t: i64, ckt: f64| monitored_branch(case, f, t, ckt);
                let dev = make(&rec.values, &links, &lookup, &branches, self.place())
                    .map_err(param_err)?;
                let d = self.push(dev, Some(rec));
                self.dependents[e].push(d);
                self.attached[g][1] = true;
            }
        }
        Ok(())
    }

    fn skip_controller(&mut self, rec: &DyrRecord) {
        self.warnings.push(format!(
            "{}:{}: {} at bus {} id {} skipped: its generator has no in-service machine",
            rec.file.display(),
            rec.line,
            rec.model,
            rec.bus,
            rec.id
        ));
    }

    fn converter_links(&self, d: usize, rec: &DyrRecord) -> Result<ConverterLinks, BuildError> {
        self.devices[d].converter_links().ok_or_else(|| {
            rec.error(
                "IBUS",
                format!(
                    "an electrical control drives a converter, and this generator's model is {}",
                    self.devices[d].model()
                ),
            )
            .into()
        })
    }

    fn links(&self, d: usize) -> Result<MachineLinks, BuildError> {
        self.devices[d]
            .machine_links()
            .ok_or_else(|| BuildError::Invalid("machine without links".into()))
    }

    /// IEEEG1's optional low-pressure machine (ICONs JBUS, M).
    fn second_machine(&self, rec: &DyrRecord) -> Result<Option<MachineLinks>, BuildError> {
        if rec.model != "IEEEG1" || rec.n_icons < 2 {
            return Ok(None);
        }
        let jbus = rec.icon(0, "JBUS")?;
        if jbus == 0 {
            return Ok(None);
        }
        let m = rec.icon(1, "M")?;
        let id = if m == 0 {
            rec.id.clone()
        } else {
            m.to_string()
        };
        let g = u32::try_from(jbus)
            .ok()
            .and_then(|b| self.case.generator_idx(b, &id))
            .ok_or_else(|| rec.error("JBUS", format!("no generator {id} at bus {jbus}")))?;
        let d = self.machine_of_gen[g]
            .ok_or_else(|| rec.error("JBUS", "the low-pressure generator has no machine model"))?;
        Ok(Some(self.links(d)?))
    }

    fn check_machines(&self) -> Result<(), BuildError> {
        for (g, gen) in self.case.generators.iter().enumerate() {
            if gen.in_service && self.machine_of_gen[g].is_none() {
                let bus = self.case.buses[gen.bus].number;
                return Err(BuildError::Invalid(format!(
                    "in-service generator at bus {bus} id {} has no machine model in the dynamic data",
                    gen.id
                )));
            }
        }
        Ok(())
    }
}

impl Builder<'_> {
    /// The admittance part of every load (at scale 1) and, with a CONL split, a device for
    /// its constant-current and constant-power parts.
    #[allow(clippy::type_complexity)]
    fn add_loads(
        &mut self,
        pf: &PowerFlowSolution,
        model: &LoadModel,
    ) -> Result<(Vec<(usize, c64)>, Vec<Option<usize>>), BuildError> {
        let mut load_y = Vec::with_capacity(self.case.loads.len());
        let mut zip = vec![None; self.case.loads.len()];
        for (k, l) in self.case.loads.iter().enumerate() {
            let vm = pf.vm[l.bus].max(1e-3);
            match model {
                // Consumption S = |V|²·Y*, so Y = S*/|V|².
                LoadModel::ConstantImpedance => {
                    load_y.push((l.bus, c64::new(l.p_at(vm), -l.q_at(vm)) / (vm * vm)));
                }
                LoadModel::Conl(conv) => {
                    let c = conv.convert(l, vm).map_err(|e| {
                        BuildError::Invalid(format!(
                            "load {k} at bus {}: {e}",
                            self.case.buses[l.bus].number
                        ))
                    })?;
                    load_y.push((l.bus, c64::new(c.yp, -c.yq)));
                    if l.in_service && [c.p, c.q, c.ip, c.iq].iter().any(|v| *v != 0.0) {
                        zip[k] =
                            Some(self.push(Box::new(ZipLoad::new(l.bus, &c, conv.pqbrak)), None));
                    }
                }
            }
        }
        Ok((load_y, zip))
    }
}

/// Index of the bus numbered `n`, if any.
fn bus_index(case: &Case, n: i64) -> Option<usize> {
    let n = u32::try_from(n).ok()?;
    case.buses.iter().position(|b| b.number == n)
}

/// The in-service branch between buses numbered `from` and `to` with circuit `ckt` (NaN, a
/// letter in the DYR: the only such branch), measured at `from`.
fn monitored_branch(
    case: &Case,
    from: i64,
    to: i64,
    ckt: f64,
) -> Result<super::device::MonitoredBranch, String> {
    let (f, t) = match (bus_index(case, from), bus_index(case, to)) {
        (Some(f), Some(t)) => (f, t),
        _ => return Err(format!("no bus {from} or {to} in the case")),
    };
    let same_ckt = |id: &str| ckt.is_nan() || id.trim().parse::<f64>().ok() == Some(ckt);
    let found: Vec<usize> = (0..case.branches.len())
        .filter(|&k| {
            let br = &case.branches[k];
            br.in_service
                && ((br.from == f && br.to == t) || (br.from == t && br.to == f))
                && same_ckt(&br.ckt)
        })
        .collect();
    let [k] = found[..] else {
        return Err(format!(
            "{} in-service branches {from}–{to} match the circuit (need one)",
            found.len()
        ));
    };
    let br = &case.branches[k];
    let s = crate::network::BranchStamp::of(br)
        .ok_or_else(|| format!("branch {from}–{to} has a zero series impedance"))?;
    let (y_self, y_other) = if br.from == f {
        (s.ff, s.ft)
    } else {
        (s.tt, s.tf)
    };
    Ok(super::device::MonitoredBranch {
        branch: k,
        end: f,
        other: t,
        y_self,
        y_other,
        sbase: case.base_mva,
    })
}

/// A device's build note with the record it came from: `origin: note`, where a note's own
/// `MODEL at bus … :` prefix is replaced by `origin` (which adds file, line and ID).
fn located(origin: Option<&str>, model: &str, note: &str) -> String {
    let Some(origin) = origin else {
        return note.to_string();
    };
    let text = match note.split_once(": ") {
        Some((who, rest)) if who.starts_with(model) => rest,
        _ => note,
    };
    format!("{origin}: {text}")
}

/// Sets bus voltages from the power flow and initialises every device in order.
fn initialise(
    dae: &mut GridDae,
    pf: &PowerFlowSolution,
) -> Result<(Vec<f64>, Vec<f64>), BuildError> {
    let mut x = vec![0.0; dae_solver::DaeProblem::n_diff(dae)];
    let mut y = vec![0.0; dae_solver::DaeProblem::n_alg(dae)];
    for b in 0..dae.n_bus() {
        let v = c64::from_polar(pf.vm[b], pf.va[b]);
        let mut vars = InitVars {
            x: &mut x,
            y: &mut y,
        };
        vars.set(bus_vr(b), v.re);
        vars.set(bus_vi(b), v.im);
    }
    for dev in dae.devices_mut() {
        let mut vars = InitVars {
            x: &mut x,
            y: &mut y,
        };
        dev.init(&mut vars)?;
    }
    dae.refresh_limits();
    Ok((x, y))
}

//! The renewable-share transform: synchronous units replaced by converter plants
//! (REGCA1 + REECA1 + REPCA1) of the same rating until a share `s` of the online generation
//! (MW) is converter-based. The case — and so its power flow — is unchanged: each plant keeps
//! its unit's P, Q limits, voltage set-point and MBASE; only the dynamic records change.
//!
//! Choice of units (deterministic, no seed), closest first: repeatedly convert the eligible
//! unit that brings the converter share closest to `s` (ties: the larger dispatch, then the
//! lower bus number, then id), until no unit left brings it closer. Eligible: in service, `0 < PG ≤ MBASE`, a synchronous machine record,
//! not at the power flow's slack bus (the angle reference stays a machine) and not the
//! low-pressure unit of another unit's IEEEG1. Units that are converter-based already (a
//! REGCA1 record, or no machine record: the builder's converter stand-in) count toward the
//! share. docs/sweeps.md ("Renewable share") explains the rule and the parameter sets.

use std::path::PathBuf;

use super::OperatingPointError;
use crate::case::{BusType, Case};
use crate::dynamics::registry;
use crate::dynamics::substitute::is_machine_model;
use crate::io::dyr::{DynamicData, DyrRecord};

/// The DYR model of the converter.
pub const CONVERTER_MODEL: &str = "REGCA1";
/// The DYR model of the electrical control.
pub const ELECTRICAL_CONTROL_MODEL: &str = "REECA1";
/// The DYR model of the plant control.
pub const PLANT_CONTROL_MODEL: &str = "REPCA1";

/// REGCA1 values (ICON `Lvplsw`, 14 CONs): the PSS/E example set of PowerSimulationsDynamics.jl's
/// `test/benchmarks/psse/RENA` (the data PSS/E's own reference runs used): `Lvplsw 0`,
/// `Tg 0.02`, `Rrpwr 10`, `Brkpt 0.9`, `Zerox 0.4`, `Lvpl1 1.22`, `Volim 1.2`, `Lvpnt1 0.9`,
/// `Lvpnt0 0.5`, `Iolim −1.3`, `Tfltr 0.2`, `Khv 0`, `Iqrmax 100`, `Iqrmin −100`, `Accel 0`.
pub const REGCA1_VALUES: [f64; 15] = [
    0.0, 0.02, 10.0, 0.9, 0.4, 1.22, 1.2, 0.9, 0.5, -1.3, 0.2, 0.0, 100.0, -100.0, 0.0,
];

/// MBASE (MVA) of the plant of the PSS/E example set (RENA's unit at bus 103), the rating
/// its REPCA1 voltage-loop gains were set for.
pub const EXAMPLE_MBASE: f64 = 100.0;

/// Converter current limit `Imax` (pu on MBASE), the PSS/E example set's.
pub const IMAX: f64 = 1.11;
/// Reactive power limits of the example set (pu on MBASE), widened per unit to hold its
/// power-flow Q.
pub const Q_LIMIT: f64 = 0.44;

/// REECA1 values: 6 ICONs (`BUSR`, `PFFLAG`, `VFLAG`, `QFLAG`, `PFLAG`, `PQFLAG`) then 45
/// CONs, for a unit with `PMAX` = `pmax` pu and power-flow Q = `q0` pu (both on MBASE).
/// Flags: local bus, Q control, Q command from REPCA1 as a current `Qext/V` (QFLAG 0), no
/// speed dependence, Q priority. CONs: the PSS/E example set of REECB1 (same source as
/// [`REGCA1_VALUES`]) for every parameter REECA1 shares with it; the voltage-dip logic on
/// (`Vdip 0.9`, `Vup 1.1`, WECC typical) with the example's `Kqv 1`, `dbd ±0.01`,
/// `Iqh1/Iql1 ±1.1`; `Iqfrz 0`, `Thld 0`, `Thld2 0` (no post-dip hold); `Tp 0.05` (the
/// example's 0 would make the filter algebraic); `Vref0 0` and `Vref1 0` (PSS/E: 0 = the
/// initial voltage); `VMIN 0` (the example's 0.9 bounds the Q-PI of QFLAG 1, unused here;
/// ANDES starts that unused PI at 0 and fails its initialisation when the bound is above
/// 0); `PMAX` the unit's; both VDL tables flat at `Imax`.
pub fn reeca1_values(pmax: f64, q0: f64) -> Vec<f64> {
    let (qmax, qmin) = (Q_LIMIT.max(q0), (-Q_LIMIT).min(q0));
    let mut v = vec![
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, // BUSR, PFFLAG, VFLAG, QFLAG, PFLAG, PQFLAG
        -99.0, 99.0, 0.02, -0.01, 0.01, // Vdip, Vup, Trv, dbd1, dbd2
        1.0, 1.1, -1.1, 0.0, 0.0, // Kqv, Iqh1, Iql1, Vref0, Iqfrz
        0.0, 0.0, 0.05, qmax, qmin, // Thld, Thld2, Tp, QMax, QMin
        1.05, 0.0, 0.0, 0.01, 10.0, // VMAX, VMIN, Kqp, Kqi, Kvp
        60.0, 0.0, 0.02, 99.0, -99.0, // Kvi, Vref1, Tiq, dPmax, dPmin
        pmax, 0.0, IMAX, 0.02, // PMAX, PMIN, Imax, Tpord
    ];
    for _ in 0..2 {
        // (Vq1, Iq1) … (Vq4, Iq4), then (Vp1, Ip1) … (Vp4, Ip4).
        for vk in [0.2, 0.5, 0.8, 1.0] {
            v.extend([vk, IMAX]);
        }
    }
    v
}

/// REPCA1 values: 7 ICONs (`BUSR`, `BUS1`, `BUS2`, `CKTID`, `VCFlag`, `RefFlag`, `Fflag`) then
/// 27 CONs, for a unit with `PMAX` = `pmax` pu and power-flow Q = `q0` pu (on MBASE),
/// monitoring `branch` = `(plant bus, other end, ckt)` (external numbers; `(0, 0, 0)`: the
/// unit's terminals). Flags: reactive droop (VCFlag 0, `Kc 0`: the bus voltage itself), voltage
/// control (RefFlag 1: the power flow's set-point is held), frequency response on
/// (Fflag 1). CONs: the PSS/E example set (same source as [`REGCA1_VALUES`], its
/// `FREQ_FLAG` file): `Tfltr 0.02`, `Kp 18`, `Ki 5`, `Tft 0`, `Tfv 0.05`, `Vfrz 0`, `Rc 0`,
/// `Xc 0`, `Kc 0`, `emax/emin ±0.1`, `dbd ±0.01`, `Qmax/Qmin ±0.43`, `Kpg 1`, `Kig 0.05`,
/// `Tp 0.25`, `femax/femin ±99`, `Pmin 0`, `Tg 0.1`; with the unit's `PMAX`, the WECC
/// governor-response deadband `fdbd ±0.0006` pu (36 mHz) and 5 % droop both ways
/// (`Ddn = Dup = 20`; the example's 0 and ±0.01 pu would switch frequency response off).
///
/// The voltage PI gains `Kp 18`, `Ki 5` are the example's in MVar per pu of voltage error
/// for its plant of [`EXAMPLE_MBASE`] MVA, so on a plant of `mbase` MVA they are scaled by
/// `EXAMPLE_MBASE / mbase` (pu on MBASE). Unscaled, a 1684 MVA plant at IEEE 39's bus 38 gets
/// 17 times the example's reactive gain and its voltage loop oscillates (docs/models/repca1.md,
/// "Gains and plant rating").
pub fn repca1_values(pmax: f64, q0: f64, branch: (u32, u32, u32), mbase: f64) -> Vec<f64> {
    let (qmax, qmin) = (0.43f64.max(q0), (-0.43f64).min(q0));
    let scale = if mbase.is_finite() && mbase > 0.0 {
        EXAMPLE_MBASE / mbase
    } else {
        1.0
    };
    vec![
        0.0,
        f64::from(branch.0),
        f64::from(branch.1),
        f64::from(branch.2),
        0.0,
        1.0,
        1.0, // BUSR, BUS1, BUS2, CKTID, VCFlag, RefFlag, Fflag
        0.02,
        18.0 * scale,
        5.0 * scale,
        0.0,
        0.05, // Tfltr, Kp, Ki, Tft, Tfv
        0.0,
        0.0,
        0.0,
        0.0,
        0.1, // Vfrz, Rc, Xc, Kc, emax
        -0.1,
        -0.01,
        0.01,
        qmax,
        qmin, // emin, dbd1, dbd2, Qmax, Qmin
        1.0,
        0.05,
        0.25,
        -0.0006,
        0.0006, // Kpg, Kig, Tp, fdbd1, fdbd2
        99.0,
        -99.0,
        pmax,
        0.0,
        0.1, // femax, femin, Pmax, Pmin, Tg
        20.0,
        20.0, // Ddn, Dup
    ]
}

/// One unit the transform converted.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConvertedUnit {
    /// Index into `case.generators`.
    pub generator: usize,
    /// External bus number.
    pub bus: u32,
    /// Machine id.
    pub id: String,
    /// Dispatch, MW.
    pub p_mw: f64,
    /// Machine base (the plant's rating), MVA.
    pub mbase: f64,
    /// The machine's records that were removed (model names, file order).
    pub removed: Vec<String>,
}

/// The dynamic data at a renewable share, with what was done to reach it.
#[derive(Debug, Clone)]
pub struct RenewableShare {
    /// The share asked for.
    pub asked: f64,
    /// Converter share of the online generation before the transform.
    pub before: f64,
    /// Converter share reached.
    pub reached: f64,
    /// The units converted, in the order chosen.
    pub converted: Vec<ConvertedUnit>,
    /// The dynamic data: the converted units' machine, exciter, governor and stabiliser
    /// records removed, REGCA1 + REECA1 + REPCA1 added.
    pub dyn_data: DynamicData,
}

/// How each in-service generator with P > 0 stands.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Unit {
    /// Converter-based already.
    Converter,
    /// A synchronous unit the transform may convert.
    Eligible,
    /// Synchronous and kept (slack, rating, IEEEG1 low-pressure unit).
    Kept,
}

fn classify(case: &Case, dyn_data: &DynamicData) -> Vec<Option<Unit>> {
    let mut machine: Vec<Option<bool>> = vec![None; case.generators.len()]; // Some(is converter)
    let mut lp_unit = vec![false; case.generators.len()];
    for r in &dyn_data.records {
        let Some(g) = r.generator else { continue };
        let is_machine = match registry::model(&r.model) {
            Some(m) => registry::stage(&m.ctor) == 0,
            None => is_machine_model(&r.model),
        };
        if is_machine {
            machine[g] = Some(r.model == CONVERTER_MODEL);
        }
        if r.model == "IEEEG1" && r.values.len() >= 2 && r.values[0] > 0.0 {
            let id = if r.values[1] == 0.0 {
                r.id.clone()
            } else {
                format!("{}", r.values[1])
            };
            if let Some(lp) = case.generator_idx(r.values[0] as u32, &id) {
                if lp != g {
                    lp_unit[lp] = true;
                }
            }
        }
    }
    case.generators
        .iter()
        .enumerate()
        .map(|(g, gen)| {
            if !gen.in_service || gen.pg <= 0.0 {
                return None;
            }
            Some(match machine[g] {
                None | Some(true) => Unit::Converter,
                Some(false) => {
                    let slack = case.buses[gen.bus].kind == BusType::Slack;
                    let rated = gen.mbase.is_finite() && gen.pg * case.base_mva <= gen.mbase;
                    if slack || !rated || lp_unit[g] {
                        Unit::Kept
                    } else {
                        Unit::Eligible
                    }
                }
            })
        })
        .collect()
}

/// The units to convert for share `share` ∈ [0, 1], in the order of the rule (module docs).
/// Fails when `share` is not in [0, 1] or exceeds what converting every eligible unit gives.
pub fn choose_units(
    case: &Case,
    dyn_data: &DynamicData,
    share: f64,
) -> Result<Vec<usize>, OperatingPointError> {
    if !(share.is_finite() && (0.0..=1.0).contains(&share)) {
        return Err(OperatingPointError::BadShare(share));
    }
    let units = classify(case, dyn_data);
    let p = |g: usize| case.generators[g].pg;
    let total: f64 = (0..units.len())
        .filter(|&g| units[g].is_some())
        .map(p)
        .sum();
    if total <= 0.0 {
        return Err(OperatingPointError::NoGeneration);
    }
    let mut conv: f64 = (0..units.len())
        .filter(|&g| units[g] == Some(Unit::Converter))
        .map(p)
        .sum();
    let mut eligible: Vec<usize> = (0..units.len())
        .filter(|&g| units[g] == Some(Unit::Eligible))
        .collect();
    let max = (conv + eligible.iter().map(|&g| p(g)).sum::<f64>()) / total;
    if share > max + 1e-9 {
        return Err(OperatingPointError::ShareUnreachable { asked: share, max });
    }
    let key = |g: usize| {
        (
            case.buses[case.generators[g].bus].number,
            case.generators[g].id.clone(),
        )
    };
    // Larger units first on ties of the distance, then bus number and id.
    eligible.sort_by(|&a, &b| p(b).total_cmp(&p(a)).then_with(|| key(a).cmp(&key(b))));
    let mut chosen = Vec::new();
    loop {
        let now = (conv / total - share).abs();
        let best = eligible
            .iter()
            .enumerate()
            .map(|(k, &g)| (k, ((conv + p(g)) / total - share).abs()))
            .filter(|&(_, d)| d < now)
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let Some((k, _)) = best else { break };
        let g = eligible.remove(k);
        conv += p(g);
        chosen.push(g);
    }
    Ok(chosen)
}

/// The one in-service branch at `bus` (index), as `(bus, other end, ckt)` in external
/// numbers — REPCA1 reads the flow from its BUS1 towards BUS2 at BUS1, so this is the
/// plant's output — or `(0, 0, 0)` when the bus has none or several (REPCA1 then measures
/// the unit's terminals).
fn monitored_branch(case: &Case, bus: usize) -> (u32, u32, u32) {
    let mut at = case
        .branches
        .iter()
        .filter(|b| b.in_service && (b.from == bus || b.to == bus));
    match (at.next(), at.next()) {
        (Some(b), None) => match b.ckt.trim().parse::<u32>() {
            Ok(ckt) => {
                let other = if b.from == bus { b.to } else { b.from };
                (case.buses[bus].number, case.buses[other].number, ckt)
            }
            Err(_) => (0, 0, 0),
        },
        _ => (0, 0, 0),
    }
}

/// The three records of the converter plant that replaces generator `g`.
pub fn plant_records(case: &Case, g: usize) -> Vec<DyrRecord> {
    let gen = &case.generators[g];
    let to_mbase = case.base_mva / gen.mbase;
    let pmax = if gen.pmax.is_finite() && gen.pmax > gen.pg {
        gen.pmax * to_mbase
    } else {
        gen.pg * to_mbase
    };
    let q0 = gen.qg * to_mbase;
    let branch = monitored_branch(case, gen.bus);
    [
        (CONVERTER_MODEL, REGCA1_VALUES.to_vec()),
        (ELECTRICAL_CONTROL_MODEL, reeca1_values(pmax, q0)),
        (
            PLANT_CONTROL_MODEL,
            repca1_values(pmax, q0, branch, gen.mbase),
        ),
    ]
    .into_iter()
    .map(|(model, values)| {
        let layout = registry::model(model);
        DyrRecord {
            bus: case.buses[gen.bus].number,
            model: model.to_string(),
            id: gen.id.clone(),
            values,
            file: PathBuf::from("the renewable-share transform"),
            line: 0,
            generator: Some(g),
            supported: layout.is_some(),
            n_icons: layout.map_or(0, |m| m.icons),
        }
    })
    .collect()
}

/// `dyn_data` with generators `units` converted: every record attached to them removed and
/// their plant records ([`plant_records`]) added at the end.
pub fn convert_units(
    case: &Case,
    dyn_data: &DynamicData,
    units: &[usize],
) -> (DynamicData, Vec<ConvertedUnit>) {
    let mut converted: Vec<ConvertedUnit> = units
        .iter()
        .map(|&g| {
            let gen = &case.generators[g];
            ConvertedUnit {
                generator: g,
                bus: case.buses[gen.bus].number,
                id: gen.id.clone(),
                p_mw: gen.pg * case.base_mva,
                mbase: gen.mbase,
                removed: Vec::new(),
            }
        })
        .collect();
    let mut records = Vec::with_capacity(dyn_data.records.len() + 3 * units.len());
    for r in &dyn_data.records {
        match converted
            .iter_mut()
            .find(|c| Some(c.generator) == r.generator)
        {
            Some(c) => c.removed.push(r.model.clone()),
            None => records.push(r.clone()),
        }
    }
    for &g in units {
        records.extend(plant_records(case, g));
    }
    (DynamicData::from_records(records), converted)
}

/// The case's dynamic data at converter share `share` (module docs for the rule).
pub fn at_renewable_share(
    case: &Case,
    dyn_data: &DynamicData,
    share: f64,
) -> Result<RenewableShare, OperatingPointError> {
    let chosen = choose_units(case, dyn_data, share)?;
    let before = converter_share(case, dyn_data);
    let (data, converted) = convert_units(case, dyn_data, &chosen);
    let reached = converter_share(case, &data);
    Ok(RenewableShare {
        asked: share,
        before,
        reached,
        converted,
        dyn_data: data,
    })
}

/// Share of the online generation (in-service units with P > 0, MW of the case's dispatch)
/// that is converter-based under `dyn_data`.
pub fn converter_share(case: &Case, dyn_data: &DynamicData) -> f64 {
    let units = classify(case, dyn_data);
    let (mut conv, mut total) = (0.0, 0.0);
    for (g, u) in units.iter().enumerate() {
        if let Some(u) = u {
            total += case.generators[g].pg;
            if *u == Unit::Converter {
                conv += case.generators[g].pg;
            }
        }
    }
    if total > 0.0 {
        conv / total
    } else {
        0.0
    }
}

//! Synthetic dynamic data: a PSS/E DYR file with plausible GENROU + exciter + governor
//! records for every in-service generator of a static case (`gridswitch synth-dyr`).
//!
//! Every unit is classified ([`UnitKind`]) from its MATPOWER `mpc.genfuel` entry when the
//! case has one, else from its size; typical per-unit data of that kind (on the unit's
//! rating, [`rating_mva`]) are converted to the case's MBASE, which is what the simulator
//! reads. Limits are set from the unit's own operating point (the power flow
//! `gridswitch simulate` starts from, [`solve_initial`], and the machine initialisation), so
//! that the model starts inside them. Rules and sources: `docs/models/synth-dyr.md`. The
//! output is a pure function of the case.

use std::fmt::Write as _;
use std::path::Path;

use crate::case::Case;
use crate::dynamics::build::{build, BuildError, DynamicOptions};
use crate::dynamics::device::Var;
use crate::dynamics::initial_pf::solve_initial;
use crate::error::GridError;
use crate::io::dyr::parse_dyr;
use crate::powerflow::{PfOptions, PowerFlowSolution};

/// What a unit is taken to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum UnitKind {
    /// Fossil steam unit with reheat (coal, oil, biomass, …): GENROU + IEEET1 + TGOV1 (reheat).
    Steam,
    /// Nuclear steam unit (4-pole): GENROU + IEEET1 + TGOV1 (reheat).
    Nuclear,
    /// Gas turbine / combined cycle: GENROU + SEXS + TGOV1 (no reheat).
    GasTurbine,
    /// Hydro unit: GENROU with salient-pole data + SEXS + IEEEG2.
    Hydro,
    /// Wind plant stand-in: GENROU + SEXS, no governor.
    Wind,
    /// Solar plant stand-in: GENROU + SEXS, no governor.
    Solar,
    /// Synchronous condenser (no active power): GENROU + SEXS, no governor.
    Condenser,
}

impl UnitKind {
    /// Short lower-case name used in the DYR comments and summaries.
    pub fn name(self) -> &'static str {
        match self {
            UnitKind::Steam => "steam",
            UnitKind::Nuclear => "nuclear",
            UnitKind::GasTurbine => "gas-turbine",
            UnitKind::Hydro => "hydro",
            UnitKind::Wind => "wind",
            UnitKind::Solar => "solar",
            UnitKind::Condenser => "condenser",
        }
    }

    /// The kind of a MATPOWER `genfuel` string (MATPOWER's GENFUELS list), `None` when the
    /// fuel says nothing about the machine (`other`, `unknown`, unrecognised).
    pub fn from_fuel(fuel: &str) -> Option<UnitKind> {
        Some(match fuel.trim().to_ascii_lowercase().as_str() {
            "coal" | "oil" | "refuse" | "wood" | "biomass" | "geothermal" | "wastewater" => {
                UnitKind::Steam
            }
            "nuclear" => UnitKind::Nuclear,
            "ng" | "lng" | "dfo" | "jetfuel" | "kerosene" | "propane" | "gas" => {
                UnitKind::GasTurbine
            }
            "hydro" | "hydrops" => UnitKind::Hydro,
            "wind" => UnitKind::Wind,
            "solar" => UnitKind::Solar,
            "syncgen" => UnitKind::Condenser,
            _ => return None,
        })
    }
}

/// Units of at least this Pmax (MW) are steam units when no fuel is known; smaller ones are
/// gas turbines.
pub const STEAM_MIN_MW: f64 = 150.0;
/// Rated power factor used to turn Pmax (and the power-flow |S|) into an MVA rating.
pub const RATED_PF: f64 = 0.9;
/// Units with Pmax below this (MW, i.e. Pmax ≈ 0) are synchronous condensers.
pub const CONDENSER_MAX_MW: f64 = 0.001;
/// Reactive limits at or beyond this (MVAr) are placeholders for "unlimited", not ratings.
const Q_PLACEHOLDER: f64 = 9000.0;

/// Why a case could not be synthesised.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SynthError {
    /// The power flow failed, so there is no operating point to start from.
    #[error("power flow: {0}")]
    PowerFlow(#[from] GridError),
    /// The synthesised data did not build (a bug in the rules, or a degenerate case).
    #[error("the synthesised dynamic data do not initialise: {0}")]
    Build(#[from] BuildError),
    /// The case has nothing to synthesise.
    #[error("{0}")]
    Invalid(String),
}

/// Where the rating of a unit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RatingSource {
    /// The case's MBASE.
    Mbase,
    /// `max(Pmax, |S0|)/RATED_PF` (MBASE missing, the MATPOWER default, or below the unit's output).
    Pmax,
    /// `max(|Qmax|, |Qmin|, |S0|)` of a condenser.
    Qlimits,
}

/// The plan for one in-service generator.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitPlan {
    /// Index into `Case::generators`.
    pub generator: usize,
    /// Unit kind.
    pub kind: UnitKind,
    /// Whether the kind came from the case's fuel list (else from size).
    pub from_fuel: bool,
    /// Rating the typical data are scaled to, MVA.
    pub rating_mva: f64,
    /// Where the rating came from.
    pub rating_source: RatingSource,
    /// Field voltage at the operating point, pu.
    pub efd0: f64,
    /// Mechanical power at the operating point, pu on the case MBASE.
    pub pm0: f64,
    /// Exciter model written.
    pub exciter: &'static str,
    /// Governor model written (`None`: constant mechanical power).
    pub governor: Option<&'static str>,
}

/// A synthesised DYR file.
#[derive(Debug, Clone)]
pub struct Synthesis {
    /// The DYR text.
    pub dyr: String,
    /// One plan per in-service generator, in case order.
    pub units: Vec<UnitPlan>,
    /// Notes (fuel list ignored, and the like).
    pub warnings: Vec<String>,
}

/// Typical machine data on the unit's own rating (pu, s).
#[derive(Debug, Clone, Copy)]
struct MachineData {
    tdo_p: f64,
    tdo_pp: f64,
    tqo_p: f64,
    tqo_pp: f64,
    h: f64,
    xd: f64,
    xq: f64,
    xd_p: f64,
    xq_p: f64,
    x_pp: f64,
    xl: f64,
    s10: f64,
    s12: f64,
}

/// Round-rotor data: Kundur (1994) Table 4.2, thermal units (see docs/models/synth-dyr.md).
const ROUND_ROTOR: MachineData = MachineData {
    tdo_p: 6.0,
    tdo_pp: 0.035,
    tqo_p: 1.0,
    tqo_pp: 0.05,
    h: 4.0,
    xd: 1.8,
    xq: 1.7,
    xd_p: 0.30,
    xq_p: 0.55,
    x_pp: 0.25,
    xl: 0.15,
    s10: 0.10,
    s12: 0.40,
};

/// Salient-pole data (hydro): Kundur (1994) Table 4.2, hydraulic units; X′q = Xq as in GENSAL.
const SALIENT_POLE: MachineData = MachineData {
    tdo_p: 6.0,
    tdo_pp: 0.05,
    tqo_p: 1.0,
    tqo_pp: 0.06,
    h: 3.0,
    xd: 1.0,
    xq: 0.65,
    xd_p: 0.30,
    xq_p: 0.65,
    x_pp: 0.25,
    xl: 0.15,
    s10: 0.10,
    s12: 0.40,
};

fn machine_data(kind: UnitKind) -> MachineData {
    let h = match kind {
        UnitKind::Steam => 4.0,
        UnitKind::Nuclear => 5.0,
        UnitKind::GasTurbine => 5.0,
        UnitKind::Hydro => 3.0,
        UnitKind::Wind => 3.0,
        UnitKind::Solar => 1.0,
        UnitKind::Condenser => 1.5,
    };
    let base = if kind == UnitKind::Hydro {
        SALIENT_POLE
    } else {
        ROUND_ROTOR
    };
    MachineData { h, ..base }
}

/// The rating typical data are scaled to: the case MBASE when it is usable (positive, not
/// the MATPOWER default shared by every generator, and at least the unit's Pmax and
/// power-flow |S0|), else `max(Pmax, |S0|)/RATED_PF`; condensers use their reactive limits.
pub fn rating_mva(
    case: &Case,
    g: usize,
    s0_mva: f64,
    kind: UnitKind,
    default_mbase: bool,
) -> (f64, RatingSource) {
    let gen = &case.generators[g];
    let pmax = gen.pmax * case.base_mva;
    if gen.mbase > 0.0 && !default_mbase && gen.mbase >= pmax.max(s0_mva) {
        return (gen.mbase, RatingSource::Mbase);
    }
    if kind == UnitKind::Condenser {
        let q = [gen.qmax, gen.qmin]
            .iter()
            .map(|q| (q * case.base_mva).abs())
            .filter(|q| *q < Q_PLACEHOLDER)
            .fold(s0_mva, f64::max);
        return (q.max(1.0), RatingSource::Qlimits);
    }
    ((pmax.max(s0_mva) / RATED_PF).max(1.0), RatingSource::Pmax)
}

/// Classifies generator `g` from its fuel (if known) and size.
pub fn classify(case: &Case, g: usize, fuel: Option<&str>) -> (UnitKind, bool) {
    let pmax_mw = case.generators[g].pmax * case.base_mva;
    if pmax_mw < CONDENSER_MAX_MW {
        return (UnitKind::Condenser, false);
    }
    if let Some(k) = fuel.and_then(UnitKind::from_fuel) {
        return (k, true);
    }
    let kind = if pmax_mw >= STEAM_MIN_MW {
        UnitKind::Steam
    } else {
        UnitKind::GasTurbine
    };
    (kind, false)
}

/// Reads the `mpc.genfuel` cell array of a MATPOWER file (`None` for other formats or when
/// the file has none).
pub fn read_genfuel(path: &Path) -> Result<Option<Vec<String>>, GridError> {
    let text = std::fs::read_to_string(path).map_err(|error| GridError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    if crate::io::detect::detect_format(path, &text) != crate::io::detect::CaseFormat::Matpower {
        return Ok(None);
    }
    Ok(genfuel_of(&text))
}

/// The quoted entries of `mpc.genfuel = { ... };` in MATPOWER text.
pub fn genfuel_of(text: &str) -> Option<Vec<String>> {
    let start = text
        .lines()
        .position(|l| l.trim_start().starts_with("mpc.genfuel"))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().skip(start).enumerate() {
        let body = line.split('%').next().unwrap_or("");
        let body = if k == 0 {
            body.split_once('{').map_or("", |(_, b)| b)
        } else {
            body
        };
        let (body, done) = match body.split_once('}') {
            Some((b, _)) => (b, true),
            None => (body, false),
        };
        let mut parts = body.split('\'');
        parts.next();
        while let Some(name) = parts.next() {
            out.push(name.to_string());
            parts.next();
        }
        if done {
            return Some(out);
        }
    }
    None
}

/// Synthesises the DYR of `case`. `fuels`: one MATPOWER fuel string per generator of the
/// case (in case order), if known; a list of the wrong length is ignored with a warning.
pub fn synthesize(case: &Case, fuels: Option<&[String]>) -> Result<Synthesis, SynthError> {
    let mut warnings = Vec::new();
    let fuels = match fuels {
        Some(f) if f.len() != case.generators.len() => {
            warnings.push(format!(
                "mpc.genfuel has {} entries for {} generators: ignored, types guessed from size",
                f.len(),
                case.generators.len()
            ));
            None
        }
        other => other,
    };
    let pf = solve_initial(case, &PfOptions::default())?.solution;
    let on: Vec<usize> = (0..case.generators.len())
        .filter(|&g| case.generators[g].in_service)
        .collect();
    if on.is_empty() {
        return Err(SynthError::Invalid(
            "the case has no in-service generator".into(),
        ));
    }
    let default_mbase = case
        .generators
        .iter()
        .all(|g| (g.mbase - case.base_mva).abs() < 1e-9);
    let mut units = Vec::with_capacity(on.len());
    let mut machines = Vec::with_capacity(on.len());
    for &g in &on {
        let s0 = pf.pg[g].hypot(pf.qg[g]) * case.base_mva;
        let (kind, from_fuel) = classify(case, g, fuels.map(|f| f[g].as_str()));
        let (rating, src) = rating_mva(case, g, s0, kind, default_mbase);
        machines.push(genrou_record(case, g, kind, rating));
        units.push(UnitPlan {
            generator: g,
            kind,
            from_fuel,
            rating_mva: rating,
            rating_source: src,
            efd0: 0.0,
            pm0: 0.0,
            exciter: "",
            governor: None,
        });
    }
    operating_point(case, &pf, &machines, &mut units)?;
    let mut dyr = header(case, fuels.is_some(), default_mbase);
    for (u, m) in units.iter_mut().zip(&machines) {
        let gen = &case.generators[u.generator];
        let _ = writeln!(
            dyr,
            "// {} bus {} id {}: {}{}, rating {} MVA ({}), MBASE {} MVA",
            case.name,
            case.buses[gen.bus].number,
            gen.id,
            u.kind.name(),
            if u.from_fuel { " (fuel)" } else { " (size)" },
            num(u.rating_mva),
            match u.rating_source {
                RatingSource::Mbase => "MBASE",
                RatingSource::Pmax => "from Pmax",
                RatingSource::Qlimits => "from Q limits",
            },
            num(gen.mbase)
        );
        dyr.push_str(m);
        dyr.push_str(&controllers(case, u));
    }
    check(case, &pf, &dyr)?;
    Ok(Synthesis {
        dyr,
        units,
        warnings,
    })
}

fn header(case: &Case, fuels: bool, default_mbase: bool) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// Synthetic dynamic data for {} written by `gridswitch synth-dyr` \
         (rules and sources: docs/models/synth-dyr.md).",
        case.name
    );
    let _ = writeln!(
        s,
        "// Unit types from {}; {}.",
        if fuels {
            "mpc.genfuel"
        } else {
            "size (no fuel list)"
        },
        if default_mbase {
            "MBASE is the MATPOWER default: ratings from Pmax"
        } else {
            "ratings from MBASE where it covers the unit's output"
        }
    );
    let _ = writeln!(
        s,
        "// Per-unit values are on each generator's case MBASE, which the simulator reads."
    );
    s
}

/// Formats a value with at most 6 decimals and no trailing zeros.
fn num(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s.into()
    }
}

fn record(bus: u32, model: &str, id: &str, values: &[f64]) -> String {
    let mut s = format!("{bus} '{model}' '{id}'");
    for (k, v) in values.iter().enumerate() {
        s.push(if k > 0 && k % 8 == 0 { '\n' } else { ' ' });
        if k > 0 && k % 8 == 0 {
            s.push_str("   ");
        }
        s.push_str(&num(*v));
    }
    s.push_str(" /\n");
    s
}

fn genrou_record(case: &Case, g: usize, kind: UnitKind, rating: f64) -> String {
    let gen = &case.generators[g];
    let d = machine_data(kind);
    // Typical data are on the rating; the simulator reads them on the case MBASE.
    let z = gen.mbase / rating;
    let h = d.h / z;
    let values = [
        d.tdo_p,
        d.tdo_pp,
        d.tqo_p,
        d.tqo_pp,
        h,
        0.0,
        d.xd * z,
        d.xq * z,
        d.xd_p * z,
        d.xq_p * z,
        d.x_pp * z,
        d.xl * z,
        d.s10,
        d.s12,
    ];
    record(case.buses[gen.bus].number, "GENROU", &gen.id, &values)
}

/// Builds the machines alone at the power-flow point and reads each unit's Efd0 and Pm0.
fn operating_point(
    case: &Case,
    pf: &PowerFlowSolution,
    machines: &[String],
    units: &mut [UnitPlan],
) -> Result<(), SynthError> {
    let text: String = machines.concat();
    let data = parse_dyr(&text, Path::new("<synth-dyr machines>"), case)
        .map_err(|e| SynthError::Build(BuildError::Record(e)))?;
    let built = build(case, &data, pf, &DynamicOptions::default())?;
    let value = |v: Var| match v {
        Var::X(i) => built.x0[i],
        Var::Y(i) => built.y0[i],
    };
    let mut per_gen = vec![None; case.generators.len()];
    for dev in built.dae.devices() {
        if let Some(m) = dev.machine_links() {
            per_gen[m.generator] = Some((value(m.efd), value(m.pm)));
        }
    }
    for u in units.iter_mut() {
        let (efd0, pm0) = per_gen[u.generator].ok_or_else(|| {
            SynthError::Invalid(format!("generator {} has no machine", u.generator))
        })?;
        u.efd0 = efd0;
        u.pm0 = pm0;
    }
    Ok(())
}

/// Field voltage of the unit's machine at rated output (1 pu MVA at `RATED_PF` lagging,
/// 1 pu terminal voltage), unsaturated, on the machine's own base.
fn rated_efd(d: &MachineData) -> f64 {
    let v = num_complex::Complex64::new(1.0, 0.0);
    let i = num_complex::Complex64::from_polar(1.0, -RATED_PF.acos());
    let eq = v + num_complex::Complex64::new(0.0, d.xq) * i;
    let delta = eq.arg();
    // d-axis current magnitude (component of I along the d axis, lagging E_Q by 90°).
    let id =
        (i * num_complex::Complex64::from_polar(1.0, -(delta - std::f64::consts::FRAC_PI_2))).re;
    eq.norm() + (d.xd - d.xq) * id.abs()
}

/// Exciter ceiling: twice the field voltage at rated load (a common 2.0 pu ceiling ratio,
/// IEEE Std 421.4), and at least 1.3 times the operating field voltage.
fn ceiling(kind: UnitKind, efd0: f64) -> f64 {
    (2.0 * rated_efd(&machine_data(kind))).max(1.3 * efd0)
}

fn controllers(case: &Case, u: &mut UnitPlan) -> String {
    let gen = &case.generators[u.generator];
    let bus = case.buses[gen.bus].number;
    let id = gen.id.as_str();
    let mut s = String::new();
    let ceil = ceiling(u.kind, u.efd0);
    if matches!(u.kind, UnitKind::Steam | UnitKind::Nuclear) {
        // IEEE Std 421.5 DC1A sample data, separately excited (KE = 1); saturation 0.10 at
        // 75 % of the ceiling and 0.33 at the ceiling, VRMAX so that the ceiling is reached.
        let (se1, se2) = (0.10, 0.33);
        let vrmax = ceil * (1.0 + se2);
        s.push_str(&record(
            bus,
            "IEEET1",
            id,
            &[
                0.0,
                46.0,
                0.06,
                vrmax,
                -vrmax,
                1.0,
                0.46,
                0.1,
                1.0,
                0.0,
                0.75 * ceil,
                se1,
                ceil,
                se2,
            ],
        ));
        u.exciter = "IEEET1";
    } else {
        // PSS/E SEXS typical data (TA/TB 0.1, TB 10 s, K 100, TE 0.1 s).
        let emin = (u.efd0 - 1.0).min(0.0);
        s.push_str(&record(
            bus,
            "SEXS",
            id,
            &[0.1, 10.0, 100.0, 0.1, emin, ceil],
        ));
        u.exciter = "SEXS";
    }
    let z = gen.mbase / u.rating_mva;
    let pmax = (gen.pmax * case.base_mva / gen.mbase).max(0.0);
    // Valve/gate limit: Pmax, with at least 5 % of the rating above the operating point.
    let vmax = pmax.max(u.pm0 + 0.05 / z);
    let governed = u.pm0 > 0.0 && gen.pmax > 0.0;
    u.governor = None;
    match u.kind {
        _ if !governed => {}
        UnitKind::Steam | UnitKind::Nuclear | UnitKind::GasTurbine => {
            // R 5 % on the rating; reheat (Kundur §9.1.3: F_HP 0.3, T_RH 7 s) for steam.
            let (t2, t3) = if u.kind == UnitKind::GasTurbine {
                (0.0, 0.0)
            } else {
                (2.1, 7.0)
            };
            s.push_str(&record(
                bus,
                "TGOV1",
                id,
                &[0.05 * z, 0.5, vmax, 0.0, t2, t3, 0.0],
            ));
            u.governor = Some("TGOV1");
        }
        UnitKind::Hydro => {
            let (t1, t2) = hydro_droop(machine_data(UnitKind::Hydro).h, HYDRO_TW);
            s.push_str(&record(
                bus,
                "IEEEG2",
                id,
                &[20.0 / z, t1, t2, 0.2, vmax, 0.0, HYDRO_TW],
            ));
            u.governor = Some("IEEEG2");
        }
        UnitKind::Wind | UnitKind::Solar | UnitKind::Condenser => {}
    }
    s
}

/// Water starting time of the synthetic hydro units, s (Kundur §9.1.2: 0.5–4 s at full load).
const HYDRO_TW: f64 = 1.5;

/// Transient-droop compensation of a hydro governor (Kundur §9.2.3, eqs. 9.32–9.33):
/// `Rt = [2.3 − (Tw − 1)·0.15]·Tw/TM`, `TR = [5 − (Tw − 1)·0.5]·Tw`, `TM = 2H`, mapped to
/// IEEEG2's `K(1 + sT2)/((1 + sT1)(1 + sT3))` as `T1 = TR·Rt/R`, `T2 = TR` (R = 0.05).
fn hydro_droop(h: f64, tw: f64) -> (f64, f64) {
    let rt = (2.3 - (tw - 1.0) * 0.15) * tw / (2.0 * h);
    let tr = (5.0 - (tw - 1.0) * 0.5) * tw;
    (tr * rt / 0.05, tr)
}

/// Builds the complete data once, so that a rule that fails to initialise is reported here
/// rather than by the first simulation.
fn check(case: &Case, pf: &PowerFlowSolution, dyr: &str) -> Result<(), SynthError> {
    let data = parse_dyr(dyr, Path::new("<synth-dyr>"), case)
        .map_err(|e| SynthError::Build(BuildError::Record(e)))?;
    build(case, &data, pf, &DynamicOptions::default())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fuels_map_to_kinds() {
        assert_eq!(UnitKind::from_fuel("coal"), Some(UnitKind::Steam));
        assert_eq!(UnitKind::from_fuel(" NG "), Some(UnitKind::GasTurbine));
        assert_eq!(UnitKind::from_fuel("hydro"), Some(UnitKind::Hydro));
        assert_eq!(UnitKind::from_fuel("other"), None);
    }

    #[test]
    fn genfuel_cells_are_read() {
        let text = "mpc.gen = [1 2 3];\nmpc.genfuel = {\n\t'coal';\n\t'ng'; % c\n\t'wind';\n};\n";
        assert_eq!(
            genfuel_of(text).unwrap(),
            vec!["coal".to_string(), "ng".into(), "wind".into()]
        );
        assert_eq!(
            genfuel_of("mpc.genfuel = {'hydro'; 'solar'};").unwrap(),
            vec!["hydro".to_string(), "solar".into()]
        );
        assert!(genfuel_of("mpc.gen = [];").is_none());
    }

    #[test]
    fn numbers_are_short_and_stable() {
        assert_eq!(num(2.0), "2");
        assert_eq!(num(0.05), "0.05");
        assert_eq!(num(-1e-9), "0");
        assert_eq!(num(1.0 / 3.0), "0.333333");
    }

    #[test]
    fn hydro_droop_follows_kundur() {
        // Kundur Example: Tw = 1 s, TM = 2H = 6 s → Rt = 2.3/6, TR = 5 s.
        let (t1, t2) = hydro_droop(3.0, 1.0);
        assert!((t2 - 5.0).abs() < 1e-12);
        assert!((t1 - 5.0 * (2.3 / 6.0) / 0.05).abs() < 1e-9);
    }

    #[test]
    fn rated_field_voltage_is_plausible() {
        let e = rated_efd(&ROUND_ROTOR);
        assert!(e > 2.0 && e < 3.5, "{e}");
    }
}

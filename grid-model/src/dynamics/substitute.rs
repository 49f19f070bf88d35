//! Substitutions for DYR models without an implementation: a table mapping an unsupported
//! model to a supported one with a documented parameter conversion, and a generic fallback by
//! model family (docs/models/substitutions.md). The builder applies them to every unsupported
//! record attached to a generator and reports each one in its warnings.
//!
//! A substitute only fills a free slot (a generator that already has an exciter keeps it) and
//! only when its converted parameters pass the target model's own validation; otherwise the
//! record stays unsupported and the warning says why.

use super::models::{genrou, gensal, ieeeg2, ieeet1, ieeex1, sexs, tgov1};
use super::registry::{self, Constructor};
use crate::case::Case;
use crate::io::dyr::{DynamicData, DyrRecord};

/// Data a conversion may use besides the record's values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Context {
    /// Machine base of the record's generator, MVA.
    pub mbase: f64,
}

/// Converts a record's values (ICONs then CONs, as read) into the target's values.
type Convert = fn(&[f64], &Context) -> Result<Vec<f64>, String>;

/// One row of the substitution table.
#[derive(Clone, Copy)]
pub struct Rule {
    /// Unsupported DYR model (upper case).
    pub from: &'static str,
    /// Supported model that replaces it.
    pub to: &'static str,
    /// Number of values (ICONs + CONs) the source record must have.
    pub values: usize,
    /// The conversion in words (repeated in each warning).
    pub note: &'static str,
    convert: Convert,
}

impl Rule {
    /// The target's values for a record's `values` (ICONs then CONs), or why there are none.
    pub fn apply(&self, values: &[f64], ctx: &Context) -> Result<Vec<f64>, String> {
        if values.len() == self.values {
            (self.convert)(values, ctx)
        } else {
            Err(format!(
                "expected {} values, the record has {}",
                self.values,
                values.len()
            ))
        }
    }
}

/// The specific substitutions (docs/models/substitutions.md lists the conversions).
pub const RULES: &[Rule] = &[
    Rule {
        from: "GENTPJ",
        to: "GENROU",
        values: 15,
        note: "the 14 GENROU CONs kept; Kis (stator-current saturation) dropped",
        convert: gentpj,
    },
    Rule {
        from: "GENROE",
        to: "GENROU",
        values: 14,
        note: "same 14 CONs; exponential saturation read as GENROU's quadratic curve through \
               the same S(1.0), S(1.2) (only while GENROE is not registered)",
        convert: same_genrou,
    },
    Rule {
        from: "GENSAE",
        to: "GENSAL",
        values: 12,
        note: "same 12 CONs; exponential saturation on |psi''| read as GENSAL's quadratic \
               curve on E'q (only while GENSAE is not registered)",
        convert: same_gensal,
    },
    Rule {
        from: "EXDC2",
        to: "IEEEX1",
        values: 16,
        note: "same 16 CONs (1981 DC2); VRMAX/VRMIN no longer scaled by VT",
        convert: same_dc1,
    },
    Rule {
        from: "IEEET2",
        to: "IEEET1",
        values: 14,
        note: "rate feedback KF·s/((1+sTF1)(1+sTF2)) as KF·s/(1+s(TF1+TF2)); Switch 0",
        convert: ieeet2,
    },
    Rule {
        from: "IEESGO",
        to: "TGOV1",
        values: 11,
        note: "R = 1/K1, T1 = T1 + T3, T2 = T2 (lead), T3 = T4, limits PMAX/PMIN; K2, K3, T5, T6 dropped",
        convert: ieesgo,
    },
    Rule {
        from: "ESDC1A",
        to: "IEEEX1",
        values: 16,
        note: "same 16 CONs (IEEE DC1A = IEEEX1 block diagram)",
        convert: same_dc1,
    },
    Rule {
        from: "ESDC2A",
        to: "IEEEX1",
        values: 16,
        note: "same 16 CONs; VRMAX/VRMIN no longer scaled by VT",
        convert: same_dc1,
    },
    Rule {
        from: "SCRX",
        to: "SEXS",
        values: 8,
        note: "TA/TB, TB, K, TE, EMIN, EMAX kept; CSWITCH (Efd × Et when bus-fed) and rc/rfd dropped",
        convert: scrx,
    },
    Rule {
        from: "ESST4B",
        to: "SEXS",
        values: 17,
        note: "PI KPR + KIR/s as K(1+sTA)/(1+sTB) with TB = 10 s: K = KP·KIR·TB, TA = KPR/KIR; \
               TE = TA; E limits = KP·VMMAX·VRMAX, KP·VMMIN·|VRMIN|",
        convert: esst4b,
    },
    Rule {
        from: "EXPIC1",
        to: "SEXS",
        values: 24,
        note: "PI KA(1+sTA1)/s as K(1+sTA1)/(1+sTB) with TB = 10 s: K = KP·KA·TB (KA·TB when KP = 0); \
               TE = TA2; E limits from EFDMAX/EFDMIN (or KP·VRMAX/VRMIN)",
        convert: expic1,
    },
    Rule {
        from: "GGOV1",
        to: "TGOV1",
        values: 35,
        note: "droop R, valve Tact, turbine Kturb·(valve − Wfnl) limits, lead-lag Tc/Tb, Dm; \
               rescaled from Trate to MBASE; PID, load and acceleration limiters dropped",
        convert: ggov1,
    },
    Rule {
        from: "HYGOV",
        to: "IEEEG2",
        values: 12,
        note: "K = 1/R, T1 = Tr·(R + r)/R, T2 = Tr, T3 = Tg, PMAX/PMIN = At·(GMAX/GMIN − qNL), T4 = TW; \
               Tf, VELM and Dturb dropped",
        convert: hygov,
    },
];

/// The generic fallback of an exciter: SEXS with the PSS/E test data of the
/// PowerSimulationsDynamics SEXS benchmark (also ANDES' SEXS defaults, EMIN/EMAX ±50 pu).
pub const FALLBACK_EXCITER: [f64; 6] = [0.4, 5.0, 20.0, 1.0, -50.0, 50.0];
/// The generic fallback of a turbine-governor: TGOV1 with ANDES' defaults (R 0.05, T1 0.5,
/// VMAX 1.2, VMIN 0, T2 2.1, T3 7, Dt 0; cases/ieee39/ieee39_ref.dyr uses the same).
pub const FALLBACK_GOVERNOR: [f64; 7] = [0.05, 0.5, 1.2, 0.0, 2.1, 7.0, 0.0];

/// The model given to an in-service generator that has no machine record: the converter
/// REGCA1 (no inertia, a current at the power-flow point aligned with the terminal voltage,
/// reduced at low voltage by LVPL and the low-voltage active current management), with the
/// PSS/E example data OpenIPSL uses as REGCA1 defaults: `Lvplsw 1`, `Tg 0.02`, `Rrpwr 10`,
/// `Brkpt 0.9`, `Zerox 0.5`, `Lvpl1 1.22`, `Volim 1.2`, `Lvpnt1 0.8`, `Lvpnt0 0.4`,
/// `Iolim −1.3`, `Tfltr 0.02`, `Khv 0.7`, `Iqrmax/Iqrmin ±999` (no rate limit in effect),
/// `Accel 0.7` (unused). In ACTIVSg2000: 98 wind and solar plants (docs/models/substitutions.md).
pub const MISSING_MACHINE: [f64; 15] = [
    1.0, 0.02, 10.0, 0.9, 0.5, 1.22, 1.2, 0.8, 0.4, -1.3, 0.02, 0.7, 999.0, -999.0, 0.7,
];
/// The DYR model of [`MISSING_MACHINE`].
pub const MISSING_MACHINE_MODEL: &str = "REGCA1";

/// Prefixes of PSS/E synchronous machine model names (the generic fallback gives them the
/// nearest synchronous model; never the converter stand-in).
const MACHINE_PREFIXES: &[&str] = &["GEN"];
/// Prefixes of PSS/E stabilizer model names: no fallback (the machine runs without a PSS).
const STABILIZER_PREFIXES: &[&str] = &["PSS", "STAB", "IEEEST", "ST2CUT", "IVOST", "OSTB"];
/// Prefixes of PSS/E exciter model names (the generic fallback gives them SEXS).
const EXCITER_PREFIXES: &[&str] = &[
    "EX", "ES", "IEEET", "IEEEX", "SCRX", "SEXS", "AC", "DC", "ST", "URST", "BBSEX", "CELIN",
    "REXS",
];
/// Prefixes of PSS/E turbine-governor model names (the generic fallback gives them TGOV1).
const GOVERNOR_PREFIXES: &[&str] = &[
    "TGOV", "GAST", "GGOV", "HYGOV", "IEEEG", "IEESGO", "WSIEG", "WEHGOV", "PIDGOV", "DEGOV",
    "CRCMGV", "URGS", "WPIDHY", "HYG", "H6", "WSHYG", "TURCZT",
];

/// What [`substitutes`] found.
#[derive(Debug, Clone, Default)]
pub struct Substitutes {
    /// Supported records standing for unsupported ones (same file, line, bus, id).
    pub records: Vec<DyrRecord>,
    /// One line per unsupported record attached to a generator: substituted or why not.
    pub warnings: Vec<String>,
}

/// The substitute of every unsupported record of `data` that is attached to a generator of
/// `case` and belongs to a known family, per [`RULES`] or the generic fallback.
pub fn substitutes(data: &DynamicData, case: &Case) -> Substitutes {
    let mut taken: Vec<[bool; 4]> = vec![[false; 4]; case.generators.len()];
    for r in data.records.iter().filter(|r| r.supported) {
        if let (Some(g), Some(m)) = (r.generator, registry::model(&r.model)) {
            taken[g][registry::stage(&m.ctor)] = true;
        }
    }
    // A generator with a machine record of its own, supported or not, never gets the
    // converter stand-in: no case with a machine record runs without a machine.
    let mut machine_record = vec![false; case.generators.len()];
    for r in &data.records {
        let is_machine = match registry::model(&r.model) {
            Some(m) => registry::stage(&m.ctor) == 0,
            None => is_machine_model(&r.model),
        };
        if let (true, Some(g)) = (is_machine, r.generator) {
            machine_record[g] = true;
        }
    }
    let mut out = Substitutes::default();
    for rec in data.records.iter().filter(|r| !r.supported) {
        let Some(g) = rec.generator else { continue };
        let Some((to, values, note)) = choose(
            rec,
            &Context {
                mbase: case.generators[g].mbase,
            },
        ) else {
            continue;
        };
        let here = format!(
            "{}:{}: {} at bus {} id {}",
            rec.file.display(),
            rec.line,
            rec.model,
            rec.bus,
            rec.id
        );
        let target = registry::model(to);
        let (values, target) = match (values, target) {
            (Ok(v), Some(t)) => (v, t),
            (Err(e), _) => {
                out.warnings
                    .push(format!("{here} not substituted by {to}: {e}"));
                continue;
            }
            (_, None) => continue,
        };
        let stage = registry::stage(&target.ctor);
        if taken[g][stage] {
            out.warnings.push(format!(
                "{here} not substituted by {to}: the generator already has a {}",
                kind(&target.ctor)
            ));
            continue;
        }
        taken[g][stage] = true;
        out.warnings
            .push(format!("{here} substituted by {to}: {note}"));
        out.records.push(DyrRecord {
            model: to.to_string(),
            values,
            supported: true,
            n_icons: target.icons,
            ..rec.clone()
        });
    }
    add_missing_machines(data, case, &taken, &machine_record, &mut out);
    out
}

/// A REGCA1 record ([`MISSING_MACHINE`]) for every in-service generator without any machine
/// record; one whose machine record could not be substituted is reported instead (the
/// build then fails naming the generator).
fn add_missing_machines(
    data: &DynamicData,
    case: &Case,
    taken: &[[bool; 4]],
    machine_record: &[bool],
    out: &mut Substitutes,
) {
    let file = data
        .records
        .first()
        .map(|r| r.file.clone())
        .unwrap_or_default();
    for (g, gen) in case.generators.iter().enumerate() {
        if !gen.in_service || taken[g][0] {
            continue;
        }
        let bus = case.buses[gen.bus].number;
        if machine_record[g] {
            out.warnings.push(format!(
                "{}: generator at bus {bus} id {} has a machine record that could not be \
                 built or substituted: no converter stand-in (a machine record never runs \
                 without a machine)",
                file.display(),
                gen.id,
            ));
            continue;
        }
        out.warnings.push(format!(
            "{}: generator at bus {bus} id {} has no supported machine model: substituted by \
             {MISSING_MACHINE_MODEL} (converter, constant current commands at the power-flow \
             point, PSS/E example data; ZSOURCE unused)",
            file.display(),
            gen.id,
        ));
        out.records.push(DyrRecord {
            bus,
            model: MISSING_MACHINE_MODEL.into(),
            id: gen.id.clone(),
            values: MISSING_MACHINE.to_vec(),
            file: file.clone(),
            line: 0,
            generator: Some(g),
            supported: true,
            n_icons: registry::model(MISSING_MACHINE_MODEL).map_or(0, |m| m.icons),
        });
    }
}

/// Whether an unsupported record of model `name` describes a synchronous machine.
pub fn is_machine_model(name: &str) -> bool {
    MACHINE_PREFIXES.iter().any(|p| name.starts_with(p))
}

/// The generic substitute of an unsupported synchronous machine: GENROU from the first 14
/// values when the record has at least 14 (the GENROU layout that GENTPF, GENQEC and the
/// like extend), GENSAL from a 12-value record (the salient-pole layout); otherwise none.
fn machine_fallback(values: &[f64]) -> Choice {
    if values.len() >= 14 {
        let note = "generic machine fallback: the first 14 CONs read as GENROU's \
                    (T'do T''do T'qo T''qo H D Xd Xq X'd X'q X''d Xl S(1.0) S(1.2))";
        let v = checked(values[..14].to_vec(), genrou::Params::from_cons);
        ("GENROU", v, note)
    } else if values.len() == 12 {
        let note = "generic machine fallback: the 12 CONs read as GENSAL's \
                    (T'do T''do T''qo H D Xd Xq X'd X''d Xl S(1.0) S(1.2))";
        (
            "GENSAL",
            checked(values.to_vec(), gensal::Params::from_cons),
            note,
        )
    } else {
        let e = format!(
            "{} values match neither the GENROU (≥ 14) nor the GENSAL (12) layout",
            values.len()
        );
        ("GENROU", Err(e), "")
    }
}

/// The specific rule for DYR model `name` (upper case), if any.
pub fn rule(name: &str) -> Option<&'static Rule> {
    RULES.iter().find(|r| r.from == name)
}

/// A substitute: target model, converted values (or why they cannot be), note.
type Choice = (&'static str, Result<Vec<f64>, String>, &'static str);

/// The substitute for `rec`, if a rule or the fallback applies.
fn choose(rec: &DyrRecord, ctx: &Context) -> Option<Choice> {
    if let Some(rule) = rule(&rec.model) {
        return Some((rule.to, rule.apply(&rec.values, ctx), rule.note));
    }
    let starts = |list: &[&str]| list.iter().any(|p| rec.model.starts_with(p));
    if starts(MACHINE_PREFIXES) {
        Some(machine_fallback(&rec.values))
    } else if starts(STABILIZER_PREFIXES) {
        None
    } else if starts(EXCITER_PREFIXES) {
        let note = "generic exciter fallback (SEXS test data 0.4, 5, 20, 1, −50, 50)";
        Some(("SEXS", Ok(FALLBACK_EXCITER.to_vec()), note))
    } else if starts(GOVERNOR_PREFIXES) {
        let note = "generic governor fallback (TGOV1 0.05, 0.5, 1.2, 0, 2.1, 7, 0)";
        Some(("TGOV1", Ok(FALLBACK_GOVERNOR.to_vec()), note))
    } else {
        None
    }
}

fn kind(c: &Constructor) -> &'static str {
    match c {
        Constructor::Machine(_) => "machine model",
        Constructor::Exciter(_) => "exciter",
        Constructor::Governor(_) => "governor",
        Constructor::Stabilizer(_) => "stabilizer",
        Constructor::Electrical(_) => "electrical control",
        Constructor::Plant(_) => "plant control",
    }
}

/// Lag time constant that stands for an integrator in the PI-to-lead-lag conversions (s).
const PI_TB: f64 = 10.0;

fn checked<P, E: std::fmt::Display>(
    v: Vec<f64>,
    validate: impl Fn(&[f64]) -> Result<P, E>,
) -> Result<Vec<f64>, String> {
    validate(&v).map_err(|e| format!("converted data rejected: {e}"))?;
    Ok(v)
}

fn same_dc1(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    checked(c.to_vec(), ieeex1::Params::from_cons)
}

fn scrx(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    checked(c[..6].to_vec(), sexs::Params::from_cons)
}

/// ESST4B CONs: TR, KPR, KIR, VRMAX, VRMIN, TA, KPM, KIM, VMMAX, VMMIN, KG, KP, KI, VBMAX, KC,
/// XL, THETAP.
fn esst4b(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    let (kpr, kir, vrmax, vrmin, ta, vmmax, vmmin, kp) =
        (c[1], c[2], c[3], c[4], c[5], c[8], c[9], c[11]);
    if kir <= 0.0 || kp <= 0.0 {
        return Err(format!("needs KIR > 0 and KP > 0, got {kir}, {kp}"));
    }
    let (emax, emin) = (kp * vmmax * vrmax.abs(), kp * vmmin * vrmin.abs());
    let v = vec![(kpr / kir) / PI_TB, PI_TB, kp * kir * PI_TB, ta, emin, emax];
    checked(v, sexs::Params::from_cons)
}

/// EXPIC1 CONs: TR, KA, TA1, VR1, VR2, TA2, TA3, TA4, VRMAX, VRMIN, KF, TF1, TF2, EFDMAX,
/// EFDMIN, KE, TE, E1, SE1, E2, SE2, KP, KI, KC.
fn expic1(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    let (ka, ta1, ta2, vrmax, vrmin, efdmax, efdmin, kp) =
        (c[1], c[2], c[5], c[8], c[9], c[13], c[14], c[21]);
    let gain = if kp > 0.0 { kp } else { 1.0 };
    let (emax, emin) = if efdmax > efdmin {
        (efdmax, efdmin)
    } else {
        (gain * vrmax, gain * vrmin)
    };
    let v = vec![ta1 / PI_TB, PI_TB, gain * ka * PI_TB, ta2, emin, emax];
    checked(v, sexs::Params::from_cons)
}

/// GGOV1 values: ICONs Rselect, Flag, then R, Tpelec, maxerr, minerr, Kpgov, Kigov, Kdgov,
/// Tdgov, Vmax, Vmin, Tact, Kturb, Wfnl, Tb, Tc, Teng, Tfload, Kpload, Kiload, Ldref, Dm,
/// Ropen, Rclose, Kimw, Aset, Ka, Ta, Trate, db, Tsa, Tsb, Rup, Rdown.
fn ggov1(c: &[f64], ctx: &Context) -> Result<Vec<f64>, String> {
    let (rselect, r, vmax, vmin, tact, kturb, wfnl) =
        (c[0], c[2], c[10], c[11], c[12], c[13], c[14]);
    let (tb, tc, dm, trate) = (c[15], c[16], c[22], c[29]);
    let scale = if trate > 0.0 { trate / ctx.mbase } else { 1.0 };
    let droop = if rselect != 0.0 && r > 0.0 { r } else { 0.05 };
    let t1 = if tact > 0.0 { tact } else { 0.5 };
    let (t2, t3) = if tb > 0.0 { (tc, tb) } else { (0.0, 0.0) };
    let v = vec![
        droop / scale,
        t1,
        kturb * (vmax - wfnl) * scale,
        kturb * (vmin - wfnl) * scale,
        t2,
        t3,
        dm * scale,
    ];
    checked(v, tgov1::Params::from_cons)
}

/// HYGOV CONs: R, r, Tr, Tf, Tg, VELM, GMAX, GMIN, TW, At, Dturb, qNL.
fn hygov(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    let (r_perm, r_temp, tr, tg, gmax, gmin, tw, at, qnl) =
        (c[0], c[1], c[2], c[4], c[6], c[7], c[8], c[9], c[11]);
    if r_perm <= 0.0 {
        return Err(format!("needs R > 0, got {r_perm}"));
    }
    let v = vec![
        1.0 / r_perm,
        tr * (r_perm + r_temp) / r_perm,
        tr,
        tg,
        at * (gmax - qnl),
        at * (gmin - qnl),
        tw,
    ];
    checked(v, ieeeg2::Params::from_cons)
}

/// GENROE CONs: GENROU's 14.
fn same_genrou(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    checked(c.to_vec(), genrou::Params::from_cons)
}

/// GENSAE CONs: GENSAL's 12.
fn same_gensal(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    checked(c.to_vec(), gensal::Params::from_cons)
}

/// GENTPJ CONs: the 14 GENROU CONs, then Kis.
fn gentpj(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    checked(c[..14].to_vec(), genrou::Params::from_cons)
}

/// IEEET2 CONs: TR, KA, TA, VRMAX, VRMIN, KE, TE, KF, TF1, TF2, E1, SE1, E2, SE2.
fn ieeet2(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    let mut v = c[..9].to_vec();
    v[8] = c[8] + c[9];
    v.push(0.0);
    v.extend_from_slice(&c[10..14]);
    checked(v, ieeet1::Params::from_cons)
}

/// IEESGO CONs: T1, T2, T3, T4, T5, T6, K1, K2, K3, PMAX, PMIN.
fn ieesgo(c: &[f64], _: &Context) -> Result<Vec<f64>, String> {
    if c[6] <= 0.0 {
        return Err(format!("needs K1 > 0, got {}", c[6]));
    }
    let v = vec![1.0 / c[6], c[0] + c[2], c[9], c[10], c[1], c[3], 0.0];
    checked(v, tgov1::Params::from_cons)
}

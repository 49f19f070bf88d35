//! ESST1A: IEEE 421.5 type ST1A potential-source controlled-rectifier exciter (PSS/E
//! ESST1A, UEL and OEL inputs off); docs/models/esst1a.md.
//!
//! ```text
//! Ec ─▶ 1/(1+sTR) ─Vm─▶(−)Σ─▶ [VIMIN, VIMAX] ─VI─▶ (1+sTC)/(1+sTB) ─▶ (1+sTC1)/(1+sTB1)
//!        Vref, Vs (VOS = 1) ─▶(+)▲(−) VF                                         │
//!   ┌─────────────────────────────────────────────────────────────────────────────┘
//!   └▶ KA/(1+sTA) [VAMIN, VAMAX] ─VA─▶Σ─▶ lim ─▶ Efd
//!      Vs (VOS = 2) ─▶(+)  KLR·max(XadIfd − ILR, 0) ─▶(−)
//! lim: VT·VRMIN ≤ Efd ≤ VT·VRMAX − KC·XadIfd;  VF = sKF/(1+sTF) of the input of lim
//! ```
//! The VA lag is non-windup. No UEL/OEL model is attached, so the UEL input is 0 and the
//! HV/LV gates pass VA through (ICON UEL is read and reported, not used). A zero TR, TB,
//! TB1 or TA bypasses its block; `KF = 0` or `TF = 0` removes the rate feedback.

use std::sync::OnceLock;

use super::blocks::dc_exciter::magnitude;
use super::blocks::exciter_io::{exciter_io, ExciterInputs, Needs};
use super::blocks::st1_init::{set_states, St1Point};
use super::blocks::{expect_len, finite, non_negative, positive, widen, StateLayout};
use super::exst1::clamp_t;
use super::machine_common::Scalar;
use crate::dynamics::{
    InitError, InitVars, LocalLimit, MachineLinks, ParamError, Placement, Ports,
};

/// Slot of the voltage transducer state `Vm` (present when `TR > 0`).
pub const SLOT_VM: usize = 0;
/// Slot of the first lead-lag state (present when `TB > 0`).
pub const SLOT_LL1: usize = 1;
/// Slot of the second lead-lag state (present when `TB1 > 0`).
pub const SLOT_LL2: usize = 2;
/// Slot of the regulator output `VA` (present when `TA > 0`; non-windup `[VAMIN, VAMAX]`).
pub const SLOT_VA: usize = 3;
/// Slot of the rate-feedback state (present when `KF > 0` and `TF > 0`).
pub const SLOT_XF: usize = 4;

static SLOT_NAMES: [&str; 5] = ["vm", "vll1", "vll2", "va", "xf"];
static NAMES: OnceLock<Vec<Vec<&'static str>>> = OnceLock::new();

/// Where the stabilizer signal enters (ICON `VOS`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Vos {
    /// 1: at the voltage summing point.
    VoltageSum,
    /// 2: added to VA, after the regulator.
    AfterRegulator,
}

/// ESST1A parameters: ICONs `UEL`, `VOS`, then the 18 CONs in DYR order (pu on MBASE, s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// ICON 1 `UEL`: where a UEL signal would enter (1 summing point, 2 HV gate, 3 LV gate);
    /// no UEL model is attached, so it has no effect.
    pub uel: i32,
    /// ICON 2 `VOS`: stabilizer input location.
    pub vos: Vos,
    /// CON 1 `TR` (s): voltage transducer time constant; 0 bypasses.
    pub tr: f64,
    /// CON 2 `VIMAX` (pu).
    pub vimax: f64,
    /// CON 3 `VIMIN` (pu).
    pub vimin: f64,
    /// CON 4 `TC` (s): first lead.
    pub tc: f64,
    /// CON 5 `TB` (s): first lag; 0 bypasses.
    pub tb: f64,
    /// CON 6 `TC1` (s): second lead.
    pub tc1: f64,
    /// CON 7 `TB1` (s): second lag; 0 bypasses.
    pub tb1: f64,
    /// CON 8 `KA` (pu): regulator gain, `> 0`.
    pub ka: f64,
    /// CON 9 `TA` (s): regulator time constant; 0 makes VA = clamp(KA·input).
    pub ta: f64,
    /// CON 10 `VAMAX` (pu).
    pub vamax: f64,
    /// CON 11 `VAMIN` (pu).
    pub vamin: f64,
    /// CON 12 `VRMAX` (pu): upper output limit, scaled by VT.
    pub vrmax: f64,
    /// CON 13 `VRMIN` (pu): lower output limit, scaled by VT.
    pub vrmin: f64,
    /// CON 14 `KC` (pu): rectifier loading factor, `≥ 0`.
    pub kc: f64,
    /// CON 15 `KF` (pu): rate feedback gain.
    pub kf: f64,
    /// CON 16 `TF` (s): rate feedback time constant.
    pub tf: f64,
    /// CON 17 `KLR` (pu): field current limiter gain, `≥ 0`.
    pub klr: f64,
    /// CON 18 `ILR` (pu): field current limiter reference.
    pub ilr: f64,
}

impl Params {
    /// Parses and validates the 2 ICONs and 18 CONs.
    pub fn from_cons(values: &[f64]) -> Result<Params, ParamError> {
        expect_len("ESST1A", values, 20)?;
        let err = |field, message: String| Err(ParamError { field, message });
        let uel = values[0];
        if !(uel == 1.0 || uel == 2.0 || uel == 3.0) {
            return err("UEL", format!("must be 1, 2 or 3 (got {uel})"));
        }
        let vos = if values[1] == 1.0 {
            Vos::VoltageSum
        } else if values[1] == 2.0 {
            Vos::AfterRegulator
        } else {
            return err("VOS", format!("must be 1 or 2 (got {})", values[1]));
        };
        let c = &values[2..];
        let p = Params {
            uel: uel as i32,
            vos,
            tr: non_negative("TR", c[0])?,
            vimax: finite("VIMAX", c[1])?,
            vimin: finite("VIMIN", c[2])?,
            tc: non_negative("TC", c[3])?,
            tb: non_negative("TB", c[4])?,
            tc1: non_negative("TC1", c[5])?,
            tb1: non_negative("TB1", c[6])?,
            ka: positive("KA", c[7])?,
            ta: non_negative("TA", c[8])?,
            vamax: finite("VAMAX", c[9])?,
            vamin: finite("VAMIN", c[10])?,
            vrmax: finite("VRMAX", c[11])?,
            vrmin: finite("VRMIN", c[12])?,
            kc: non_negative("KC", c[13])?,
            kf: non_negative("KF", c[14])?,
            tf: non_negative("TF", c[15])?,
            klr: non_negative("KLR", c[16])?,
            ilr: finite("ILR", c[17])?,
        };
        for (lo, hi, name) in [
            (p.vimin, p.vimax, "VIMIN"),
            (p.vamin, p.vamax, "VAMIN"),
            (p.vrmin, p.vrmax, "VRMIN"),
        ] {
            if lo > hi {
                return err(name, format!("{name} {lo} exceeds its maximum {hi}"));
            }
        }
        if p.tb == 0.0 && p.tc != 0.0 {
            return err(
                "TC",
                "lead TC without lag TB is improper; set TB > 0 or TC = 0".into(),
            );
        }
        if p.tb1 == 0.0 && p.tc1 != 0.0 {
            return err(
                "TC1",
                "lead TC1 without lag TB1 is improper; set TB1 > 0 or TC1 = 0".into(),
            );
        }
        Ok(p)
    }
}

/// The ESST1A exciter of one machine. States (present ones, in this order): `vm`, `vll1`,
/// `vll2`, `va`, `xf`.
#[derive(Debug, Clone)]
pub struct Esst1a {
    p: Params,
    machine: MachineLinks,
    layout: StateLayout<5>,
    io: ExciterInputs,
    ports: Ports,
    limits: Vec<LocalLimit>,
    notes: Vec<String>,
    /// Notes made at construction (those after them come from initialisation).
    build_notes: usize,
    vref: f64,
    efd0: f64,
}

impl Esst1a {
    /// Builds the exciter of `machine`, states at `place.x0..`; the machine must expose its
    /// field current.
    pub fn new(
        params: Params,
        machine: &MachineLinks,
        place: Placement,
    ) -> Result<Self, ParamError> {
        let p = params;
        let layout = StateLayout::new([
            p.tr > 0.0,
            p.tb > 0.0,
            p.tb1 > 0.0,
            p.ta > 0.0,
            p.kf > 0.0 && p.tf > 0.0,
        ]);
        let needs = Needs {
            current: false,
            field_current: true,
        };
        let (ports, io) = exciter_io(layout.len(), machine, place, needs)?;
        let limits = layout
            .get(SLOT_VA)
            .map(|state| LocalLimit {
                state,
                lo: p.vamin,
                hi: p.vamax,
            })
            .into_iter()
            .collect();
        let who = format!(
            "ESST1A at bus {} (gen#{})",
            machine.bus_number, machine.generator
        );
        let mut notes = vec![format!(
            "{who}: UEL = {}, no UEL/OEL model attached: UEL input 0, HV/LV gates pass VA",
            p.uel
        )];
        if p.kf > 0.0 && p.tf == 0.0 {
            notes.push(format!(
                "{who}: KF = {} with TF = 0: rate feedback dropped",
                p.kf
            ));
        }
        if p.ta == 0.0 && layout.get(SLOT_XF).is_some() {
            notes.push(format!("{who}: TA = 0 with rate feedback: VF held at 0"));
        }
        Ok(Esst1a {
            p,
            machine: *machine,
            layout,
            io,
            ports,
            limits,
            build_notes: notes.len(),
            notes,
            vref: 0.0,
            efd0: 0.0,
        })
    }

    /// Local state index of a slot ([`SLOT_VM`], …), `None` when absent.
    pub fn local_index(&self, slot: usize) -> Option<usize> {
        self.layout.get(slot)
    }
    /// The parameters in effect: the record's, with any limit moved by initialisation.
    pub fn params(&self) -> &Params {
        &self.p
    }
    /// Voltage reference (set by initialisation).
    pub fn vref(&self) -> f64 {
        self.vref
    }
    /// Changes the voltage reference.
    pub fn set_vref(&mut self, vref: f64) {
        self.vref = vref;
    }

    /// Field-current limiter term `KLR·max(XadIfd − ILR, 0)`.
    fn ilim<T: Scalar>(&self, ifd: T) -> T {
        let d = ifd - self.p.ilr;
        if d.val() > 0.0 {
            d * self.p.klr
        } else {
            T::c(0.0)
        }
    }

    fn residual<T: Scalar>(&self, z: &[T], out: &mut [T]) {
        let p = &self.p;
        let (l, io) = (&self.layout, &self.io);
        let ec = magnitude(z[io.vr], z[io.vi]);
        let vm = l.get(SLOT_VM).map_or(ec, |i| z[i]);
        let vs = io.vs.map_or(T::c(0.0), |k| z[k]);
        let ifd = io.ifd.map_or(T::c(0.0), |k| z[k]);
        let (vs_sum, vs_after) = match p.vos {
            Vos::VoltageSum => (vs, T::c(0.0)),
            Vos::AfterRegulator => (T::c(0.0), vs),
        };
        let lead_lag = |slot, u: T, tc: f64, tb: f64| match l.get(slot) {
            Some(i) => z[i] + (u - z[i]) * (tc / tb),
            None => u,
        };
        // The rate feedback reads the limiter input u = VA − ILIM (+ Vs), i.e. a state
        // when TA > 0. With TA = 0 it is taken at its steady-state value (VF = 0) — the
        // algebraic loop is not closed; ESST1A data with TA = 0 and KF > 0 get a note.
        let xf = l.get(SLOT_XF).map(|i| z[i]);
        let tail = self.ilim(ifd) * -1.0 + vs_after;
        let vf_of = |u: T| xf.map_or(T::c(0.0), |x| (u - x) * (p.kf / p.tf));
        let va_state = l.get(SLOT_VA).map(|i| z[i]);
        let vf = va_state.map_or(T::c(0.0), |va| vf_of(va + tail));
        let e = vs_sum - vm - vf + self.vref;
        let vi = if e.val() > p.vimax {
            T::c(p.vimax)
        } else if e.val() < p.vimin {
            T::c(p.vimin)
        } else {
            e
        };
        let y1 = lead_lag(SLOT_LL1, vi, p.tc, p.tb);
        let y2 = lead_lag(SLOT_LL2, y1, p.tc1, p.tb1);
        let va = match va_state {
            Some(va) => va,
            None => clamp_t(y2 * p.ka, T::c(p.vamin), T::c(p.vamax)),
        };
        let u = va + tail;
        let efd = clamp_t(u, ec * p.vrmin, ec * p.vrmax - ifd * p.kc);
        if let Some(i) = l.get(SLOT_VM) {
            out[i] = (ec - vm) / p.tr;
        }
        if let Some(i) = l.get(SLOT_LL1) {
            out[i] = (vi - z[i]) / p.tb;
        }
        if let Some(i) = l.get(SLOT_LL2) {
            out[i] = (y1 - z[i]) / p.tb1;
        }
        if let Some(i) = l.get(SLOT_VA) {
            out[i] = (y2 * p.ka - va) / p.ta;
        }
        if let Some(i) = l.get(SLOT_XF) {
            out[i] = (u - z[i]) / p.tf;
        }
        out[l.len()] = efd - self.efd0;
    }
}

super::blocks::device_via_residual!(Esst1a, "ESST1A");

impl Esst1a {
    /// Steady state: `u0 = Efd0`, `VA0 = Efd0 + KLR·max(IFD0 − ILR, 0) − Vs0·[VOS = 2]`,
    /// lead-lags at `VI0 = VA0/KA`, `xf = u0` (VF = 0), `Vm0 = Ec0`,
    /// `Vref = Ec0 + VI0 − Vs0·[VOS = 1]`. An initial value beyond its limit moves the limit:
    /// `VRMAX` so that `VT0·VRMAX − KC·IFD0 = Efd0` (`VRMIN`: `VT0·VRMIN = Efd0`),
    /// `VAMAX`/`VAMIN` to `VA0`, `VIMAX`/`VIMIN` to `VI0`; each move leaves a note.
    fn init_steady_state(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let m = self.machine;
        let op = St1Point::read("ESST1A", &m, &self.ports, &self.io, vars)?;
        self.notes.truncate(self.build_notes);
        let who = format!("ESST1A at bus {} (gen#{})", m.bus_number, m.generator);
        let mut p = self.p;
        let (vs_sum, vs_after) = match p.vos {
            Vos::VoltageSum => (op.vs0, 0.0),
            Vos::AfterRegulator => (0.0, op.vs0),
        };
        let va0 = op.efd0 + self.ilim(op.ifd0) - vs_after;
        let notes = &mut self.notes;
        (p.vrmin, p.vrmax) =
            op.widen_output(notes, &who, (p.vrmin, p.vrmax), (0.0, p.kc * op.ifd0));
        (p.vamin, p.vamax) = widen(notes, &who, ("VAMIN", "VAMAX"), va0, (p.vamin, p.vamax));
        let vi0 = va0 / p.ka;
        (p.vimin, p.vimax) = widen(notes, &who, ("VIMIN", "VIMAX"), vi0, (p.vimin, p.vimax));
        for l in &mut self.limits {
            (l.lo, l.hi) = (p.vamin, p.vamax);
        }
        self.p = p;
        self.efd0 = op.efd0;
        self.vref = op.ec0 + vi0 - vs_sum;
        let values = [op.ec0, vi0, vi0, va0, op.efd0];
        set_states(vars, &self.ports, &self.layout, &values);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_rules() {
        // The PSID ESST1A benchmark data (test_case55), UEL 1, VOS 1.
        let mut c = [
            1.0, 1.0, 0.01, 5.0, -5.0, 14.142, 20.0, 14.142, 20.0, 200.0, 0.1, 6.3, 2.1, 6.0, 0.0,
            0.5, 0.01, 0.01, 0.01, 2.8,
        ];
        assert!(Params::from_cons(&c).is_ok());
        c[1] = 3.0;
        assert_eq!(Params::from_cons(&c).unwrap_err().field, "VOS");
        c[1] = 2.0;
        c[12] = 7.0;
        assert_eq!(Params::from_cons(&c).unwrap_err().field, "VAMIN");
        assert_eq!(Params::from_cons(&c[..19]).unwrap_err().field, "ESST1A");
    }
}

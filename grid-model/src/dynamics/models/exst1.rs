//! EXST1: IEEE type ST1 potential-source static exciter (PSS/E EXST1); docs/models/exst1.md.
//!
//! ```text
//! Ec ─▶ 1/(1+sTR) ─Vm─▶(−)Σ─▶ [VIMIN, VIMAX] ─VI─▶ (1+sTC)/(1+sTB) ─▶ KA/(1+sTA) ─VR─▶ lim ─▶ Efd
//!                Vref, Vs ─▶(+)▲(−)                                                      │
//!                              └──────────── VF = sKF/(1+sTF) ◀────────────────── VR ◀──┘
//! lim: VT·VRMIN − KC·XadIfd ≤ Efd ≤ VT·VRMAX − KC·XadIfd (static, on the output)
//! ```
//! A zero TR, TB or TA bypasses its block; `KF = 0` or `TF = 0` removes the rate feedback.
//! The regulator state VR has no limit of its own (PSID `EXST1`); the rate feedback reads VR.

use std::sync::OnceLock;

use super::blocks::dc_exciter::magnitude;
use super::blocks::exciter_io::{exciter_io, ExciterInputs, Needs};
use super::blocks::st1_init::{set_states, St1Point};
use super::blocks::{expect_len, finite, non_negative, positive, widen, StateLayout};
use super::machine_common::Scalar;
use crate::dynamics::{
    InitError, InitVars, LocalLimit, MachineLinks, ParamError, Placement, Ports,
};

/// Slot of the voltage transducer state `Vm` (present when `TR > 0`).
pub const SLOT_VM: usize = 0;
/// Slot of the lead-lag state (present when `TB > 0`).
pub const SLOT_LL: usize = 1;
/// Slot of the regulator output `VR` (present when `TA > 0`).
pub const SLOT_VR: usize = 2;
/// Slot of the rate-feedback state (present when `KF > 0` and `TF > 0`).
pub const SLOT_XF: usize = 3;

static SLOT_NAMES: [&str; 4] = ["vm", "vll", "vr", "xf"];
static NAMES: OnceLock<Vec<Vec<&'static str>>> = OnceLock::new();

/// EXST1 parameters (DYR order), pu on MBASE and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// CON 1 `TR` (s): voltage transducer time constant; 0 bypasses.
    pub tr: f64,
    /// CON 2 `VIMAX` (pu): upper limit of the voltage error.
    pub vimax: f64,
    /// CON 3 `VIMIN` (pu): lower limit of the voltage error.
    pub vimin: f64,
    /// CON 4 `TC` (s): lead time constant.
    pub tc: f64,
    /// CON 5 `TB` (s): lag time constant; 0 bypasses the lead-lag.
    pub tb: f64,
    /// CON 6 `KA` (pu): regulator gain, `> 0`.
    pub ka: f64,
    /// CON 7 `TA` (s): regulator time constant; 0 makes VR = KA·(lead-lag output).
    pub ta: f64,
    /// CON 8 `VRMAX` (pu): upper output limit, scaled by VT.
    pub vrmax: f64,
    /// CON 9 `VRMIN` (pu): lower output limit, scaled by VT.
    pub vrmin: f64,
    /// CON 10 `KC` (pu): rectifier loading factor on `XadIfd`, `≥ 0`.
    pub kc: f64,
    /// CON 11 `KF` (pu): rate feedback gain.
    pub kf: f64,
    /// CON 12 `TF` (s): rate feedback time constant.
    pub tf: f64,
}

impl Params {
    /// Parses and validates the 12 CONs in PSS/E order.
    pub fn from_cons(cons: &[f64]) -> Result<Params, ParamError> {
        expect_len("EXST1", cons, 12)?;
        let c = cons;
        let p = Params {
            tr: non_negative("TR", c[0])?,
            vimax: finite("VIMAX", c[1])?,
            vimin: finite("VIMIN", c[2])?,
            tc: non_negative("TC", c[3])?,
            tb: non_negative("TB", c[4])?,
            ka: positive("KA", c[5])?,
            ta: non_negative("TA", c[6])?,
            vrmax: finite("VRMAX", c[7])?,
            vrmin: finite("VRMIN", c[8])?,
            kc: non_negative("KC", c[9])?,
            kf: non_negative("KF", c[10])?,
            tf: non_negative("TF", c[11])?,
        };
        let err = |field, message: String| Err(ParamError { field, message });
        if p.vimin > p.vimax {
            return err(
                "VIMIN",
                format!("VIMIN {} exceeds VIMAX {}", p.vimin, p.vimax),
            );
        }
        if p.vrmin > p.vrmax {
            return err(
                "VRMIN",
                format!("VRMIN {} exceeds VRMAX {}", p.vrmin, p.vrmax),
            );
        }
        if p.tb == 0.0 && p.tc != 0.0 {
            return err(
                "TC",
                "lead TC without lag TB is improper; set TB > 0 or TC = 0".into(),
            );
        }
        Ok(p)
    }
}

/// `v` limited to `[lo, hi]`, bounds that depend on the inputs (their derivative is carried
/// when a bound is active).
pub(crate) fn clamp_t<T: Scalar>(v: T, lo: T, hi: T) -> T {
    if v.val() > hi.val() {
        hi
    } else if v.val() < lo.val() {
        lo
    } else {
        v
    }
}

/// The EXST1 exciter of one machine. States (present ones, in this order): `vm` (TR > 0),
/// `vll` (TB > 0), `vr` (TA > 0), `xf` (KF, TF > 0).
#[derive(Debug, Clone)]
pub struct Exst1 {
    p: Params,
    machine: MachineLinks,
    layout: StateLayout<4>,
    io: ExciterInputs,
    ports: Ports,
    limits: Vec<LocalLimit>,
    notes: Vec<String>,
    /// Notes made at construction (those after them come from initialisation).
    build_notes: usize,
    vref: f64,
    efd0: f64,
}

impl Exst1 {
    /// Builds the exciter of `machine`, states at `place.x0..`; the machine must expose its
    /// field current (GENROU, GENSAL and their exponential forms).
    pub fn new(
        params: Params,
        machine: &MachineLinks,
        place: Placement,
    ) -> Result<Self, ParamError> {
        let p = params;
        let feedback = p.kf > 0.0 && p.tf > 0.0;
        let layout = StateLayout::new([p.tr > 0.0, p.tb > 0.0, p.ta > 0.0, feedback]);
        let needs = Needs {
            current: false,
            field_current: true,
        };
        let (ports, io) = exciter_io(layout.len(), machine, place, needs)?;
        let mut notes = Vec::new();
        if p.kf > 0.0 && p.tf == 0.0 {
            notes.push(format!(
                "EXST1 at bus {} (gen#{}): KF = {} with TF = 0: rate feedback dropped",
                machine.bus_number, machine.generator, p.kf
            ));
        }
        Ok(Exst1 {
            p,
            machine: *machine,
            layout,
            io,
            ports,
            limits: Vec::new(),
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

    fn residual<T: Scalar>(&self, z: &[T], out: &mut [T]) {
        let p = &self.p;
        let (l, io) = (&self.layout, &self.io);
        let st = |slot| l.get(slot).map(|i| z[i]);
        let ec = magnitude(z[io.vr], z[io.vi]);
        let vm = st(SLOT_VM).unwrap_or(ec);
        let vs = io.vs.map_or(T::c(0.0), |k| z[k]);
        let ifd = io.ifd.map_or(T::c(0.0), |k| z[k]);
        let kfb = if l.get(SLOT_XF).is_some() {
            p.kf / p.tf
        } else {
            0.0
        };
        let xf = l.get(SLOT_XF).map_or(T::c(0.0), |i| z[i]);
        let e0 = vs - vm + self.vref;
        let lim = |e: T| {
            if e.val() > p.vimax {
                T::c(p.vimax)
            } else if e.val() < p.vimin {
                T::c(p.vimin)
            } else {
                e
            }
        };
        // Lead-lag output r·VI + (1 − r)·x (r = TC/TB; VI itself when bypassed).
        let (r, x_ll) = match l.get(SLOT_LL) {
            Some(i) => (p.tc / p.tb, z[i]),
            None => (1.0, T::c(0.0)),
        };
        let ll = |vi: T| vi * r + x_ll * (1.0 - r);
        let (vr, vi) = match l.get(SLOT_VR) {
            Some(i) => (z[i], lim(e0 - (z[i] - xf) * kfb)),
            None => {
                // TA = 0: VR = KA·ll(VI), VI = lim(e0 − KF/TF·(VR − xf)), solved exactly.
                let vr_free =
                    (x_ll * (1.0 - r) + (e0 + xf * kfb) * r) * p.ka / (1.0 + p.ka * r * kfb);
                let vi_free = e0 - (vr_free - xf) * kfb;
                if vi_free.val() > p.vimax || vi_free.val() < p.vimin {
                    let vi = lim(vi_free);
                    (ll(vi) * p.ka, vi)
                } else {
                    (vr_free, vi_free)
                }
            }
        };
        let vt = ec;
        let efd = clamp_t(vr, vt * p.vrmin - ifd * p.kc, vt * p.vrmax - ifd * p.kc);
        if let Some(i) = l.get(SLOT_VM) {
            out[i] = (ec - vm) / p.tr;
        }
        if let Some(i) = l.get(SLOT_LL) {
            out[i] = (vi - z[i]) / p.tb;
        }
        if let Some(i) = l.get(SLOT_VR) {
            out[i] = (ll(vi) * p.ka - vr) / p.ta;
        }
        if let Some(i) = l.get(SLOT_XF) {
            out[i] = (vr - z[i]) / p.tf;
        }
        out[l.len()] = efd - self.efd0;
    }
}

super::blocks::device_via_residual!(Exst1, "EXST1");

impl Exst1 {
    /// Steady state: `VR0 = Efd0`, lead-lag and error at `VI0 = VR0/KA`, `VF0 = 0`
    /// (`xf = VR0`), `Vm0 = Ec0`, `Vref = Ec0 + VI0 − Vs0`. An `Efd0` beyond the output
    /// limits moves `VRMAX` (or `VRMIN`) so that `VT0·VRMAX − KC·IFD0 = Efd0`, a `VI0` beyond
    /// `[VIMIN, VIMAX]` moves that limit to `VI0`; each move leaves a note.
    fn init_steady_state(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let m = self.machine;
        let op = St1Point::read("EXST1", &m, &self.ports, &self.io, vars)?;
        self.notes.truncate(self.build_notes);
        let who = format!("EXST1 at bus {} (gen#{})", m.bus_number, m.generator);
        let p = &mut self.p;
        let kc_ifd = p.kc * op.ifd0;
        (p.vrmin, p.vrmax) =
            op.widen_output(&mut self.notes, &who, (p.vrmin, p.vrmax), (kc_ifd, kc_ifd));
        let vi0 = op.efd0 / p.ka;
        (p.vimin, p.vimax) = widen(
            &mut self.notes,
            &who,
            ("VIMIN", "VIMAX"),
            vi0,
            (p.vimin, p.vimax),
        );
        self.efd0 = op.efd0;
        self.vref = op.ec0 + vi0 - op.vs0;
        let values = [op.ec0, vi0, op.efd0, op.efd0];
        set_states(vars, &self.ports, &self.layout, &values);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_rules() {
        // The PSID 4-bus benchmark record.
        let mut c = [
            0.01, 5.0, -5.0, 10.0, 20.0, 200.0, 0.1, 6.0, 0.0, 0.0, 0.0, 0.1,
        ];
        assert!(Params::from_cons(&c).is_ok());
        c[5] = 0.0;
        assert_eq!(Params::from_cons(&c).unwrap_err().field, "KA");
        c[5] = 200.0;
        c[4] = 0.0;
        assert_eq!(Params::from_cons(&c).unwrap_err().field, "TC");
        assert_eq!(Params::from_cons(&c[..11]).unwrap_err().field, "EXST1");
    }
}

//! IEEET1: IEEE 1968 Type 1 DC exciter (PSS/E), psse-models.md §4; docs/models/ieeet1.md.
//!
//! ```text
//! Ec ─▶ 1/(1+sTR) ─Vm─▶(−)Σ(+)◀─ Vref        VR ∈ [VRMIN, VRMAX] (non-windup)
//!                       (−)▲    └─▶ KA/(1+sTA) ─VR─▶Σ─▶ 1/(sTE) ─┬─▶ Efd
//!                          │                        ▲(−)          │
//!                          │               (KE + SE(Efd))·Efd ◀───┤
//!                          └──── VF ◀── KF·s/(1+sTF) ◀────────────┘
//! ```

use super::blocks::{
    dc_exciter::{EFD, VM, VR, XF},
    expect_len, finite, non_negative, positive, DcExciter, DcExciterData, QuadSat,
};
use crate::dynamics::{MachineLinks, ParamError, Placement};

/// Slot of `Vm` (see [`Ieeet1::local_index`]).
pub const SLOT_VM: usize = VM;
/// Slot of `VR`.
pub const SLOT_VR: usize = VR;
/// Slot of `Efd`.
pub const SLOT_EFD: usize = EFD;
/// Slot of `xf`.
pub const SLOT_XF: usize = XF;

/// IEEET1 parameters (DYR order), pu on MBASE and seconds, after validation and the
/// parameter-only PSS/E rule for `VRMAX = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// CON 1 `TR` (s): voltage transducer time constant; 0 bypasses (`Vm = Ec`).
    pub tr: f64,
    /// CON 2 `KA` (pu): regulator gain, `> 0`.
    pub ka: f64,
    /// CON 3 `TA` (s): regulator time constant; 0 makes `VR = clamp(KA·e)`.
    pub ta: f64,
    /// CON 4 `VRMAX` (pu): regulator upper limit; computed when entered as 0.
    pub vrmax: f64,
    /// CON 5 `VRMIN` (pu): regulator lower limit; `−VRMAX` when `VRMAX` was computed.
    pub vrmin: f64,
    /// CON 6 `KE` (pu): exciter constant; 0 means computed at initialisation.
    pub ke: f64,
    /// CON 7 `TE` (s): exciter time constant, `> 0`.
    pub te: f64,
    /// CON 8 `KF` (pu): rate-feedback gain.
    pub kf: f64,
    /// CON 9 `TF` (s): rate-feedback time constant, `> 0`.
    pub tf: f64,
    /// CON 10 `Switch`: unused by PSS/E (kept as entered).
    pub switch: f64,
    /// CONs 11–14 `E1, SE(E1), E2, SE(E2)` fitted to the quadratic saturation (any 0: none).
    pub sat: QuadSat,
    /// CON 13 `E2` (pu), used by the `VRMAX = 0` rule.
    pub e2: f64,
    /// Whether `VRMAX`/`VRMIN` were computed from `VRMAX = 0`.
    pub vrmax_computed: bool,
}

impl Params {
    /// Parses and validates the 14 CONs in PSS/E order.
    pub fn from_cons(cons: &[f64]) -> Result<Params, ParamError> {
        expect_len("IEEET1", cons, 14)?;
        let c = cons;
        let sat = QuadSat::fit(["E1", "SE(E1)", "E2", "SE(E2)"], c[10], c[11], c[12], c[13])?;
        let data = DcExciterData {
            tr: non_negative("TR", c[0])?,
            ka: positive("KA", c[1])?,
            ta: non_negative("TA", c[2])?,
            tb: 0.0,
            tc: 0.0,
            vrmax: finite("VRMAX", c[3])?,
            vrmin: finite("VRMIN", c[4])?,
            ke: finite("KE", c[5])?,
            te: positive("TE", c[6])?,
            kf: finite("KF", c[7])?,
            tf: positive("TF", c[8])?,
            sat,
            e2: c[12],
            vrmax_computed: false,
            efd_floor: false,
            vt_scaled_limits: false,
        }
        .apply_zero_rules()?;
        Ok(Params {
            tr: data.tr,
            ka: data.ka,
            ta: data.ta,
            vrmax: data.vrmax,
            vrmin: data.vrmin,
            ke: data.ke,
            te: data.te,
            kf: data.kf,
            tf: data.tf,
            switch: c[9],
            sat,
            e2: data.e2,
            vrmax_computed: data.vrmax_computed,
        })
    }

    fn data(&self) -> DcExciterData {
        DcExciterData {
            tr: self.tr,
            ka: self.ka,
            ta: self.ta,
            tb: 0.0,
            tc: 0.0,
            vrmax: self.vrmax,
            vrmin: self.vrmin,
            ke: self.ke,
            te: self.te,
            kf: self.kf,
            tf: self.tf,
            sat: self.sat,
            e2: self.e2,
            vrmax_computed: self.vrmax_computed,
            efd_floor: false,
            vt_scaled_limits: false,
        }
    }
}

/// The IEEET1 exciter of one machine. States (present ones, in this order): `vm` (TR > 0),
/// `vr` (TA > 0, non-windup `[VRMIN, VRMAX]`), `efd`, `xf`.
#[derive(Debug, Clone)]
pub struct Ieeet1 {
    core: DcExciter,
}

impl Ieeet1 {
    /// Builds the exciter of `machine`, states at `place.x0..`.
    pub fn new(params: Params, machine: &MachineLinks, place: Placement) -> Self {
        Ieeet1 {
            core: DcExciter::new("IEEET1", params.data(), machine, place),
        }
    }
    /// Local state index of a slot ([`SLOT_VM`], …), `None` when bypassed.
    pub fn local_index(&self, slot: usize) -> Option<usize> {
        self.core.layout().get(slot)
    }
    /// Effective `KE` (computed at initialisation when entered as 0).
    pub fn ke(&self) -> f64 {
        self.core.ke()
    }
    /// Effective `[VRMIN, VRMAX]`.
    pub fn vr_limits(&self) -> (f64, f64) {
        (self.core.data().vrmin, self.core.data().vrmax)
    }
    /// Voltage reference (set by initialisation).
    pub fn vref(&self) -> f64 {
        self.core.vref()
    }
    /// Changes the voltage reference.
    pub fn set_vref(&mut self, vref: f64) {
        self.core.set_vref(vref);
    }
}

super::blocks::device_via_core!(Ieeet1, warnings);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{Device, LocalLimit, Var};

    fn links() -> MachineLinks {
        MachineLinks {
            generator: 0,
            bus: 0,
            bus_number: 1,
            delta: Var::X(10),
            omega: Var::X(11),
            efd: Var::Y(2),
            pm: Var::Y(3),
            mbase: 100.0,
            outputs: None,
        }
    }

    #[test]
    fn zero_time_constants_remove_states() {
        let mut c = [
            0.1, 100.0, 0.02, 5.0, -5.0, 1.0, 0.1, 0.03, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        let place = Placement { x0: 3, y0: 0 };
        let d = Ieeet1::new(Params::from_cons(&c).unwrap(), &links(), place);
        assert_eq!(d.state_names(), &["vm", "vr", "efd", "xf"]);
        assert_eq!(
            d.limits(),
            &[LocalLimit {
                state: 1,
                lo: -5.0,
                hi: 5.0
            }]
        );
        assert_eq!(d.ports().inputs[0], Var::X(3));
        assert_eq!(d.ports().outputs.last(), Some(&Var::Y(2)));
        (c[0], c[2]) = (0.0, 0.0);
        let d = Ieeet1::new(Params::from_cons(&c).unwrap(), &links(), place);
        assert_eq!(d.state_names(), &["efd", "xf"]);
        assert!(d.limits().is_empty());
        assert_eq!(d.local_index(SLOT_EFD), Some(0));
    }

    #[test]
    fn vrmax_rule_with_positive_ke_scales_by_e2() {
        let c = [
            0.0, 100.0, 0.02, 0.0, 0.0, 0.5, 0.1, 0.03, 1.0, 0.0, 2.9, 0.5, 3.9, 0.86,
        ];
        let p = Params::from_cons(&c).unwrap();
        assert!((p.vrmax - (0.5 + 0.86) * 3.9).abs() < 1e-12);
        assert_eq!(p.vrmin, -p.vrmax);
        // Saturation disabled and KE ≤ 0: the computed VRMAX is 0, which is rejected.
        let c = [
            0.0, 100.0, 0.02, 0.0, 0.0, 0.0, 0.1, 0.03, 1.0, 0.0, 0.0, 0.5, 3.9, 0.86,
        ];
        assert_eq!(Params::from_cons(&c).unwrap_err().field, "VRMAX");
    }

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        use crate::dynamics::models::jacobian_check::fd_gap;
        // Paper data (VRMAX = 0, KE = 0 rules, saturation), then TR = TA = 0 (static clamp),
        // then entered limits without saturation; kicks small enough to stay off the kinks.
        let paper = [
            0.1, 100.0, 0.02, 0.0, 0.0, 0.0, 0.1, 0.03, 1.0, 0.0, 2.9, 0.5, 3.9, 0.86,
        ];
        let mut static_gain = paper;
        (static_gain[0], static_gain[2]) = (0.0, 0.0);
        let plain = [
            0.02, 50.0, 0.05, 5.0, -5.0, 1.0, 0.5, 0.06, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        for (cons, efd0) in [(paper, 3.2), (static_gain, 2.0), (plain, 1.5)] {
            let p = Params::from_cons(&cons).unwrap();
            let mut d = Ieeet1::new(p, &links(), Placement { x0: 3, y0: 0 });
            let (mut x, mut y) = (vec![0.0; 12], vec![1.02, 0.15, efd0, 0.8]);
            let n = d.state_names().len();
            let kick: Vec<f64> = (0..n + 2).map(|k| 1e-4 * (k as f64 + 1.0)).collect();
            let gap = fd_gap(&mut d, &mut x, &mut y, &kick);
            assert!(gap < 1e-5, "{cons:?}: {gap:e}");
        }
    }
}

//! ESDC1A: IEEE 421.5-2005 type DC1A DC commutator exciter (PSS/E); docs/models/esdc1a.md.
//! The IEEEX1 diagram (shared core `blocks::dc_exciter`) with a non-windup floor `Efd ≥ 0` on
//! the exciter state (OpenIPSL `ESDC1A.mo`, `RotatingExciterLimited`).
//!
//! ```text
//! Ec ─▶ 1/(1+sTR) ─Vm─▶Σ◀─ Vref, Vs ─▶ (1+sTC)/(1+sTB) ─▶ KA/(1+sTA) ─VR─▶Σ─▶ 1/(sTE) ─┬─▶ Efd ≥ 0
//!                      ▲(−) VF                      [VRMIN, VRMAX]       ▲(−)          │
//!                      │                                 (KE + SE(Efd))·Efd ◀──────────┤
//!                      └──── KF·s/(1+sTF1) ◀───────────────────────────────────────────┘
//! ```

use super::blocks::dc_exciter::{EFD, VLL, VM, VR, XF};
use super::blocks::{DcExciter, DcExciterData};
use crate::dynamics::{MachineLinks, ParamError, Placement};

/// Slot of `Vm` (see [`Esdc1a::local_index`]).
pub const SLOT_VM: usize = VM;
/// Slot of the lead-lag state.
pub const SLOT_VLL: usize = VLL;
/// Slot of `VR`.
pub const SLOT_VR: usize = VR;
/// Slot of `Efd`.
pub const SLOT_EFD: usize = EFD;
/// Slot of `xf`.
pub const SLOT_XF: usize = XF;

/// ESDC1A parameters: the 16 CONs `TR KA TA TB TC VRMAX VRMIN KE TE KF TF1 Switch E1 SE(E1)
/// E2 SE(E2)` (pu on MBASE, seconds) after validation and the PSS/E `VRMAX = 0` rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// The validated DC-exciter data (with the `Efd ≥ 0` floor).
    pub data: DcExciterData,
}

impl Params {
    /// Parses and validates the 16 CONs in PSS/E order.
    pub fn from_cons(cons: &[f64]) -> Result<Params, ParamError> {
        let mut data = DcExciterData::from_dc1_cons("ESDC1A", cons)?;
        data.efd_floor = true;
        Ok(Params { data })
    }
}

/// The ESDC1A exciter of one machine. States (present ones, in this order): `vm` (TR > 0),
/// `vll` (TB > 0), `vr` (TA > 0, non-windup `[VRMIN, VRMAX]`), `efd` (non-windup `≥ 0`), `xf`.
#[derive(Debug, Clone)]
pub struct Esdc1a {
    core: DcExciter,
}

impl Esdc1a {
    /// Builds the exciter of `machine`, states at `place.x0..`.
    pub fn new(params: Params, machine: &MachineLinks, place: Placement) -> Self {
        Esdc1a {
            core: DcExciter::new("ESDC1A", params.data, machine, place),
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
    /// Voltage reference (set by initialisation).
    pub fn vref(&self) -> f64 {
        self.core.vref()
    }
}

super::blocks::device_via_core!(Esdc1a, warnings);

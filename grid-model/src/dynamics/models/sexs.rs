//! SEXS: simplified excitation system (PSS/E), psse-models.md §6; docs/models/sexs.md.
//!
//! ```text
//! Vref ─▶Σ─e─▶ (1 + s·TA)/(1 + s·TB) ─y─▶ K/(1 + s·TE) ─▶ Efd ∈ [EMIN, EMAX] (non-windup)
//!   Ec ──▶(−)
//!   Vs ──▶(+)  (stabilizer signal, read when the machine exposes its outputs)
//! ```
//! With `TE = 0`, `Efd = clamp(K·y, EMIN, EMAX)` is written directly into the machine's `Efd`
//! row (no state).

use std::sync::OnceLock;

use super::blocks::dc_exciter::magnitude;
use super::blocks::dual::{dual_jacobian, sclamp};
use super::blocks::{
    exciter_ports, expect_len, finite, init_error, non_negative, positive, widen, StateLayout,
};
use super::genrou::Scalar;
use crate::dynamics::{
    bus_vi, bus_vr, Device, InitError, InitVars, LocalLimit, MachineLinks, ParamError, Placement,
    Ports, Var,
};

/// Slot of the lead-lag state `xl` (always present, `TB > 0`).
pub const SLOT_XL: usize = 0;
/// Slot of the field-voltage state `Efd` (present when `TE > 0`).
pub const SLOT_EFD: usize = 1;

static SLOT_NAMES: [&str; 2] = ["xl", "efd"];
static NAMES: OnceLock<Vec<Vec<&'static str>>> = OnceLock::new();

/// SEXS parameters (DYR order), pu on MBASE and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// CON 1 `TA/TB`: lead-to-lag ratio of the lead-lag.
    pub ta_tb: f64,
    /// CON 2 `TB` (s): lead-lag lag time constant, `> 0`.
    pub tb: f64,
    /// CON 3 `K` (pu): exciter gain, `> 0`.
    pub k: f64,
    /// CON 4 `TE` (s): exciter time constant; 0 makes `Efd = clamp(K·y)`.
    pub te: f64,
    /// CON 5 `EMIN` (pu): lower field-voltage limit.
    pub emin: f64,
    /// CON 6 `EMAX` (pu): upper field-voltage limit, `≥ EMIN`.
    pub emax: f64,
}

impl Params {
    /// Parses and validates the 6 CONs in PSS/E order.
    pub fn from_cons(cons: &[f64]) -> Result<Params, ParamError> {
        expect_len("SEXS", cons, 6)?;
        let p = Params {
            ta_tb: non_negative("TA/TB", cons[0])?,
            tb: positive("TB", cons[1])?,
            k: positive("K", cons[2])?,
            te: non_negative("TE", cons[3])?,
            emin: finite("EMIN", cons[4])?,
            emax: finite("EMAX", cons[5])?,
        };
        if p.emin > p.emax {
            return Err(ParamError {
                field: "EMAX",
                message: format!("EMAX {} below EMIN {}", p.emax, p.emin),
            });
        }
        Ok(p)
    }
}

/// The SEXS exciter of one machine. States: `xl`, then `efd` when `TE > 0`.
#[derive(Debug, Clone)]
pub struct Sexs {
    p: Params,
    machine: MachineLinks,
    layout: StateLayout<2>,
    ports: Ports,
    limits: Vec<LocalLimit>,
    /// Local input index of the stabilizer signal `Vs`, when the machine exposes it.
    vs: Option<usize>,
    vref: f64,
    efd0: f64,
    /// Limits moved at initialisation (PowerWorld's rule), for the build warnings.
    notes: Vec<String>,
}

impl Sexs {
    /// Builds the exciter of `machine`, states at `place.x0..`.
    pub fn new(params: Params, machine: &MachineLinks, place: Placement) -> Self {
        let layout = StateLayout::new([true, params.te > 0.0]);
        let limits = layout
            .get(SLOT_EFD)
            .map(|state| LocalLimit {
                state,
                lo: params.emin,
                hi: params.emax,
            })
            .into_iter()
            .collect();
        let mut ports = exciter_ports(layout.len(), machine, place);
        let vs = machine.outputs.map(|o| {
            ports.inputs.push(o.vs);
            ports.inputs.len() - 1
        });
        Sexs {
            p: params,
            machine: *machine,
            layout,
            ports,
            limits,
            vs,
            vref: 0.0,
            efd0: 0.0,
            notes: Vec::new(),
        }
    }
    /// Local state index of a slot, `None` when bypassed.
    pub fn local_index(&self, slot: usize) -> Option<usize> {
        self.layout.get(slot)
    }
    /// Voltage reference (set by initialisation).
    pub fn vref(&self) -> f64 {
        self.vref
    }
    /// Changes the voltage reference.
    pub fn set_vref(&mut self, vref: f64) {
        self.vref = vref;
    }

    /// Residual over any [`Scalar`]: `e = Vref + Vs − Ec`, the lead-lag, then the limited lag
    /// (or the clamped gain when `TE = 0`); last the `Efd − Efd0` term.
    fn residual<T: Scalar>(&self, z: &[T], out: &mut [T]) {
        let p = &self.p;
        let n = self.layout.len();
        let vs = self.vs.map_or(T::c(0.0), |k| z[k]);
        let e = vs - magnitude(z[n], z[n + 1]) + self.vref;
        let xl = z[0];
        let y = xl + (e - xl) * p.ta_tb;
        out[0] = (e - xl) / p.tb;
        let efd = match self.layout.get(SLOT_EFD) {
            Some(i) => {
                out[i] = (y * p.k - z[i]) / p.te;
                z[i]
            }
            None => sclamp(y * p.k, p.emin, p.emax),
        };
        out[n] = efd - self.efd0;
    }
}

impl Device for Sexs {
    fn model(&self) -> &'static str {
        "SEXS"
    }
    fn state_names(&self) -> &'static [&'static str] {
        self.layout.names(&SLOT_NAMES, &NAMES)
    }
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn limits(&self) -> &[LocalLimit] {
        &self.limits
    }
    fn warnings(&self) -> &[String] {
        &self.notes
    }

    fn eval(&self, _t: f64, inputs: &[f64], outputs: &mut [f64]) {
        self.residual(inputs, outputs);
    }

    fn jacobian(&self, _t: f64, inputs: &[f64], jac: &mut [f64]) {
        let n_out = self.ports.outputs.len();
        dual_jacobian(inputs, n_out, jac, |z, out| self.residual(z, out));
    }

    /// psse-models.md §6c: `xl = Efd0/K`, `Vref = Ec0 + Efd0/K`, `Efd = Efd0`. An `Efd0`
    /// outside `[EMIN, EMAX]` moves the violated limit to it, with a note (PowerWorld's rule).
    fn init(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let m = self.machine;
        let efd0 = vars.get(m.efd);
        let ec0 = vars.get(bus_vr(m.bus)).hypot(vars.get(bus_vi(m.bus)));
        if !(efd0.is_finite() && ec0.is_finite()) {
            return Err(init_error(
                "SEXS",
                &m,
                format!("non-finite Efd0 {efd0} or Ec0 {ec0}"),
            ));
        }
        self.notes.clear();
        let who = format!("SEXS at bus {} (gen#{})", m.bus_number, m.generator);
        let names = ("EMIN", "EMAX");
        (self.p.emin, self.p.emax) = widen(
            &mut self.notes,
            &who,
            names,
            efd0,
            (self.p.emin, self.p.emax),
        );
        for l in &mut self.limits {
            (l.lo, l.hi) = (self.p.emin, self.p.emax);
        }
        let vs0 = match (self.vs, m.outputs) {
            (Some(_), Some(o)) => vars.get(o.vs),
            _ => 0.0,
        };
        self.efd0 = efd0;
        self.vref = ec0 - vs0 + efd0 / self.p.k;
        if let Some(Var::X(x0)) = self.ports.inputs.first().copied() {
            vars.set(Var::X(x0), efd0 / self.p.k);
            if let Some(i) = self.layout.get(SLOT_EFD) {
                vars.set(Var::X(x0 + i), efd0);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn te_zero_has_no_efd_state_and_limits_are_checked() {
        let p = Params::from_cons(&[0.1, 10.0, 100.0, 0.0, 0.0, 4.0]).unwrap();
        let links = MachineLinks {
            generator: 0,
            bus: 0,
            bus_number: 1,
            delta: Var::X(10),
            omega: Var::X(11),
            efd: Var::Y(2),
            pm: Var::Y(3),
            mbase: 100.0,
            outputs: None,
        };
        let d = Sexs::new(p, &links, Placement { x0: 0, y0: 4 });
        assert_eq!(d.state_names(), &["xl"]);
        assert!(d.limits().is_empty());
        assert_eq!(d.ports().outputs, vec![Var::X(0), Var::Y(2)]);
        assert_eq!(
            Params::from_cons(&[0.1, 10.0, 100.0, 0.1, 5.0, 4.0])
                .unwrap_err()
                .field,
            "EMAX"
        );
        assert_eq!(
            Params::from_cons(&[0.1, 10.0, 0.0, 0.1, 0.0, 4.0])
                .unwrap_err()
                .field,
            "K"
        );
        assert_eq!(
            Params::from_cons(&[0.1, 10.0, 1.0, -0.1, 0.0, 4.0])
                .unwrap_err()
                .field,
            "TE"
        );
    }
}

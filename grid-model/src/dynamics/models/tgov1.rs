//! TGOV1: steam turbine-governor (PSS/E), psse-models.md §7; docs/models/tgov1.md.
//!
//! ```text
//! Pref ─▶Σ─▶ 1/R ─▶ 1/(1 + s·T1) ─Pv─▶ (1 + s·T2)/(1 + s·T3) ─y─▶Σ─▶ Pm (pu on MBASE)
//!   Δω ─▶(−)        Pv ∈ [VMIN, VMAX] (non-windup)       Dt·Δω ──▶(−)
//! ```

use std::sync::OnceLock;

use super::blocks::{
    clamp, expect_len, finite, governor_ports, init_error, lag_rate, lead_lag_out, non_negative,
    positive, widen, StateLayout,
};
use crate::dynamics::{
    Device, InitError, InitVars, LocalLimit, MachineLinks, ParamError, Placement, Ports, Var,
};

/// Slot of the valve position `Pv` (present when `T1 > 0`; non-windup `[VMIN, VMAX]`).
pub const SLOT_PV: usize = 0;
/// Slot of the reheat lead-lag state `x` (present when `T3 > 0`).
pub const SLOT_X: usize = 1;

static SLOT_NAMES: [&str; 2] = ["pv", "x"];
static NAMES: OnceLock<Vec<Vec<&'static str>>> = OnceLock::new();

/// TGOV1 parameters (DYR order), pu on MBASE and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// CON 1 `R` (pu speed / pu power): droop, `> 0`.
    pub r: f64,
    /// CON 2 `T1` (s): valve time constant; 0 makes `Pv = clamp((Pref − Δω)/R)`.
    pub t1: f64,
    /// CON 3 `VMAX` (pu on MBASE): upper valve limit.
    pub vmax: f64,
    /// CON 4 `VMIN` (pu on MBASE): lower valve limit, `≤ VMAX`.
    pub vmin: f64,
    /// CON 5 `T2` (s): reheat lead time constant (0 when `T3 = 0`).
    pub t2: f64,
    /// CON 6 `T3` (s): reheat lag time constant; 0 bypasses the lead-lag.
    pub t3: f64,
    /// CON 7 `Dt` (pu power / pu speed): turbine damping.
    pub dt: f64,
}

impl Params {
    /// Parses and validates the 7 CONs in PSS/E order.
    pub fn from_cons(cons: &[f64]) -> Result<Params, ParamError> {
        expect_len("TGOV1", cons, 7)?;
        let p = Params {
            r: positive("R", cons[0])?,
            t1: non_negative("T1", cons[1])?,
            vmax: finite("VMAX", cons[2])?,
            vmin: finite("VMIN", cons[3])?,
            t2: non_negative("T2", cons[4])?,
            t3: non_negative("T3", cons[5])?,
            dt: finite("Dt", cons[6])?,
        };
        if p.vmin > p.vmax {
            return Err(ParamError {
                field: "VMIN",
                message: format!("VMIN {} exceeds VMAX {}", p.vmin, p.vmax),
            });
        }
        if p.t3 == 0.0 && p.t2 != 0.0 {
            return Err(ParamError {
                field: "T2",
                message: "lead T2 without lag T3 is improper; set T3 > 0 or T2 = 0".into(),
            });
        }
        Ok(p)
    }
}

/// The TGOV1 governor of one machine. States: `pv` (T1 > 0), `x` (T3 > 0).
#[derive(Debug, Clone)]
pub struct Tgov1 {
    p: Params,
    machine: MachineLinks,
    layout: StateLayout<2>,
    ports: Ports,
    limits: Vec<LocalLimit>,
    pref: f64,
    pm0: f64,
    /// Limits moved at initialisation (PowerWorld's rule), for the build warnings.
    notes: Vec<String>,
}

impl Tgov1 {
    /// Builds the governor of `machine`, states at `place.x0..`.
    pub fn new(params: Params, machine: &MachineLinks, place: Placement) -> Self {
        let layout = StateLayout::new([params.t1 > 0.0, params.t3 > 0.0]);
        let limits = layout
            .get(SLOT_PV)
            .map(|state| LocalLimit {
                state,
                lo: params.vmin,
                hi: params.vmax,
            })
            .into_iter()
            .collect();
        Tgov1 {
            p: params,
            machine: *machine,
            layout,
            ports: governor_ports(layout.len(), machine, None, place),
            limits,
            pref: 0.0,
            pm0: 0.0,
            notes: Vec::new(),
        }
    }
    /// Local state index of a slot, `None` when bypassed.
    pub fn local_index(&self, slot: usize) -> Option<usize> {
        self.layout.get(slot)
    }
    /// Power reference `Pref` (pu speed, = R·Pm0 at initialisation).
    pub fn pref(&self) -> f64 {
        self.pref
    }
    /// Changes the power reference.
    pub fn set_pref(&mut self, pref: f64) {
        self.pref = pref;
    }
}

impl Device for Tgov1 {
    fn model(&self) -> &'static str {
        "TGOV1"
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
        let p = &self.p;
        let n = self.layout.len();
        let dw = inputs[n] - 1.0;
        let cmd = (self.pref - dw) / p.r;
        let pv = match self.layout.get(SLOT_PV) {
            Some(i) => {
                outputs[i] = lag_rate(cmd, inputs[i], p.t1);
                inputs[i]
            }
            None => clamp(cmd, p.vmin, p.vmax),
        };
        let y = match self.layout.get(SLOT_X) {
            Some(i) => {
                outputs[i] = lag_rate(pv, inputs[i], p.t3);
                lead_lag_out(pv, inputs[i], p.t2, p.t3)
            }
            None => pv,
        };
        outputs[n] = y - p.dt * dw - self.pm0;
    }

    fn jacobian(&self, _t: f64, inputs: &[f64], jac: &mut [f64]) {
        let p = &self.p;
        let n = self.layout.len();
        let n_in = n + 1;
        jac[..(n + 1) * n_in].fill(0.0);
        // ∂Pv/∂(inputs): the state itself, or the clamped command −Δω/R.
        let mut dpv = [0.0; 3];
        match self.layout.get(SLOT_PV) {
            Some(i) => {
                jac[i * n_in + i] = -1.0 / p.t1;
                jac[i * n_in + n] = -1.0 / (p.r * p.t1);
                dpv[i] = 1.0;
            }
            None => {
                let cmd = (self.pref - (inputs[n] - 1.0)) / p.r;
                if cmd > p.vmin && cmd < p.vmax {
                    dpv[n] = -1.0 / p.r;
                }
            }
        }
        let dy_dpv = match self.layout.get(SLOT_X) {
            Some(i) => {
                for j in 0..n_in {
                    jac[i * n_in + j] = dpv[j] / p.t3;
                }
                jac[i * n_in + i] = -1.0 / p.t3;
                jac[n * n_in + i] = 1.0 - p.t2 / p.t3;
                p.t2 / p.t3
            }
            None => 1.0,
        };
        for j in 0..n_in {
            jac[n * n_in + j] += dy_dpv * dpv[j];
        }
        jac[n * n_in + n] -= p.dt;
    }

    /// psse-models.md §7c: `Pv = x = Pm0`, `Pref = R·Pm0`. A `Pm0` outside `[VMIN, VMAX]`
    /// moves the violated limit to it, with a note (PowerWorld's rule).
    fn init(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let m = self.machine;
        let pm0 = vars.get(m.pm);
        if !pm0.is_finite() {
            return Err(init_error("TGOV1", &m, format!("Pm0 = {pm0}")));
        }
        self.notes.clear();
        let who = format!("TGOV1 at bus {} (gen#{})", m.bus_number, m.generator);
        let names = ("VMIN", "VMAX");
        (self.p.vmin, self.p.vmax) = widen(
            &mut self.notes,
            &who,
            names,
            pm0,
            (self.p.vmin, self.p.vmax),
        );
        for l in &mut self.limits {
            (l.lo, l.hi) = (self.p.vmin, self.p.vmax);
        }
        self.pm0 = pm0;
        self.pref = self.p.r * pm0;
        for i in 0..self.layout.len() {
            if let Var::X(g) = self.ports.inputs[i] {
                vars.set(Var::X(g), pm0);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_limits_and_validation() {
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
        let p = Params::from_cons(&[0.05, 0.5, 1.0, 0.1, 3.0, 10.0, 0.0]).unwrap();
        let d = Tgov1::new(p, &links, Placement { x0: 7, y0: 0 });
        assert_eq!(d.state_names(), &["pv", "x"]);
        assert_eq!(
            d.limits(),
            &[LocalLimit {
                state: 0,
                lo: 0.1,
                hi: 1.0
            }]
        );
        assert_eq!(d.ports().inputs, vec![Var::X(7), Var::X(8), Var::X(11)]);
        let p = Params::from_cons(&[0.05, 0.0, 1.0, 0.1, 0.0, 10.0, 0.0]).unwrap();
        let d = Tgov1::new(p, &links, Placement { x0: 7, y0: 0 });
        assert_eq!(d.state_names(), &["x"]);
        assert_eq!(d.local_index(SLOT_X), Some(0));
        assert_eq!(
            Params::from_cons(&[0.05, 0.5, 1.0, 1.1, 3.0, 10.0, 0.0])
                .unwrap_err()
                .field,
            "VMIN"
        );
        assert_eq!(
            Params::from_cons(&[0.05, 0.5, 1.0, 0.0, 3.0, 0.0, 0.0])
                .unwrap_err()
                .field,
            "T2"
        );
        assert_eq!(
            Params::from_cons(&[0.05, -0.5, 1.0, 0.0, 3.0, 1.0, 0.0])
                .unwrap_err()
                .field,
            "T1"
        );
    }
}

//! GAST: gas turbine-governor (PSS/E GAST); docs/models/gast.md.
//!
//! ```text
//! Pref − Δω/R ─▶ LV gate ─▶ 1/(1+sT1) [VMIN, VMAX] ─x1─▶ 1/(1+sT2) ─x2─▶Σ─▶ Pm (pu on MBASE)
//!   AT + KT·(AT − x3) ─▶┘                                    │     Dturb·Δω ─▶(−)
//!                      x3 ◀── 1/(1+sT3) ◀────────────────────┘
//! ```
//! The fuel valve lag x1 is non-windup. The low-value gate selects the smaller of the speed
//! governor's demand and the exhaust-temperature load limit. `T2 = 0` or `T3 = 0` bypasses
//! that lag; `R = 0` removes the droop (PSID's reading).

use std::sync::OnceLock;

use super::blocks::dual::{dual_jacobian, sclamp};
use super::blocks::StateLayout;
use super::blocks::{expect_len, finite, governor_ports, init_error, non_negative, positive};
use super::machine_common::Scalar;
use crate::dynamics::{
    Device, InitError, InitVars, LocalLimit, MachineLinks, ParamError, Placement, Ports, Var,
};

/// Slot of the fuel valve `x1` (always present; non-windup `[VMIN, VMAX]`).
pub const SLOT_X1: usize = 0;
/// Slot of the turbine `x2` (present when `T2 > 0`).
pub const SLOT_X2: usize = 1;
/// Slot of the load-limit measurement `x3` (present when `T3 > 0`).
pub const SLOT_X3: usize = 2;

static SLOT_NAMES: [&str; 3] = ["x1", "x2", "x3"];
static NAMES: OnceLock<Vec<Vec<&'static str>>> = OnceLock::new();

/// Tolerance on `Pm0 ≤ AT` at initialisation (pu).
const AT_TOL: f64 = 1e-6;

/// GAST parameters (DYR order), pu on MBASE and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// CON 1 `R` (pu speed / pu power): droop; 0 removes the speed feedback.
    pub r: f64,
    /// CON 2 `T1` (s): fuel valve time constant, `> 0`.
    pub t1: f64,
    /// CON 3 `T2` (s): turbine time constant; 0 bypasses.
    pub t2: f64,
    /// CON 4 `T3` (s): load-limit (exhaust temperature) time constant; 0 bypasses.
    pub t3: f64,
    /// CON 5 `AT` (pu on MBASE): ambient temperature load limit.
    pub at: f64,
    /// CON 6 `KT` (pu): load-limit feedback gain.
    pub kt: f64,
    /// CON 7 `VMAX` (pu on MBASE): upper valve limit.
    pub vmax: f64,
    /// CON 8 `VMIN` (pu on MBASE): lower valve limit, `≤ VMAX`.
    pub vmin: f64,
    /// CON 9 `Dturb` (pu power / pu speed): turbine damping.
    pub dturb: f64,
}

impl Params {
    /// Parses and validates the 9 CONs in PSS/E order.
    pub fn from_cons(c: &[f64]) -> Result<Params, ParamError> {
        expect_len("GAST", c, 9)?;
        let p = Params {
            r: non_negative("R", c[0])?,
            t1: positive("T1", c[1]).map_err(|e| ParamError {
                message: format!("{} (the valve lag breaks the load-limit loop)", e.message),
                ..e
            })?,
            t2: non_negative("T2", c[2])?,
            t3: non_negative("T3", c[3])?,
            at: finite("AT", c[4])?,
            kt: non_negative("KT", c[5])?,
            vmax: finite("VMAX", c[6])?,
            vmin: finite("VMIN", c[7])?,
            dturb: finite("Dturb", c[8])?,
        };
        if p.vmin > p.vmax {
            return Err(ParamError {
                field: "VMIN",
                message: format!("VMIN {} exceeds VMAX {}", p.vmin, p.vmax),
            });
        }
        Ok(p)
    }
}

/// The GAST governor of one machine. States: `x1`, then `x2` (T2 > 0), `x3` (T3 > 0).
#[derive(Debug, Clone)]
pub struct Gast {
    p: Params,
    machine: MachineLinks,
    layout: StateLayout<3>,
    ports: Ports,
    limits: Vec<LocalLimit>,
    notes: Vec<String>,
    pref: f64,
    pm0: f64,
}

impl Gast {
    /// Builds the governor of `machine`, states at `place.x0..`.
    pub fn new(params: Params, machine: &MachineLinks, place: Placement) -> Self {
        let p = params;
        let layout = StateLayout::new([true, p.t2 > 0.0, p.t3 > 0.0]);
        let limits = vec![LocalLimit {
            state: 0,
            lo: p.vmin,
            hi: p.vmax,
        }];
        let mut notes = Vec::new();
        if p.r == 0.0 {
            notes.push(format!(
                "GAST at bus {} (gen#{}): R = 0: no droop (speed feedback removed)",
                machine.bus_number, machine.generator
            ));
        }
        Gast {
            p,
            machine: *machine,
            layout,
            ports: governor_ports(layout.len(), machine, None, place),
            limits,
            notes,
            pref: 0.0,
            pm0: 0.0,
        }
    }
    /// Local state index of a slot, `None` when bypassed.
    pub fn local_index(&self, slot: usize) -> Option<usize> {
        self.layout.get(slot)
    }
    /// Load reference `Pref` (pu on MBASE, = Pm0 at initialisation).
    pub fn pref(&self) -> f64 {
        self.pref
    }
    /// Changes the load reference.
    pub fn set_pref(&mut self, pref: f64) {
        self.pref = pref;
    }

    fn residual<T: Scalar>(&self, z: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = &self.layout;
        let n = l.len();
        let dw = z[n] - 1.0;
        let inv_r = if p.r > 0.0 { 1.0 / p.r } else { 0.0 };
        let x1 = z[0];
        // x1 is held in [VMIN, VMAX] by the solver; the clamp only guards a step past it.
        let x1s = sclamp(x1, p.vmin, p.vmax);
        let x2 = l.get(SLOT_X2).map_or(x1s, |i| z[i]);
        let x3 = l.get(SLOT_X3).map_or(x2, |i| z[i]);
        let demand = dw * (-inv_r) + self.pref;
        let limit = (x3 * -1.0 + p.at) * p.kt + p.at;
        let x_in = if limit.val() < demand.val() {
            limit
        } else {
            demand
        };
        out[0] = (x_in - x1) / p.t1;
        if let Some(i) = l.get(SLOT_X2) {
            out[i] = (x1s - x2) / p.t2;
        }
        if let Some(i) = l.get(SLOT_X3) {
            out[i] = (x2 - x3) / p.t3;
        }
        out[n] = x2 - dw * p.dturb - self.pm0;
    }
}

impl Device for Gast {
    fn model(&self) -> &'static str {
        "GAST"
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
        dual_jacobian(inputs, n_out, jac, |z, o| self.residual(z, o));
    }

    /// `x1 = x2 = x3 = Pm0`, `Pref = Pm0`; needs `VMIN ≤ Pm0 ≤ VMAX` and `Pm0 ≤ AT` (else
    /// the load limit holds the valve below Pm0 and there is no steady state).
    fn init(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let (p, m) = (self.p, self.machine);
        let pm0 = vars.get(m.pm);
        if !(pm0 >= p.vmin && pm0 <= p.vmax) {
            return Err(init_error(
                "GAST",
                &m,
                format!(
                    "Pm0 = {pm0} outside [VMIN, VMAX] = [{}, {}]",
                    p.vmin, p.vmax
                ),
            ));
        }
        if pm0 > p.at + AT_TOL {
            return Err(init_error(
                "GAST",
                &m,
                format!("Pm0 = {pm0} above the load limit AT = {}", p.at),
            ));
        }
        self.pm0 = pm0;
        self.pref = pm0;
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
    use crate::dynamics::models::jacobian_check::fd_gap;

    fn links() -> MachineLinks {
        MachineLinks {
            generator: 0,
            bus: 0,
            bus_number: 102,
            delta: Var::X(0),
            omega: Var::X(1),
            efd: Var::Y(2),
            pm: Var::Y(3),
            mbase: 100.0,
            outputs: None,
        }
    }

    #[test]
    fn parameter_rules_and_jacobian() {
        // The PSID GAST benchmark record.
        let c = [0.05, 0.2, 0.2, 2.0, 1.0, 2.5, 1.1, 0.01, 0.0];
        let p = Params::from_cons(&c).unwrap();
        let mut bad = c;
        bad[1] = 0.0;
        assert_eq!(Params::from_cons(&bad).unwrap_err().field, "T1");
        bad = c;
        bad[7] = 2.0;
        assert_eq!(Params::from_cons(&bad).unwrap_err().field, "VMIN");
        // Pm0 = 0.8 (below AT): both gate branches, by the sign of the speed kick.
        for kick_w in [2e-3, -2e-3] {
            let mut d = Gast::new(p, &links(), Placement { x0: 2, y0: 4 });
            let (mut x, mut y) = (vec![0.0, 1.0, 0.0, 0.0, 0.0], vec![0.0, 0.0, 0.0, 0.8]);
            let kick = [1e-3, 2e-3, -1e-3, kick_w];
            let gap = fd_gap(&mut d, &mut x, &mut y, &kick);
            assert!(gap < 1e-6, "kick {kick_w}: gap {gap}");
        }
        let mut d = Gast::new(p, &links(), Placement { x0: 2, y0: 4 });
        let (mut x, mut y) = (vec![0.0; 5], vec![0.0, 0.0, 0.0, 1.05]);
        let err = d
            .init(&mut InitVars {
                x: &mut x,
                y: &mut y,
            })
            .unwrap_err();
        assert!(err.message.contains("load limit"), "{err}");
    }
}

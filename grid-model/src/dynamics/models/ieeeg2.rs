//! IEEEG2: IEEE Type 2 hydro governor with water hammer (PSS/E), psse-models.md §9;
//! docs/models/ieeeg2.md.
//!
//! ```text
//! Δω ─▶ K/(1+sT1) ─a─▶ (1+sT2)/(1+sT3) ─y─▶(−)Σ◀─ Po ─▶ clamp[PMIN, PMAX] ─u─▶ (1 − sT4)/(1 + 0.5·sT4) ─▶ Pm
//! ```
//! The limiter is static; `Pm` after the water hammer is not limited.

use std::sync::OnceLock;

use super::blocks::{
    clamp, expect_len, finite, governor_ports, init_error, lag_rate, lead_lag_out, non_negative,
    widen, StateLayout,
};
use crate::dynamics::{
    Device, InitError, InitVars, LocalLimit, MachineLinks, ParamError, Placement, Ports, Var,
};

/// Slot of the governor lag state `K/(1+sT1)` (present when `T1 > 0`).
pub const SLOT_A: usize = 0;
/// Slot of the lead-lag state `(1+sT2)/(1+sT3)` (present when `T3 > 0`).
pub const SLOT_B: usize = 1;
/// Slot of the water-hammer state `xw` (present when `T4 > 0`).
pub const SLOT_W: usize = 2;

static SLOT_NAMES: [&str; 3] = ["xa", "xb", "xw"];
static NAMES: OnceLock<Vec<Vec<&'static str>>> = OnceLock::new();

/// IEEEG2 parameters (DYR order), pu on MBASE and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// CON 1 `K` (pu power / pu speed): governor gain.
    pub k: f64,
    /// CON 2 `T1` (s): governor compensator lag.
    pub t1: f64,
    /// CON 3 `T2` (s): governor compensator lead.
    pub t2: f64,
    /// CON 4 `T3` (s): governor time constant.
    pub t3: f64,
    /// CON 5 `PMAX` (pu on MBASE): upper gate limit.
    pub pmax: f64,
    /// CON 6 `PMIN` (pu on MBASE): lower gate limit.
    pub pmin: f64,
    /// CON 7 `T4` (s): water starting time; 0 passes through.
    pub t4: f64,
}

impl Params {
    /// Parses and validates the 7 CONs in PSS/E order.
    pub fn from_cons(cons: &[f64]) -> Result<Params, ParamError> {
        expect_len("IEEEG2", cons, 7)?;
        let p = Params {
            k: finite("K", cons[0])?,
            t1: non_negative("T1", cons[1])?,
            t2: non_negative("T2", cons[2])?,
            t3: non_negative("T3", cons[3])?,
            pmax: finite("PMAX", cons[4])?,
            pmin: finite("PMIN", cons[5])?,
            t4: non_negative("T4", cons[6])?,
        };
        if p.pmin > p.pmax {
            return Err(ParamError {
                field: "PMIN",
                message: "PMIN exceeds PMAX".into(),
            });
        }
        if p.t1 == 0.0 && p.t3 == 0.0 && p.t2 != 0.0 {
            return Err(ParamError {
                field: "T2",
                message: "lead T2 without lag T1 or T3 is improper".into(),
            });
        }
        Ok(p)
    }

    /// `(T1, T3)` as realised: `K(1+sT2)/((1+sT1)(1+sT3))` is symmetric in T1, T3, so when only
    /// T1 is non-zero it is moved to the lead-lag (which needs the lag).
    fn lags(&self) -> (f64, f64) {
        if self.t3 == 0.0 {
            (0.0, self.t1)
        } else {
            (self.t1, self.t3)
        }
    }
}

/// The IEEEG2 governor of one machine. States (present ones): `xa`, `xb`, `xw`.
#[derive(Debug, Clone)]
pub struct Ieeeg2 {
    p: Params,
    t1: f64,
    t3: f64,
    machine: MachineLinks,
    layout: StateLayout<3>,
    ports: Ports,
    po: f64,
    pm0: f64,
    /// Limits moved at initialisation (PowerWorld's rule), for the build warnings.
    notes: Vec<String>,
}

impl Ieeeg2 {
    /// Builds the governor of `machine`, states at `place.x0..`.
    pub fn new(params: Params, machine: &MachineLinks, place: Placement) -> Self {
        let (t1, t3) = params.lags();
        let layout = StateLayout::new([t1 > 0.0, t3 > 0.0, params.t4 > 0.0]);
        Ieeeg2 {
            p: params,
            t1,
            t3,
            machine: *machine,
            layout,
            ports: governor_ports(layout.len(), machine, None, place),
            po: 0.0,
            pm0: 0.0,
            notes: Vec::new(),
        }
    }
    /// Local state index of a slot, `None` when bypassed.
    pub fn local_index(&self, slot: usize) -> Option<usize> {
        self.layout.get(slot)
    }
    /// Load reference `Po` (= Pm0 at initialisation).
    pub fn po(&self) -> f64 {
        self.po
    }
    /// Changes the load reference.
    pub fn set_po(&mut self, po: f64) {
        self.po = po;
    }
}

impl Ieeeg2 {
    /// The lead-lag output `y` (before `Po − y` and the limiter).
    fn chain_y(&self, inputs: &[f64]) -> f64 {
        let (p, l) = (&self.p, &self.layout);
        let n = l.len();
        let a_in = p.k * (inputs[n] - 1.0);
        let a = l.get(SLOT_A).map_or(a_in, |i| inputs[i]);
        l.get(SLOT_B)
            .map_or(a, |i| lead_lag_out(a, inputs[i], p.t2, self.t3))
    }
}

impl Device for Ieeeg2 {
    fn model(&self) -> &'static str {
        "IEEEG2"
    }
    fn state_names(&self) -> &'static [&'static str] {
        self.layout.names(&SLOT_NAMES, &NAMES)
    }
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn limits(&self) -> &[LocalLimit] {
        &[]
    }
    fn warnings(&self) -> &[String] {
        &self.notes
    }

    fn eval(&self, _t: f64, inputs: &[f64], outputs: &mut [f64]) {
        let p = &self.p;
        let l = &self.layout;
        let n = l.len();
        let a_in = p.k * (inputs[n] - 1.0);
        let a = match l.get(SLOT_A) {
            Some(i) => {
                outputs[i] = lag_rate(a_in, inputs[i], self.t1);
                inputs[i]
            }
            None => a_in,
        };
        let y = match l.get(SLOT_B) {
            Some(i) => {
                outputs[i] = lag_rate(a, inputs[i], self.t3);
                lead_lag_out(a, inputs[i], p.t2, self.t3)
            }
            None => a,
        };
        let u = clamp(self.po - y, p.pmin, p.pmax);
        // Water hammer (1 − sT4)/(1 + 0.5·sT4): 0.5·T4·dxw/dt = u − xw, Pm = 3·xw − 2·u.
        let pm = match l.get(SLOT_W) {
            Some(i) => {
                outputs[i] = lag_rate(u, inputs[i], 0.5 * p.t4);
                3.0 * inputs[i] - 2.0 * u
            }
            None => u,
        };
        outputs[n] = pm - self.pm0;
    }

    /// psse-models.md §9c: governor states 0, `Po = Pm0`, `xw = Pm0`, `PMIN ≤ Pm0 ≤ PMAX`.
    fn jacobian(&self, _t: f64, inputs: &[f64], jac: &mut [f64]) {
        let p = &self.p;
        let l = &self.layout;
        let n = l.len();
        let n_in = n + 1;
        jac[..(n + 1) * n_in].fill(0.0);
        // Gradients over the inputs (≤ 3 states + ω) of the signals along the chain.
        let unit = |i: usize| {
            let mut g = [0.0; 4];
            g[i] = 1.0;
            g
        };
        let lin = |a: f64, ga: &[f64; 4], b: f64, gb: &[f64; 4]| {
            std::array::from_fn::<f64, 4, _>(|k| a * ga[k] + b * gb[k])
        };
        let mut row =
            |i: usize, g: &[f64; 4]| jac[i * n_in..(i + 1) * n_in].copy_from_slice(&g[..n_in]);
        let g_in = lin(p.k, &unit(n), 0.0, &unit(n));
        let g_a = match l.get(SLOT_A) {
            Some(i) => {
                row(i, &lin(1.0 / self.t1, &g_in, -1.0 / self.t1, &unit(i)));
                unit(i)
            }
            None => g_in,
        };
        let g_y = match l.get(SLOT_B) {
            Some(i) => {
                row(i, &lin(1.0 / self.t3, &g_a, -1.0 / self.t3, &unit(i)));
                let r = p.t2 / self.t3;
                lin(1.0 - r, &unit(i), r, &g_a)
            }
            None => g_a,
        };
        let u = self.po - self.chain_y(inputs);
        let g_u = if u > p.pmin && u < p.pmax {
            lin(-1.0, &g_y, 0.0, &g_y)
        } else {
            [0.0; 4]
        };
        let g_pm = match l.get(SLOT_W) {
            Some(i) => {
                let c = 1.0 / (0.5 * p.t4);
                row(i, &lin(c, &g_u, -c, &unit(i)));
                lin(3.0, &unit(i), -2.0, &g_u)
            }
            None => g_u,
        };
        row(n, &g_pm);
    }

    /// `Po = Pm0`, every state at its steady value. A `Pm0` outside `[PMIN, PMAX]` moves the
    /// violated limit to it, with a note (PowerWorld's rule).
    fn init(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let m = self.machine;
        let pm0 = vars.get(m.pm);
        if !pm0.is_finite() {
            return Err(init_error("IEEEG2", &m, format!("Pm0 = {pm0}")));
        }
        self.notes.clear();
        let who = format!("IEEEG2 at bus {} (gen#{})", m.bus_number, m.generator);
        let names = ("PMIN", "PMAX");
        (self.p.pmin, self.p.pmax) = widen(
            &mut self.notes,
            &who,
            names,
            pm0,
            (self.p.pmin, self.p.pmax),
        );
        self.po = pm0;
        self.pm0 = pm0;
        if let Some(&Var::X(x0)) = self.ports.inputs.first() {
            for slot in 0..3 {
                if let Some(i) = self.layout.get(slot) {
                    vars.set(Var::X(x0 + i), if slot == SLOT_W { pm0 } else { 0.0 });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_t1_moves_to_the_lead_lag() {
        let links = MachineLinks {
            generator: 0,
            bus: 0,
            bus_number: 30,
            delta: Var::X(10),
            omega: Var::X(11),
            efd: Var::Y(2),
            pm: Var::Y(3),
            mbase: 100.0,
            outputs: None,
        };
        let place = Placement { x0: 0, y0: 0 };
        let paper = Params::from_cons(&[20.0, 50.0, 9.99, 1.0, 20.0, 0.0, 1.0]).unwrap();
        assert_eq!(
            Ieeeg2::new(paper, &links, place).state_names(),
            &["xa", "xb", "xw"]
        );
        let p = Params::from_cons(&[20.0, 5.0, 2.0, 0.0, 20.0, 0.0, 0.0]).unwrap();
        let d = Ieeeg2::new(p, &links, place);
        assert_eq!(d.state_names(), &["xb"]);
        assert_eq!((d.t1, d.t3), (0.0, 5.0));
        assert_eq!(
            Params::from_cons(&[20.0, 5.0, 2.0, 0.0, 0.0, 1.0, 0.0])
                .unwrap_err()
                .field,
            "PMIN"
        );
    }

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        use crate::dynamics::models::jacobian_check::fd_gap;
        let links = MachineLinks {
            generator: 0,
            bus: 0,
            bus_number: 30,
            delta: Var::X(10),
            omega: Var::X(11),
            efd: Var::Y(2),
            pm: Var::Y(3),
            mbase: 100.0,
            outputs: None,
        };
        let place = Placement { x0: 0, y0: 0 };
        // Paper data (all three states), a lead-lag only (T3 = 0), and no states at all.
        for cons in [
            [20.0, 50.0, 9.99, 1.0, 20.0, 0.0, 1.0],
            [20.0, 5.0, 2.0, 0.0, 20.0, 0.0, 0.0],
            [20.0, 0.0, 0.0, 0.0, 20.0, 0.0, 0.0],
        ] {
            let mut d = Ieeeg2::new(Params::from_cons(&cons).unwrap(), &links, place);
            let (mut x, mut y) = (vec![0.0; 12], vec![1.0, 0.0, 1.5, 0.6]);
            x[11] = 1.0;
            let n = d.state_names().len();
            let kick: Vec<f64> = (0..=n).map(|k| 1e-4 * (k as f64 + 1.0)).collect();
            let gap = fd_gap(&mut d, &mut x, &mut y, &kick);
            assert!(gap < 1e-5, "{cons:?}: {gap:e}");
        }
    }
}

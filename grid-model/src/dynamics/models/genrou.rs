//! GENROU: round-rotor synchronous machine with quadratic saturation on the air-gap flux
//! (PSS/E form, as reproduced in `notes/psse-models.md` §1 from OpenIPSL, STEPS and ANDES).
//! GENROE (`genroe.rs`) is the same machine with PSS/E's exponential saturation.
//!
//! The pieces every machine shares live in [`super::machine_common`] and are re-exported here
//! so that `models::genrou::{MachineInput, SwingForm, QuadSat, Dual, Scalar}` keep working.
//! Equations and the initialisation chain are documented in `docs/models/genrou.md`.
// `!(a > b)` on purpose: it also rejects NaN parameters.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use num_complex::Complex64;

pub(crate) use super::machine_common::{
    dual_jacobian, eval_fixed, expect_len, perr, positive, residual_with_outputs, rotor_angle,
    rotor_notes, stator, swing, to_dq, Extra, N_OUTPUTS,
};
pub use super::machine_common::{
    Dual, ExpSat, MachineInput, MachineSat, QuadSat, Scalar, SwingForm,
};
use crate::dynamics::device::{
    bus_vi, bus_vr, Device, InitError, InitVars, MachineLinks, ParamError, Placement, Ports, Var,
};

/// GENROU parameters (DYR CONs in PSS/E order). Times in s, reactances in pu on MBASE.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// T′do: d-axis transient open-circuit time constant, s.
    pub t_do_p: f64,
    /// T″do: d-axis sub-transient open-circuit time constant, s.
    pub t_do_pp: f64,
    /// T′qo: q-axis transient open-circuit time constant, s.
    pub t_qo_p: f64,
    /// T″qo: q-axis sub-transient open-circuit time constant, s.
    pub t_qo_pp: f64,
    /// H: inertia constant, s on MBASE.
    pub h: f64,
    /// D: damping, pu power per pu speed deviation, on MBASE.
    pub d: f64,
    /// Xd: d-axis synchronous reactance, pu.
    pub xd: f64,
    /// Xq: q-axis synchronous reactance, pu.
    pub xq: f64,
    /// X′d: d-axis transient reactance, pu.
    pub xd_p: f64,
    /// X′q: q-axis transient reactance, pu.
    pub xq_p: f64,
    /// X″d = X″q: sub-transient reactance, pu.
    pub xd_pp: f64,
    /// Xl: stator leakage reactance, pu.
    pub xl: f64,
    /// S(1.0): saturation factor at 1.0 pu air-gap flux (0 = no saturation).
    pub s10: f64,
    /// S(1.2): saturation factor at 1.2 pu air-gap flux.
    pub s12: f64,
}

impl Params {
    /// Number of DYR CONs.
    pub const N_CONS: usize = 14;

    /// Reads `T'do T''do T'qo T''qo H D Xd Xq X'd X'q X''d Xl S(1.0) S(1.2)` and validates
    /// them ([`Params::validate`]).
    pub fn from_cons(cons: &[f64]) -> Result<Params, ParamError> {
        let p = Self::parse(cons)?;
        p.validate()?;
        Ok(p)
    }

    /// Reads the 14 CONs and checks everything but the saturation curve
    /// ([`Params::validate_rotor`]); GENROE shares it.
    pub fn parse(cons: &[f64]) -> Result<Params, ParamError> {
        expect_len(cons, Self::N_CONS)?;
        let p = Params {
            t_do_p: cons[0],
            t_do_pp: cons[1],
            t_qo_p: cons[2],
            t_qo_pp: cons[3],
            h: cons[4],
            d: cons[5],
            xd: cons[6],
            xq: cons[7],
            xd_p: cons[8],
            xq_p: cons[9],
            xd_pp: cons[10],
            xl: cons[11],
            s10: cons[12],
            s12: cons[13],
        };
        p.validate_rotor()?;
        Ok(p)
    }

    /// [`Params::validate_rotor`] plus the quadratic saturation curve.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.validate_rotor()?;
        QuadSat::fit(self.s10, self.s12, "S(1.0)", "S(1.2)")?;
        Ok(())
    }

    /// The rules without which the equations cannot be evaluated (notes §1(d)), no stricter
    /// than PSS/E: time constants and H > 0, `Xl ≤ X″ ≤ X′d, X′q` with `X′d, X′q > Xl` (the γ
    /// divisors), `Xd ≥ X′d`, `Xq ≥ X′q`, `Xd > Xl`. `T″ ≥ T′` and `X′ = X″` are accepted
    /// with a warning ([`Params::notes`]).
    pub fn validate_rotor(&self) -> Result<(), ParamError> {
        positive("T'do", self.t_do_p)?;
        positive("T''do", self.t_do_pp)?;
        positive("T'qo", self.t_qo_p)?;
        positive("T''qo", self.t_qo_pp)?;
        positive("H", self.h)?;
        positive("X''d", self.xd_pp)?;
        // Xl = X″ is legal (TAMU ACTIVSg2000 has it): only X′d − Xl and X′q − Xl divide.
        if !(self.xl >= 0.0 && self.xl <= self.xd_pp) {
            return Err(perr("Xl", "must be ≥ 0 and ≤ X''d"));
        }
        if !(self.xd_pp <= self.xd_p && self.xd_p > self.xl) {
            return Err(perr("X'd", "must be ≥ X''d and > Xl"));
        }
        if !(self.xd_pp <= self.xq_p && self.xq_p > self.xl) {
            return Err(perr("X'q", "must be ≥ X''d (= X''q) and > Xl"));
        }
        if !(self.xd >= self.xd_p) {
            return Err(perr("Xd", "must be ≥ X'd"));
        }
        if !(self.xq >= self.xq_p) {
            return Err(perr("Xq", "must be ≥ X'q"));
        }
        if !self.d.is_finite() {
            return Err(perr("D", "must be finite"));
        }
        Ok(())
    }

    /// Warnings for accepted but unusual data (`T″ ≥ T′`, `X′ = X″`), naming `who`.
    pub fn notes(&self, who: &str) -> Vec<String> {
        rotor_notes(
            who,
            &[
                ("d", self.t_do_p, self.t_do_pp, self.xd_p),
                ("q", self.t_qo_p, self.t_qo_pp, self.xq_p),
            ],
            self.xd_pp,
        )
    }
}

/// Local state indices.
pub mod state {
    /// Rotor angle δ, rad.
    pub const DELTA: usize = 0;
    /// Rotor speed ω, pu.
    pub const OMEGA: usize = 1;
    /// d-axis transient voltage E′q, pu.
    pub const EQ_P: usize = 2;
    /// q-axis transient voltage E′d, pu.
    pub const ED_P: usize = 3;
    /// d-axis damper flux ψkd, pu.
    pub const PSI_KD: usize = 4;
    /// q-axis damper flux ψkq, pu.
    pub const PSI_KQ: usize = 5;
}

/// Number of own states.
pub const N_STATES: usize = 6;
const N_LOCAL: usize = N_STATES + 4;
const N_EXT: usize = N_LOCAL + N_OUTPUTS;

/// Derived constants (notes §1(b) common definitions).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Gammas {
    d1: f64,
    q1: f64,
    d2: f64,
    q2: f64,
    qd: f64,
}

/// A GENROU machine.
#[derive(Debug, Clone)]
pub struct Genrou {
    p: Params,
    m: MachineInput,
    ra: f64,
    x_pp: f64,
    g: Gammas,
    sat: MachineSat,
    name: &'static str,
    ports: Ports,
    place: Placement,
    efd0: f64,
    pm0: f64,
    warnings: Vec<String>,
}

const GENROU_STATES: [&str; N_STATES] = ["delta", "omega", "e1q", "e1d", "psikd", "psikq"];

impl Genrou {
    /// Builds the machine. Ra = ZSOURCE R; X″ = the DYR X″d (a differing ZSOURCE X is
    /// recorded in [`Genrou::warnings`]).
    pub fn new(params: Params, input: MachineInput, place: Placement) -> Self {
        // Validated parameters always fit; an unvalidated bad curve means no saturation.
        let sat = QuadSat::fit(params.s10, params.s12, "S(1.0)", "S(1.2)").unwrap_or_default();
        Self::with_saturation("GENROU", params, MachineSat::Quadratic(sat), input, place)
    }

    /// The GENROU equations with saturation curve `sat`, reported as model `name` (GENROE
    /// uses the exponential curve).
    pub fn with_saturation(
        name: &'static str,
        params: Params,
        sat: MachineSat,
        input: MachineInput,
        place: Placement,
    ) -> Self {
        let p = params;
        let who = format!("{name} at bus {} id {}", input.bus_number, input.id);
        let mut warnings = p.notes(&who);
        if (input.x_source - p.xd_pp).abs() > 1e-6 {
            warnings.push(format!(
                "{who}: ZSOURCE X = {} differs from X''d = {}; using X''d",
                input.x_source, p.xd_pp
            ));
        }
        let g = Gammas {
            d1: (p.xd_pp - p.xl) / (p.xd_p - p.xl),
            q1: (p.xd_pp - p.xl) / (p.xq_p - p.xl),
            d2: (p.xd_p - p.xd_pp) / (p.xd_p - p.xl).powi(2),
            q2: (p.xq_p - p.xd_pp) / (p.xq_p - p.xl).powi(2),
            qd: (p.xq - p.xl) / (p.xd - p.xl),
        };
        Genrou {
            name,
            ports: input.ports(N_STATES, place),
            ra: input.r_source,
            x_pp: p.xd_pp,
            p,
            m: input,
            g,
            sat,
            place,
            efd0: 0.0,
            pm0: 0.0,
            warnings,
        }
    }

    /// Parameters.
    pub fn params(&self) -> &Params {
        &self.p
    }
    /// Warnings raised while building (ZSOURCE vs X″d).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    /// Efd0 found at init, pu.
    pub fn efd0(&self) -> f64 {
        self.efd0
    }
    /// Pm0 found at init, pu on MBASE.
    pub fn pm0(&self) -> f64 {
        self.pm0
    }
    /// Saturation curve in use.
    pub fn saturation(&self) -> MachineSat {
        self.sat
    }

    /// The residual over any [`Scalar`]; `z` in local input order.
    fn residual<T: Scalar>(&self, z: &[T; N_LOCAL], out: &mut [T; N_LOCAL]) -> Extra<T> {
        let [delta, omega, eqp, edp, psikd, psikq, efd, pm, vr, vi] = *z;
        let (p, g) = (&self.p, &self.g);
        let psidpp = eqp * g.d1 + psikd * (1.0 - g.d1);
        let psiqpp = edp * g.q1 + psikq * (1.0 - g.q1);
        let (id, iq, inr, ini) = stator(self.ra, self.x_pp, delta, psidpp, psiqpp, vr, vi);
        let se = self.sat.se((psidpp * psidpp + psiqpp * psiqpp).sqrt());
        let xadifd = eqp + (id * g.d1 + (eqp - psikd) * g.d2) * (p.xd - p.xd_p) + se * psidpp;
        let xaqi1q =
            edp + ((edp - psikq) * g.q2 - iq * g.q1) * (p.xq - p.xq_p) + se * psiqpp * g.qd;
        let te = psidpp * iq + psiqpp * id;
        out[0] = (omega - self.m.frame_speed) * self.m.omega_b();
        out[1] = swing(self.m.swing, p.h, p.d, omega, pm, te);
        out[2] = (efd - xadifd) / p.t_do_p;
        out[3] = -xaqi1q / p.t_qo_p;
        out[4] = (eqp - psikd - id * (p.xd_p - p.xl)) / p.t_do_pp;
        out[5] = (edp - psikq + iq * (p.xq_p - p.xl)) / p.t_qo_pp;
        out[6] = -efd + self.efd0;
        out[7] = -pm + self.pm0;
        let k = self.m.mbase / self.m.sbase;
        out[8] = -inr * k;
        out[9] = -ini * k;
        Extra { id, iq, xadifd }
    }

    /// Rotor angle solving the q-axis steady state (notes §1(c) step 2).
    fn init_delta(&self, v: Complex64, i: Complex64, e_pp: Complex64, se0: f64) -> f64 {
        rotor_angle(v, i, e_pp, se0 * self.g.qd, self.x_pp, self.p.xq, self.ra)
    }
}

impl Device for Genrou {
    fn model(&self) -> &'static str {
        self.name
    }
    fn state_names(&self) -> &'static [&'static str] {
        &GENROU_STATES
    }
    fn algeb_names(&self) -> &'static [&'static str] {
        self.m.algeb_names()
    }
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn eval(&self, _t: f64, inputs: &[f64], outputs: &mut [f64]) {
        if self.m.outputs {
            eval_fixed::<N_EXT>(inputs, outputs, |z, out| {
                residual_with_outputs(z, out, |zc, oc| self.residual(zc, oc))
            });
        } else {
            eval_fixed::<N_LOCAL>(inputs, outputs, |z, out| {
                self.residual(z, out);
            });
        }
    }
    fn jacobian(&self, _t: f64, inputs: &[f64], jac: &mut [f64]) {
        if self.m.outputs {
            dual_jacobian::<N_EXT>(inputs, jac, |z, out| {
                residual_with_outputs(z, out, |zc, oc| self.residual(zc, oc))
            });
        } else {
            dual_jacobian::<N_LOCAL>(inputs, jac, |z, out| {
                self.residual(z, out);
            });
        }
    }
    fn norton_admittance(&self) -> Option<(usize, Complex64)> {
        Some(self.m.norton(self.ra, self.x_pp))
    }
    fn machine_links(&self) -> Option<MachineLinks> {
        Some(self.m.links(self.place))
    }
    fn set_frame_speed(&mut self, speed: f64) {
        self.m.frame_speed = speed;
    }

    /// Notes §1(c), after OpenIPSL GENROU, ANDES `genrou.py` and STEPS `genrou.cpp`.
    fn init(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let (vr, vi) = (vars.get(bus_vr(self.m.bus)), vars.get(bus_vi(self.m.bus)));
        // 1. I on MBASE and E″ = V + (Ra + jX″)·I; Se is a function of |ψ″| = |E″| only.
        let (v, i) = self.m.terminal(self.name, vr, vi)?;
        let e_pp = v + Complex64::new(self.ra, self.x_pp) * i;
        let se0 = self.sat.se(e_pp.norm());
        // 2. δ from the q-axis steady state.
        let delta = self.init_delta(v, i, e_pp, se0);
        // 3. Rotor frame: ψ″d = E″q, ψ″q = E″d.
        let (idq, edq) = (to_dq(i, delta), to_dq(e_pp, delta));
        let (id, iq, psidpp, psiqpp) = (idq.re, idq.im, edq.im, edq.re);
        // 4. Rotor states.
        let p = &self.p;
        let eqp = psidpp + (p.xd_p - self.x_pp) * id;
        let psikd = eqp - (p.xd_p - p.xl) * id;
        let edp = psiqpp - (p.xq_p - self.x_pp) * iq;
        let psikq = edp + (p.xq_p - p.xl) * iq;
        // 5. Efd0 = XadIfd0; 6. Pm0 = Te0 = P + Ra·|I|² (Δω0 = 0).
        self.efd0 = (1.0 + se0) * psidpp + (p.xd - self.x_pp) * id;
        self.pm0 = self.m.p0 * self.m.sbase / self.m.mbase + self.ra * i.norm_sqr();
        let x0 = self.place.x0;
        for (k, val) in [delta, 1.0, eqp, edp, psikd, psikq].into_iter().enumerate() {
            vars.set(Var::X(x0 + k), val);
        }
        vars.set(Var::Y(self.place.y0), self.efd0);
        vars.set(Var::Y(self.place.y0 + 1), self.pm0);
        self.m.init_outputs(vars, self.place, v, i, self.efd0);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_fit_matches_notes() {
        // notes §0: (S1, S2) = (0.1, 0.8) gives A = 0.90469, B = 11.008.
        let s = QuadSat::fit(0.1, 0.8, "S1", "S2").unwrap();
        assert!((s.a - 0.90469).abs() < 1e-5, "A = {}", s.a);
        assert!((s.b - 11.008).abs() < 1e-3, "B = {}", s.b);
        assert!((s.se(1.0) - 0.1).abs() < 1e-12);
        assert!((s.se(1.2) - 0.8).abs() < 1e-12);
        assert!(!QuadSat::fit(0.0, 1.0, "S1", "S2").unwrap().is_on());
    }

    #[test]
    fn dual_matches_closed_form_derivatives() {
        let x = Dual::<2>::var(0.7, 0);
        let y = Dual::<2>::var(1.3, 1);
        let f = (x * y).sin() / (x * x + y).sqrt() - y * 2.0;
        let (xv, yv) = (0.7f64, 1.3f64);
        let r = (xv * xv + yv).sqrt();
        let dfdx = (xv * yv).cos() * yv / r - (xv * yv).sin() * xv / r.powi(3);
        let dfdy = (xv * yv).cos() * xv / r - 0.5 * (xv * yv).sin() / r.powi(3) - 2.0;
        assert!((f.d[0] - dfdx).abs() < 1e-14);
        assert!((f.d[1] - dfdy).abs() < 1e-14);
    }

    #[test]
    fn param_errors_name_the_field() {
        let good = [
            10.2, 0.03, 1.5, 0.04, 4.2, 0.0, 1.0, 0.69, 0.31, 0.31, 0.217, 0.1302, 0.0, 0.0,
        ];
        assert!(Params::from_cons(&good).is_ok());
        let cases: [(usize, f64, &str); 5] = [
            (10, 0.4, "X'd"), // X'' > X'd
            (11, 0.3, "Xl"),  // Xl > X''
            (0, 0.0, "T'do"), // T'do = 0 divides
            (3, 0.0, "T''qo"),
            (4, 0.0, "H"), // H = 0
        ];
        // PSS/E accepts T'' ≥ T' (999 s: no damper) and X' = X'': warnings, not errors.
        let mut c = good;
        (c[1], c[3], c[8]) = (999.0, 999.0, 0.217);
        let p = Params::from_cons(&c).unwrap();
        let notes = p.notes("GENROU at bus 1 id 1");
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(notes[0].contains("T''do = 999"), "{}", notes[0]);
        for (k, val, field) in cases {
            let mut c = good;
            c[k] = val;
            assert_eq!(Params::from_cons(&c).unwrap_err().field, field, "con {k}");
        }
        let mut c = good;
        c[9] = 0.2;
        assert_eq!(Params::from_cons(&c).unwrap_err().field, "X'q");
        assert_eq!(Params::from_cons(&good[..13]).unwrap_err().field, "CONs");
    }
}

//! GENSAL: salient-pole machine with quadratic saturation on E′q (d-axis only), after
//! OpenIPSL GENSAL (notes §2). Stator, swing equation and Norton interface are GENROU's.
//! GENSAE (`gensae.rs`) runs the same rotor with the exponential curve on |ψ″| on both axes
//! ([`SalientForm`]). Equations and init are documented in `docs/models/gensal.md`.
// `!(a > b)` on purpose: it also rejects NaN parameters.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use num_complex::Complex64;

use super::machine_common::{
    dual_jacobian, eval_fixed, expect_len, perr, positive, residual_with_outputs, rotor_angle,
    rotor_notes, stator, swing, to_dq, Extra, MachineInput, MachineSat, QuadSat, Scalar, N_OUTPUTS,
};
use crate::dynamics::device::{
    bus_vi, bus_vr, Device, InitError, InitVars, MachineLinks, ParamError, Placement, Ports, Var,
};

/// GENSAL parameters (DYR CONs in PSS/E order). Times in s, reactances in pu on MBASE.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// T′do: d-axis transient open-circuit time constant, s.
    pub t_do_p: f64,
    /// T″do: d-axis sub-transient open-circuit time constant, s.
    pub t_do_pp: f64,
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
    /// X″d = X″q: sub-transient reactance, pu.
    pub xd_pp: f64,
    /// Xl: stator leakage reactance, pu.
    pub xl: f64,
    /// S(1.0): saturation factor of E′q at 1.0 pu (0 = no saturation).
    pub s10: f64,
    /// S(1.2): saturation factor of E′q at 1.2 pu.
    pub s12: f64,
}

impl Params {
    /// Number of DYR CONs.
    pub const N_CONS: usize = 12;

    /// Reads `T'do T''do T''qo H D Xd Xq X'd X''d Xl S(1.0) S(1.2)` and validates them.
    pub fn from_cons(cons: &[f64]) -> Result<Params, ParamError> {
        let p = Self::parse(cons)?;
        QuadSat::fit(p.s10, p.s12, "S(1.0)", "S(1.2)")?;
        Ok(p)
    }

    /// Reads the 12 CONs and checks everything but the saturation curve (GENSAE shares it).
    pub fn parse(cons: &[f64]) -> Result<Params, ParamError> {
        expect_len(cons, Self::N_CONS)?;
        let p = Params {
            t_do_p: cons[0],
            t_do_pp: cons[1],
            t_qo_pp: cons[2],
            h: cons[3],
            d: cons[4],
            xd: cons[5],
            xq: cons[6],
            xd_p: cons[7],
            xd_pp: cons[8],
            xl: cons[9],
            s10: cons[10],
            s12: cons[11],
        };
        p.validate()?;
        Ok(p)
    }

    /// The rules without which the equations cannot be evaluated, no stricter than PSS/E:
    /// time constants and H > 0, `Xl ≤ X″ ≤ X′d` with `X′d > Xl`, `Xd ≥ X′d`, `Xq > X″`,
    /// `Xd > Xl`. `T″do ≥ T′do` and `X′d = X″d` (the 4-bus EXST1/EXAC1/ESST1A benchmarks:
    /// 999 s and 0.4 = 0.4) are accepted with a warning ([`Params::notes`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("T'do", self.t_do_p)?;
        positive("T''do", self.t_do_pp)?;
        positive("T''qo", self.t_qo_pp)?;
        positive("H", self.h)?;
        positive("X''d", self.xd_pp)?;
        // Xl = X″ is legal (TAMU ACTIVSg2000 has it): only X′d − Xl divides.
        if !(self.xl >= 0.0 && self.xl <= self.xd_pp) {
            return Err(perr("Xl", "must be ≥ 0 and ≤ X''d"));
        }
        if !(self.xd_pp <= self.xd_p && self.xd_p > self.xl) {
            return Err(perr("X'd", "must be ≥ X''d and > Xl"));
        }
        if !(self.xd >= self.xd_p) {
            return Err(perr("Xd", "must be ≥ X'd"));
        }
        if !(self.xq > self.xd_pp) {
            return Err(perr("Xq", "must be > X''d (= X''q)"));
        }
        if !self.d.is_finite() {
            return Err(perr("D", "must be finite"));
        }
        Ok(())
    }

    /// Warnings for accepted but unusual data (`T″do ≥ T′do`, `X′d = X″d`), naming `who`.
    pub fn notes(&self, who: &str) -> Vec<String> {
        rotor_notes(
            who,
            &[("d", self.t_do_p, self.t_do_pp, self.xd_p)],
            self.xd_pp,
        )
    }
}

/// Which salient-pole model the equations are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SalientForm {
    /// GENSAL: `Se(E′q)·E′q` in the field current, no q-axis saturation.
    Gensal,
    /// GENSAE: `Se(|ψ″|)·ψ″d` in the field current and `−Se(|ψ″|)·γqd·ψ″q` in the q-axis
    /// flux equation (OpenIPSL GENSAE, PSID `SalientPoleExponential`).
    Gensae,
}

/// Local state indices.
pub mod state {
    /// Rotor angle δ, rad.
    pub const DELTA: usize = 0;
    /// Rotor speed ω, pu.
    pub const OMEGA: usize = 1;
    /// d-axis transient voltage E′q, pu.
    pub const EQ_P: usize = 2;
    /// d-axis damper flux ψkd, pu.
    pub const PSI_KD: usize = 3;
    /// q-axis sub-transient flux ψ″q, pu.
    pub const PSI_QPP: usize = 4;
}

/// Number of own states.
pub const N_STATES: usize = 5;
const N_LOCAL: usize = N_STATES + 4;
const N_EXT: usize = N_LOCAL + N_OUTPUTS;
const STATES: [&str; N_STATES] = ["delta", "omega", "e1q", "psikd", "psi2q"];

/// A GENSAL machine.
#[derive(Debug, Clone)]
pub struct Gensal {
    p: Params,
    m: MachineInput,
    ra: f64,
    x_pp: f64,
    gd1: f64,
    gd2: f64,
    gqd: f64,
    sat: MachineSat,
    form: SalientForm,
    name: &'static str,
    ports: Ports,
    place: Placement,
    efd0: f64,
    pm0: f64,
    warnings: Vec<String>,
}

impl Gensal {
    /// Builds the machine; Ra = ZSOURCE R, X″ = DYR X″d (a differing ZSOURCE X is recorded
    /// in [`Gensal::warnings`]).
    pub fn new(params: Params, input: MachineInput, place: Placement) -> Self {
        let sat = QuadSat::fit(params.s10, params.s12, "S(1.0)", "S(1.2)").unwrap_or_default();
        Self::with_form(
            "GENSAL",
            SalientForm::Gensal,
            params,
            MachineSat::Quadratic(sat),
            input,
            place,
        )
    }

    /// The salient-pole equations of `form` with curve `sat`, reported as model `name`.
    pub fn with_form(
        name: &'static str,
        form: SalientForm,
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
        Gensal {
            name,
            form,
            gqd: (p.xq - p.xl) / (p.xd - p.xl),
            gd1: (p.xd_pp - p.xl) / (p.xd_p - p.xl),
            gd2: (p.xd_p - p.xd_pp) / (p.xd_p - p.xl).powi(2),
            ra: input.r_source,
            x_pp: p.xd_pp,
            ports: input.ports(N_STATES, place),
            p,
            m: input,
            sat,
            place,
            efd0: 0.0,
            pm0: 0.0,
            warnings,
        }
    }

    /// Warnings raised while building.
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

    fn residual<T: Scalar>(&self, z: &[T; N_LOCAL], out: &mut [T; N_LOCAL]) -> Extra<T> {
        let [delta, omega, eqp, psikd, psiqpp, efd, pm, vr, vi] = *z;
        let p = &self.p;
        let psidpp = eqp * self.gd1 + psikd * (1.0 - self.gd1);
        let (id, iq, inr, ini) = stator(self.ra, self.x_pp, delta, psidpp, psiqpp, vr, vi);
        let kd = eqp - psikd - id * (p.xd_p - p.xl);
        let (sat_d, sat_q) = match self.form {
            SalientForm::Gensal => (eqp * self.sat.se(eqp), T::c(0.0)),
            SalientForm::Gensae => {
                let se = self.sat.se((psidpp * psidpp + psiqpp * psiqpp).sqrt());
                (se * psidpp, se * psiqpp * self.gqd)
            }
        };
        let xadifd = eqp + sat_d + (id + kd * self.gd2) * (p.xd - p.xd_p);
        let te = psidpp * iq + psiqpp * id;
        out[0] = (omega - self.m.frame_speed) * self.m.omega_b();
        out[1] = swing(self.m.swing, p.h, p.d, omega, pm, te);
        out[2] = (efd - xadifd) / p.t_do_p;
        out[3] = kd / p.t_do_pp;
        out[4] = (-psiqpp + iq * (p.xq - self.x_pp) - sat_q) / p.t_qo_pp;
        out[5] = -efd + self.efd0;
        out[6] = -pm + self.pm0;
        let k = self.m.mbase / self.m.sbase;
        out[7] = -inr * k;
        out[8] = -ini * k;
        Extra { id, iq, xadifd }
    }
}

impl Device for Gensal {
    fn model(&self) -> &'static str {
        self.name
    }
    fn state_names(&self) -> &'static [&'static str] {
        &STATES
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

    /// Notes §2(c), after OpenIPSL GENSAL and GENSAE.
    fn init(&mut self, vars: &mut InitVars<'_>) -> Result<(), InitError> {
        let (vr, vi) = (vars.get(bus_vr(self.m.bus)), vars.get(bus_vi(self.m.bus)));
        let (v, i) = self.m.terminal(self.name, vr, vi)?;
        let p = &self.p;
        let e_pp = v + Complex64::new(self.ra, self.x_pp) * i;
        let (delta, se0) = match self.form {
            // δ = arg(V + (Ra + jXq)·I): the q-axis steady state ψ″q = (Xq − X″)·Iq.
            SalientForm::Gensal => ((v + Complex64::new(self.ra, p.xq) * i).arg(), 0.0),
            // ψ″q·(1 + γqd·Se0) = (Xq − X″)·Iq with Se0 = Se(|E″|), as GENROU.
            SalientForm::Gensae => {
                let se0 = self.sat.se(e_pp.norm());
                let d = rotor_angle(v, i, e_pp, se0 * self.gqd, self.x_pp, p.xq, self.ra);
                (d, se0)
            }
        };
        let (edq, idq) = (to_dq(e_pp, delta), to_dq(i, delta));
        let (psidpp, id, iq) = (edq.im, idq.re, idq.im);
        let eqp = psidpp + (p.xd_p - self.x_pp) * id;
        if !(eqp > 0.0) {
            return Err(self
                .m
                .init_error(self.name, format!("E'q0 = {eqp} is not positive")));
        }
        let psikd = eqp - (p.xd_p - p.xl) * id;
        let psiqpp = match self.form {
            SalientForm::Gensal => (p.xq - self.x_pp) * iq,
            SalientForm::Gensae => edq.re,
        };
        let sat_d = match self.form {
            SalientForm::Gensal => eqp * self.sat.se(eqp),
            SalientForm::Gensae => se0 * psidpp,
        };
        self.efd0 = eqp + sat_d + (p.xd - p.xd_p) * id;
        self.pm0 = self.m.p0 * self.m.sbase / self.m.mbase + self.ra * i.norm_sqr();
        let x0 = self.place.x0;
        for (k, val) in [delta, 1.0, eqp, psikd, psiqpp].into_iter().enumerate() {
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
    fn psse_accepted_data_runs_with_notes_and_impossible_data_is_refused() {
        // The PSID 4-bus EXST1/EXAC1/ESST1A record: T''do = T''qo = 999 > T'do = 8,
        // X'd = X''d = 0.4.
        let c = [
            8.0, 999.0, 999.0, 3.5, 4.0, 2.1, 2.1, 0.4, 0.4, 0.1, 0.0, 0.0,
        ];
        let p = Params::from_cons(&c).unwrap();
        let notes = p.notes("GENSAL at bus 2 id 1");
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(notes[0].contains("T''do = 999 ≥ T'do = 8"), "{}", notes[0]);
        assert!(notes[1].contains("X'd = X''d = 0.4"), "{}", notes[1]);
        let refuse = |k: usize, v: f64| {
            let mut bad = c;
            bad[k] = v;
            Params::from_cons(&bad).unwrap_err()
        };
        assert_eq!(refuse(8, 0.5).field, "X'd"); // X'' > X'd
        let e = refuse(9, 0.4); // Xl = X'd = X'': X'd − Xl divides
        assert_eq!(
            (e.field, e.message.as_str()),
            ("X'd", "must be ≥ X''d and > Xl")
        );
        assert_eq!(refuse(0, 0.0).field, "T'do");
        assert_eq!(refuse(6, 0.4).field, "Xq");
    }
}

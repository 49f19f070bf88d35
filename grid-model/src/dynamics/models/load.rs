//! Dynamic loads: the PSS/E CONL-style conversion of power-flow loads, and [`ZipLoad`], the
//! device carrying the constant-current and constant-power parts.
//!
//! The grid stamps the constant-admittance part ([`ConvertedLoad::yp`], `yq`) into the Ybus
//! diagonal itself; a [`ZipLoad`] adds the current of the other two parts into its bus's
//! current-balance rows (`+I_load`, since it consumes). Below the break-point voltage
//! PQBRAK both parts blend smoothly (C¹) into constant impedance. See `docs/models/loads.md`.
// `!(a > b)` on purpose: it also rejects NaN parameters.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::genrou::{dual_jacobian, perr, Scalar};
use crate::case::Load;
use crate::dynamics::device::{bus_vi, bus_vr, Device, InitError, InitVars, ParamError, Ports};

/// How the constant-power part of each power-flow load is split for dynamics (PSS/E CONL).
/// Fractions of P (and of Q) go to constant current and constant admittance; the rest stays
/// constant power. Loads' own constant-current and admittance parts are kept as they are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadConversion {
    /// Fraction of the constant-power P converted to constant current.
    pub p_current: f64,
    /// Fraction of the constant-power P converted to constant admittance.
    pub p_admittance: f64,
    /// Fraction of the constant-power Q converted to constant current.
    pub q_current: f64,
    /// Fraction of the constant-power Q converted to constant admittance.
    pub q_admittance: f64,
    /// PQBRAK: voltage (pu) below which constant-power and constant-current parts blend
    /// into constant impedance.
    pub pqbrak: f64,
}

impl Default for LoadConversion {
    /// Everything to constant admittance (the conversion the grid uses by default), PQBRAK
    /// 0.7 pu.
    fn default() -> Self {
        LoadConversion {
            p_current: 0.0,
            p_admittance: 1.0,
            q_current: 0.0,
            q_admittance: 1.0,
            pqbrak: 0.7,
        }
    }
}

impl LoadConversion {
    /// Checks that the fractions are in [0, 1] with sums ≤ 1 and PQBRAK in (0, 2).
    pub fn validate(&self) -> Result<(), ParamError> {
        let fractions = [
            ("p_current", self.p_current),
            ("p_admittance", self.p_admittance),
            ("q_current", self.q_current),
            ("q_admittance", self.q_admittance),
        ];
        for (field, v) in fractions {
            if !(0.0..=1.0).contains(&v) {
                return Err(perr(field, "must be in [0, 1]"));
            }
        }
        if self.p_current + self.p_admittance > 1.0 + 1e-12 {
            return Err(perr("p_admittance", "P fractions must sum to ≤ 1"));
        }
        if self.q_current + self.q_admittance > 1.0 + 1e-12 {
            return Err(perr("q_admittance", "Q fractions must sum to ≤ 1"));
        }
        if !(self.pqbrak > 0.0 && self.pqbrak < 2.0) {
            return Err(perr("pqbrak", "must be in (0, 2) pu"));
        }
        Ok(())
    }

    /// Splits `load` at its power-flow voltage magnitude `vm0` (pu). Constant current is
    /// sized as `I = frac·P/vm0` and admittance as `Y = frac·P/vm0²`, so the converted load
    /// draws the same power at `vm0`.
    pub fn convert(&self, load: &Load, vm0: f64) -> Result<ConvertedLoad, ParamError> {
        self.validate()?;
        if !(vm0 > 0.0 && vm0.is_finite()) {
            return Err(perr("vm0", "power-flow voltage must be > 0"));
        }
        let rest_p = 1.0 - self.p_current - self.p_admittance;
        let rest_q = 1.0 - self.q_current - self.q_admittance;
        Ok(ConvertedLoad {
            p: rest_p * load.p,
            q: rest_q * load.q,
            ip: load.ip + self.p_current * load.p / vm0,
            iq: load.iq + self.q_current * load.q / vm0,
            yp: load.yp + self.p_admittance * load.p / (vm0 * vm0),
            yq: load.yq + self.q_admittance * load.q / (vm0 * vm0),
        })
    }
}

/// A load split into its three parts, pu on the system base (each given at 1 pu voltage).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConvertedLoad {
    /// Constant-power active part.
    pub p: f64,
    /// Constant-power reactive part.
    pub q: f64,
    /// Constant-current active part at 1 pu.
    pub ip: f64,
    /// Constant-current reactive part at 1 pu.
    pub iq: f64,
    /// Constant-admittance active part at 1 pu (the grid stamps it into Ybus).
    pub yp: f64,
    /// Constant-admittance reactive part at 1 pu (positive = inductive).
    pub yq: f64,
}

/// The constant-current and constant-power parts of a load at one bus. No own states.
#[derive(Debug, Clone)]
pub struct ZipLoad {
    /// Bus index.
    pub bus: usize,
    /// Constant-power active demand, pu on the system base.
    pub p_pu: f64,
    /// Constant-power reactive demand, pu.
    pub q_pu: f64,
    /// Constant-current active demand at 1 pu voltage, pu.
    pub ip_pu: f64,
    /// Constant-current reactive demand at 1 pu voltage, pu.
    pub iq_pu: f64,
    /// Multiplier on all demand (1 = as in the power flow; load shedding lowers it).
    pub scale: f64,
    /// Break-point voltage PQBRAK, pu.
    pub pqbrak: f64,
    ports: Ports,
}

impl ZipLoad {
    /// The non-admittance parts of `load` at bus index `bus`.
    pub fn new(bus: usize, load: &ConvertedLoad, pqbrak: f64) -> Self {
        let rows = vec![bus_vr(bus), bus_vi(bus)];
        ZipLoad {
            bus,
            p_pu: load.p,
            q_pu: load.q,
            ip_pu: load.ip,
            iq_pu: load.iq,
            scale: 1.0,
            pqbrak,
            ports: Ports {
                inputs: rows.clone(),
                outputs: rows,
            },
        }
    }

    /// Demand `(P, Q)` at voltage magnitude `vm` (pu), including `scale`.
    pub fn power(&self, vm: f64) -> (f64, f64) {
        let (a, b) = self.admittance_like(vm);
        (a * vm * vm, b * vm * vm)
    }

    /// `(a, b)` with `I_load = (a − j·b)·V`, i.e. `P = a·|V|²`, `Q = b·|V|²`.
    fn admittance_like<T: Scalar>(&self, vm: T) -> (T, T) {
        let vb = self.pqbrak;
        let x = vm / vb;
        // Constant power: 1/V² above PQBRAK; below, P(V) = P·(3x² − 2x³) (C¹ at x = 1).
        // Constant current: 1/V above; below, P(V) = Ip·Vb·(2x² − x³) (C¹ at x = 1).
        let (fp, fi) = if vm.val() >= vb {
            (T::c(1.0) / (vm * vm), T::c(1.0) / vm)
        } else {
            ((-x * 2.0 + 3.0) / (vb * vb), (-x + 2.0) / vb)
        };
        let a = (fp * self.p_pu + fi * self.ip_pu) * self.scale;
        let b = (fp * self.q_pu + fi * self.iq_pu) * self.scale;
        (a, b)
    }

    fn residual<T: Scalar>(&self, z: &[T; 2], out: &mut [T; 2]) {
        let [vr, vi] = *z;
        let vm = (vr * vr + vi * vi).sqrt();
        if vm.val() < 1e-9 {
            *out = [T::c(0.0); 2];
            return;
        }
        let (a, b) = self.admittance_like(vm);
        out[0] = a * vr + b * vi;
        out[1] = a * vi - b * vr;
    }
}

impl Device for ZipLoad {
    fn set_scale(&mut self, scale: f64) {
        self.scale = scale;
    }

    fn model(&self) -> &'static str {
        "ZIPLOAD"
    }
    fn state_names(&self) -> &'static [&'static str] {
        &[]
    }
    fn ports(&self) -> &Ports {
        &self.ports
    }
    fn eval(&self, _t: f64, inputs: &[f64], outputs: &mut [f64]) {
        let mut out = [0.0; 2];
        self.residual(&[inputs[0], inputs[1]], &mut out);
        outputs[..2].copy_from_slice(&out);
    }
    fn jacobian(&self, _t: f64, inputs: &[f64], jac: &mut [f64]) {
        dual_jacobian::<2>(inputs, jac, |z, out| self.residual(z, out));
    }
    fn init(&mut self, _vars: &mut InitVars<'_>) -> Result<(), InitError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load() -> ZipLoad {
        let c = ConvertedLoad {
            p: 1.2,
            q: 0.4,
            ip: 0.5,
            iq: -0.2,
            ..Default::default()
        };
        ZipLoad::new(3, &c, 0.7)
    }

    #[test]
    fn power_is_zip_above_pqbrak_and_c1_across_it() {
        let l = load();
        for vm in [0.8, 1.0, 1.1] {
            let (p, q) = l.power(vm);
            assert!((p - (1.2 + 0.5 * vm)).abs() < 1e-12);
            assert!((q - (0.4 - 0.2 * vm)).abs() < 1e-12);
        }
        let h = 1e-7;
        let (lo, hi) = (l.power(0.7 - h), l.power(0.7 + h));
        assert!((lo.0 - hi.0).abs() < 1e-6, "P continuous at PQBRAK");
        let slope = |v: f64| (l.power(v + h).0 - l.power(v - h).0) / (2.0 * h);
        assert!((slope(0.7 - 2.0 * h) - slope(0.7 + 2.0 * h)).abs() < 1e-4);
        // Far below PQBRAK the load tends to constant impedance: P ∝ V².
        let (p1, _) = l.power(0.01);
        let (p2, _) = l.power(0.02);
        assert!((p2 / p1 - 4.0).abs() < 0.1, "ratio {}", p2 / p1);
    }

    #[test]
    fn current_matches_power_and_scale() {
        let mut l = load();
        l.scale = 0.75;
        let (vr, vi) = (0.95, -0.2);
        let mut out = [0.0; 2];
        l.eval(0.0, &[vr, vi], &mut out);
        let vm = f64::hypot(vr, vi);
        let s = num_complex::Complex64::new(vr, vi) * num_complex::Complex64::new(out[0], -out[1]);
        let (p, q) = l.power(vm);
        assert!((s.re - p).abs() < 1e-12 && (s.im - q).abs() < 1e-12);
        assert!((p - 0.75 * (1.2 + 0.5 * vm)).abs() < 1e-12);
    }

    #[test]
    fn exact_jacobian_matches_central_fd() {
        let l = load();
        for (vr, vi) in [(1.02, -0.1), (0.4, 0.3)] {
            let mut jac = [0.0; 4];
            l.jacobian(0.0, &[vr, vi], &mut jac);
            let h = 1e-6;
            for j in 0..2 {
                let (mut up, mut dn) = ([vr, vi], [vr, vi]);
                up[j] += h;
                dn[j] -= h;
                let (mut fu, mut fdn) = ([0.0; 2], [0.0; 2]);
                l.eval(0.0, &up, &mut fu);
                l.eval(0.0, &dn, &mut fdn);
                for i in 0..2 {
                    let fd = (fu[i] - fdn[i]) / (2.0 * h);
                    assert!((jac[i * 2 + j] - fd).abs() < 1e-7, "({i},{j}) at {vr},{vi}");
                }
            }
        }
    }

    #[test]
    fn conversion_preserves_power_at_v0() {
        let pf = Load {
            bus: 0,
            id: "1".into(),
            in_service: true,
            p: 2.5,
            q: 0.3,
            ip: 0.1,
            iq: 0.0,
            yp: 0.05,
            yq: 0.0,
        };
        let conv = LoadConversion {
            p_current: 0.4,
            p_admittance: 0.3,
            q_current: 0.0,
            q_admittance: 1.0,
            pqbrak: 0.7,
        };
        let vm0 = 0.96;
        let c = conv.convert(&pf, vm0).unwrap();
        let p = c.p + c.ip * vm0 + c.yp * vm0 * vm0;
        let q = c.q + c.iq * vm0 + c.yq * vm0 * vm0;
        assert!((p - pf.p_at(vm0)).abs() < 1e-12);
        assert!((q - pf.q_at(vm0)).abs() < 1e-12);
        assert!((c.p - 0.3 * 2.5).abs() < 1e-12 && c.q == 0.0);
        let bad = LoadConversion {
            p_current: 0.8,
            ..conv
        };
        assert_eq!(bad.convert(&pf, vm0).unwrap_err().field, "p_admittance");
    }
}

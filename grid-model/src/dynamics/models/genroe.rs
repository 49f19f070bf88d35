//! GENROE: GENROU's round-rotor machine with PSS/E's exponential saturation
//! `Se(|ψ″|) = S(1.0)·|ψ″|^A`, `A = ln(S(1.2)/S(1.0))/ln 1.2`, on the air-gap flux (both
//! axes, the q-axis scaled by `(Xq − Xl)/(Xd − Xl)`, as GENROU). Same 14 CONs, states,
//! stator, swing equation, Norton interface and initialisation chain as GENROU (the
//! initialisation only needs `Se(|E″|)`, whatever its form). docs/models/genroe.md.

use super::genrou::{Genrou, Params};
use super::machine_common::{ExpSat, MachineInput, MachineSat};
use crate::dynamics::device::{ParamError, Placement};

/// Number of DYR CONs: `T'do T''do T'qo T''qo H D Xd Xq X'd X'q X''d Xl S(1.0) S(1.2)`.
pub const N_CONS: usize = Params::N_CONS;

/// Reads and validates the 14 CONs (GENROU's rotor rules, the exponential curve's own).
pub fn params_from_cons(cons: &[f64]) -> Result<Params, ParamError> {
    let p = Params::parse(cons)?;
    ExpSat::fit(p.s10, p.s12, "S(1.0)", "S(1.2)")?;
    Ok(p)
}

/// Builds a GENROE machine (a [`Genrou`] reporting model `GENROE`).
pub fn new(params: Params, input: MachineInput, place: Placement) -> Genrou {
    // Validated parameters always fit; an unvalidated bad curve means no saturation.
    let sat = ExpSat::fit(params.s10, params.s12, "S(1.0)", "S(1.2)").unwrap_or_default();
    Genrou::with_saturation("GENROE", params, MachineSat::Exponential(sat), input, place)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_curve_passes_through_both_points() {
        // The PSID GENROE benchmark: S(1.0) = 0.0392, S(1.2) = 0.2672.
        let s = ExpSat::fit(0.0392, 0.2672, "S1", "S2").unwrap();
        assert!((s.se(1.0) - 0.0392).abs() < 1e-12);
        assert!((s.se(1.2) - 0.2672).abs() < 1e-12);
        assert!(!ExpSat::fit(0.0, 0.0, "S1", "S2").unwrap().is_on());
        assert_eq!(ExpSat::fit(0.1, 0.0, "S1", "S2").unwrap_err().field, "S2");
        let x = super::super::machine_common::Dual::<1>::var(1.1, 0);
        let h = 1e-6;
        let fd = (s.se(1.1 + h) - s.se(1.1 - h)) / (2.0 * h);
        assert!((s.se(x).d[0] - fd).abs() < 1e-8);
    }

    #[test]
    fn rejects_only_what_cannot_run() {
        let mut c = [
            8.0, 0.03, 0.4, 0.05, 6.175, 0.05, 1.8, 1.7, 0.3, 0.55, 0.25, 0.2, 0.0392, 0.2672,
        ];
        assert!(params_from_cons(&c).is_ok());
        c[12] = -0.1;
        assert_eq!(params_from_cons(&c).unwrap_err().field, "S(1.0)");
        c[12] = 0.0392;
        c[11] = 0.3; // Xl > X''
        assert_eq!(params_from_cons(&c).unwrap_err().field, "Xl");
    }
}

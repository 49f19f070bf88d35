//! GENSAE: salient-pole machine with PSS/E's exponential saturation
//! `Se(|ψ″|) = S(1.0)·|ψ″|^A`, `A = ln(S(1.2)/S(1.0))/ln 1.2`, on the air-gap flux. Unlike
//! GENSAL it saturates both axes: `Se·ψ″d` enters the field current and `−Se·γqd·ψ″q` the
//! q-axis flux equation (OpenIPSL GENSAE, PSID `SalientPoleExponential`). Same 12 CONs,
//! states, stator and swing equation as GENSAL; δ0 from GENROU's q-axis steady state.
//! docs/models/gensae.md.

use super::gensal::{Gensal, Params, SalientForm};
use super::machine_common::{ExpSat, MachineInput, MachineSat};
use crate::dynamics::device::{ParamError, Placement};

/// Number of DYR CONs: `T'do T''do T''qo H D Xd Xq X'd X''d Xl S(1.0) S(1.2)`.
pub const N_CONS: usize = Params::N_CONS;

/// Reads and validates the 12 CONs (GENSAL's rotor rules, the exponential curve's own).
pub fn params_from_cons(cons: &[f64]) -> Result<Params, ParamError> {
    let p = Params::parse(cons)?;
    ExpSat::fit(p.s10, p.s12, "S(1.0)", "S(1.2)")?;
    Ok(p)
}

/// Builds a GENSAE machine (a [`Gensal`] in [`SalientForm::Gensae`], model `GENSAE`).
pub fn new(params: Params, input: MachineInput, place: Placement) -> Gensal {
    let sat = ExpSat::fit(params.s10, params.s12, "S(1.0)", "S(1.2)").unwrap_or_default();
    Gensal::with_form(
        "GENSAE",
        SalientForm::Gensae,
        params,
        MachineSat::Exponential(sat),
        input,
        place,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn benchmark_record_is_accepted() {
        // PSID GENSAE benchmark: T'do 5, T''do 0.05, T''qo 0.2, H 5, D 0, Xd 1, Xq 0.75,
        // X'd 0.4, X''d 0.25, Xl 0.1, S(1.0) 0.11, S(1.2) 0.62.
        let c = [
            5.0, 0.05, 0.2, 5.0, 0.0, 1.0, 0.75, 0.4, 0.25, 0.1, 0.11, 0.62,
        ];
        assert!(params_from_cons(&c).is_ok());
        let mut bad = c;
        bad[11] = 0.0;
        assert_eq!(params_from_cons(&bad).unwrap_err().field, "S(1.2)");
    }
}

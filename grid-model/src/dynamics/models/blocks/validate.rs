//! Parameter checks that report the DYR field name.

use crate::dynamics::ParamError;

/// Checks the number of CONs of a DYR record.
pub fn expect_len(model: &'static str, cons: &[f64], n: usize) -> Result<(), ParamError> {
    if cons.len() == n {
        Ok(())
    } else {
        Err(ParamError {
            field: model,
            message: format!("expected {n} CONs, got {}", cons.len()),
        })
    }
}

/// A finite value.
pub fn finite(field: &'static str, v: f64) -> Result<f64, ParamError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParamError {
            field,
            message: format!("must be finite, got {v}"),
        })
    }
}

/// A finite value `> 0`.
pub fn positive(field: &'static str, v: f64) -> Result<f64, ParamError> {
    if finite(field, v)? > 0.0 {
        Ok(v)
    } else {
        Err(ParamError {
            field,
            message: format!("must be > 0, got {v}"),
        })
    }
}

/// A finite value `≥ 0` (time constants: zero bypasses the block).
pub fn non_negative(field: &'static str, v: f64) -> Result<f64, ParamError> {
    if finite(field, v)? >= 0.0 {
        Ok(v)
    } else {
        Err(ParamError {
            field,
            message: format!("must be >= 0, got {v}"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_field() {
        assert_eq!(positive("TF", 0.0).unwrap_err().field, "TF");
        assert_eq!(non_negative("TA", -0.1).unwrap_err().field, "TA");
        assert_eq!(finite("KA", f64::NAN).unwrap_err().field, "KA");
        assert!(non_negative("TA", 0.0).is_ok());
        assert!(expect_len("SEXS", &[0.0; 5], 6).is_err());
    }
}

//! PSS/E quadratic exciter saturation `SE(x) = B·(x − A)²/x` for `x > A`, else 0, fitted
//! through `(E1, SE(E1))` and `(E2, SE(E2))` (OpenIPSL `SE.mo`, ANDES `ExcQuadSat`).

use crate::dynamics::ParamError;

/// Fitted quadratic saturation; `b = 0` means no saturation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadSat {
    /// Threshold `A` (pu).
    pub a: f64,
    /// Coefficient `B` (1/pu).
    pub b: f64,
}

impl QuadSat {
    /// No saturation.
    pub const NONE: QuadSat = QuadSat { a: 0.0, b: 0.0 };

    /// Fit through `(e1, s1)`, `(e2, s2)`. Any of the four equal to zero disables saturation
    /// (PowerSystems.jl rule; it covers the OpenIPSL `S1 = 0` and ANDES `S2 = 0` rules).
    /// The field names are used in errors.
    pub fn fit(
        names: [&'static str; 4],
        e1: f64,
        s1: f64,
        e2: f64,
        s2: f64,
    ) -> Result<QuadSat, ParamError> {
        for (name, v) in names.iter().zip([e1, s1, e2, s2]) {
            super::non_negative(name, v)?;
        }
        if e1 == 0.0 || s1 == 0.0 || e2 == 0.0 || s2 == 0.0 {
            return Ok(QuadSat::NONE);
        }
        let bad = |field, message: &str| ParamError {
            field,
            message: message.to_string(),
        };
        if e1 == e2 {
            return Err(bad(names[2], "E2 must differ from E1"));
        }
        // a = √(S1·E1 / (S2·E2)); A = (a·E2 − E1)/(a − 1); B = S1·E1/(E1 − A)².
        let ratio = ((s1 * e1) / (s2 * e2)).sqrt();
        if (ratio - 1.0).abs() < 1e-12 {
            return Err(bad(
                names[3],
                "SE(E1)·E1 = SE(E2)·E2: saturation fit is singular",
            ));
        }
        let a = (ratio * e2 - e1) / (ratio - 1.0);
        let b = s1 * e1 / ((e1 - a) * (e1 - a));
        if !(a.is_finite() && b.is_finite()) {
            return Err(bad(names[3], "saturation fit is not finite"));
        }
        Ok(QuadSat { a, b })
    }

    /// `x·SE(x) = B·(x − A)²` for `x > A`, else 0 (the term that enters the equations).
    #[inline]
    pub fn x_se(&self, x: f64) -> f64 {
        if x > self.a {
            self.b * (x - self.a) * (x - self.a)
        } else {
            0.0
        }
    }

    /// `d(x·SE(x))/dx`.
    #[inline]
    pub fn dx_se(&self, x: f64) -> f64 {
        if x > self.a {
            2.0 * self.b * (x - self.a)
        } else {
            0.0
        }
    }

    /// `SE(x)` (0 for `x ≤ 0`).
    pub fn se(&self, x: f64) -> f64 {
        if x > 0.0 {
            self.x_se(x) / x
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: [&str; 4] = ["E1", "SE(E1)", "E2", "SE(E2)"];

    #[test]
    fn fit_reproduces_both_points() {
        let s = QuadSat::fit(N, 2.9, 0.5, 3.9, 0.86).unwrap();
        assert!((s.se(2.9) - 0.5).abs() < 1e-12);
        assert!((s.se(3.9) - 0.86).abs() < 1e-12);
        assert!(s.a > 0.0 && s.a < 2.9);
    }

    #[test]
    fn fit_matches_note_machine_values() {
        // psse-models.md §0: (S1, S2) = (0.1, 0.8) at (1.0, 1.2) gives A = 0.90469, B = 11.008.
        let s = QuadSat::fit(N, 1.0, 0.1, 1.2, 0.8).unwrap();
        assert!((s.a - 0.90469).abs() < 1e-5, "{}", s.a);
        assert!((s.b - 11.008).abs() < 1e-3, "{}", s.b);
    }

    #[test]
    fn any_zero_disables_and_bad_data_errors() {
        for z in 0..4 {
            let mut v = [2.9, 0.5, 3.9, 0.86];
            v[z] = 0.0;
            assert_eq!(
                QuadSat::fit(N, v[0], v[1], v[2], v[3]).unwrap(),
                QuadSat::NONE
            );
        }
        assert_eq!(QuadSat::NONE.x_se(5.0), 0.0);
        assert_eq!(QuadSat::fit(N, 2.0, 0.5, 2.0, 0.8).unwrap_err().field, "E2");
        assert_eq!(
            QuadSat::fit(N, 1.0, 0.4, 2.0, 0.2).unwrap_err().field,
            "SE(E2)"
        );
        assert_eq!(
            QuadSat::fit(N, 1.0, -0.4, 2.0, 0.2).unwrap_err().field,
            "SE(E1)"
        );
    }
}

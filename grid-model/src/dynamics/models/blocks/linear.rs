//! Linear first-order blocks written as (state derivative, output) pairs.
//!
//! - lag `1/(1 + sT)`: `T·dx/dt = u − x`, output `x`;
//! - lead-lag `(1 + sT_lead)/(1 + sT_lag)`: `T_lag·dx/dt = u − x`, output
//!   `x + (T_lead/T_lag)·(u − x)`;
//! - washout `K·s/(1 + sT)`: `T·dx/dt = u − x`, output `(K/T)·(u − x)`.
//!
//! A zero time constant bypasses the block (the model then has no state for it and uses the
//! input directly); that choice is made by the model through [`super::StateLayout`].

/// Derivative of a first-order lag state: `(u − x)/t` (`t > 0`).
#[inline]
pub fn lag_rate(u: f64, x: f64, t: f64) -> f64 {
    (u - x) / t
}

/// Output of a lead-lag `(1 + s·t_lead)/(1 + s·t_lag)` realised with state `x`.
#[inline]
pub fn lead_lag_out(u: f64, x: f64, t_lead: f64, t_lag: f64) -> f64 {
    x + (t_lead / t_lag) * (u - x)
}

/// Output of a washout `k·s/(1 + s·t)` realised with state `x` (`t·dx/dt = u − x`).
#[inline]
pub fn washout_out(u: f64, x: f64, k: f64, t: f64) -> f64 {
    (k / t) * (u - x)
}

/// Deterministic static clamp to `[lo, hi]` (`lo ≤ hi`; NaN passes through unchanged).
#[inline]
pub fn clamp(v: f64, lo: f64, hi: f64) -> f64 {
    if v > hi {
        hi
    } else if v < lo {
        lo
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lead_lag_steady_state_is_unity_gain() {
        // At steady state x = u, so the output is u whatever the time constants.
        assert_eq!(lead_lag_out(0.7, 0.7, 3.0, 0.5), 0.7);
        // Initial jump of a step: output moves by t_lead/t_lag of the step.
        assert!((lead_lag_out(1.0, 0.0, 3.0, 0.5) - 6.0).abs() < 1e-15);
    }

    #[test]
    fn washout_blocks_dc() {
        assert_eq!(washout_out(2.0, 2.0, 0.03, 1.0), 0.0);
        assert!((washout_out(1.0, 0.0, 0.03, 1.0) - 0.03).abs() < 1e-15);
    }

    #[test]
    fn clamp_is_deterministic_at_bounds() {
        assert_eq!(clamp(2.0, -1.0, 1.0), 1.0);
        assert_eq!(clamp(-2.0, -1.0, 1.0), -1.0);
        assert_eq!(clamp(1.0, -1.0, 1.0), 1.0);
        assert_eq!(lag_rate(1.0, 0.0, 0.5), 2.0);
    }
}

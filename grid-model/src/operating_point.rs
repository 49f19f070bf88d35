//! Operating-point transforms for stress studies: every load scaled by a factor λ (or by
//! per-load Monte-Carlo factors) and the change in demand re-dispatched over the in-service
//! units in proportion to their headroom to PMAX (footroom to PMIN when demand falls). The
//! result is a new steady-state case: solve its power flow and initialise the dynamics from
//! it as for any case. The renewable-share transform ([`renewable`]) changes the dynamic data
//! instead: synchronous units become converter plants with the same power flow.

pub mod renewable;

pub use renewable::{at_renewable_share, converter_share, ConvertedUnit, RenewableShare};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::case::Case;

/// Errors of an operating-point transform.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OperatingPointError {
    /// A load factor that is not a finite number > 0.
    #[error("load factor {factor} (load {load}) must be a finite number > 0")]
    BadFactor {
        /// Load index.
        load: usize,
        /// The factor.
        factor: f64,
    },
    /// The factor list does not have one entry per load.
    #[error("{got} load factors for {loads} loads")]
    FactorCount {
        /// Factors given.
        got: usize,
        /// Loads of the case.
        loads: usize,
    },
    /// An invalid noise level.
    #[error("operating-point noise σ = {0} must be finite and ≥ 0")]
    BadNoise(f64),
    /// The in-service units cannot cover the change in demand within their limits.
    #[error(
        "the in-service units cannot take {needed_mw:.1} MW of re-dispatch: their room to \
         {limit} is {room_mw:.1} MW"
    )]
    NoRoom {
        /// Change in generation asked for, MW (negative: a decrease).
        needed_mw: f64,
        /// Room left in the asked direction, MW.
        room_mw: f64,
        /// `PMAX` or `PMIN`.
        limit: &'static str,
    },
    /// A renewable share outside [0, 1].
    #[error("renewable share {0} must be a fraction in [0, 1]")]
    BadShare(f64),
    /// More converter share asked for than converting every eligible unit gives.
    #[error(
        "renewable share {asked} cannot be reached: converting every eligible synchronous \
         unit (in service, 0 < PG ≤ MBASE, not at the slack bus) gives {max:.4}"
    )]
    ShareUnreachable {
        /// Share asked for.
        asked: f64,
        /// The largest reachable share.
        max: f64,
    },
    /// No in-service unit produces active power.
    #[error("no in-service generator with P > 0: no generation to take a share of")]
    NoGeneration,
}

/// `case` with every load's P and Q (all of its constant-power, -current and -admittance
/// parts) times `factor`, and generation re-dispatched to match.
pub fn at_load_scale(case: &Case, factor: f64) -> Result<Case, OperatingPointError> {
    scale_loads(case, &vec![factor; case.loads.len()])
}

/// `case` with load `k` times `factors[k]` and the change in demand re-dispatched over the
/// in-service units in proportion to each one's headroom to PMAX (to PMIN when demand
/// falls). Losses change with the flows; the power flow's swing bus takes that part.
pub fn scale_loads(case: &Case, factors: &[f64]) -> Result<Case, OperatingPointError> {
    if factors.len() != case.loads.len() {
        return Err(OperatingPointError::FactorCount {
            got: factors.len(),
            loads: case.loads.len(),
        });
    }
    if let Some((load, &factor)) = factors
        .iter()
        .enumerate()
        .find(|(_, f)| !(f.is_finite() && **f > 0.0))
    {
        return Err(OperatingPointError::BadFactor { load, factor });
    }
    let mut out = case.clone();
    let mut delta_p = 0.0;
    for (l, &f) in out.loads.iter_mut().zip(factors) {
        if l.in_service {
            delta_p += (f - 1.0) * l.p_at(1.0);
        }
        for v in [
            &mut l.p, &mut l.q, &mut l.ip, &mut l.iq, &mut l.yp, &mut l.yq,
        ] {
            *v *= f;
        }
    }
    redispatch(&mut out, delta_p)?;
    Ok(out)
}

/// Spreads `delta_p` (pu) over the in-service units in proportion to their room.
fn redispatch(case: &mut Case, delta_p: f64) -> Result<(), OperatingPointError> {
    if delta_p == 0.0 {
        return Ok(());
    }
    let up = delta_p > 0.0;
    let room = |g: &crate::case::Generator| -> f64 {
        let r = if up { g.pmax - g.pg } else { g.pg - g.pmin };
        if g.in_service && r.is_finite() {
            r.max(0.0)
        } else {
            0.0
        }
    };
    let total: f64 = case.generators.iter().map(room).sum();
    if total < delta_p.abs() * (1.0 - 1e-12) {
        return Err(OperatingPointError::NoRoom {
            needed_mw: delta_p * case.base_mva,
            room_mw: total * case.base_mva,
            limit: if up { "PMAX" } else { "PMIN" },
        });
    }
    let shares: Vec<f64> = case.generators.iter().map(|g| room(g) / total).collect();
    for (g, share) in case.generators.iter_mut().zip(shares) {
        g.pg += delta_p * share;
    }
    Ok(())
}

/// Per-load lognormal factors `exp(σ·ε − σ²/2)` (mean 1) with ε standard normal, drawn from
/// the stream keyed by `(seed, sample)`: the same seed and sample give the same factors on
/// any machine and in any order of evaluation. Sample and load count fix every draw.
pub fn lognormal_factors(
    loads: usize,
    sigma: f64,
    seed: u64,
    sample: u64,
) -> Result<Vec<f64>, OperatingPointError> {
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(OperatingPointError::BadNoise(sigma));
    }
    // A domain constant keeps these streams apart from the rollouts' (seed, rollout) ones.
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6F70_5F6E_6F69_7365);
    rng.set_stream(sample);
    Ok((0..loads)
        .map(|_| {
            let u1: f64 = 1.0 - rng.gen::<f64>();
            let u2: f64 = rng.gen::<f64>();
            let eps = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            (sigma * eps - 0.5 * sigma * sigma).exp()
        })
        .collect())
}

/// The operating point `(load_scale, noise sample)`: loads times `load_scale` and, with
/// `sigma > 0`, each also times its lognormal factor of `sample`.
pub fn operating_point(
    case: &Case,
    load_scale: f64,
    sigma: f64,
    seed: u64,
    sample: Option<u64>,
) -> Result<Case, OperatingPointError> {
    let mut factors = vec![load_scale; case.loads.len()];
    if let Some(k) = sample {
        let noise = lognormal_factors(case.loads.len(), sigma, seed, k)?;
        for (f, n) in factors.iter_mut().zip(noise) {
            *f *= n;
        }
    }
    scale_loads(case, &factors)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case39() -> Case {
        crate::io::matpower::parse_matpower(
            include_str!("../../cases/matpower/case39.m"),
            std::path::Path::new("case39.m"),
        )
        .expect("case39 parses")
    }

    fn total_load(c: &Case) -> f64 {
        c.loads
            .iter()
            .filter(|l| l.in_service)
            .map(|l| l.p_at(1.0))
            .sum()
    }

    fn total_gen(c: &Case) -> f64 {
        c.generators
            .iter()
            .filter(|g| g.in_service)
            .map(|g| g.pg)
            .sum()
    }

    #[test]
    fn scaling_moves_generation_by_the_change_in_load_within_pmax() {
        let c = case39();
        let s = at_load_scale(&c, 1.1).unwrap();
        let d_load = total_load(&s) - total_load(&c);
        assert!((d_load - 0.1 * total_load(&c)).abs() < 1e-9);
        assert!((total_gen(&s) - total_gen(&c) - d_load).abs() < 1e-9);
        for (g0, g1) in c.generators.iter().zip(&s.generators) {
            assert!(
                g1.pg <= g0.pg.max(g0.pmax) + 1e-12,
                "unit at bus {}",
                g0.bus
            );
            assert!(g1.pg >= g0.pg - 1e-12);
        }
        // Units at or above PMAX take nothing.
        let full = c.generators.iter().position(|g| g.pg >= g.pmax).unwrap();
        assert_eq!(s.generators[full].pg, c.generators[full].pg);
        let q0: f64 = c.loads.iter().map(|l| l.q_at(1.0)).sum();
        let q1: f64 = s.loads.iter().map(|l| l.q_at(1.0)).sum();
        assert!((q1 - 1.1 * q0).abs() < 1e-9);
    }

    #[test]
    fn scale_one_is_the_case_itself_and_bad_input_is_refused() {
        let c = case39();
        let s = at_load_scale(&c, 1.0).unwrap();
        assert_eq!(s.generators, c.generators);
        assert_eq!(s.loads, c.loads);
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                at_load_scale(&c, bad),
                Err(OperatingPointError::BadFactor { .. })
            ));
        }
        let err = at_load_scale(&c, 3.0).unwrap_err();
        assert!(
            matches!(err, OperatingPointError::NoRoom { limit: "PMAX", .. }),
            "{err}"
        );
    }

    #[test]
    fn lognormal_factors_are_seeded_per_sample_with_mean_one() {
        let a = lognormal_factors(2000, 0.1, 7, 3).unwrap();
        assert_eq!(a, lognormal_factors(2000, 0.1, 7, 3).unwrap());
        assert_ne!(a, lognormal_factors(2000, 0.1, 7, 4).unwrap());
        assert_ne!(a, lognormal_factors(2000, 0.1, 8, 3).unwrap());
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        assert!((mean - 1.0).abs() < 0.01, "{mean}");
        let log_sd = {
            let l: Vec<f64> = a.iter().map(|x| x.ln()).collect();
            let m = l.iter().sum::<f64>() / l.len() as f64;
            (l.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (l.len() - 1) as f64).sqrt()
        };
        assert!((log_sd - 0.1).abs() < 0.01, "{log_sd}");
        assert!(lognormal_factors(3, -0.1, 1, 1).is_err());
        assert_eq!(lognormal_factors(3, 0.0, 1, 1).unwrap(), vec![1.0; 3]);
    }
}

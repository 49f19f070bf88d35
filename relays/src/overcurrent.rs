//! Branch overcurrent: an inverse-time element integrating `(I/I_limit − 1)·dt` (COSMIC's
//! rule, clamped at zero so that it cools down below the limit) plus an instantaneous element.
//! At a constant multiple `M > 1` of the limit the integral element operates after
//! `trip_integral_s / (M − 1)` seconds, rounded up to the relay grid.

use grid_model::BranchKind;

use crate::relay::{Relay, RelayKind, Trip, TripTarget};
use crate::sample::{GridInfo, Sample};
use crate::settings::OvercurrentSettings;

/// Overcurrent relays on every protected branch.
#[derive(Debug, Clone, PartialEq)]
pub struct Overcurrent {
    settings: OvercurrentSettings,
    /// Current limit per branch, pu on the system base at 1 pu voltage (0 = unprotected).
    limit_pu: Vec<f64>,
    /// Integral of `(I/I_limit − 1)·dt` per branch, s.
    integral: Vec<f64>,
}

impl Overcurrent {
    /// Relays with the given limits (MVA per branch; 0 or negative = unprotected).
    pub fn new(settings: &OvercurrentSettings, grid: &GridInfo, limits_mva: &[f64]) -> Self {
        let limit_pu = grid
            .branches
            .iter()
            .zip(limits_mva)
            .map(|(br, &mva)| {
                let covered = br.kind == BranchKind::Line || settings.transformers;
                if covered && mva.is_finite() && mva > 0.0 {
                    mva / grid.base_mva
                } else {
                    0.0
                }
            })
            .collect::<Vec<_>>();
        Overcurrent {
            settings: settings.clone(),
            integral: vec![0.0; limit_pu.len()],
            limit_pu,
        }
    }

    /// The current limit of branch `k`, pu (0 = unprotected).
    pub fn limit_pu(&self, k: usize) -> f64 {
        self.limit_pu[k]
    }

    /// The integrator state of branch `k`, s.
    pub fn integral(&self, k: usize) -> f64 {
        self.integral[k]
    }

    /// One relay-grid step of branch `k` at current magnitude `i_pu`: returns the element
    /// that operated and its measured value (multiple of the limit, or the integral).
    pub fn step(&mut self, k: usize, i_pu: f64, dt: f64) -> Option<(RelayKind, f64)> {
        let lim = self.limit_pu[k];
        if lim <= 0.0 {
            return None;
        }
        let m = i_pu / lim;
        if m >= self.settings.instantaneous_multiple {
            self.integral[k] = 0.0;
            return Some((RelayKind::InstantaneousOvercurrent, m));
        }
        let acc = (self.integral[k] + (m - 1.0) * dt).max(0.0);
        if acc >= self.settings.trip_integral_s - 1e-12 {
            self.integral[k] = 0.0;
            return Some((RelayKind::Overcurrent, m));
        }
        self.integral[k] = acc;
        None
    }
}

impl Relay for Overcurrent {
    fn evaluate(&mut self, _grid: &GridInfo, s: &Sample, dt: f64, trips: &mut Vec<Trip>) {
        for k in 0..self.limit_pu.len() {
            if !s.branch_on[k] {
                self.integral[k] = 0.0;
                continue;
            }
            let (i_f, i_t) = s.branch_i[k];
            if let Some((relay, value)) = self.step(k, i_f.norm().max(i_t.norm()), dt) {
                trips.push(Trip {
                    target: TripTarget::Branch(k),
                    relay,
                    value,
                });
            }
        }
    }
}

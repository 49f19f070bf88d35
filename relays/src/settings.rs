//! Relay settings, read from a TOML file. Every field has a default (see `docs/relays.md`),
//! so an empty file is valid; unknown fields are errors.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::RelayError;

/// All protection settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Relay evaluation interval, s (the paper's 0.1 s relay grid).
    pub interval_s: f64,
    /// Line and transformer overcurrent.
    pub overcurrent: OvercurrentSettings,
    /// Under-voltage load shedding.
    pub uvls: UvlsSettings,
    /// Under-frequency load shedding.
    pub ufls: UflsSettings,
    /// Generator protection.
    pub generator: GeneratorSettings,
    /// Distance zone 1 on lines.
    pub distance: DistanceSettings,
    /// Acceptable voltage band of the outcome metrics.
    pub band: BandSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            interval_s: 0.1,
            overcurrent: OvercurrentSettings::default(),
            uvls: UvlsSettings::default(),
            ufls: UflsSettings::default(),
            generator: GeneratorSettings::default(),
            distance: DistanceSettings::default(),
            band: BandSettings::default(),
        }
    }
}

/// Which branch rating the overcurrent relays use when no N-1 limits are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rating {
    /// RAW RATEA / MATPOWER rateA.
    RateA,
    /// RATEB.
    RateB,
    /// RATEC.
    RateC,
}

/// Inverse-time overcurrent on branches, integrating `(I/I_limit − 1)·dt` as COSMIC does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OvercurrentSettings {
    /// Switch.
    pub enabled: bool,
    /// Also protect transformers.
    pub transformers: bool,
    /// Rating used when no N-1 limits file is given.
    pub rating: Rating,
    /// Trip when `∫ (I/I_limit − 1) dt` reaches this, s (2.5 = 5 s at 50 % overload).
    pub trip_integral_s: f64,
    /// Instantaneous trip above this multiple of the limit.
    pub instantaneous_multiple: f64,
}

impl Default for OvercurrentSettings {
    fn default() -> Self {
        OvercurrentSettings {
            enabled: true,
            transformers: true,
            rating: Rating::RateA,
            trip_integral_s: 2.5,
            instantaneous_multiple: 3.0,
        }
    }
}

/// Under-voltage load shedding, per load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UvlsSettings {
    /// Switch.
    pub enabled: bool,
    /// Pickup voltage, pu.
    pub threshold_pu: f64,
    /// Time below the threshold before an operation, s.
    pub delay_s: f64,
    /// Fraction of the initial demand shed per operation.
    pub step_fraction: f64,
    /// Shed the whole remaining load on the first operation.
    pub whole_load: bool,
}

impl Default for UvlsSettings {
    fn default() -> Self {
        UvlsSettings {
            enabled: true,
            threshold_pu: 0.9,
            delay_s: 0.5,
            step_fraction: 0.25,
            whole_load: false,
        }
    }
}

/// One under-frequency shedding stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UflsStep {
    /// Pickup frequency, Hz.
    pub hz: f64,
    /// Fraction of the initial demand shed, per load.
    pub fraction: f64,
    /// Time below `hz` before the stage operates, s.
    pub delay_s: f64,
}

/// Under-frequency load shedding in stages, per load, on its island's centre-of-inertia
/// frequency. Each stage operates once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UflsSettings {
    /// Switch.
    pub enabled: bool,
    /// Stages, any order.
    pub steps: Vec<UflsStep>,
}

impl Default for UflsSettings {
    fn default() -> Self {
        let step = |hz, fraction| UflsStep {
            hz,
            fraction,
            delay_s: 0.2,
        };
        UflsSettings {
            enabled: true,
            steps: vec![step(59.3, 0.1), step(59.0, 0.1), step(58.7, 0.1)],
        }
    }
}

/// Generator protection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneratorSettings {
    /// Switch.
    pub enabled: bool,
    /// Under-speed trip, Hz.
    pub underspeed_hz: f64,
    /// Over-speed trip, Hz.
    pub overspeed_hz: f64,
    /// Time outside the speed band before tripping, s.
    pub speed_delay_s: f64,
    /// Loss of synchronism: |δ − δ_COI| of its island beyond this, rad.
    pub loss_of_sync_rad: f64,
    /// Terminal under-voltage pickup, pu.
    pub undervoltage_pu: f64,
    /// Time below `undervoltage_pu` before tripping, s.
    pub undervoltage_delay_s: f64,
}

impl Default for GeneratorSettings {
    fn default() -> Self {
        GeneratorSettings {
            enabled: true,
            underspeed_hz: 57.5,
            overspeed_hz: 61.8,
            speed_delay_s: 0.2,
            loss_of_sync_rad: std::f64::consts::PI,
            undervoltage_pu: 0.8,
            undervoltage_delay_s: 1.0,
        }
    }
}

/// Mho distance zone 1 at both ends of every line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DistanceSettings {
    /// Switch (off by default).
    pub enabled: bool,
    /// Reach as a fraction of the line impedance.
    pub reach: f64,
    /// Time inside the zone before tripping, s.
    pub delay_s: f64,
}

impl Default for DistanceSettings {
    fn default() -> Self {
        DistanceSettings {
            enabled: false,
            reach: 0.9,
            delay_s: 0.0,
        }
    }
}

/// The acceptable voltage band of every energised bus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BandSettings {
    /// Lower bound, pu.
    pub vmin_pu: f64,
    /// Upper bound, pu.
    pub vmax_pu: f64,
}

impl Default for BandSettings {
    fn default() -> Self {
        BandSettings {
            vmin_pu: 0.9,
            vmax_pu: 1.12,
        }
    }
}

impl Settings {
    /// Parses and validates settings from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, RelayError> {
        let s: Settings = toml::from_str(text).map_err(|e| RelayError::Settings(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Reads and validates a settings file.
    pub fn read(path: &Path) -> Result<Self, RelayError> {
        let text = std::fs::read_to_string(path).map_err(|error| RelayError::Io {
            path: path.display().to_string(),
            error,
        })?;
        Self::from_toml(&text)
    }

    /// The settings as TOML (every field spelled out).
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of numbers, booleans and arrays cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks ranges.
    pub fn validate(&self) -> Result<(), RelayError> {
        let bad = |field, message: &str| {
            Err(RelayError::InvalidSetting {
                field,
                message: message.into(),
            })
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let nonneg = |v: f64| v.is_finite() && v >= 0.0;
        let frac = |v: f64| v.is_finite() && v > 0.0 && v <= 1.0;
        if !pos(self.interval_s) {
            return bad("interval_s", "must be > 0");
        }
        let oc = &self.overcurrent;
        if !pos(oc.trip_integral_s) {
            return bad("overcurrent.trip_integral_s", "must be > 0");
        }
        if !(oc.instantaneous_multiple.is_finite() && oc.instantaneous_multiple > 1.0) {
            return bad("overcurrent.instantaneous_multiple", "must be > 1");
        }
        let uv = &self.uvls;
        if !pos(uv.threshold_pu) || !nonneg(uv.delay_s) || !frac(uv.step_fraction) {
            return bad(
                "uvls",
                "threshold_pu > 0, delay_s >= 0, 0 < step_fraction <= 1",
            );
        }
        for st in &self.ufls.steps {
            if !pos(st.hz) || !nonneg(st.delay_s) || !frac(st.fraction) {
                return bad("ufls.steps", "hz > 0, delay_s >= 0, 0 < fraction <= 1");
            }
        }
        let g = &self.generator;
        if !(pos(g.underspeed_hz) && g.overspeed_hz > g.underspeed_hz) {
            return bad("generator", "need 0 < underspeed_hz < overspeed_hz");
        }
        if !pos(g.loss_of_sync_rad) || !nonneg(g.speed_delay_s) {
            return bad("generator", "loss_of_sync_rad > 0, speed_delay_s >= 0");
        }
        if !nonneg(g.undervoltage_pu) || !nonneg(g.undervoltage_delay_s) {
            return bad(
                "generator",
                "undervoltage_pu and undervoltage_delay_s must be >= 0",
            );
        }
        if !pos(self.distance.reach) || !nonneg(self.distance.delay_s) {
            return bad("distance", "reach > 0, delay_s >= 0");
        }
        if !(pos(self.band.vmin_pu) && self.band.vmax_pu > self.band.vmin_pu) {
            return bad("band", "need 0 < vmin_pu < vmax_pu");
        }
        Ok(())
    }
}

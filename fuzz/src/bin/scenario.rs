//! The `gridswitch simulate --scenario` TOML (the CLI's private `Scenario`: `tf`, `step`,
//! `[[events]]` of `grid_model::dynamics::event::EventSpec`), and each line as an `--event`
//! string (`EventSpec::from_str`).
use grid_model::dynamics::event::EventSpec;
use serde::Deserialize;

/// Mirror of `cli::cmd::simulate::Scenario` (private to the binary).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
struct Scenario {
    tf: Option<f64>,
    step: Option<toml::Value>,
    #[serde(default)]
    events: Vec<EventSpec>,
}

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let text = gridswitch_fuzz::text(data);
        let _ = toml::from_str::<Scenario>(&text);
        for line in text.lines() {
            let _ = line.parse::<EventSpec>();
        }
    });
}

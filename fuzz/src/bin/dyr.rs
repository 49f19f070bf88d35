//! DYR reader (`grid_model::io::dyr::parse_dyr`) against a fixed 3-bus case, then the
//! dynamic model's build and initialisation at its power flow (parameter checks, init).
use std::path::Path;
use std::sync::OnceLock;

use grid_model::dynamics::build::{build, DynamicOptions};
use grid_model::powerflow::{solve_ac, PfOptions, PowerFlowSolution};
use grid_model::Case;

fn base() -> &'static (Case, PowerFlowSolution) {
    static BASE: OnceLock<(Case, PowerFlowSolution)> = OnceLock::new();
    BASE.get_or_init(|| {
        let case = gridswitch_fuzz::base_case();
        let pf = solve_ac(&case, &PfOptions::default()).expect("base case solves");
        (case, pf)
    })
}

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let (case, pf) = base();
        let text = gridswitch_fuzz::text(data);
        if let Ok(dyn_data) = grid_model::io::dyr::parse_dyr(&text, Path::new("fuzz.dyr"), case) {
            let _ = build(case, &dyn_data, pf, &DynamicOptions::default());
        }
    });
}

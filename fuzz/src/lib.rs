//! Shared pieces of the fuzz targets (`src/bin/*.rs`, one per reader; docs/fuzzing.md).

use std::path::Path;

use grid_model::Case;

/// The small RAW case every DYR input is read against (buses 1–3, generators at 1 and 2).
pub const BASE_RAW: &str = include_str!("../../grid-model/tests/data/bad/ok_base.raw");

/// The base case, parsed.
pub fn base_case() -> Case {
    grid_model::io::psse_raw::parse_raw(BASE_RAW, Path::new("ok_base.raw"))
        .expect("the fuzz base case parses")
}

/// Input bytes as text (lossy: the readers take `&str`).
pub fn text(data: &[u8]) -> std::borrow::Cow<'_, str> {
    String::from_utf8_lossy(data)
}

/// A parsed case small enough to take through Ybus and the power flow in well under a
/// second per input.
pub fn small(case: &Case) -> bool {
    case.buses.len() <= 64 && case.branches.len() <= 256 && case.generators.len() <= 64
}

/// Takes a parsed case through Ybus, topology and the AC power flow: none of them may panic
/// on whatever the parser accepted.
pub fn network(case: &Case) {
    use grid_model::powerflow::{solve_ac, PfOptions};
    if !small(case) {
        return;
    }
    let opts = PfOptions {
        max_iterations: 20,
        ..Default::default()
    };
    let _ = solve_ac(case, &opts);
}

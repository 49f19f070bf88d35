//! MATPOWER reader (`grid_model::io::matpower::parse_matpower`), then Ybus and the power
//! flow of what it accepted.
use std::path::Path;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let text = gridswitch_fuzz::text(data);
        if let Ok(case) = grid_model::io::matpower::parse_matpower(&text, Path::new("fuzz.m")) {
            gridswitch_fuzz::network(&case);
        }
    });
}

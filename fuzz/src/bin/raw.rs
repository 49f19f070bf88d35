//! PSS/E RAW reader (`grid_model::io::psse_raw::parse_raw`), then Ybus and the power flow
//! of what it accepted.
use std::path::Path;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let text = gridswitch_fuzz::text(data);
        if let Ok(case) = grid_model::io::psse_raw::parse_raw(&text, Path::new("fuzz.raw")) {
            gridswitch_fuzz::network(&case);
        }
    });
}

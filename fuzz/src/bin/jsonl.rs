//! The sweep's JSON Lines results as `--resume` and `merge` read them
//! (`policy_switch::read_records`: one `SweepRecord` per non-blank line), through a
//! temporary file so the real entry point runs.
use std::io::Write;

fn main() {
    let path = std::env::temp_dir().join(format!("gridswitch-fuzz-{}.jsonl", std::process::id()));
    afl::fuzz!(|data: &[u8]| {
        if let Ok(mut f) = std::fs::File::create(&path) {
            if f.write_all(data).is_ok() {
                drop(f);
                let _ = policy_switch::read_records(&path);
            }
        }
    });
}

//! Relay settings TOML (`relays::Settings::from_toml`, with its validation).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        let text = gridswitch_fuzz::text(data);
        let _ = relays::Settings::from_toml(&text);
    });
}

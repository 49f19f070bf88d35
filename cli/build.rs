//! Build script of the `gridswitch` binary.

/// On x86-64 Linux (glibc) the binary is linked position-dependent (`-no-pie`): the
/// loader then has no relative relocations to apply (about 16 000) and does not write,
/// and so copy, the ≈ 250 kB of relocated read-only data, which a one-shot `gridswitch
/// pf` pays for at every start. The objects are position-independent as usual; only the
/// final link differs.
fn main() {
    let target = std::env::var("TARGET").unwrap_or_default();
    let crt_static = std::env::var("CARGO_CFG_TARGET_FEATURE")
        .is_ok_and(|f| f.split(',').any(|x| x == "crt-static"));
    if target == "x86_64-unknown-linux-gnu" && !crt_static {
        println!("cargo:rustc-link-arg-bin=gridswitch=-no-pie");
    }
    println!("cargo:rerun-if-changed=build.rs");
}

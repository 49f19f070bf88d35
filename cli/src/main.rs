//! The `gridswitch` binary.
fn main() {
    println!("gridswitch");
}

//! The `dexl` command line: wires the language front end and the runtime together.

fn main() {
    println!("dexl");
}

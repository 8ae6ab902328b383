//! Writes the digest of every library module's code (`src/cache/code.rs`) into the build, so
//! that each cached stage's key holds the code it runs and the crates it computes with.

#[path = "src/cache/code.rs"]
#[allow(dead_code)]
mod code;

use std::fmt::Write;
use std::path::Path;

fn main() {
    // Read when the script runs, not when it is compiled: a build script compiled for one
    // checkout is reused by another that shares the target folder, and would digest the
    // first checkout's sources.
    let root = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let root = Path::new(&root);
    for watched in ["src", "Cargo.toml", "Cargo.lock"] {
        println!("cargo::rerun-if-changed={watched}");
    }
    let modules = code::modules(root).unwrap_or_else(|e| panic!("reading the sources: {e}"));
    let mut out = String::from("/// Module path -> (digest, files reached).\n");
    out.push_str("pub static MODULES: &[(&str, &str, &[&str])] = &[\n");
    for m in modules.values() {
        writeln!(out, "    ({:?}, {:?}, &{:?}),", m.module, m.digest, m.files).unwrap();
    }
    out.push_str("];\n");
    let dest = Path::new(&std::env::var("OUT_DIR").unwrap()).join("code_digests.rs");
    std::fs::write(dest, out).unwrap();
}

//! Puts the chosen board's memory layout where the linker finds it as `memory.x`.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    let layout = if env::var_os("CARGO_FEATURE_F405").is_some() {
        "memory/f405.x"
    } else if env::var_os("CARGO_FEATURE_G431").is_some() {
        "memory/g431.x"
    } else {
        "memory/mps2.x"
    };
    if let Err(e) = fs::copy(layout, out.join("memory.x")) {
        panic!("copying {layout} to OUT_DIR: {e}");
    }
    println!("cargo:rustc-link-search={}", out.display());
    if env::var_os("CARGO_FEATURE_DEFMT").is_some() {
        println!("cargo:rustc-link-arg=-Tdefmt.x"); // defmt's interned strings
    }
    println!("cargo:rerun-if-changed=memory");
}

//! Puts `memory.x` where cortex-m-rt's `link.x` finds it.
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    std::fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    // thermatt-qemu-faults' build-time settings (read by `option_env!`).
    for var in [
        "THERMATT_FAULTS_INJECTIONS",
        "THERMATT_FAULTS_LEVELS",
        "THERMATT_FAULTS_SEED",
        "THERMATT_FAULTS_FIRST",
    ] {
        println!("cargo:rerun-if-env-changed={var}");
    }
}

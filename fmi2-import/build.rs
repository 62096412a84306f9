//! Builds the C shim for the FMI logger (C-variadic; stable Rust cannot define one).
fn main() {
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new()
        .file("src/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("levelsim_fmi2_logger");
}

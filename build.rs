//! Builds the C shim for the FMI logger (C-variadic; stable Rust cannot define one).
fn main() {
    println!("cargo:rerun-if-changed=src/importer/logger.c");
    cc::Build::new()
        .file("src/importer/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("levelsim_fmi2_logger");
}

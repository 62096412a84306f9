//! Compile `lag3.c` into `$OUT_DIR/Lag3.so` with the C compiler the `cc` crate finds (a shared
//! library, not a static one: it is an FMU binary, loaded by `dlopen`).
use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=lag3.c");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let so = out.join("Lag3.so");
    let compiler = cc::Build::new().get_compiler();
    let status = Command::new(compiler.path())
        .args([
            "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
        ])
        .args(["-fvisibility=hidden", "-o"])
        .arg(&so)
        .arg("lag3.c")
        .arg("-lm")
        .status()
        .expect("run the C compiler");
    assert!(status.success(), "compiling lag3.c failed");
    println!("cargo:rustc-env=LAG3_SO={}", so.display());
}

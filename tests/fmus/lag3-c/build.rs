//! Compile `lag3.c` into `$OUT_DIR/Lag3.so`, `ramp3.c` into `$OUT_DIR/Ramp3.so`,
//! `relay64.c` into `$OUT_DIR/Relay64.so` and `teamplane.c` into `$OUT_DIR/TeamPlane.so` with the C
//! compiler the `cc` crate finds (shared libraries, not static ones: they are FMU binaries,
//! loaded by `dlopen`).
use std::path::PathBuf;
use std::process::Command;

fn main() {
    for f in [
        "lag3.c",
        "ramp3.c",
        "relay64.c",
        "teamplane.c",
        "fmi3_min.h",
    ] {
        println!("cargo:rerun-if-changed={f}");
    }
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let compiler = cc::Build::new().get_compiler();
    for (src, name, var) in [
        ("lag3.c", "Lag3.so", "LAG3_SO"),
        ("ramp3.c", "Ramp3.so", "RAMP3_SO"),
        ("relay64.c", "Relay64.so", "RELAY64_SO"),
        ("teamplane.c", "TeamPlane.so", "TEAMPLANE_SO"),
    ] {
        let so = out.join(name);
        let status = Command::new(compiler.path())
            .args([
                "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
            ])
            .args(["-fvisibility=hidden", "-o"])
            .arg(&so)
            .arg(src)
            .arg("-lm")
            .status()
            .expect("run the C compiler");
        assert!(status.success(), "compiling {src} failed");
        println!("cargo:rustc-env={var}={}", so.display());
    }
}

//! Makes the wheel self-contained, the way TransportPlant.fmu is:
//! - the extension gets the run path `$ORIGIN` (as DT_RPATH, which also serves libode's own
//!   dependency on libccd), so it loads the `libode.so.8` and `libccd.so.2` shipped beside it;
//! - the models' shared libraries (`libPayloadLeveler.so`, `libTeamLeveler.so`,
//!   `libTransportPlant.so`, `libTeamMotion.so`: what levelsim packs into FMUs at run time) and the two ODE libraries
//!   are copied into `levelsim/`, the package folder maturin puts into the wheel.
//!
//! The model libraries come from `$LEVELSIM_FMU_LIB_DIR` when it is set (a workspace's
//! `target/release`, already built), otherwise from a `cargo build --release` of the four
//! model crates into `../target/python-models` (a folder of its own: this build may hold the
//! lock of the usual one).
use std::path::{Path, PathBuf};
use std::process::Command;

const MODELS: [(&str, &str); 4] = [
    ("payload-leveler-fmu", "PayloadLeveler"),
    ("team-leveler-fmu", "TeamLeveler"),
    ("transport-plant-fmu", "TransportPlant"),
    ("team-motion-fmu", "TeamMotion"),
];
const ODE_LIBS: [&str; 2] = ["libode.so.8", "libccd.so.2"];

fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,--disable-new-dtags,-rpath,$ORIGIN");
    println!("cargo:rerun-if-env-changed=LEVELSIM_FMU_LIB_DIR");
    println!("cargo:rerun-if-changed=build.rs");
    let here = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = here
        .parent()
        .expect("python/ sits in the repository")
        .to_path_buf();
    let package = here.join("levelsim");
    let lib_dir = match std::env::var_os("LEVELSIM_FMU_LIB_DIR") {
        Some(d) => {
            let d = PathBuf::from(d);
            for (_, id) in MODELS {
                println!(
                    "cargo:rerun-if-changed={}",
                    d.join(format!("lib{id}.so")).display()
                );
            }
            d
        }
        None => build_models(&root),
    };
    for (_, id) in MODELS {
        let file = format!("lib{id}.so");
        copy(&lib_dir.join(&file), &package.join(&file));
    }
    for (name, from) in resolve(&lib_dir.join("libTransportPlant.so"), &ODE_LIBS) {
        copy(&from, &package.join(name));
    }
}

/// `cargo build --release -p <the model crates>` in the root workspace, into a target
/// folder of its own; returns the folder the libraries are in.
fn build_models(root: &Path) -> PathBuf {
    for d in [
        "controller",
        "plant-ode",
        "models",
        "fmu",
        "fmi2-sys",
        "modeldescription",
    ] {
        println!("cargo:rerun-if-changed={}", root.join(d).display());
    }
    println!(
        "cargo:rerun-if-changed={}",
        root.join("Cargo.lock").display()
    );
    let target = root.join("target").join("python-models");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root)
        .args(["build", "--release", "--locked", "--target-dir"])
        .arg(&target);
    for (krate, _) in MODELS {
        cmd.args(["-p", krate]);
    }
    // what this build script was given is for this package, not for the nested build
    for (k, _) in std::env::vars_os() {
        let k = k.to_string_lossy().into_owned();
        if k.starts_with("CARGO_") && k != "CARGO_HOME" && k != "CARGO_MAKEFLAGS"
            || [
                "OUT_DIR",
                "TARGET",
                "HOST",
                "PROFILE",
                "OPT_LEVEL",
                "DEBUG",
                "NUM_JOBS",
                "RUSTC",
                "RUSTDOC",
                "RUSTC_LINKER",
            ]
            .contains(&k.as_str())
            || k.starts_with("PYO3_")
        {
            cmd.env_remove(k);
        }
    }
    let status = cmd.status().unwrap_or_else(|e| {
        panic!("levelsim-python: cannot run cargo for the model libraries: {e}")
    });
    if !status.success() {
        panic!(
            "levelsim-python: `cargo build --release -p payload-leveler-fmu -p transport-plant-fmu \
             -p team-motion-fmu` failed ({status}); see its output above"
        );
    }
    target.join("release")
}

/// Where `ldd` resolves each of `names` for `library`. (What `src/export.rs`
/// `bundled_dependencies` reads for TransportPlant.fmu; a build script cannot call the crate it
/// is building against, hence this second reading of ldd's `name => /path (0x...)` lines.)
fn resolve(library: &Path, names: &[&'static str]) -> Vec<(&'static str, PathBuf)> {
    let out = Command::new("ldd")
        .arg(library)
        .output()
        .unwrap_or_else(|e| panic!("levelsim-python: cannot run ldd: {e}"));
    let text = String::from_utf8_lossy(&out.stdout);
    let resolved: std::collections::HashMap<&str, &str> = text
        .lines()
        .filter_map(|l| {
            let (name, rest) = l.split_once(" => ")?;
            let path = rest.split(" (").next()?;
            path.starts_with('/').then_some((name.trim(), path))
        })
        .collect();
    names
        .iter()
        .map(|name| match resolved.get(name) {
            Some(p) => (*name, PathBuf::from(p)),
            None => panic!(
                "levelsim-python: `ldd {}` does not resolve {name} (is libode-dev installed?)",
                library.display()
            ),
        })
        .collect()
}

/// Copy `from` to `to`, without its debug information (`strip --strip-debug`, when binutils is
/// there: a fifth of the size), when the bytes differ (keeps the mtime of an unchanged file).
fn copy(from: &Path, to: &Path) {
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets it"));
    let stripped = out_dir.join(from.file_name().expect("a file"));
    let source = match Command::new("strip")
        .arg("--strip-debug")
        .arg("-o")
        .arg(&stripped)
        .arg(from)
        .status()
    {
        Ok(s) if s.success() => stripped,
        _ => {
            println!(
                "cargo:warning=strip failed on {}: shipping it unstripped",
                from.display()
            );
            from.to_path_buf()
        }
    };
    let bytes = std::fs::read(&source)
        .unwrap_or_else(|e| panic!("levelsim-python: reading {}: {e}", source.display()));
    if std::fs::read(to).ok().as_deref() != Some(&bytes[..]) {
        std::fs::write(to, &bytes)
            .unwrap_or_else(|e| panic!("levelsim-python: writing {}: {e}", to.display()));
    }
}

//! Finds Debian's ODE with pkg-config (or `ODE_INCLUDE_DIR` + `ODE_LIB_DIR`), forwards its
//! precision define to clang and generates bindings for the `d*` API with bindgen.
//!
//! Environment overrides (rerun when they change):
//! - `ODE_LIB_DIR`, `ODE_INCLUDE_DIR`: skip pkg-config and use these folders.
//! - `ODE_PRECISION`: `dDOUBLE` or `dSINGLE`, when the headers and flags do not say.
use std::env;
use std::path::PathBuf;

fn main() {
    for v in [
        "ODE_LIB_DIR",
        "ODE_INCLUDE_DIR",
        "ODE_PRECISION",
        "PKG_CONFIG_PATH",
    ] {
        println!("cargo:rerun-if-env-changed={v}");
    }
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-changed=src/ode_guard.c");

    let mut clang_args: Vec<String> = Vec::new();
    let mut defines: Vec<String> = Vec::new();
    if let Ok(lib_dir) = env::var("ODE_LIB_DIR") {
        println!("cargo:rustc-link-search=native={lib_dir}");
        println!("cargo:rustc-link-lib=dylib=ode");
        if let Ok(inc) = env::var("ODE_INCLUDE_DIR") {
            clang_args.push(format!("-I{inc}"));
        }
    } else {
        let lib = pkg_config::Config::new()
            .atleast_version("0.13")
            .probe("ode")
            .unwrap_or_else(|e| {
                panic!(
                    "ODE not found with pkg-config ({e}).\n\
                     Install it: apt-get install libode-dev libclang-dev pkg-config\n\
                     or set ODE_LIB_DIR and ODE_INCLUDE_DIR."
                )
            });
        for p in &lib.include_paths {
            clang_args.push(format!("-I{}", p.display()));
        }
        for (k, v) in &lib.defines {
            if k == "dDOUBLE" || k == "dSINGLE" {
                defines.push(k.clone());
            }
            match v {
                Some(v) => clang_args.push(format!("-D{k}={v}")),
                None => clang_args.push(format!("-D{k}")),
            }
        }
    }
    // Debian's pkg-config file carries no precision define (ode/precision.h does); an explicit
    // override wins. A mismatch between these and the library corrupts memory, which the test
    // `precision_matches_the_library` (dCheckConfiguration) catches.
    if let Ok(p) = env::var("ODE_PRECISION") {
        clang_args.push(format!("-D{p}"));
        defines.push(p);
    }
    if defines.len() > 1 {
        panic!("conflicting ODE precision defines: {defines:?}");
    }

    // ODE's error handlers (see src/ode_guard.c), with the same include paths and defines
    let mut cc = cc::Build::new();
    cc.file("src/ode_guard.c").warnings(true);
    for a in &clang_args {
        if let Some(inc) = a.strip_prefix("-I") {
            cc.include(inc);
        } else if let Some(d) = a.strip_prefix("-D") {
            match d.split_once('=') {
                Some((k, v)) => cc.define(k, Some(v)),
                None => cc.define(d, None),
            };
        }
    }
    cc.compile("levelsim_ode_guard");

    let bindings = bindgen::Builder::default()
        .header("wrapper.h")
        .clang_args(&clang_args)
        .allowlist_function("d.*")
        .allowlist_type("d.*")
        .allowlist_var("d.*")
        .derive_default(true)
        .layout_tests(false)
        .generate_comments(false)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .generate()
        .expect("bindgen failed on ode/ode.h");
    let out = PathBuf::from(env::var("OUT_DIR").unwrap()).join("ode_bindings.rs");
    bindings.write_to_file(&out).expect("write bindings");
}

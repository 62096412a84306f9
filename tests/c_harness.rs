//! The C harness (`tests/c/harness.c`): built with the system C compiler, run on
//! PayloadLeveler.so, and run again under valgrind memcheck (zero errors, nothing definitely
//! lost) when valgrind is installed (it is on the CI machines).

mod common;
use std::path::PathBuf;
use std::process::Command;

fn setup() -> (PathBuf, PathBuf, String, String) {
    let d = std::env::temp_dir().join(format!("levelsim-harness-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let fmu_path =
        levelsim::export::export_payload_leveler(&d, None).expect("build the workspace first");
    let unz = d.join("unz");
    std::fs::create_dir_all(&unz).unwrap();
    fmi2_import::unpack(&fmu_path, &unz).unwrap();
    let md =
        modeldescription::ModelDescription::from_file(&unz.join("modelDescription.xml")).unwrap();
    let exe = d.join("harness");
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/c/harness.c");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-g",
            "-O1",
            "-D_GNU_SOURCE",
            src,
            "-o",
        ])
        .arg(&exe)
        .args(["-ldl", "-lm"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let uri = fmi2_sys::path_to_file_uri(&unz.join("resources"));
    (
        exe,
        unz.join("binaries/linux64/PayloadLeveler.so"),
        md.guid,
        uri,
    )
}

#[test]
fn c_harness_calls_every_function_badly_and_survives() {
    let (exe, so, guid, uri) = setup();
    let out = Command::new(&exe)
        .arg(&so)
        .arg(&guid)
        .arg(&uri)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("all checks held"));

    if Command::new("valgrind").arg("--version").output().is_err() {
        // scripts/setup installs valgrind; in strict mode (CI, tests/run) a missing one is a
        // failure, not a skip
        assert!(
            !common::strict(),
            "valgrind is not installed (scripts/setup installs it): the memcheck pass cannot run"
        );
        eprintln!("valgrind not installed: memcheck pass skipped (run scripts/setup)");
        return;
    }
    let vg = Command::new("valgrind")
        .args([
            "--tool=memcheck",
            "--error-exitcode=99",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite,indirect,possible",
            "--show-leak-kinds=definite,indirect,possible",
        ])
        .arg(&exe)
        .arg(&so)
        .arg(&guid)
        .arg(&uri)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&vg.stderr);
    assert!(
        vg.status.success(),
        "valgrind found errors or leaks:\n{err}"
    );
    assert!(err.contains("ERROR SUMMARY: 0 errors"), "{err}");
    // nothing lost, of any kind: either every block was freed, or the leak summary says 0
    if !err.contains("All heap blocks were freed") {
        for kind in ["definitely lost", "indirectly lost", "possibly lost"] {
            let line = err
                .lines()
                .find(|l| l.contains(kind))
                .unwrap_or_else(|| panic!("no `{kind}` line in valgrind's summary:\n{err}"));
            assert!(line.contains(" 0 bytes in 0 blocks"), "{line}\n{err}");
        }
    }
}

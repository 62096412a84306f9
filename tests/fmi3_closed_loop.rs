//! The closed loop run by levelsim through the FMI 3.0 exports equals the run through the FMI
//! 2.0 exports: `levelsim export --fmi-version 2` and `3` into two folders, `levelsim run
//! --plant fmu --motion fmu --fmu-dir <folder>` on a standing (tilt-5-0) and a driving
//! (heightmap) scenario, run.csv compared byte for byte (the same model code runs behind both
//! edges). The PayloadLeveler.fmu found in the folder runs isolated (`levelsim fmu-host`, the
//! default for a found FMU) and, once, in levelsim's process (`--no-isolate`). Also: FMUs the
//! run cannot use are refused naming the file and the standard. Needs the cdylibs built
//! (`cargo build --release --workspace`).

mod common;
use common::exe;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

fn levelsim(args: &[&str]) -> std::process::Output {
    Command::new(exe())
        .args(args)
        .output()
        .expect("run the levelsim binary")
}

/// `levelsim export --fmi-version v --scenario s --out <tmp>/<s>-fmi<v>`.
fn export(tmp: &Path, s: &str, v: u8) -> PathBuf {
    let dir = tmp.join(format!("{s}-fmi{v}"));
    let o = levelsim(&[
        "export",
        "--fmi-version",
        &v.to_string(),
        "--scenario",
        s,
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // the folder really holds FMUs of that standard
    for f in ["PayloadLeveler.fmu", "TransportPlant.fmu", "TeamMotion.fmu"] {
        let md = entry(&dir.join(f), "modelDescription.xml");
        assert!(
            md.contains(&format!("fmiVersion=\"{v}.0\"")),
            "{f} is not FMI {v}"
        );
    }
    dir
}

/// The text of `name` in the zip `fmu`.
fn entry(fmu: &Path, name: &str) -> String {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut s = String::new();
    z.by_name(name).unwrap().read_to_string(&mut s).unwrap();
    s
}

/// `levelsim run s` for `duration` s with the FMU plant and motion from `fmus`; its run.csv.
fn run(fmus: &Path, out: &Path, s: &str, duration: &str, extra: &[&str]) -> Vec<u8> {
    let o = run_output(fmus, out, s, duration, extra);
    let err = String::from_utf8_lossy(&o.stderr);
    // a short drive ends before the route does (exit status 1, said so): any other end is a
    // failure
    assert!(
        o.status.success() || err.contains("route_not_completed"),
        "{s} with {}: {err}",
        fmus.display()
    );
    std::fs::read(out.join("run.csv")).unwrap()
}

/// The process of [`run`].
fn run_output(
    fmus: &Path,
    out: &Path,
    s: &str,
    duration: &str,
    extra: &[&str],
) -> std::process::Output {
    let mut args = vec![
        "run",
        s,
        "--plant",
        "fmu",
        "--motion",
        "fmu",
        "--no-plots",
        "--fmu-dir",
        fmus.to_str().unwrap(),
        "--set",
        duration,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    levelsim(&args)
}

/// The first line at which `a` and `b` differ, for the message.
fn first_difference(a: &[u8], b: &[u8]) -> String {
    let (a, b) = (String::from_utf8_lossy(a), String::from_utf8_lossy(b));
    let header: Vec<&str> = a.lines().next().unwrap_or("").split(',').collect();
    for (k, (x, y)) in a.lines().zip(b.lines()).enumerate() {
        if x != y {
            let col = x
                .split(',')
                .zip(y.split(','))
                .position(|(p, q)| p != q)
                .unwrap_or(0);
            return format!(
                "line {} column {}: `{}` vs `{}`",
                k + 1,
                header.get(col).unwrap_or(&"?"),
                x.split(',').nth(col).unwrap_or(""),
                y.split(',').nth(col).unwrap_or("")
            );
        }
    }
    format!("{} vs {} lines", a.lines().count(), b.lines().count())
}

#[test]
fn the_closed_loop_through_the_fmi3_fmus_equals_the_fmi2_run() {
    let tmp = tempfile::tempdir().unwrap();
    for (s, duration, rows) in [
        ("tilt-5-0", "duration=8", 4001),
        ("heightmap", "duration=10", 5001),
    ] {
        let f2 = export(tmp.path(), s, 2);
        let f3 = export(tmp.path(), s, 3);
        let names = ["PayloadLeveler.fmu", "TransportPlant.fmu", "TeamMotion.fmu"];
        let exported: Vec<Vec<u8>> = names
            .iter()
            .map(|f| std::fs::read(f3.join(f)).unwrap())
            .collect();
        let r2 = run(&f2, &tmp.path().join(format!("{s}-run2")), s, duration, &[]);
        let r3 = run(&f3, &tmp.path().join(format!("{s}-run3")), s, duration, &[]);
        assert_eq!(
            String::from_utf8_lossy(&r2).lines().count(),
            rows,
            "{s}: rows"
        );
        assert!(
            r2 == r3,
            "{s}: run.csv through the FMI 3 FMUs differs from the FMI 2 run at {}",
            first_difference(&r2, &r3)
        );
        if s == "heightmap" {
            // the found PayloadLeveler.fmu in levelsim's own process too
            let r3n = run(
                &f3,
                &tmp.path().join(format!("{s}-run3n")),
                s,
                duration,
                &["--no-isolate"],
            );
            assert!(
                r2 == r3n,
                "{s}: --no-isolate FMI 3 run differs at {}",
                first_difference(&r2, &r3n)
            );
            // every FMU of the run is the folder's: the folder still holds its FMI 3 files,
            // byte for byte (nothing was exported over them) ...
            for (f, bytes) in names.iter().zip(&exported) {
                assert!(
                    std::fs::read(f3.join(f)).unwrap() == *bytes,
                    "{f} in the folder was replaced by the run"
                );
            }
            // ... and the run opens the folder's TeamMotion.fmu: one whose route is not this
            // scenario's (it accelerates at half the rate) is refused by name
            let slow = tmp.path().join("heightmap-fmi3-slow");
            std::fs::create_dir_all(&slow).unwrap();
            for f in ["PayloadLeveler.fmu", "TransportPlant.fmu"] {
                std::fs::copy(f3.join(f), slow.join(f)).unwrap();
            }
            rezip(
                &f3.join("TeamMotion.fmu"),
                &slow.join("TeamMotion.fmu"),
                "resources/motion.toml",
                |t| {
                    assert!(t.contains("accel = 0.05\n"), "{t}");
                    t.replace("accel = 0.05\n", "accel = 0.025\n")
                },
            );
            let o = run_output(&slow, &tmp.path().join("heightmap-slow"), s, duration, &[]);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                !o.status.success()
                    && err.contains("heightmap-fmi3-slow/TeamMotion.fmu")
                    && err.contains("is not scenario heightmap's"),
                "{err}"
            );
        }
    }
}

/// A copy of the zip `from` at `to` with `name` passed through `edit`.
fn rezip(from: &Path, to: &Path, name: &str, edit: impl Fn(String) -> String) {
    let mut z = zip::ZipArchive::new(std::fs::File::open(from).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(to).unwrap());
    let opts = zip::write::SimpleFileOptions::default().unix_permissions(0o644);
    for i in 0..z.len() {
        let mut f = z.by_index(i).unwrap();
        let n = f.name().unwrap().to_string();
        let mut bytes = Vec::new();
        f.read_to_end(&mut bytes).unwrap();
        if n == name {
            bytes = edit(String::from_utf8(bytes).unwrap()).into_bytes();
        }
        if n.ends_with('/') {
            w.add_directory(n, opts).unwrap();
        } else {
            w.start_file(n, opts).unwrap();
            w.write_all(&bytes).unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn fmus_the_run_cannot_use_are_refused_naming_the_file_and_the_standard() {
    let tmp = tempfile::tempdir().unwrap();
    let f3 = export(tmp.path(), "tilt-5-0", 3);
    let out = tmp.path().join("out");
    let fail = |dir: &Path, extra: &[&str]| {
        let mut args = vec![
            "run",
            "tilt-5-0",
            "--no-plots",
            "--set",
            "duration=1",
            "--fmu-dir",
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = levelsim(&args);
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    // a TransportPlant.fmu exported for another scenario
    let other = export(tmp.path(), "heightmap", 3);
    let e = fail(&other, &["--plant", "fmu"]);
    assert!(
        e.contains("TransportPlant.fmu")
            && e.contains("resources/plant.toml is not scenario tilt-5-0's"),
        "{e}"
    );
    // an FMI 3 PayloadLeveler.fmu without `payload_roll`, isolated (the default) and in
    // process (a parameter such as `mode` may be missing: the FMU's own value stands)
    let bad = tmp.path().join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    rezip(
        &f3.join("PayloadLeveler.fmu"),
        &bad.join("PayloadLeveler.fmu"),
        "modelDescription.xml",
        |s| s.replace("name=\"payload_roll\"", "name=\"payload_roll_renamed\""),
    );
    for extra in [&[][..], &["--no-isolate"][..]] {
        let e = fail(&bad, extra);
        assert!(
            e.contains("PayloadLeveler.fmu (FMI 3.0)")
                && e.contains("required input `payload_roll`, Real [rad]: no such variable"),
            "{extra:?}: {e}"
        );
    }
    // an FMU of a standard the run does not take
    rezip(
        &f3.join("PayloadLeveler.fmu"),
        &bad.join("PayloadLeveler.fmu"),
        "modelDescription.xml",
        |s| s.replace("fmiVersion=\"3.0\"", "fmiVersion=\"1.0\""),
    );
    let e = fail(&bad, &[]);
    assert!(
        e.contains("PayloadLeveler.fmu") && e.contains("fmiVersion is \"1.0\""),
        "{e}"
    );
}

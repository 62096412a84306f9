//! `levelsim simulate` and `levelsim info --load` on what the Reference FMUs' FMI 3 models
//! need beyond scalars (StateSpace's arrays sized by structural parameters, Stair's
//! `terminateSimulation`), on our own test FMU Ramp3 (tests/fmus/lag3-c/ramp3.c): `y[k] =
//! (k + 1) t` for `k < n` (n a structural parameter, 3), `flags = [steps odd, t >= 0.25]` (a
//! fixed size 2), `steps`; the FMU stops itself at the first step reaching `stop_at` (0.35 s).
//! Arrays are written as their values separated by spaces, as fmusim writes them. And the FMI 2
//! side of Stair's stop: an FMI 2 FMU that stops itself (our Counter with `stop_at`) gets its
//! last row at `fmi2LastSuccessfulTime`, the time it reached.

mod common;
use common::exe;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Ramp3.fmu (its description passed through `edit`) in a temporary folder.
fn ramp3(dir: &Path, edit: impl Fn(&str) -> String) -> PathBuf {
    let path = dir.join("Ramp3.fmu");
    let so = std::fs::read(lag3_c::RAMP3_LIBRARY).unwrap();
    let md = edit(lag3_c::RAMP3_MODEL_DESCRIPTION);
    let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let opts = zip::write::SimpleFileOptions::default().unix_permissions(0o755);
    for (name, data) in [
        ("modelDescription.xml", md.as_bytes()),
        ("binaries/x86_64-linux/Ramp3.so", &so[..]),
    ] {
        z.start_file(name, opts).unwrap();
        z.write_all(data).unwrap();
    }
    z.finish().unwrap();
    path
}

/// `levelsim simulate fmu args`: the output and the CSV's rows (cells split at commas).
fn simulate(fmu: &Path, args: &[&str]) -> (Output, Vec<Vec<String>>) {
    let out = fmu.with_file_name("out.csv");
    let o = Command::new(exe())
        .arg("simulate")
        .arg(fmu)
        .arg("--output")
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    let text = std::fs::read_to_string(&out).unwrap_or_default();
    let rows = text
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (o, rows)
}

#[test]
fn array_outputs_are_written_whole_and_the_fmus_own_stop_ends_the_run() {
    let d = tempfile::tempdir().unwrap();
    let fmu = ramp3(d.path(), str::to_string);
    for (stop_at, rows_want, end) in [(None, 5, "0.4"), (Some("stop_at=0.5"), 6, "0.5")] {
        let mut args = vec![];
        if let Some(s) = stop_at {
            args.extend(["--start-value", s]);
        }
        let (o, rows) = simulate(&fmu, &args);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(rows[0], ["time", "y", "steps", "flags"]);
        // a row at t = 0, one per 0.1 s step, the last at the time the FMU stopped
        assert_eq!(rows.len() - 1, rows_want, "{stop_at:?}: {rows:?}");
        assert!(
            stdout.contains(&format!("the run ended at {end} s: stop_at reached")),
            "{stdout}"
        );
        for (k, r) in rows[1..].iter().enumerate() {
            let t: f64 = r[0].parse().unwrap();
            assert!((t - 0.1 * k as f64).abs() < 1e-12, "row {k}: {r:?}");
            let y: Vec<f64> = r[1].split(' ').map(|x| x.parse().unwrap()).collect();
            assert_eq!(y.len(), 3, "row {k}: {r:?}");
            for (e, v) in y.iter().enumerate() {
                assert!((v - (e + 1) as f64 * t).abs() < 1e-12, "row {k}: {r:?}");
            }
            assert_eq!(r[2], k.to_string());
            let flags = format!("{} {}", k % 2, u8::from(t >= 0.25));
            assert_eq!(r[3], flags, "row {k}: {r:?}");
        }
    }
    // info --load reads and instantiates it
    let o = Command::new(exe())
        .args(["info", "--load"])
        .arg(&fmu)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("instantiated and freed one instance: OK"));
}

#[test]
fn what_arrays_need_and_simulate_does_not_do_is_refused_by_name() {
    let d = tempfile::tempdir().unwrap();
    let fmu = ramp3(d.path(), str::to_string);
    // the structural parameter that sizes `y` would need configuration mode
    let (o, _) = simulate(&fmu, &["--start-value", "n=2"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains("n is a structural parameter that sizes arrays")
            && e.contains("configuration mode"),
        "{e}"
    );
    // a dimension naming no variable: the size is unknown, for simulate and for info
    let bad = tempfile::tempdir().unwrap();
    let fmu = ramp3(bad.path(), |x| {
        x.replace(
            "<Dimension valueReference=\"1\"/>",
            "<Dimension valueReference=\"9\"/>",
        )
    });
    for args in [&["simulate"][..], &["info", "--load"][..]] {
        let o = Command::new(exe()).args(args).arg(&fmu).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(
            e.contains("variable `y`: dimension 1 names value reference 9, which no variable has"),
            "{args:?}: {e}"
        );
    }
}

#[test]
fn an_fmi2_fmu_that_stops_itself_gets_its_last_row_at_the_time_it_reached() {
    let d = tempfile::tempdir().unwrap();
    let md = fmu::describe::<simple_fmus::Counter>(&()).unwrap();
    let lib = levelsim::export::find_library("Counter", None)
        .expect("build the workspace first (cargo build --release --workspace)");
    let fmu = levelsim::export::write_fmu(d.path(), &md, &lib, &[], &[]).unwrap();
    let (o, rows) = simulate(
        &fmu,
        &[
            "--start-value",
            "stop_at=3",
            "--step",
            "0.1",
            "--stop-time",
            "1",
        ],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // n = 0, 1, 2, 3: the step from 0.2 reaches stop_at; its row is at the FMU's time after it
    // (0.2 + 0.1), not at 0.2
    let want: Vec<Vec<String>> = [
        ["time", "n"],
        ["0", "0"],
        ["0.1", "1"],
        ["0.2", "2"],
        ["0.30000000000000004", "3"],
    ]
    .iter()
    .map(|r| r.iter().map(|c| c.to_string()).collect())
    .collect();
    assert_eq!(rows, want);
    assert!(
        stdout.contains("the run ended at 0.30000000000000004 s")
            && stdout.contains("n reached stop_at = 3"),
        "{stdout}"
    );
}

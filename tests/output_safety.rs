//! Output under pressure: decimated rows keep the metrics of every step, time stamps come
//! from step counting (no drift), and a full disk or an unwritable folder gives a clear error
//! while the rows written so far stay intact.

mod common;
use common::exe;
use levelsim::run::{RunOptions, run};
use levelsim::scenario::Scenario;
use std::process::Command;

fn opts(out: &std::path::Path, interval: Option<f64>) -> RunOptions {
    RunOptions {
        output_interval: interval,
        ..common::run_options(out)
    }
}

#[test]
fn decimated_output_keeps_every_steps_metrics_and_exact_times() {
    let mut s = Scenario::load("tilt-5-0").unwrap();
    s.duration = 6.0;
    let d = tempfile::tempdir().unwrap();
    let full = run(s.clone(), &opts(&d.path().join("full"), None)).unwrap();
    let thin = run(s, &opts(&d.path().join("thin"), Some(0.25))).unwrap();
    // the same metrics (they see every step either way), apart from the wall clock
    let strip = |m: &levelsim::run::Metrics| {
        let mut m = m.clone();
        m.wall_s = 0.0;
        m.real_time_factor = 0.0;
        m
    };
    assert_eq!(strip(&full), strip(&thin));
    let text = std::fs::read_to_string(d.path().join("thin/run.csv")).unwrap();
    let times: Vec<String> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect();
    assert_eq!(times.len(), 24);
    // step counting: row k is at exactly k * 0.25 s, printed in shortest form
    for (k, t) in times.iter().enumerate() {
        let want = (k + 1) as f64 * 250.0 * 0.001;
        assert_eq!(t.parse::<f64>().unwrap(), want, "row {k}");
    }
    assert_eq!(times.last().unwrap(), "6");
    // and every thin row is the full run's row at that time, byte for byte
    let full_text = std::fs::read_to_string(d.path().join("full/run.csv")).unwrap();
    let full_rows: Vec<&str> = full_text.lines().skip(1).collect();
    for (k, row) in text.lines().skip(1).enumerate() {
        assert_eq!(row, full_rows[250 * (k + 1) - 1]);
    }
    let e = run(
        Scenario::load("tilt-5-0").unwrap(),
        &opts(&d.path().join("bad"), Some(0.0015)),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("--output-interval") && e.contains("multiple"),
        "{e}"
    );
}

/// Run `levelsim run` with its output on a filesystem the test makes (in a private mount
/// namespace: root and `unshare` from util-linux, installed by scripts/setup); returns the exit
/// code, stderr and the run.csv it left (copied out of the namespace).
fn run_on_mount(mount_opts: &str, scenario: &str) -> Option<(i32, String, String)> {
    let root = std::env::var("USER").map(|u| u == "root").unwrap_or(false)
        || Command::new("id")
            .arg("-u")
            .output()
            .map(|o| o.stdout == b"0\n")
            .unwrap_or(false);
    if !root || Command::new("unshare").arg("--version").output().is_err() {
        assert!(
            !common::strict(),
            "strict mode (CI, tests/run) must run this as root with unshare"
        );
        eprintln!("needs root and unshare: skipped");
        return None;
    }
    let d = tempfile::tempdir().unwrap();
    let mnt = d.path().join("mnt");
    let keep = d.path().join("keep");
    std::fs::create_dir_all(&mnt).unwrap();
    std::fs::create_dir_all(&keep).unwrap();
    let script = format!(
        "mount -t tmpfs -o {mount_opts} tmpfs '{m}' && mkdir -p '{m}/run' 2>/dev/null; \
         '{exe}' run '{scenario}' --controller library --no-plots --out '{m}/run'; c=$?; \
         cp '{m}/run/run.csv' '{k}/' 2>/dev/null; exit $c",
        m = mnt.display(),
        k = keep.display(),
        exe = exe().display(),
    );
    let out = Command::new("unshare")
        .args(["-m", "sh", "-c", &script])
        .output()
        .unwrap();
    let csv = std::fs::read_to_string(keep.join("run.csv")).unwrap_or_default();
    Some((
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        csv,
    ))
}

#[test]
fn a_full_disk_is_a_clear_error_and_the_rows_so_far_stay_intact() {
    let d = tempfile::tempdir().unwrap();
    let scen = d.path().join("long.toml");
    std::fs::write(
        &scen,
        include_str!("../scenarios/tilt-5-0.toml").replace("duration = 20.0", "duration = 10.0"),
    )
    .unwrap();
    // 10 s at 1 ms is 10,000 rows of ~450 bytes: far more than 1 MiB
    let Some((code, err, csv)) = run_on_mount("size=1m", scen.to_str().unwrap()) else {
        return;
    };
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("No space left on device") && err.contains("complete rows, up to t = "),
        "{err}"
    );
    let (rows, _) = common::complete_csv(&csv);
    assert!(rows > 100, "{rows} rows kept");
    assert!(
        err.contains(&format!("up to t = {} s", rows as f64 * 0.001)),
        "{err}"
    );
}

#[test]
fn an_unwritable_output_folder_is_a_clear_error() {
    // a path through a file
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let out = Command::new(exe())
        .args([
            "run",
            "tilt-0-0",
            "--controller",
            "library",
            "--no-plots",
            "--out",
        ])
        .arg(file.join("run"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("a-file") && err.contains("Not a directory"),
        "{err}"
    );
    // a read-only filesystem
    if let Some((code, err, _)) = run_on_mount("ro", "tilt-0-0") {
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("Read-only file system"), "{err}");
    }
}

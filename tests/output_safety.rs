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
    // the communication step (2 ms: the default preset's physics step)
    let h = s.step;
    let per_row = (0.25 / h).round() as usize;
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
        let want = ((k + 1) * per_row) as f64 * h;
        assert_eq!(t.parse::<f64>().unwrap(), want, "row {k}");
    }
    assert_eq!(times.last().unwrap(), "6");
    // and every thin row is the full run's row at that time, byte for byte
    let full_text = std::fs::read_to_string(d.path().join("full/run.csv")).unwrap();
    let full_rows: Vec<&str> = full_text.lines().skip(1).collect();
    for (k, row) in text.lines().skip(1).enumerate() {
        assert_eq!(row, full_rows[per_row * (k + 1) - 1]);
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
    // 10 s at 2 ms is 5,000 rows of ~450 bytes: far more than 1 MiB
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
    let h = levelsim::scenario::Scenario::load("tilt-5-0").unwrap().step;
    assert!(
        err.contains(&format!("up to t = {} s", rows as f64 * h)),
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

#[test]
fn a_run_that_cannot_start_touches_no_file_and_results_appear_whole() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    for f in ["run.csv", "metrics.json"] {
        std::fs::write(out.join(f), "an older run's\n").unwrap();
    }
    let mut s = Scenario::load("tilt-5-0").unwrap();
    s.duration = 0.5;
    // a bad option, checked before anything is written
    assert!(run(s.clone(), &opts(&out, Some(0.0015))).is_err());
    // a simulation that cannot be built (the watchdog's limit is refused)
    let mut bad = opts(&out, None);
    bad.sim.step_timeout = Some(-1.0);
    assert!(run(s.clone(), &bad).is_err());
    for f in ["run.csv", "metrics.json"] {
        assert_eq!(
            std::fs::read_to_string(out.join(f)).unwrap(),
            "an older run's\n",
            "{f} was touched by a run that never started"
        );
    }
    // nor is a folder made for it
    let fresh = d.path().join("fresh");
    assert!(run(s.clone(), &opts(&fresh, Some(0.0015))).is_err());
    assert!(!fresh.exists());
    // a run that starts replaces the files whole, and leaves no temporary file behind
    run(s, &opts(&out, None)).unwrap();
    assert!(
        std::fs::read_to_string(out.join("run.csv"))
            .unwrap()
            .starts_with("time,")
    );
    assert!(
        std::fs::read_to_string(out.join("metrics.json"))
            .unwrap()
            .contains("tilt_rms_deg")
    );
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".partial")), "{names:?}");
}

#[test]
fn a_standing_run_that_ends_before_start_up_is_not_a_success() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("short");
    let r = Command::new(exe())
        .args(["run", "tilt-0-0", "--controller", "library", "--no-plots"])
        .args(["--set", "duration=1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("startup_not_done") && err.contains("before start-up"),
        "{err}"
    );
    // the files are still complete
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert!(m["startup_s"].is_null(), "{m}");
    // and metrics.json says the run did not do its job
    assert_eq!(m["status"], "startup_not_done", "{m}");
}

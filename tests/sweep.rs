//! `levelsim sweep`: the same sweep with one and with two jobs gives byte-identical
//! `sweep.csv`; a run that cannot start is a row with its error; every axis point is a row.

mod common;
use common::exe;
use std::process::Command;

#[test]
fn one_and_two_jobs_give_identical_rows_and_failed_runs_are_rows() {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("s.toml");
    std::fs::write(
        &file,
        "scenario = \"tilt-5-0\"\n[set]\nduration = 7.0\ncontroller_impl = \"library\"\n\
         [axes]\n\"controller.kp\" = [3000.0, 5000.0]\nseed = [1, 2]\n\
         [[cases]]\n\"controller.gain\" = \"nan\"\n[[cases]]\n\"imu.noise\" = 0.001\n",
    )
    .unwrap();
    let mut csv = Vec::new();
    for jobs in ["1", "2"] {
        let out = d.path().join(format!("j{jobs}"));
        let r = Command::new(exe())
            .args(["sweep", file.to_str().unwrap(), "--jobs", jobs, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        assert!(String::from_utf8_lossy(&r.stdout).contains("6 of 6 runs"));
        csv.push(std::fs::read(out.join("sweep.csv")).unwrap());
        assert!(out.join("timing.csv").is_file());
    }
    assert!(
        csv[0] == csv[1],
        "sweep.csv differs between --jobs 1 and --jobs 2"
    );
    let text = String::from_utf8(csv.remove(0)).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 7);
    assert!(
        rows[0].starts_with(
            "run,controller.kp,seed,controller.gain,imu.noise,status,error,tilt_rms_deg"
        )
    );
    // the product, the last axis fastest
    assert!(rows[1].starts_with("0,3000.0,1,") && rows[2].starts_with("1,3000.0,2,"));
    assert!(rows[3].starts_with("2,5000.0,1,") && rows[4].starts_with("3,5000.0,2,"));
    assert!(rows[5].contains(",error,") && rows[5].contains("controller.gain: NaN must be in"));
    assert!(rows[6].contains(",ok,"));
    // the kp axis did something
    let rms = |r: &str| r.split(',').nth(7).unwrap().parse::<f64>().unwrap();
    assert_ne!(rms(rows[1]), rms(rows[3]));
}

#[test]
fn a_bad_sweep_file_is_a_clear_error() {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("s.toml");
    std::fs::write(&file, "scenario = \"tilt-5-0\"\n[axes]\nseed = 3\n").unwrap();
    let r = Command::new(exe())
        .args(["sweep", file.to_str().unwrap(), "--out"])
        .arg(d.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("axes.seed must be a list"));
}

#[test]
fn ctrl_c_keeps_the_finished_rows() {
    use std::os::unix::process::CommandExt;
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("s.toml");
    let seeds: Vec<String> = (1..=400).map(|k| k.to_string()).collect();
    std::fs::write(
        &file,
        format!(
            "scenario = \"tilt-5-0\"\n[set]\nduration = 2.0\ncontroller_impl = \"library\"\n[axes]\nseed = [{}]\n",
            seeds.join(", ")
        ),
    )
    .unwrap();
    let out = d.path().join("o");
    // its own process group, as a terminal's foreground job: Ctrl-C reaches the workers too
    let child = Command::new(exe())
        .args(["sweep", file.to_str().unwrap(), "--jobs", "2", "--out"])
        .arg(&out)
        .process_group(0)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Ctrl-C once a run has finished, however busy the machine: a worker has written its
    // first answer (a worker writes nothing else; sweep.csv is written at the end)
    let pgid = child.id();
    // (the workers are children of the threads that started them: every task's list)
    let answered = || {
        let kids: String = std::fs::read_dir(format!("/proc/{pgid}/task"))
            .map(|tasks| {
                tasks
                    .flatten()
                    .map(|t| std::fs::read_to_string(t.path().join("children")).unwrap_or_default())
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .unwrap_or_default();
        kids.split_whitespace().any(|w| {
            std::fs::read_to_string(format!("/proc/{w}/io")).is_ok_and(|io| {
                io.lines()
                    .find_map(|l| l.strip_prefix("wchar: "))
                    .is_some_and(|n| n.trim() != "0")
            })
        })
    };
    let t0 = std::time::Instant::now();
    while !answered() {
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(300),
            "no worker answered within 300 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let k = Command::new("kill")
        .args(["-s", "INT", "--", &format!("-{pgid}")])
        .status()
        .unwrap();
    assert!(k.success());
    let r = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("interrupted (Ctrl-C)") && err.contains("finished rows"),
        "{err}"
    );
    let text = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows = text.lines().count() - 1;
    assert!((1..400).contains(&rows), "{rows} rows");
    // the kept rows are complete runs
    assert!(text.lines().skip(1).all(|l| l.contains(",ok,")), "{text}");
}

#[test]
fn no_axes_means_no_empty_column_and_no_phantom_run() {
    use levelsim::sweep::{MAX_RUNS, SweepFile, tables};
    // explicit cases only: exactly MAX_RUNS of them fit (the empty product is not a run)
    let f = SweepFile {
        scenario: "tilt-5-0".into(),
        set: Default::default(),
        axes: Default::default(),
        cases: vec![toml::Table::new(); MAX_RUNS],
    };
    assert_eq!(f.cases().unwrap().len(), MAX_RUNS);
    // the header has no empty column where the axes would be
    let (csv, _) = tables(&[], &[vec![]], &[None]);
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("run,status,error,tilt_rms_deg"),
        "{header}"
    );
    assert!(!header.contains(",,"), "{header}");
}

#[test]
fn a_base_named_like_a_flag_is_a_clear_error_and_jobs_are_capped() {
    let d = tempfile::tempdir().unwrap();
    // a relative sweep file, so that the base stays `--help` (not joined to a folder)
    std::fs::write(d.path().join("s.toml"), "scenario = \"--help\"\n").unwrap();
    let r = Command::new(exe())
        .current_dir(d.path())
        .args(["sweep", "s.toml", "--out", "o"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("`--help` is neither a built-in scenario"),
        "{err}"
    );
    // a worker is never started with the base as a flag: it answers (the base is no scenario)
    // instead of printing its help and ending without an answer
    let stop = std::sync::atomic::AtomicBool::new(false);
    let runner = levelsim::sweep::Runner::cli(exe());
    let (results, failure) =
        levelsim::sweep::run_cases("--help", &[vec![]], &runner, 1, &stop, &|_| {});
    assert!(failure.is_none(), "{failure:?}");
    match &results[0] {
        Some(levelsim::sweep::Outcome::Failed(e)) => {
            assert!(e.contains("`--help` is neither a built-in scenario"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    // --jobs far above the cores is capped, and says so
    std::fs::write(
        d.path().join("one.toml"),
        "scenario = \"tilt-0-0\"\n[set]\nduration = 0.2\ncontroller_impl = \"library\"\n",
    )
    .unwrap();
    let r = Command::new(exe())
        .current_dir(d.path())
        .args(["sweep", "one.toml", "--jobs", "1000000", "--out", "o1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(err.contains("--jobs 1000000 capped at"), "{err}");
    let text = std::fs::read_to_string(d.path().join("o1/sweep.csv")).unwrap();
    assert_eq!(text.lines().count(), 2, "{text}");
    assert!(text.starts_with("run,status,error,"), "{text}");
}

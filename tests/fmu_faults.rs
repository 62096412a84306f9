//! A third-party FMU that fails mid-run: `fmi2Error`, `fmi2Fatal`, `fmi2Discard`, a panic in
//! its code, an `fmi2DoStep` that never returns, or one that ends its process (`exit(0)`,
//! SIGSEGV, SIGABRT). The run stops with the FMU's instance name and status (a timeout for the
//! hang, the exit or the signal for the others: the FMU runs in a host process, `--isolate`,
//! the default for `--fmu-dir`), exits non-zero, and leaves complete files. The FMU is
//! `tests/fmus/faulty-leveler` (PayloadLeveler's variables and law, failing on demand), taken
//! by `levelsim run --fmu-dir` as a PayloadLeveler.fmu built elsewhere.

mod common;
use common::exe;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// The faulty FMU, packaged and named PayloadLeveler.fmu in `dir`.
fn faulty_fmu(dir: &Path) {
    let md = fmu::describe::<faulty_leveler::FaultyLeveler>(&()).unwrap();
    let lib = levelsim::export::find_library("FaultyLeveler", None)
        .expect("build the workspace first (cargo build --release --workspace)");
    let p = levelsim::export::write_fmu(dir, &md, &lib, &[], &[]).unwrap();
    std::fs::rename(p, dir.join("PayloadLeveler.fmu")).unwrap();
}

/// run.csv in `dir` is complete (`common::complete_csv`); returns the last time.
fn complete_csv(dir: &Path) -> f64 {
    common::complete_csv(&std::fs::read_to_string(dir.join("run.csv")).unwrap()).1
}

#[test]
fn failing_third_party_fmus_stop_the_run_with_their_name_and_status() {
    let d = tempfile::tempdir().unwrap();
    let fmus = d.path().join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    faulty_fmu(&fmus);
    // 7 s: start-up (6.25 s) is done, so the run without a failure is a success
    let src =
        include_str!("../scenarios/tilt-5-0.toml").replace("duration = 20.0", "duration = 7.0");
    let scen = d.path().join("short.toml");
    std::fs::write(&scen, src).unwrap();
    // isolated (the default for --fmu-dir), and the in-process path for two of them
    for (mode, needle, isolation) in [
        ("none", "", "--isolate"),
        ("error", "fmi2Error", "--isolate"),
        ("fatal", "fmi2Fatal", "--isolate"),
        ("discard", "fmi2Discard", "--isolate"),
        ("panic", "panic", "--isolate"),
        ("hang", "did not return within 2 s", "--isolate"),
        ("error", "fmi2Error", "--no-isolate"),
        ("hang", "did not return within 2 s", "--no-isolate"),
    ] {
        let out = d.path().join(format!("{mode}{isolation}"));
        let t0 = Instant::now();
        let r = Command::new(exe())
            .args([
                "run",
                scen.to_str().unwrap(),
                "--controller",
                "fmu",
                "--no-plots",
            ])
            .args([
                "--step-timeout",
                "2",
                "--fmu-dir",
                fmus.to_str().unwrap(),
                isolation,
                "--out",
            ])
            .arg(&out)
            .env("LEVELSIM_FAULTY_MODE", mode)
            .env("LEVELSIM_FAULTY_AT", "0.5")
            .output()
            .unwrap();
        let wall = t0.elapsed();
        let err = String::from_utf8_lossy(&r.stderr);
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                .unwrap();
        let last = complete_csv(&out);
        if mode == "none" {
            assert!(r.status.success(), "{mode}: {err}");
            assert!(m["fault"].is_null());
            assert_eq!(m["status"], "ok");
            assert!((last - 7.0).abs() < 1e-9);
            continue;
        }
        assert_eq!(r.status.code(), Some(1), "{mode}: {err}");
        assert_eq!(m["status"], "failed", "{mode}");
        let fault = m["fault"]
            .as_str()
            .unwrap_or_else(|| panic!("{mode}: no fault in {m}"));
        eprintln!("{mode}: exit 1, {wall:?}: {fault}");
        assert!(
            fault.contains("robot1") && fault.contains(needle),
            "{mode}: {fault}"
        );
        assert!(
            err.contains("robot1") && err.contains(needle),
            "{mode}: {err}"
        );
        // the rows up to the failure are all there
        assert!(
            (0.49..=0.51).contains(&last),
            "{mode}: last row at t = {last}"
        );
        if mode == "hang" {
            assert!(
                wall < Duration::from_secs(20),
                "hang: the run took {wall:?}"
            );
        }
    }
}

/// `levelsim run` of a 7 s tilt-5-0 (start-up done at 6.25 s) with the faulty FMU from `fmus`
/// in `mode` (failing from 0.5 s), its temporary files under `tmp`; extra arguments after.
fn run_faulty(
    fmus: &Path,
    tmp: &Path,
    out: &Path,
    mode: &str,
    extra: &[&str],
) -> std::process::Output {
    let scen = out.with_extension("toml");
    std::fs::write(
        &scen,
        include_str!("../scenarios/tilt-5-0.toml").replace("duration = 20.0", "duration = 7.0"),
    )
    .unwrap();
    std::fs::create_dir_all(tmp).unwrap();
    Command::new(exe())
        .args([
            "run",
            scen.to_str().unwrap(),
            "--controller",
            "fmu",
            "--no-plots",
        ])
        .args(["--fmu-dir", fmus.to_str().unwrap(), "--out"])
        .arg(out)
        .args(extra)
        .env("LEVELSIM_FAULTY_MODE", mode)
        .env("LEVELSIM_FAULTY_AT", "0.5")
        .env("TMPDIR", tmp)
        .output()
        .unwrap()
}

#[test]
fn step_timeouts_out_of_range_are_refused_with_the_range() {
    let d = tempfile::tempdir().unwrap();
    let fmus = d.path().join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    faulty_fmu(&fmus);
    for v in ["1e308", "1e-9", "0", "nan", "-1"] {
        let out = d.path().join(format!("t{v}"));
        let arg = format!("--step-timeout={v}");
        let r = run_faulty(&fmus, &d.path().join("tmp"), &out, "none", &[&arg]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{v}: {err}");
        assert!(
            err.contains("--step-timeout: ") && err.contains("must be in [0.01, 1000000]"),
            "{v}: {err}"
        );
        assert!(!out.exists(), "{v}: the refused run made its folder");
    }
}

#[test]
fn a_nan_output_is_a_fault_naming_the_instance_and_the_variable() {
    let d = tempfile::tempdir().unwrap();
    let fmus = d.path().join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    faulty_fmu(&fmus);
    let tmp = d.path().join("tmp-nan");
    let out = d.path().join("nan");
    let r = run_faulty(&fmus, &tmp, &out, "nan", &[]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let fault = m["fault"].as_str().unwrap_or_default();
    assert!(
        fault.contains("robot1") && fault.contains("`piston_force` = NaN"),
        "{fault}"
    );
    let last = complete_csv(&out);
    assert!((0.49..=0.51).contains(&last), "last row at t = {last}");
}

#[test]
fn exit_inside_an_fmu_call_in_process_is_not_a_success() {
    let d = tempfile::tempdir().unwrap();
    let fmus = d.path().join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    faulty_fmu(&fmus);
    // exit(0) inside fmi2DoStep, the FMU in levelsim's process: the exit guard
    let out = d.path().join("exit");
    let r = run_faulty(
        &fmus,
        &d.path().join("tmp"),
        &out,
        "exit",
        &["--no-isolate"],
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("ended by exit() from loaded code"), "{err}");
    // no result files: the table stayed under its temporary name
    assert!(!out.join("run.csv").exists() && !out.join("metrics.json").exists());
}

/// The files in `out` (names).
fn listing(out: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(out)
        .map(|r| {
            r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn an_isolated_fmu_that_exits_crashes_aborts_or_hangs_is_a_named_fault() {
    let d = tempfile::tempdir().unwrap();
    let fmus = d.path().join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    faulty_fmu(&fmus);
    for (mode, needle) in [
        ("exit", "the FMU called exit()"),
        ("segv", "killed by signal 11 (SIGSEGV"),
        ("abort", "killed by signal 6 (SIGABRT"),
        (
            "hang",
            "did not return within 1 s (the FMU hangs; its host process was killed)",
        ),
    ] {
        let tmp = d.path().join(format!("tmp-{mode}"));
        let out = d.path().join(mode);
        // isolated: the default for an FMU from --fmu-dir
        let t0 = Instant::now();
        let r = run_faulty(&fmus, &tmp, &out, mode, &["--step-timeout", "1"]);
        let wall = t0.elapsed();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{mode}: {err}");
        assert!(
            err.contains("run stopped") && err.contains("robot1") && err.contains(needle),
            "{mode}: {err}"
        );
        assert!(
            err.contains("fmi2DoStep at t = 0.5"),
            "{mode}: the call: {err}"
        );
        // complete files: the table up to the fault, metrics.json saying it failed
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(m["status"], "failed", "{mode}: {m}");
        let fault = m["fault"].as_str().unwrap_or_default();
        assert!(
            fault.contains("robot1") && fault.contains(needle),
            "{mode}: {fault}"
        );
        let last = complete_csv(&out);
        assert!(
            (0.49..=0.51).contains(&last),
            "{mode}: last row at t = {last}"
        );
        assert_eq!(listing(&out), ["metrics.json", "run.csv"], "{mode}");
        // the unpack folder is the master's: removed although the host was killed
        assert!(leftovers(&tmp).is_empty(), "{mode}: {:?}", leftovers(&tmp));
        assert!(wall < Duration::from_secs(30), "{mode}: {wall:?}");
        eprintln!("{mode}: exit 1 in {wall:?}: {fault}");
    }
}

#[test]
fn an_isolated_fmu_gives_the_same_bytes_as_in_process() {
    // our own PayloadLeveler.fmu, in process (the default) and with --isolate
    let d = tempfile::tempdir().unwrap();
    let mut csv = Vec::new();
    for (name, extra, hosts) in [("in", None, 0), ("iso", Some("--isolate"), 3)] {
        let out = d.path().join(name);
        let child = Command::new(exe())
            .args(["run", "tilt-5-0", "--controller", "fmu", "--no-plots"])
            .args(["--set", "duration=7", "--out"])
            .arg(&out)
            .args(extra)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // the host processes seen while it runs: `levelsim fmu-host` children of the run
        let mut seen = std::collections::BTreeSet::new();
        let (status, err) = common::watch(
            child,
            Duration::from_secs(300),
            Duration::from_millis(20),
            |pid| seen.extend(common::fmu_hosts_of(pid)),
        )
        .expect("the run ended");
        assert!(status.success(), "{name}: {err}");
        assert_eq!(seen.len(), hosts, "{name}: fmu-host processes {seen:?}");
        csv.push(std::fs::read(out.join("run.csv")).unwrap());
    }
    assert!(csv[0].len() > 1000);
    assert!(
        csv[0] == csv[1],
        "run.csv differs between in-process and isolated"
    );
}

/// The FMU unpack folders left in `tmp`.
fn leftovers(tmp: &Path) -> Vec<String> {
    std::fs::read_dir(tmp)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("levelsim-fmu"))
        .collect()
}

#[test]
fn no_unpack_folder_is_left_in_the_temporary_folder() {
    let d = tempfile::tempdir().unwrap();
    let fmus = d.path().join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    faulty_fmu(&fmus);
    // a run that ends well and one whose FMU hangs (its thread is abandoned)
    for (mode, code) in [("none", 0), ("hang", 1)] {
        let tmp = d.path().join(format!("tmp-{mode}"));
        let r = run_faulty(
            &fmus,
            &tmp,
            &d.path().join(mode),
            mode,
            &["--step-timeout", "1"],
        );
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(code), "{mode}: {err}");
        assert!(leftovers(&tmp).is_empty(), "{mode}: {:?}", leftovers(&tmp));
    }
}

/// The host's side of the frame protocol, end to end (`levelsim fmu-host FMU DIR` as the
/// master starts it, its stdin and stdout piped here): a request before `fmi2Instantiate` and
/// a request whose list is cut short are answered as failed calls (`1` and a message) and the
/// host serves the next request; a frame longer than the protocol's 1 MiB is refused from its
/// length alone: the host ends non-zero naming the bound, without reading (or allocating) it.
#[test]
fn the_fmu_host_refuses_malformed_and_oversized_frames() {
    use std::io::{Read, Write};
    let d = tempfile::tempdir().unwrap();
    faulty_fmu(d.path());
    let fmu = d.path().join("PayloadLeveler.fmu");
    let unpacked = d.path().join("unpacked");
    fmi2_import::unpack(&fmu, &unpacked).unwrap();
    let mut host = Command::new(exe())
        .arg("fmu-host")
        .arg(&fmu)
        .arg(&unpacked)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut to = host.stdin.take().unwrap();
    let mut from = host.stdout.take().unwrap();
    let frame = |from: &mut std::process::ChildStdout| -> Vec<u8> {
        let mut len = [0u8; 4];
        from.read_exact(&mut len).unwrap();
        let mut b = vec![0u8; u32::from_le_bytes(len) as usize];
        from.read_exact(&mut b).unwrap();
        b
    };
    let send = |to: &mut std::process::ChildStdin, body: &[u8]| {
        to.write_all(&(body.len() as u32).to_le_bytes()).unwrap();
        to.write_all(body).unwrap();
        to.flush().unwrap();
    };
    // the unasked first frame: loaded
    assert_eq!(frame(&mut from), [0u8]);
    let message = |b: &[u8]| String::from_utf8_lossy(&b[5..]).into_owned();
    // fmi2EnterInitializationMode (op 3) before fmi2Instantiate
    send(&mut to, &[3]);
    let a = frame(&mut from);
    assert_eq!(a[0], 1, "{a:?}");
    assert!(
        message(&a).contains("before fmi2Instantiate"),
        "{}",
        message(&a)
    );
    // fmi2Instantiate("x"), then fmi2SetReal with 1000 references announced and none sent
    send(&mut to, &[1, 1, 0, 0, 0, b'x']);
    assert_eq!(frame(&mut from), [0u8]);
    let mut cut = vec![5u8];
    cut.extend(1000u32.to_le_bytes());
    send(&mut to, &cut);
    let a = frame(&mut from);
    assert_eq!(a[0], 1, "a list cut short was answered {a:?}");
    // ... and the host serves the next request: fmi2SetupExperiment(0, no stop)
    let mut setup = vec![2u8];
    setup.extend(0f64.to_le_bytes());
    setup.push(0);
    setup.extend(0f64.to_le_bytes());
    send(&mut to, &setup);
    assert_eq!(frame(&mut from), [0u8]);
    // a frame one byte above the bound (64 MiB), announced and never sent: refused from its
    // length
    let max = levelsim::blocks::isolate::MAX_FRAME;
    to.write_all(&(max as u32 + 1).to_le_bytes()).unwrap();
    to.flush().unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = host.try_wait().unwrap() {
            break s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "the host waits for the frame"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    host.stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(!status.success(), "{status:?}");
    assert!(
        err.contains(&format!("a frame of {} bytes (at most {max})", max + 1)),
        "{err}"
    );
}

/// An FMU that calls chdir() inside levelsim's process (`--no-isolate`): run.csv, metrics.json
/// and the plots still go to the `--out` folder given relative to where levelsim started
/// (before, they were written under the FMU's new working directory).
#[test]
fn an_fmu_that_changes_directory_does_not_move_the_runs_files() {
    let d = tempfile::tempdir().unwrap();
    let fmus = d.path().join("fmus");
    std::fs::create_dir_all(&fmus).unwrap();
    faulty_fmu(&fmus);
    let elsewhere = d.path().join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let start = d.path().join("start");
    std::fs::create_dir_all(&start).unwrap();
    let src =
        include_str!("../scenarios/tilt-5-0.toml").replace("duration = 20.0", "duration = 7.0");
    std::fs::write(start.join("short.toml"), src).unwrap();
    let r = Command::new(exe())
        .current_dir(&start)
        .args(["run", "short.toml", "--controller", "fmu", "--no-isolate"])
        .args(["--fmu-dir", fmus.to_str().unwrap(), "--out", "out/rel"])
        .env("LEVELSIM_FAULTY_MODE", "chdir")
        .env("LEVELSIM_FAULTY_AT", "0.5")
        .env("LEVELSIM_FAULTY_DIR", &elsewhere)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    for f in ["run.csv", "metrics.json", "payload_tilt.png"] {
        assert!(
            start.join("out/rel").join(f).is_file(),
            "{f} not in out/rel: {err}"
        );
    }
    assert!(
        !elsewhere.join("out").exists(),
        "files went to the FMU's directory"
    );
}

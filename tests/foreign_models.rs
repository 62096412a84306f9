//! A TransportPlant.fmu or TeamMotion.fmu built elsewhere (found in `--fmu-dir`) runs in a
//! host process of its own, as a foreign PayloadLeveler.fmu does: its `exit()`, crash, stack
//! overflow, hang or absurd output stops the run with a named fault and complete files; an
//! FMU that forks a helper before it crashes or hangs is seen at once and no process it forked
//! outlives the run; and the isolated run gives the same bytes as the run in process. The FMUs
//! are the faulty twins of `tests/fmus/faulty-leveler` (`FaultyPlant.so`, `FaultyMotion.so`:
//! TransportPlant's and TeamMotion's code and variables, failing on demand), packed into the
//! FMUs `levelsim export` writes for the scenario in place of the real binaries.

mod common;
use common::exe;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The model under test: its FMU's file name, the faulty twin's library, the `run` flag that
/// takes it, and its instance name in faults.
struct Which {
    file: &'static str,
    lib: &'static str,
    flag: [&'static str; 2],
    instance: &'static str,
}

const PLANT: Which = Which {
    file: "TransportPlant.fmu",
    lib: "FaultyPlant",
    flag: ["--plant", "fmu"],
    instance: "plant",
};

const MOTION: Which = Which {
    file: "TeamMotion.fmu",
    lib: "FaultyMotion",
    flag: ["--motion", "fmu"],
    instance: "motion",
};

/// A 7 s tilt-5-0 (start-up done at 6.25 s) in `dir`.
fn scenario(dir: &Path) -> PathBuf {
    let scen = dir.join("short.toml");
    std::fs::write(
        &scen,
        include_str!("../scenarios/tilt-5-0.toml").replace("duration = 20.0", "duration = 7.0"),
    )
    .unwrap();
    scen
}

/// `dir/fmus` holding only `w.file` as `levelsim export` writes it for `scen`, with its model
/// binary replaced by the faulty twin's (`faulty`) or kept (the real FMU, taken as foreign).
fn fmu_dir(dir: &Path, scen: &Path, w: &Which, faulty: bool) -> PathBuf {
    let fmus = dir.join(format!("fmus-{}-{faulty}", w.instance));
    let st = Command::new(exe())
        .args(["export", "--scenario", scen.to_str().unwrap(), "--out"])
        .arg(&fmus)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());
    for f in ["PayloadLeveler.fmu", "TransportPlant.fmu", "TeamMotion.fmu"] {
        if f != w.file {
            std::fs::remove_file(fmus.join(f)).unwrap();
        }
    }
    if faulty {
        swap_binary(&fmus.join(w.file), w.lib);
    }
    fmus
}

/// Replace the model binary `binaries/linux64/<identifier>.so` of the FMU at `path` by the
/// workspace's `lib<lib>.so` (the other entries kept).
fn swap_binary(path: &Path, lib: &str) {
    let so = levelsim::export::find_library(lib, None)
        .expect("build the workspace first (cargo build --release --workspace)");
    let so = std::fs::read(so).unwrap();
    let mut z = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
    let mut entries = Vec::new();
    let mut swapped = false;
    for k in 0..z.len() {
        let mut f = z.by_index(k).unwrap();
        let name = f.name().unwrap().to_string();
        let mut data = Vec::new();
        f.read_to_end(&mut data).unwrap();
        let is_model = name.starts_with("binaries/linux64/")
            && !name.contains("/lib")
            && name.ends_with(".so");
        if is_model {
            data = so.clone();
            swapped = true;
        }
        entries.push((name, data));
    }
    assert!(swapped, "no model binary in {}", path.display());
    let borrowed: Vec<(&str, &[u8])> = entries
        .iter()
        .map(|(n, d)| (n.as_str(), d.as_slice()))
        .collect();
    common::write_zip(path, &borrowed);
}

/// `levelsim run scen` with `w` from `fmus` (the controller the library), `mode` from 0.5 s;
/// the exit status, stderr, the wall time and the `levelsim fmu-host` processes seen.
fn run(
    fmus: &Path,
    scen: &Path,
    out: &Path,
    w: &Which,
    mode: &str,
    extra: &[&str],
) -> (std::process::ExitStatus, String, Duration, usize) {
    let tmp = out.with_extension("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let t0 = Instant::now();
    let child = Command::new(exe())
        .args(["run", scen.to_str().unwrap(), "--controller", "library"])
        .args(w.flag)
        .args(["--no-plots", "--fmu-dir", fmus.to_str().unwrap(), "--out"])
        .arg(out)
        .args(extra)
        .env("LEVELSIM_FAULTY_MODE", mode)
        .env("LEVELSIM_FAULTY_AT", "0.5")
        .env("LEVELSIM_FAULTY_DIR", &tmp)
        .env("TMPDIR", &tmp)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut hosts = std::collections::BTreeSet::new();
    let (status, err) = common::watch(
        child,
        Duration::from_secs(120),
        Duration::from_millis(20),
        |pid| hosts.extend(common::fmu_hosts_of(pid)),
    )
    .unwrap_or_else(|| panic!("{} {mode}: the run did not end in 120 s", w.instance));
    (status, err, t0.elapsed(), hosts.len())
}

/// The fault in `out/metrics.json`, after checking the run failed with complete files up to
/// `t` = 0.5 s.
fn failed_with(out: &Path, what: &str) -> String {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["status"], "failed", "{what}: {m}");
    let csv = std::fs::read_to_string(out.join("run.csv")).unwrap();
    let last = common::complete_csv(&csv).1;
    assert!((0.49..=0.51).contains(&last), "{what}: last row at {last}");
    m["fault"].as_str().unwrap_or_default().to_string()
}

/// [`run`] of `w` failing in `mode` with `--step-timeout timeout` (out: `dir/<instance>-<mode>`):
/// exit 1 and [`failed_with`]'s checks; the fault, the wall time and the output folder.
fn failing_run(
    dir: &Path,
    scen: &Path,
    fmus: &Path,
    w: &Which,
    mode: &str,
    timeout: &str,
) -> (String, Duration, PathBuf) {
    let what = format!("{} {mode}", w.instance);
    let out = dir.join(format!("{}-{mode}", w.instance));
    let (status, err, wall, hosts) = run(fmus, scen, &out, w, mode, &["--step-timeout", timeout]);
    assert_eq!(status.code(), Some(1), "{what}: {err}");
    // (a host that lives 0.1 s may fall between two looks at /proc; the fault names it)
    assert!(hosts <= 1, "{what}: {hosts} host processes");
    (failed_with(&out, &what), wall, out)
}

#[test]
fn a_foreign_plant_or_motion_fmu_that_crashes_exits_or_hangs_is_a_named_fault() {
    let d = tempfile::tempdir().unwrap();
    let scen = scenario(d.path());
    for w in [&PLANT, &MOTION] {
        let fmus = fmu_dir(d.path(), &scen, w, true);
        let mut cases = vec![
            ("exit", "the FMU called exit()"),
            ("segv", "killed by signal 11 (SIGSEGV"),
            ("abort", "killed by signal 6 (SIGABRT"),
            ("overflow", "killed by signal"),
            ("hang", "did not return within 1 s (the FMU hangs"),
        ];
        if w.instance == "plant" {
            cases.push((
                "huge",
                "implausible_output: plant: output `payload_roll` = 1e300",
            ));
        }
        for (mode, needle) in cases {
            let what = format!("{} {mode}", w.instance);
            let (fault, wall, _) = failing_run(d.path(), &scen, &fmus, w, mode, "1");
            assert!(
                fault.contains(needle) && fault.contains(w.instance),
                "{what}: {fault}"
            );
            if mode != "huge" {
                assert!(fault.contains("isolated"), "{what}: {fault}");
            }
            assert!(wall < Duration::from_secs(30), "{what}: {wall:?}");
            eprintln!("{what}: exit 1 in {wall:.2?}: {fault}");
        }
    }
}

#[test]
fn a_host_whose_fmu_forked_is_seen_at_once_and_no_child_outlives_the_run() {
    let d = tempfile::tempdir().unwrap();
    let scen = scenario(d.path());
    for w in [&PLANT, &MOTION] {
        let fmus = fmu_dir(d.path(), &scen, w, true);
        for (mode, needle) in [
            ("fork-segv", "killed by signal 11 (SIGSEGV"),
            ("fork-hang", "did not return within 2 s (the FMU hangs"),
        ] {
            let what = format!("{} {mode}", w.instance);
            let (fault, wall, out) = failing_run(d.path(), &scen, &fmus, w, mode, "2");
            assert!(fault.contains(needle), "{what}: {fault}");
            // the child sleeps an hour holding the host's pipe: the crash is seen by the host's
            // exit, not by the pipe's end, and the hang's kill ends the child too
            assert!(wall < Duration::from_secs(15), "{what}: {wall:?}");
            let pid: u32 = std::fs::read_to_string(out.with_extension("tmp").join("child.pid"))
                .unwrap()
                .trim()
                .parse()
                .unwrap();
            assert!(
                common::gone(pid),
                "{what}: the FMU's child {pid} outlived the run"
            );
            eprintln!("{what}: exit 1 in {wall:.2?}, child {pid} gone: {fault}");
        }
    }
}

#[test]
fn foreign_plant_and_motion_fmus_run_isolated_with_the_same_bytes_as_in_process() {
    let d = tempfile::tempdir().unwrap();
    let scen = scenario(d.path());
    for w in [&PLANT, &MOTION] {
        // the real FMU, taken from --fmu-dir as foreign: isolated by default
        let fmus = fmu_dir(d.path(), &scen, w, false);
        let mut csv = Vec::new();
        for (name, extra, want_hosts) in [("iso", None, 1), ("in", Some("--no-isolate"), 0)] {
            let out = d.path().join(format!("{}-{name}", w.instance));
            let extra: Vec<&str> = extra.into_iter().collect();
            let (status, err, _, hosts) = run(&fmus, &scen, &out, w, "none", &extra);
            assert!(status.success(), "{} {name}: {err}", w.instance);
            assert_eq!(
                hosts, want_hosts,
                "{} {name}: fmu-host processes",
                w.instance
            );
            let m: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap())
                    .unwrap();
            let said = m[w.instance].as_str().unwrap_or_default().to_string();
            let iso = if want_hosts == 1 {
                "isolated"
            } else {
                "in process"
            };
            assert!(
                said.contains(w.file) && said.contains(iso),
                "{} {name}: metrics `{}` = {said}",
                w.instance,
                w.instance
            );
            csv.push(std::fs::read(out.join("run.csv")).unwrap());
        }
        assert!(csv[0].len() > 1000);
        assert!(
            csv[0] == csv[1],
            "{}: run.csv differs between isolated and in process",
            w.instance
        );
    }
    // and the opposite way: our own exported plant and motion, isolated on request
    let out = d.path().join("own-isolated");
    let child = Command::new(exe())
        .args(["run", scen.to_str().unwrap(), "--controller", "library"])
        .args([
            "--plant",
            "fmu",
            "--motion",
            "fmu",
            "--isolate",
            "--no-plots",
            "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut hosts = std::collections::BTreeSet::new();
    let (status, err) = common::watch(
        child,
        Duration::from_secs(120),
        Duration::from_millis(20),
        |p| hosts.extend(common::fmu_hosts_of(p)),
    )
    .unwrap();
    assert!(status.success(), "{err}");
    assert_eq!(hosts.len(), 2, "plant and motion hosts");
}

//! `levelsim simulate` as safe as `levelsim run`: an FMU (or an SSP component) that calls
//! `exit()`, crashes, aborts, hangs or forks runs in a host process of its own by default, so
//! the run ends with a named fault, exit 1 and the CSV's rows so far (streamed to the file,
//! renamed into place); Ctrl-C does the same; the FMU of several SSP components is unpacked
//! once; nothing is left in the temporary folder and no process outlives the run. The FMU is
//! `tests/fmus/faulty-leveler`'s FaultyLeveler (PayloadLeveler's law, failing on demand at
//! t = 0.5 s; its default experiment, PayloadLeveler's: 60 s in steps of 1 ms).

mod common;
use common::exe;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// FaultyLeveler.fmu in `dir`.
fn faulty_fmu(dir: &Path) -> PathBuf {
    let md = fmu::describe::<faulty_leveler::FaultyLeveler>(&()).unwrap();
    let lib = levelsim::export::find_library("FaultyLeveler", None)
        .expect("build the workspace first (cargo build --release --workspace)");
    levelsim::export::write_fmu(dir, &md, &lib, &[], &[]).unwrap()
}

/// An SSP in `dir` of `n` components `c1`..`cn`, each the FMU `fmu` (one file in the package).
fn ssp_of(dir: &Path, fmu: &Path, n: usize) -> PathBuf {
    let comps: String = (1..=n)
        .map(|i| {
            format!(
                r#"<ssd:Component name="c{i}" source="resources/F.fmu"><ssd:Connectors><ssd:Connector name="piston_force" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors></ssd:Component>"#
            )
        })
        .collect();
    let ssd = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="same">
  <ssd:System name="same"><ssd:Elements>{comps}</ssd:Elements></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="10"/>
</ssd:SystemStructureDescription>
"#
    );
    let path = dir.join("same.ssp");
    let bytes = std::fs::read(fmu).unwrap();
    common::write_zip(
        &path,
        &[
            ("SystemStructure.ssd", ssd.as_bytes()),
            ("resources/F.fmu", &bytes),
        ],
    );
    path
}

/// What a `levelsim simulate` run left and said.
struct Ran {
    code: Option<i32>,
    err: String,
    wall: Duration,
    /// The most `levelsim fmu-host` children seen at once.
    hosts: usize,
    /// The most FMU unpack folders (`levelsim-fmu-*`) seen at once in its TMPDIR.
    unpacked: usize,
    /// Those left after it ended.
    left: usize,
    csv: String,
}

/// `levelsim simulate file --output out.csv` in `dir` with `mode` from 0.5 s and `extra`;
/// `interrupt_after`: send SIGINT after that long.
fn simulate(
    dir: &Path,
    file: &Path,
    mode: &str,
    extra: &[&str],
    interrupt_after: Option<Duration>,
) -> Ran {
    let tmp = dir.join(format!("tmp-{mode}"));
    std::fs::create_dir_all(&tmp).unwrap();
    let out = dir.join(format!("{mode}.csv"));
    let unpack_dirs = || {
        std::fs::read_dir(&tmp)
            .unwrap()
            .filter(|e| {
                let n = e.as_ref().unwrap().file_name();
                n.to_string_lossy().starts_with("levelsim-fmu-")
            })
            .count()
    };
    let t0 = Instant::now();
    let child = Command::new(exe())
        .arg("simulate")
        .arg(file)
        .arg("--output")
        .arg(&out)
        .args(extra)
        .env("LEVELSIM_FAULTY_MODE", mode)
        .env("LEVELSIM_FAULTY_AT", "0.5")
        .env("LEVELSIM_FAULTY_DIR", &tmp)
        .env("TMPDIR", &tmp)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (mut hosts, mut unpacked, mut sent) = (0, 0, false);
    let (status, err) = common::watch(
        child,
        Duration::from_secs(120),
        Duration::from_millis(20),
        |pid| {
            hosts = hosts.max(common::fmu_hosts_of(pid).len());
            unpacked = unpacked.max(unpack_dirs());
            if let Some(after) = interrupt_after
                && !sent
                && t0.elapsed() > after
            {
                let st = Command::new("kill")
                    .args(["-INT", &pid.to_string()])
                    .status()
                    .unwrap();
                assert!(st.success());
                sent = true;
            }
        },
    )
    .unwrap_or_else(|| panic!("{mode}: simulate did not end in 120 s"));
    Ran {
        code: status.code(),
        err,
        wall: t0.elapsed(),
        hosts,
        unpacked,
        left: unpack_dirs(),
        csv: std::fs::read_to_string(&out).unwrap_or_default(),
    }
}

#[test]
fn an_fmu_that_exits_crashes_aborts_hangs_or_forks_is_a_named_fault_with_its_rows() {
    let d = tempfile::tempdir().unwrap();
    let fmu = faulty_fmu(d.path());
    for (mode, needle) in [
        ("exit", "the FMU called exit()"),
        ("segv", "killed by signal 11 (SIGSEGV"),
        ("abort", "killed by signal 6 (SIGABRT"),
        ("overflow", "killed by signal"),
        ("hang", "did not return within 1 s (the FMU hangs"),
        ("fork-segv", "killed by signal 11 (SIGSEGV"),
        ("fork-hang", "did not return within 1 s (the FMU hangs"),
    ] {
        let r = simulate(d.path(), &fmu, mode, &["--step-timeout", "1"], None);
        assert_eq!(r.code, Some(1), "{mode}: {}", r.err);
        assert!(
            r.err
                .contains("levelsim-simulate (FaultyLeveler from FaultyLeveler.fmu")
                && r.err.contains("fmi2DoStep at t = 0.5")
                && r.err.contains(needle),
            "{mode}: {}",
            r.err
        );
        // the rows so far, complete, under the name asked for
        let (rows, last) = common::complete_csv(&r.csv);
        assert!(
            rows >= 500 && (0.499..=0.5).contains(&last),
            "{mode}: {rows} rows, last {last}"
        );
        assert!(
            r.err
                .contains(&format!("the {} rows up to t = {last} s are in", rows)),
            "{mode}: {}",
            r.err
        );
        // (a host that lives 0.1 s may fall between two looks at /proc; the fault names it)
        assert!(r.hosts <= 1 && r.err.contains("isolated"), "{mode}");
        assert_eq!(r.left, 0, "{mode}: unpack folders left");
        assert!(r.wall < Duration::from_secs(20), "{mode}: {:?}", r.wall);
        if mode.starts_with("fork") {
            let tmp = d.path().join(format!("tmp-{mode}"));
            let pid: u32 = std::fs::read_to_string(tmp.join("child.pid"))
                .unwrap()
                .trim()
                .parse()
                .unwrap();
            assert!(
                common::gone(pid),
                "{mode}: the FMU's child {pid} outlived the run"
            );
        }
        eprintln!("{mode}: exit 1 in {:.2?}: {}", r.wall, r.err.trim());
    }
}

#[test]
fn ctrl_c_keeps_the_rows_and_leaves_nothing_behind() {
    let d = tempfile::tempdir().unwrap();
    let fmu = faulty_fmu(d.path());
    // 1e4 s in steps of 1 ms: far longer than the two seconds it is given
    let r = simulate(
        d.path(),
        &fmu,
        "none",
        &["--stop-time", "10000", "--output-interval", "0.01"],
        Some(Duration::from_secs(2)),
    );
    assert_eq!(r.code, Some(1), "{}", r.err);
    assert!(r.err.contains("interrupted (Ctrl-C) at t = "), "{}", r.err);
    let (rows, last) = common::complete_csv(&r.csv);
    assert!(rows > 10 && last > 0.1, "{rows} rows, last {last}");
    assert_eq!(r.hosts, 1);
    assert_eq!(r.left, 0, "unpack folders left");
}

#[test]
fn an_ssp_of_one_fmu_three_times_unpacks_it_once_for_three_hosts() {
    let d = tempfile::tempdir().unwrap();
    let fmu = faulty_fmu(d.path());
    let ssp = ssp_of(d.path(), &fmu, 3);
    // each component hangs at 0.5 s: the run waits out its 2 s timeout with all three hosts up
    let r = simulate(d.path(), &ssp, "hang", &["--step-timeout", "2"], None);
    assert_eq!(r.code, Some(1), "{}", r.err);
    assert!(r.err.contains("did not return within 2 s"), "{}", r.err);
    assert_eq!(r.hosts, 3, "{}", r.err);
    assert_eq!(r.unpacked, 1, "one unpack folder for the three components");
    assert_eq!(r.left, 0);
    let (rows, last) = common::complete_csv(&r.csv);
    assert!(
        rows >= 500 && (0.499..=0.5).contains(&last),
        "{rows} rows, last {last}"
    );
}

#[test]
fn isolated_and_in_process_runs_write_the_same_bytes() {
    let d = tempfile::tempdir().unwrap();
    let fmu = faulty_fmu(d.path());
    let ssp = ssp_of(d.path(), &fmu, 2);
    for file in [&fmu, &ssp] {
        let args = ["--stop-time", "2"];
        let iso = simulate(d.path(), file, "none", &args, None);
        assert_eq!(iso.code, Some(0), "{}", iso.err);
        let dir = d.path().join("in");
        std::fs::create_dir_all(&dir).unwrap();
        let inp = simulate(
            &dir,
            file,
            "none",
            &[&args[..], &["--no-isolate"]].concat(),
            None,
        );
        assert_eq!(inp.code, Some(0), "{}", inp.err);
        assert!(iso.hosts >= 1 && inp.hosts == 0);
        assert!(
            iso.csv.len() > 1000 && iso.csv == inp.csv,
            "{}",
            file.display()
        );
    }
}

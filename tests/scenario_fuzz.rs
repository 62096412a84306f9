//! Random scenario files, valid and invalid, across the numeric fields: each one, run as a
//! user would (`levelsim run FILE`, a short run), ends with a scenario error or a named fault
//! (exit 1, "levelsim: error: ..."), or completes (exit 0) with metrics free of NaN; never a
//! panic, an abort, a signal, an allocation failure or a hang (each case is killed after
//! [`HANG_S`] and fails). Expensive but valid knobs (QuickStep iterations, a 10 us physics step) are kept
//! to cheap values so that a slow-but-valid run is not mistaken for a hang. A stated share of
//! the cases must run (a reader that refused every file would fail); files with one field
//! changed inside its range run long enough to get past start-up, where the tilt metrics must
//! be numbers; and the base scenario itself runs to its goal with exit 0.
//!
//! Every random test draws from a seeded generator: `LEVELSIM_FUZZ_SEED=N` replays a run (the
//! same seed gives the same cases); without it the seed is taken from the clock and printed,
//! in a failure's message too, so that any failure can be replayed.

mod common;
use common::{FIELDS, base, exe, set};
use proptest::prelude::*;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a case may run before it counts as a hang \[s\]: far above the slowest valid case
/// (a few seconds), so that a busy machine does not make a slow run look like a hang.
const HANG_S: u64 = 300;

/// The seed of this run's random cases: `LEVELSIM_FUZZ_SEED`, else from the clock; printed.
fn seed() -> u64 {
    let s = std::env::var("LEVELSIM_FUZZ_SEED")
        .ok()
        .map(|v| {
            v.trim()
                .parse::<u64>()
                .unwrap_or_else(|_| panic!("LEVELSIM_FUZZ_SEED={v}: not an unsigned integer"))
        })
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(1, |d| d.as_nanos() as u64)
        });
    eprintln!("scenario_fuzz: LEVELSIM_FUZZ_SEED={s} (set it to replay these cases)");
    s
}

/// A test runner of `cases` cases drawing from `seed` (ChaCha, the seed spread over its 32
/// bytes), failures not persisted (the seed replays them).
fn seeded(cases: u32, seed: u64) -> proptest::test_runner::TestRunner {
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    let mut bytes = [0u8; 32];
    for (k, chunk) in bytes.chunks_mut(8).enumerate() {
        chunk.copy_from_slice(
            &(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(k as u64 + 1))).to_le_bytes(),
        );
    }
    let config = ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes))
}

/// `r`, with the seed that replays it named in a failure.
fn replayable<T: std::fmt::Debug>(r: Result<(), proptest::test_runner::TestError<T>>, seed: u64) {
    if let Err(e) = r {
        panic!("{e}\nreplay: LEVELSIM_FUZZ_SEED={seed} cargo test --release --test scenario_fuzz");
    }
}

/// A value of one of the classes a user may type.
fn value(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => (0.0f64..=1.0).prop_map(move |u| lo + u * (hi.min(lo + 1e3) - lo)),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => -1e3f64..0.0,
        1 => Just(5e-324),
        1 => Just(1e-300),
        1 => Just(1e300),
    ]
}

/// Long enough for the base scenario's start-up (its slow piston included) and its 30 cm
/// route.
const LONG_S: f64 = 20.0;

fn case() -> impl Strategy<Value = (Vec<(usize, f64)>, f64)> {
    let field = (0..FIELDS.len()).prop_flat_map(|k| {
        let (_, lo, hi) = FIELDS[k];
        (Just(k), value(lo, hi))
    });
    (proptest::collection::vec(field, 1..4), 0.02f64..0.25)
}

/// One field set to a value inside its range, for a run of [`LONG_S`].
fn valid_case() -> impl Strategy<Value = (usize, f64)> {
    (0..FIELDS.len()).prop_flat_map(|k| {
        let (_, lo, hi) = FIELDS[k];
        (
            Just(k),
            (0.0f64..=1.0).prop_map(move |u| lo + u * (hi.min(lo + 1e3) - lo)),
        )
    })
}

/// How a case ended: `levelsim` exited 0 or 1 (raw, before a short run's
/// `route_not_completed` counts as clean), it ran (clean metrics, the run did not stop at the
/// scenario's checks), and it got past start-up (its metrics have a start-up time).
#[derive(Debug, Clone, Copy, PartialEq)]
struct End {
    code: i32,
    ran: bool,
    past_startup: bool,
}

fn run_case(fields: &[(usize, f64)], duration: f64) -> Result<End, TestCaseError> {
    let mut t = base();
    set(&mut t, "duration", toml::Value::Float(duration));
    for &(k, v) in fields {
        let (path, _, _) = FIELDS[k];
        // the run length stays short: the duration under test is still fuzzed, but small
        let v = if path == "duration" && v.is_finite() && v > 0.25 {
            0.25
        } else {
            v
        };
        set(&mut t, path, toml::Value::Float(v));
    }
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("fuzz.toml");
    std::fs::write(&file, toml::to_string(&t).unwrap()).unwrap();
    let child = Command::new(exe())
        .args([
            "run",
            file.to_str().unwrap(),
            "--no-plots",
            "--controller",
            "library",
            "--out",
        ])
        .arg(d.path().join("out"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let Some((status, err)) = common::watch(
        child,
        Duration::from_secs(HANG_S),
        Duration::from_millis(5),
        |_| {},
    ) else {
        return Err(TestCaseError::fail(format!(
            "{fields:?}: no end within {HANG_S} s"
        )));
    };
    prop_assert!(
        status.code().is_some(),
        "{:?}: killed by a signal: {}",
        fields,
        err
    );
    let raw = status.code().unwrap();
    // a run that ends before its start-up or its route does exits 1 (`startup_not_done`,
    // `route_not_completed`) with complete, clean metrics: the short fuzzed runs end so
    let unfinished =
        raw == 1 && (err.contains("route_not_completed") || err.contains("startup_not_done"));
    let mut end = End {
        code: raw,
        ran: false,
        past_startup: false,
    };
    match if unfinished { 0 } else { raw } {
        0 => {
            let m: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(d.path().join("out/metrics.json")).unwrap(),
            )
            .unwrap();
            end.ran = true;
            end.past_startup = !m["startup_s"].is_null();
            for (k, v) in m.as_object().unwrap() {
                let nullable = match k.as_str() {
                    "settling_s" | "startup_s" | "fault" => true,
                    // null only before start-up has ended: after it they are numbers
                    "tilt_rms_deg" | "tilt_max_deg" => !end.past_startup,
                    // null until the team has driven / moved / reached the goal
                    "time_to_goal_s"
                    | "mean_speed_ratio"
                    | "slip_angle_p95_deg"
                    | "slip_angle_max_deg"
                    | "coupling_force_p95_n"
                    | "coupling_force_max_n"
                    | "formation_error_max_m"
                    | "tilt_driving_p95_deg"
                    | "tilt_driving_max_deg"
                    | "piston_energy_j"
                    | "load_share_error_p95"
                    | "min_load_fraction" => true,
                    // null for a scenario without a route
                    "route_max_rise_m" | "route_max_rise_at" => true,
                    _ => false,
                };
                prop_assert!(
                    !v.is_null() || nullable,
                    "{:?}: metrics.json {} is null (NaN){}",
                    fields,
                    k,
                    if end.past_startup {
                        " after start-up"
                    } else {
                        ""
                    }
                );
            }
        }
        1 => prop_assert!(
            err.contains("levelsim: error: "),
            "{:?}: exit 1 without a named error: {}",
            fields,
            err
        ),
        c => prop_assert!(false, "{:?}: exit {}: {}", fields, c, err),
    }
    Ok(end)
}

#[test]
fn random_scenarios_end_in_an_error_a_named_fault_or_clean_metrics() {
    use std::cell::RefCell;
    const CASES: u32 = 200;
    let seed = seed();
    // this test's own tally (no counter shared with another test of the binary)
    let ends: RefCell<Vec<End>> = RefCell::new(Vec::new());
    let r = seeded(CASES, seed).run(&case(), |(fields, duration)| {
        let end = run_case(&fields, duration)?;
        ends.borrow_mut().push(end);
        Ok(())
    });
    replayable(r, seed);
    let ran = ends.borrow().iter().filter(|e| e.ran).count();
    // one to three fields changed, a third of the values drawn inside the valid range: about
    // one case in five is a valid file, and a valid file runs. Far fewer means the files
    // were refused wholesale
    assert!(
        ran >= CASES as usize / 10,
        "{ran} of {CASES} cases ran (the rest refused)"
    );
}

/// Files with one field changed to a value inside its range, run for [`LONG_S`]: past
/// start-up, so the tilt metrics are checked as numbers. A fixed seed: the same 8 files each
/// time, of which at least 6 must run past start-up (a value inside its own range can still be
/// refused with another field: a step that is no multiple of the physics step, a grid of too
/// many cells).
#[test]
fn valid_random_scenarios_run_past_startup_with_numbers_for_every_metric() {
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    use std::cell::RefCell;
    const CASES: u32 = 8;
    let config = ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let ends: RefCell<Vec<((usize, f64), End)>> = RefCell::new(Vec::new());
    TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha))
        .run(&valid_case(), |field| {
            let end = run_case(&[field], LONG_S)?;
            ends.borrow_mut().push((field, end));
            Ok(())
        })
        .unwrap();
    let ends = ends.into_inner();
    let past = ends.iter().filter(|e| e.1.ran && e.1.past_startup).count();
    assert!(
        past >= 6,
        "{past} of {CASES} valid files ran past start-up: {:?}",
        ends.iter()
            .map(|((k, v), e)| (FIELDS[*k].0, *v, e.code, e.past_startup))
            .collect::<Vec<_>>()
    );
}

#[test]
fn the_fuzzed_base_scenario_itself_runs_clean() {
    let end = run_case(&[], LONG_S).unwrap();
    assert_eq!(
        end,
        End {
            code: 0,
            ran: true,
            past_startup: true
        },
        "the base scenario, {LONG_S} s: exit 0, clean metrics, past start-up"
    );
}

/// A scenario name built from the pieces a path attack uses.
fn hostile_name() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just(".."),
        Just("."),
        Just("/"),
        Just("\\"),
        Just("a"),
        Just("x1"),
        Just("-"),
        Just("_"),
        Just(" "),
        Just("~"),
        Just("%2e"),
        Just("\0"),
        Just("é"),
        Just("@@DATA@@"),
    ];
    let prefix = prop_oneof![
        Just(""),
        Just("/"),
        Just("../"),
        Just("../../"),
        Just("../../../")
    ];
    (prefix, proptest::collection::vec(piece, 0..6)).prop_map(|(p, v)| format!("{p}{}", v.concat()))
}

/// Every path under `root`, recursively.
fn listing(root: &std::path::Path) -> std::collections::BTreeSet<std::path::PathBuf> {
    let mut out = std::collections::BTreeSet::new();
    let mut todo = vec![root.to_path_buf()];
    while let Some(d) = todo.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                todo.push(p.clone());
            }
            out.insert(p);
        }
    }
    out
}

/// `p` with `.` and `..` resolved by text.
fn lexical(p: &std::path::Path) -> std::path::PathBuf {
    use std::path::Component;
    let mut out = std::path::PathBuf::new();
    for c in p.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// `levelsim run` (default output folder, FMU plant and motion exported to `--fmu-dir`) and
/// `levelsim ssp` of a scenario called `name`, in `root/a/b`: nothing may appear outside
/// `root/a/b/{out,fmus,ssp}` and the temporary folder (`root/tmp`), inside `root` or beyond it.
fn name_case(name: &str) -> Result<(), TestCaseError> {
    let root = tempfile::tempdir().unwrap();
    let work = root.path().join("a/b");
    let tmp = root.path().join("tmp");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::create_dir_all(&tmp).unwrap();
    let mut t = toml::Table::new();
    t.insert("extends".into(), toml::Value::String("tilt-0-0".into()));
    t.insert("name".into(), toml::Value::String(name.into()));
    t.insert("duration".into(), toml::Value::Float(0.05));
    std::fs::write(work.join("s.toml"), toml::to_string(&t).unwrap()).unwrap();
    // where an escaping name would write, beyond `root`
    let targets: Vec<std::path::PathBuf> = ["out", "fmus", "ssp"]
        .iter()
        .map(|d| lexical(&work.join(d).join(name)))
        .chain([lexical(&work.join("ssp").join(format!("{name}.ssp")))])
        .collect();
    let existed: Vec<bool> = targets.iter().map(|p| p.exists()).collect();
    let before = listing(root.path());
    for args in [
        &[
            "run",
            "s.toml",
            "--no-plots",
            "--plant",
            "fmu",
            "--motion",
            "fmu",
            "--fmu-dir",
            "fmus",
        ][..],
        &["ssp", "s.toml", "--out", "ssp"][..],
    ] {
        let r = Command::new(exe())
            .args(args)
            .current_dir(&work)
            .env("TMPDIR", &tmp)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        prop_assert!(
            matches!(r.status.code(), Some(0 | 1)) && !err.contains("panicked"),
            "{:?}: {:?}: {}",
            name,
            args,
            err
        );
    }
    let allowed = ["a/b/out", "a/b/fmus", "a/b/ssp", "tmp"].map(|d| root.path().join(d));
    for p in listing(root.path()).difference(&before) {
        prop_assert!(
            allowed.iter().any(|a| p.starts_with(a)),
            "{:?} wrote {}",
            name,
            p.display()
        );
    }
    // a name that is allowed (1 to 100 of [A-Za-z0-9._-], not starting with `.` or `-`) made
    // a real run and a real .ssp, where they belong
    let plain = (1..=100).contains(&name.len())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
        && !name.starts_with(['.', '-']);
    if plain {
        prop_assert!(
            work.join("out").join(name).join("metrics.json").is_file(),
            "{:?}",
            name
        );
        prop_assert!(
            work.join("ssp").join(format!("{name}.ssp")).is_file(),
            "{:?}",
            name
        );
    }
    for (p, e) in targets.iter().zip(existed) {
        let inside = allowed.iter().any(|a| p.starts_with(a));
        prop_assert!(
            inside || e || !p.exists(),
            "{:?} wrote {}",
            name,
            p.display()
        );
    }
    Ok(())
}

#[test]
fn no_scenario_name_writes_outside_the_output_folder() {
    let seed = seed();
    let r = seeded(24, seed).run(&hostile_name(), |name| name_case(&name));
    replayable(r, seed);
}

#[test]
fn the_name_fuzz_sees_real_escapes_and_real_runs() {
    let t0 = Instant::now();
    // the cases a path attack tries first, and plain names that run
    for name in [
        "../../escaped",
        "/tmp/levelsim-escaped-name",
        "../../../x",
        "ok-name",
        "a.b_c",
    ] {
        name_case(name).unwrap();
    }
    assert!(
        t0.elapsed() < Duration::from_secs(300),
        "{:?}",
        t0.elapsed()
    );
}

//! Every number a user can type: each numeric scenario field, set to NaN, +-inf, 0, -1, a
//! subnormal, a tiny and a huge value, is either inside the field's valid range (and the
//! scenario loads) or refused with an error that names the field, the value, the range and the
//! line. Derived quantities (grid cells, physics steps, output rows, robots) are bounded by
//! `[limits]`, and the bound can be raised.

use levelsim::scenario::Scenario;

const VALUES: [f64; 8] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -1.0,
    5e-324,
    1e-300,
    1e300,
];

mod common;
use common::{FIELDS, VARIANT_FIELDS, base, base_with, set};

fn load(t: &toml::Table) -> Result<Scenario, String> {
    let text = toml::to_string(t).unwrap();
    Scenario::from_toml(&text, "fuzz.toml").map_err(|e| e.to_string())
}

/// The name a message uses for a TOML path: an (x, y) pair or a (from, to) window is named as
/// a whole (`robots[1][0]` -> `robots[1]`).
fn message_name(path: &str) -> String {
    let pairs = [
        "robots[",
        "path.waypoints[",
        "faults.imu_dropout[",
        "lookahead.dropout[",
    ];
    if pairs.iter().any(|p| path.starts_with(p)) && path.matches('[').count() == 2 {
        path[..path.rfind('[').unwrap()].to_string()
    } else {
        path.to_string()
    }
}

#[test]
fn every_bad_number_is_refused_naming_field_value_range_and_line() {
    assert!(base().contains_key("terrain"));
    load(&base()).expect("the base scenario is valid");
    let mut checked = 0;
    let fields = FIELDS
        .iter()
        .map(|&(p, lo, hi)| ("", p, lo, hi))
        .chain(VARIANT_FIELDS.iter().copied());
    for (overlay, path, lo, hi) in fields {
        let table = || {
            if overlay.is_empty() {
                base()
            } else {
                base_with(overlay)
            }
        };
        load(&table()).unwrap_or_else(|e| panic!("the base for {path} is valid: {e}"));
        for v in VALUES {
            let mut t = table();
            set(&mut t, path, toml::Value::Float(v));
            let valid = v >= lo && v <= hi && !(v != 0.0 && v.is_subnormal());
            let r = load(&t);
            // in the range but refused by a later check of the same field, which names it
            // (an arc of no angle is no arc)
            if let (Err(e), "path.legs[1].angle_deg", 0.0) = (&r, path, v) {
                assert!(
                    e.contains("path.legs[1]: arc angle 0 rad must be non-zero")
                        && e.contains("line "),
                    "{e}"
                );
                continue;
            }
            // (a robot moved inside its range can leave the payload's centre outside the
            // team's polygon, which the load-sharing check refuses, naming the robots)
            if let Err(e) = &r
                && valid
                && path.starts_with("robots[")
                && e.contains("robots: the payload's centre")
            {
                assert!(e.contains("line "), "{e}");
                continue;
            }
            match (&r, valid) {
                (Ok(_), true) => {}
                (Err(e), false) => {
                    let name = message_name(path);
                    assert!(
                        e.contains(&format!("{name}: ")),
                        "{path} = {v}: error does not name the field: {e}"
                    );
                    assert!(
                        e.contains("must be in [") || e.contains("subnormal"),
                        "{path} = {v}: error gives no range: {e}"
                    );
                    assert!(
                        e.contains("line "),
                        "{path} = {v}: error gives no line: {e}"
                    );
                    checked += 1;
                }
                (Ok(_), false) => panic!("{path} = {v} was accepted (valid range [{lo}, {hi}])"),
                (Err(e), true) => panic!("{path} = {v} is in [{lo}, {hi}] but refused: {e}"),
            }
        }
    }
    assert!(checked > 500, "{checked} refusals");
}

/// The field names the checks pass to `check_range` (their local `r`), read from the source:
/// `r("name", ..`, `r(&format!("name[{k}]"), ..` and `r(&f, ..` / `r(&f("x"), ..` with `f`
/// the nearest `let f = format!(..)` or `let f = |n| format!(..{n})` before the call. Indices
/// become `[]`; `prefix` is put before each name (`terrain.` for the terrain's checks).
fn checked_fields(source: &str, prefix: &str) -> Vec<String> {
    let template = |s: &str| -> String {
        let i = s.find("format!(\"").unwrap() + 9;
        s[i..i + s[i..].find('"').unwrap()].to_string()
    };
    let mut names = Vec::new();
    for (at, _) in source.match_indices("r(") {
        if source[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
            continue; // `for(`, `err(`, ...
        }
        let arg = source[at + 2..].trim_start();
        let arg = &arg[..arg.find(',').unwrap()];
        let name = if let Some(lit) = arg.strip_prefix('"') {
            lit.trim_end_matches('"').to_string()
        } else if arg.starts_with("&format!(") {
            template(arg)
        } else if let Some(rest) = arg.strip_prefix("&f") {
            let def = &source[source[..at].rfind("let f = ").unwrap()..at];
            let t = template(def);
            match rest.strip_prefix("(\"") {
                // `|n: &str| format!("planks[{k}].{n}")`: the closure's argument in its place
                Some(x) => {
                    let x = x.trim_end_matches(&['"', ')'][..]);
                    let param = def["let f = |".len()..def.find(':').unwrap()].to_string();
                    t.replace(&format!("{{{param}}}"), x)
                }
                None => t,
            }
        } else {
            panic!("a check_range call this reader does not know: r({arg}, ..)");
        };
        names.push(format!("{prefix}{}", normalise(&name)));
    }
    names
}

/// `robots[{i}]`, `robots[1][0]` -> `robots[]`: the field, whatever the index.
fn normalise(path: &str) -> String {
    let mut out = String::new();
    let mut depth = 0;
    for c in path.chars() {
        match c {
            '[' => {
                depth += 1;
                if depth == 1 {
                    out.push_str("[]");
                }
            }
            ']' => depth -= 1,
            _ if depth == 0 => out.push(c),
            _ => {}
        }
    }
    out.replace("[][]", "[]")
}

#[test]
fn the_bad_number_list_has_every_field_the_checks_range_check() {
    let root = env!("CARGO_MANIFEST_DIR");
    let read = |p: &str| std::fs::read_to_string(format!("{root}/{p}")).unwrap();
    let mut checked = checked_fields(&read("plant-ode/src/config.rs"), "");
    let terrain = read("plant-ode/src/terrain.rs");
    // the terrain's checks (`Terrain::check`), whose messages get `terrain.` put before them
    let body = &terrain[terrain.find("pub fn check(").unwrap()..];
    checked.extend(checked_fields(
        &body[..body.find("\n    }\n").unwrap()],
        "terrain.",
    ));
    let features = read("plant-ode/src/features.rs");
    let body = &features[features.find("pub fn check(").unwrap()..];
    checked.extend(checked_fields(
        &body[..body.find("\n    }\n").unwrap()],
        "terrain.",
    ));
    checked.extend(checked_fields(&read("src/scenario/check.rs"), ""));
    checked.extend(checked_fields(&read("plant-ode/src/drive.rs"), ""));
    // the reader saw them all: every `check_range(` is one of the three aliases above
    assert!(checked.len() > 100, "{} calls read", checked.len());
    for want in [
        "duration",
        "terrain.planks[].x",
        "path.legs[].line",
        "robots[]",
    ] {
        assert!(
            checked.iter().any(|c| c == want),
            "{want} not read: {checked:?}"
        );
    }
    let listed: std::collections::HashSet<String> = FIELDS
        .iter()
        .map(|f| f.0)
        .chain(VARIANT_FIELDS.iter().map(|f| f.1))
        .map(normalise)
        .collect();
    let missing: std::collections::BTreeSet<&String> =
        checked.iter().filter(|c| !listed.contains(*c)).collect();
    assert!(
        missing.is_empty(),
        "range-checked fields not in tests/common FIELDS or VARIANT_FIELDS: {missing:?}"
    );
}

#[test]
fn integer_fields_and_counts_are_bounded() {
    for (path, v, needle) in [
        ("physics.iterations", 0, "physics.iterations"),
        ("physics.iterations", 1_000_000, "physics.iterations"),
        ("physics.contacts", 0, "physics.contacts"),
        ("physics.contacts", 9, "physics.contacts"),
        ("terrain.waves", 100_000, "terrain.waves"),
        ("faults.stuck_piston.robot", 9, "faults.stuck_piston.robot"),
        ("faults.slow_piston.robot", 0, "faults.slow_piston.robot"),
    ] {
        let mut t = base();
        set(&mut t, path, toml::Value::Integer(v));
        let e = load(&t).unwrap_err();
        assert!(e.contains(needle), "{path} = {v}: {e}");
    }
    // a negative count is a type error with line and column
    let mut t = base();
    set(&mut t, "terrain.waves", toml::Value::Integer(-3));
    let e = load(&t).unwrap_err();
    assert!(e.contains("line") && e.contains("column"), "{e}");
}

#[test]
fn derived_quantities_are_bounded_and_the_bound_can_be_raised() {
    // grid cells: 1e5 m at 1 mm is 1e16 points
    let mut t = base();
    set(&mut t, "terrain.cell", toml::Value::Float(1e-3));
    set(&mut t, "terrain.size_x", toml::Value::Float(1e5));
    let e = load(&t).unwrap_err();
    assert!(
        e.contains("limits.terrain_cells") && e.contains("terrain.cell"),
        "{e}"
    );
    // a finer grid than the default limit allows, with the limit raised: accepted
    let mut t = base();
    set(&mut t, "terrain.cell", toml::Value::Float(0.003));
    assert!(load(&t).unwrap_err().contains("limits.terrain_cells"));
    set(
        &mut t,
        "limits.terrain_cells",
        toml::Value::Integer(10_000_000),
    );
    load(&t).expect("raised limit");
    // physics steps and output rows
    let mut t = base();
    set(&mut t, "duration", toml::Value::Float(1e8));
    let e = load(&t).unwrap_err();
    assert!(
        e.contains("limits.physics_steps") && e.contains("duration"),
        "{e}"
    );
    set(
        &mut t,
        "limits.physics_steps",
        toml::Value::Integer(i64::MAX),
    );
    let e = load(&t).unwrap_err();
    assert!(e.contains("limits.output_rows"), "{e}");
    // robots
    let mut t = base();
    let many: Vec<toml::Value> = (0..300)
        .map(|k| {
            toml::Value::Array(vec![
                toml::Value::Float(-0.7 + 0.001 * k as f64),
                toml::Value::Float(if k % 2 == 0 { 1.0 } else { -1.0 }),
            ])
        })
        .collect();
    t.insert("robots".into(), toml::Value::Array(many));
    let e = load(&t).unwrap_err();
    assert!(e.contains("limits.robots"), "{e}");
}

#[test]
fn physically_meaningless_combinations_are_named() {
    // a terrain wave shorter than two grid cells
    let mut t = base();
    set(&mut t, "terrain.wavelength", toml::Value::Float(0.06));
    let e = load(&t).unwrap_err();
    assert!(
        e.contains("terrain.wavelength") && e.contains("two grid cells"),
        "{e}"
    );
    // an IMU that never samples within the run
    let mut t = base();
    set(&mut t, "duration", toml::Value::Float(0.5));
    set(&mut t, "imu.rate", toml::Value::Float(1.0));
    let e = load(&t).unwrap_err();
    assert!(
        e.contains("imu.rate") && e.contains("longer than the run"),
        "{e}"
    );
    // masses ODE cannot hold together
    let mut t = base();
    set(&mut t, "payload.mass", toml::Value::Float(9e4));
    set(&mut t, "robot.plate_mass", toml::Value::Float(0.01));
    let e = load(&t).unwrap_err();
    assert!(
        e.contains("payload.mass") && e.contains("mass ratio"),
        "{e}"
    );
}

#[test]
fn set_overrides_go_through_the_same_checks_and_are_named() {
    let set = |kv: &[(&str, &str)]| {
        let o: Vec<(String, String)> = kv
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Scenario::load_with("tilt-5-0", &o)
    };
    let s = set(&[
        ("controller.gain", "0.4"),
        ("duration", "3"),
        ("imu.seed", "7"),
    ])
    .unwrap();
    assert_eq!(s.controller.gain, 0.4);
    assert_eq!(s.duration, 3.0);
    assert_eq!(s.plant.imu.seed, 7, "a sub-seed given by --set is honoured");
    for (k, v) in [
        ("controller.gain", "nan"),
        ("controller.gain", "-inf"),
        ("robot.mass", "1e-300"),
        ("physics.step", "0"),
        ("duration", "1e300"),
    ] {
        let e = set(&[(k, v)]).unwrap_err().to_string();
        assert!(
            e.contains(k) && e.contains(&format!("(from --set {k}={v})")),
            "{e}"
        );
    }
    let e = set(&[("controller.bogus", "1")]).unwrap_err().to_string();
    assert!(e.contains("bogus"), "{e}");
    let e = set(&[("duration.x", "1")]).unwrap_err().to_string();
    assert!(e.contains("not a table"), "{e}");
}

#[test]
fn the_name_is_one_plain_file_name_so_outputs_stay_in_the_users_folder() {
    for bad in [
        "../escape",
        "/tmp/abs",
        "a/b",
        "..",
        ".",
        ".hidden",
        "--help",
        "",
        "nul\0byte",
        "tab\tname",
        "back\\slash",
        "a+b",
        "sp ace",
        "é",
    ] {
        let mut t = base();
        t.insert("name".into(), toml::Value::String(bad.into()));
        let e = load(&t).unwrap_err();
        assert!(
            e.contains("name: ") && e.contains("must be a single file name") && e.contains("line "),
            "name = {bad:?}: {e}"
        );
        // and through --set, named as the override
        let o = vec![("name".to_string(), format!("{bad:?}"))];
        let e = Scenario::load_with("tilt-5-0", &o).unwrap_err().to_string();
        assert!(e.contains("(from --set name="), "--set name={bad:?}: {e}");
    }
    let long = "x".repeat(101); // one more than the longest name
    let mut t = base();
    t.insert("name".into(), toml::Value::String(long.clone()));
    let e = load(&t).unwrap_err();
    assert!(
        e.contains("must be a single file name") && e.len() < 600,
        "{e}"
    );
    for good in ["heightmap", "tilt-5-0", "run_2.v3", "_x"] {
        let mut t = base();
        t.insert("name".into(), toml::Value::String(good.into()));
        load(&t).unwrap_or_else(|e| panic!("{good}: {e}"));
    }
    // a scenario built in code is checked again where its name becomes a path
    let mut s = Scenario::load("tilt-5-0").unwrap();
    s.name = "../../outside".into();
    let d = tempfile::tempdir().unwrap();
    let e = levelsim::ssp::export(&s, &d.path().join("ssp")).unwrap_err();
    assert!(e.to_string().contains("scenario name"), "{e}");
    let opts = levelsim::sim::Options {
        fmu_dir: Some(d.path().join("fmus")),
        plant: Some(levelsim::scenario::PlantImpl::Fmu),
        ..Default::default()
    };
    let e = levelsim::sim::Simulation::new(s, &opts).err().unwrap();
    assert!(e.to_string().contains("scenario name"), "{e}");
    assert!(
        !d.path().join("outside").exists() && !d.path().parent().unwrap().join("outside").exists()
    );
}

#[test]
fn a_set_error_names_the_override_that_was_applied() {
    // the same key twice: the last one wins, and it is the one the error names
    let o: Vec<(String, String)> = [("duration", "3"), ("duration", "-5")]
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let e = Scenario::load_with("tilt-5-0", &o).unwrap_err().to_string();
    assert!(e.contains("(from --set duration=-5)"), "{e}");
    assert!(!e.contains("duration=3"), "{e}");
}

/// `f()` on a thread, or `Err` if it takes more than 10 s (a read that blocks for ever).
fn within_10s<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> Result<T, String> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(10))
        .map_err(|_| "still blocked after 10 s".to_string())
}

#[test]
fn scenario_files_must_be_regular_files_of_bounded_size() {
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("fifo.toml");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(ok.success());
    // a FIFO (nobody writes to it) would block the read for ever
    let p = fifo.clone();
    let e = within_10s(move || Scenario::load(p.to_str().unwrap()).map(|_| ()))
        .unwrap()
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be a regular file, not a FIFO"), "{e}");
    // so would an `extends` target, or a sweep file
    let ext = d.path().join("ext.toml");
    std::fs::write(&ext, "extends = \"fifo.toml\"\nname = \"x\"\n").unwrap();
    let e = within_10s(move || Scenario::load(ext.to_str().unwrap()).map(|_| ()))
        .unwrap()
        .unwrap_err()
        .to_string();
    assert!(e.contains("extends") && e.contains("not a FIFO"), "{e}");
    let p = fifo.clone();
    let e = within_10s(move || levelsim::sweep::SweepFile::load(&p).map(|_| ()))
        .unwrap()
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a FIFO"), "{e}");
    // a folder
    let dir = d.path().join("dir.toml");
    std::fs::create_dir(&dir).unwrap();
    let e = Scenario::load(dir.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a folder"), "{e}");
    // more than 16 MiB (a sparse file: nothing is written)
    let big = d.path().join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len((16 << 20) + 1)
        .unwrap();
    let e = Scenario::load(big.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be at most 16777216 bytes"), "{e}");
    // a modelDescription.xml of more than 64 MiB, or a FIFO, given to `levelsim info`
    let xml = d.path().join("modelDescription.xml");
    std::fs::File::create(&xml)
        .unwrap()
        .set_len((64 << 20) + 1)
        .unwrap();
    let e = modeldescription::ModelDescription::from_file(&xml)
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be at most 67108864 bytes"), "{e}");
    let e = within_10s(move || modeldescription::ModelDescription::from_file(&fifo).map(|_| ()))
        .unwrap()
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be a regular file"), "{e}");
}

#[test]
fn raised_limits_are_said_on_stderr() {
    let d = tempfile::tempdir().unwrap();
    let r = std::process::Command::new(common::exe())
        .args(["run", "tilt-0-0", "--controller", "library", "--no-plots"])
        .args([
            "--set",
            "limits.robots=300",
            "--set",
            "duration=0.05",
            "--out",
        ])
        .arg(d.path().join("o"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("warning") && err.contains("limits.robots = 300 (default 256)"),
        "{err}"
    );
}

#[test]
fn a_scenario_cannot_raise_its_own_limits_only_the_command_line_can() {
    let d = tempfile::tempdir().unwrap();
    let scen = d.path().join("raises.toml");
    std::fs::write(
        &scen,
        "extends = \"tilt-0-0\"\nname = \"raises\"\nduration = 0.05\n[limits]\nrobots = 300\n",
    )
    .unwrap();
    let run = |extra: &[&str], out: &str| {
        std::process::Command::new(common::exe())
            .args(["run", scen.to_str().unwrap(), "--controller", "library"])
            .args(["--no-plots", "--out"])
            .arg(d.path().join(out))
            .args(extra)
            .output()
            .unwrap()
    };
    // the file's own [limits] raise: refused before anything is written
    let r = run(&[], "refused");
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.contains("limits.robots = 300 above its default 256") && err.contains("--limits FILE"),
        "{err}"
    );
    assert!(!d.path().join("refused").exists());
    // the same bound from --limits FILE: run, said on stderr
    let lim = d.path().join("limits.toml");
    std::fs::write(&lim, "[limits]\nrobots = 300\n").unwrap();
    let r = run(&["--limits", lim.to_str().unwrap()], "allowed");
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("warning") && err.contains("limits.robots = 300 (default 256)"),
        "{err}"
    );
    assert!(d.path().join("allowed/metrics.json").is_file(), "{err}");
    // a limits file with anything but [limits] bounds is refused, naming the key
    std::fs::write(&lim, "[limits]\nrobot = 300\n").unwrap();
    let r = run(&["--limits", lim.to_str().unwrap()], "bad");
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("limits.robot: unknown"), "{err}");
    std::fs::write(&lim, "duration = 1e9\n").unwrap();
    let r = run(&["--limits", lim.to_str().unwrap()], "bad");
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("expected only a [limits] table"), "{err}");
}

/// Every error starts with `levelsim: error:` (docs/cli.md), an argument's too: clap's own
/// `error: ` is replaced, the exit status is 2 (a usage error) and the hint stays; help is
/// still printed as help, with exit 0.
#[test]
fn argument_errors_carry_the_one_error_prefix() {
    for args in [
        &["run", "heightmap", "--exchange", "sideways"][..],
        &["run", "heightmap", "--no-such-flag"],
        &["simulate"],
    ] {
        let o = std::process::Command::new(common::exe())
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("levelsim: error: "), "{args:?}: {err}");
        assert!(!err.contains("\nerror: "), "{args:?}: {err}");
    }
    let o = std::process::Command::new(common::exe())
        .args(["run", "--help"])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("Usage: levelsim run"));
}

/// Overrides nested past any scenario's depth are refused before anything is built (a key of
/// 64,000 parts or a value 100,000 arrays deep overflowed the stack: SIGABRT), through the
/// CLI as through the library, naming the bound.
#[test]
fn override_keys_and_values_are_bounded_in_depth() {
    let load = |k: String, v: String| Scenario::load_with("tilt-5-0", &[(k, v)]);
    let e = load(vec!["a"; 64_000].join("."), "1".into())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("64000 parts") && e.contains("at most 16 parts"),
        "{e}"
    );
    let e = load(
        "duration".into(),
        format!("{}1{}", "[".repeat(100_000), "]".repeat(100_000)),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("nests 100000") && e.contains("at most 16"),
        "{e}"
    );
    // brackets inside a string do not count
    let s = load("description".into(), format!("\"{}\"", "[".repeat(100))).unwrap();
    assert_eq!(s.description.len(), 100);
    // the CLI: a clear error, not a signal
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_levelsim"))
        .args(["run", "tilt-5-0", "--no-plots", "--set"])
        .arg(format!("{}=1", vec!["k"; 64_000].join(".")))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with("levelsim: error:") && err.contains("at most 16 parts"),
        "{err}"
    );
}

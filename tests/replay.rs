//! `levelsim replay DIR` finds the run's own scenario (metrics.json `scenario_source` and
//! `overrides`), also for a scenario file of one's own; a `--scenario` that is not the run's
//! (other robots, other ground) is refused saying how to pass one's own; an Arrow-only run is
//! refused naming the command and the way.

mod common;
use common::exe;
use std::process::Command;

fn levelsim(dir: &std::path::Path, args: &[&str]) -> (bool, String) {
    let o = Command::new(exe())
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
    )
}

#[test]
fn replay_finds_the_runs_own_scenario_and_refuses_another() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(
        d.path().join("geo.toml"),
        "name = \"geo\"\nextends = \"heightmap\"\nduration = 7.0\n",
    )
    .unwrap();
    let (_, text) = levelsim(
        d.path(),
        &[
            "run",
            "geo.toml",
            "--no-plots",
            "--out",
            "out/geo",
            "--set",
            "terrain.seed=5",
        ],
    );
    assert!(d.path().join("out/geo/run.csv").is_file(), "{text}"); // (exit 1: 7 s do not complete the route)
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(d.path().join("out/geo/metrics.json")).unwrap(),
    )
    .unwrap();
    assert!(
        m["scenario_source"].as_str().unwrap().ends_with("geo.toml"),
        "{m}"
    );
    assert_eq!(m["overrides"], serde_json::json!(["terrain.seed=5"]));
    assert!(
        m["robot"].as_str().unwrap().starts_with("rigid rods"),
        "{m}"
    );
    // without --scenario: the run's own file, with its override (the ground of seed 5)
    let (ok, text) = levelsim(d.path(), &["replay", "out/geo"]);
    assert!(
        ok && d.path().join("out/geo/replay.html").is_file(),
        "{text}"
    );
    // another team, another ground: refused, saying what differs and how to pass one's own
    let (ok, text) = levelsim(d.path(), &["replay", "out/geo", "--scenario", "square"]);
    assert!(
        !ok && text.contains("the run has 3 robots, the scenario 4"),
        "{text}"
    );
    assert!(
        text.contains("pass the run's own scenario with --scenario FILE"),
        "{text}"
    );
    let (ok, text) = levelsim(d.path(), &["replay", "out/geo", "--scenario", "geo.toml"]);
    assert!(
        !ok && text.contains("the run's ground is `procedural"),
        "{text}"
    );
    // the run's file changed since: said
    std::fs::write(
        d.path().join("geo.toml"),
        "name = \"geo\"\nextends = \"square\"\nduration = 7.0\n",
    )
    .unwrap();
    let (ok, text) = levelsim(d.path(), &["replay", "out/geo"]);
    assert!(
        !ok && text.contains("its file changed since the run?"),
        "{text}"
    );
    // an Arrow-only run: replay says that it reads run.csv, and how
    let (_, text) = levelsim(
        d.path(),
        &[
            "run",
            "tilt-5-0",
            "--no-plots",
            "--format",
            "arrow",
            "--out",
            "out/ar",
            "--set",
            "duration=7",
        ],
    );
    assert!(d.path().join("out/ar/run.arrow").is_file(), "{text}");
    let (ok, text) = levelsim(d.path(), &["replay", "out/ar"]);
    assert!(
        !ok && text.contains("levelsim replay reads run.csv; this run wrote run.arrow only"),
        "{text}"
    );
}

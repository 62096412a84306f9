//! Write DIR/replay.html for a finished run (its run.csv and metrics.json).

use levelsim::Error;
use levelsim::scenario::Scenario;
use std::path::PathBuf;

/// `levelsim replay`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The run's folder.
    pub dir: PathBuf,
    /// The scenario the run was made from (default: the one metrics.json names, its
    /// `scenario_source` with its `overrides`, else the built-in `scenario`); needed for the
    /// terrain and the robots' geometry.
    #[arg(long)]
    pub scenario: Option<String>,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args { dir, scenario } = args;
    let data = levelsim::compare::RunData::read(&dir, "replay")?;
    let sc = run_scenario(&dir, &data, scenario.as_deref())?;
    let frames = levelsim::output::replay::Frames::from_table(&data.columns, &data.rows)?;
    let ground = sc.plant.terrain.ground(sc.base_dir.as_deref()).ok();
    let fault = data.metrics.get("fault").and_then(|v| v.as_str());
    let path = dir.join("replay.html");
    // the run's end of start-up (metrics.json `startup_s`), marked on the plots
    let marks = levelsim::output::plots::Marks {
        startup_s: data
            .metrics
            .get("startup_s")
            .and_then(serde_json::Value::as_f64),
    };
    let bytes =
        levelsim::output::replay::write_html(&path, &sc, ground.as_ref(), &frames, fault, marks)?;
    super::print_out(&format!(
        "wrote {} ({} frames, {:.1} MB)\n",
        path.display(),
        frames.len(),
        bytes as f64 / 1e6
    ));
    Ok(())
}

/// The scenario the run in `dir` was made from: `--scenario`'s, else the one metrics.json
/// names (`scenario_source` with its `overrides`, or a built-in by `scenario`); refused if it
/// does not match the run (its robots, its ground).
fn run_scenario(
    dir: &std::path::Path,
    data: &levelsim::compare::RunData,
    given: Option<&str>,
) -> Result<Scenario, Error> {
    let m = &data.metrics;
    let text = |k: &str| m.get(k).and_then(|v| v.as_str()).unwrap_or("").to_string();
    let (source, overrides): (String, Vec<(String, String)>) = match given {
        Some(s) => (s.to_string(), Vec::new()),
        None if !text("scenario_source").is_empty() => (
            text("scenario_source"),
            m.get("overrides")
                .and_then(|v| v.as_array())
                .into_iter()
                .flatten()
                .filter_map(|v| v.as_str()?.split_once('='))
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        ),
        None if Scenario::builtin_names().contains(&data.name) => (data.name.clone(), Vec::new()),
        None => {
            return Err(Error::Invalid(format!(
                "{}: the run was made from scenario `{}`, which is not a built-in and metrics.json does not say its file: pass it with --scenario FILE",
                dir.display(),
                data.name
            )));
        }
    };
    let sc = Scenario::load_with(&source, &overrides).map_err(|e| {
        Error::Invalid(format!(
            "{}: the run's scenario `{source}`: {e}; pass the run's own scenario with --scenario FILE",
            dir.display()
        ))
    })?;
    // the run's robots (run.csv's columns) and ground (metrics.json) are the scenario's
    let robots = data.robots();
    let ground = text("ground");
    let sc_ground = sc
        .plant
        .terrain
        .describe(sc.base_dir.as_deref(), &sc.plant.limits);
    let mut differ = Vec::new();
    if robots != sc.robots().len() {
        differ.push(format!(
            "the run has {robots} robots, the scenario {}",
            sc.robots().len()
        ));
    }
    if !ground.is_empty() && ground != sc_ground {
        differ.push(format!(
            "the run's ground is `{ground}`, the scenario's `{sc_ground}`"
        ));
    }
    if !differ.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: scenario `{source}` is not the one this run was made from ({}): {}; pass the run's own scenario with --scenario FILE{}",
            dir.display(),
            data.name,
            differ.join("; "),
            if given.is_some() {
                " (or leave --scenario out: metrics.json names the run's)"
            } else {
                " (its file changed since the run?)"
            }
        )));
    }
    Ok(sc)
}

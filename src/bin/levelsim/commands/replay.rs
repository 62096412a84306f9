//! Write DIR/replay.html for a finished run (its run.csv and metrics.json).

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim replay`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The run's folder.
    pub dir: PathBuf,
    /// The scenario the run was made from (default: metrics.json's `scenario`, a
    /// built-in name); needed for the terrain and the robots' geometry.
    #[arg(long)]
    pub scenario: Option<String>,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args { dir, scenario } = args;
    let data = levelsim::compare::RunData::read(&dir)?;
    let name = scenario.unwrap_or_else(|| data.name.clone());
    let sc = levelsim::scenario::Scenario::load(&name)?;
    let frames = levelsim::output::replay::Frames::from_table(&data.columns, &data.rows)?;
    let ground = sc.plant.terrain.ground(sc.base_dir.as_deref()).ok();
    let fault = data.metrics.get("fault").and_then(|v| v.as_str());
    let path = dir.join("replay.html");
    let bytes = levelsim::output::replay::write_html(&path, &sc, ground.as_ref(), &frames, fault)?;
    super::print_out(&format!(
        "wrote {} ({} frames, {:.1} MB)\n",
        path.display(),
        frames.len(),
        bytes as f64 / 1e6
    ));
    Ok(())
}

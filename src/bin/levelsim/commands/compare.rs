//! Two finished runs side by side (e.g. a run against its -uncontrolled baseline): their
//! payload tilt and piston lengths overlaid (DIR/compare_tilt.png, compare_pistons.png; A
//! solid, B dashed) and their metrics in one table (printed and DIR/compare.md).

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim compare`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The first run's folder (run.csv, metrics.json).
    pub a: PathBuf,
    /// The second run's folder.
    pub b: PathBuf,
    /// Output folder (default: out/compare/<A>-vs-<B>, by scenario name).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args { a, b, out } = args;
    // the names come from the runs' metrics.json: one plain folder name each, or no
    // default folder
    let name = |d: &PathBuf| {
        let n = levelsim::compare::RunData::read(d, "compare")?.name;
        levelsim::scenario::check_name(&n).map(|()| n).map_err(|e| {
            Error::Invalid(format!(
                "{}: metrics.json: scenario: {e}; give --out",
                d.display()
            ))
        })
    };
    let out = match out {
        Some(o) => o,
        None => PathBuf::from("out/compare").join(format!("{}-vs-{}", name(&a)?, name(&b)?)),
    };
    let table = levelsim::compare::compare(&a, &b, &out)?;
    super::print_out(&format!(
        "{table}wrote {}/compare_tilt.png, compare_pistons.png, compare.md\n",
        out.display()
    ));
    Ok(())
}

//! Step the bare plant of a scenario open-loop (every piston pushed by one constant force,
//! robots still) and write its outputs under the TransportPlant.fmu variable names: the
//! reference the plant FMU is compared with.

use levelsim::Error;
use std::path::PathBuf;

/// `levelsim plant`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Built-in scenario name or file.
    pub scenario: String,
    /// Piston force [N] on every robot.
    #[arg(long, default_value_t = 25.0)]
    pub force: f64,
    /// Simulated time [s].
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// Communication step [s], a multiple of the scenario's physics step (default: the
    /// scenario's own `step`).
    #[arg(long)]
    pub step: Option<f64>,
    /// Output CSV (required).
    #[arg(long)]
    pub out: PathBuf,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args {
        scenario,
        force,
        duration,
        step,
        out,
    } = args;
    let sc = levelsim::scenario::Scenario::load(&scenario)?;
    let step = step.unwrap_or(sc.step);
    let physics = sc.plant.physics.step;
    if !(step > 0.0 && step.is_finite()) || plant_ode::physics_steps(step, physics) == Ok(0) {
        return Err(Error::Invalid(format!(
            "--step {step}: a communication step must be a positive multiple of the physics step {physics} s of scenario `{scenario}`"
        )));
    }
    if plant_ode::physics_steps(step, physics).is_err() {
        return Err(Error::Invalid(format!(
            "--step {step}: not a multiple of the physics step {physics} s of scenario `{scenario}` (its own step is {} s)",
            sc.step
        )));
    }
    let mut plant = plant_ode::Plant::new(sc.plant.clone(), sc.base_dir.as_deref())
        .map_err(|e| Error::Invalid(e.to_string()))?;
    let n = plant.robot_count();
    use std::fmt::Write as _;
    let mut text = format!("time,{}\n", transport_plant::output_names(n).join(","));
    let mut values = Vec::new();
    let mut row = |p: &plant_ode::Plant, t: f64, text: &mut String| {
        transport_plant::output_values(p, &mut values);
        let _ = write!(text, "{t}");
        for v in &values {
            let _ = write!(text, ",{v}");
        }
        text.push('\n');
    };
    row(&plant, 0.0, &mut text);
    let steps = (duration / step).round() as usize;
    for k in 1..=steps {
        for i in 0..n {
            plant.set_inputs(i, force, 0.0, 0.0);
        }
        if let Err(f) = plant.step(step) {
            return Err(Error::Invalid(f.to_string()));
        }
        row(&plant, k as f64 * step, &mut text);
    }
    std::fs::write(&out, text).map_err(|e| Error::io(&out, e))?;
    Ok(())
}

//! Measurement cases for bench/run (prints one JSON object).

use levelsim::Error;
use levelsim::scenario::{ControllerImpl, PlantImpl};
use std::path::PathBuf;

/// `levelsim bench`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// bare | closed | controllers | scaling | isolate (the --isolate cost; --fmu) |
    /// isolate-plant | isolate-motion (the same for TransportPlant.fmu, TeamMotion.fmu) |
    /// team-leveler (TeamLeveler's QP solve times per update in a closed loop)
    pub case: String,
    /// Scenario (bare, closed).
    #[arg(long, default_value = "heightmap")]
    pub scenario: String,
    /// Simulated seconds.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Controller implementation (closed, scaling).
    #[arg(long, value_enum, default_value = "fmu")]
    pub controller: ControllerImpl,
    /// Plant implementation (closed).
    #[arg(long, value_enum, default_value = "native")]
    pub plant: PlantImpl,
    /// PayloadLeveler.fmu (controllers).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// Instances or robots.
    #[arg(long, default_value_t = 3)]
    pub n: usize,
    /// Steps (controllers).
    #[arg(long, default_value_t = 10000)]
    pub steps: usize,
    /// Override a scenario key, KEY=VALUE (repeatable; team-leveler only; default: none).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Run the command.
pub fn exec(args: Args) -> Result<(), Error> {
    let Args {
        case,
        scenario,
        seconds,
        controller,
        plant,
        fmu,
        n,
        steps,
        set,
    } = args;
    use levelsim::scenario::Scenario;
    let (ci, pi) = (controller, plant);
    let v = match case.as_str() {
        "bare" => levelsim::bench::bare_plant(&Scenario::load(&scenario)?, seconds)?,
        "closed" => levelsim::bench::closed_loop(Scenario::load(&scenario)?, seconds, ci, pi)?,
        "controllers" => {
            let f = fmu.ok_or_else(|| Error::Invalid("--fmu is required".into()))?;
            levelsim::bench::controllers_only(&f, n, steps)?
        }
        "isolate" => levelsim::bench::isolate_overhead(
            &fmu.ok_or_else(|| Error::Invalid("--fmu is required".into()))?,
            Scenario::load(&scenario)?,
            seconds,
        )?,
        "isolate-plant" | "isolate-motion" => levelsim::bench::isolate_overhead_model(
            case == "isolate-plant",
            Scenario::load(&scenario)?,
            seconds,
        )?,
        "scaling" => levelsim::bench::closed_loop(
            levelsim::bench::scaled(n)?,
            seconds,
            ci,
            PlantImpl::Native,
        )?,
        "team-leveler" => {
            let overrides = set
                .iter()
                .map(|kv| {
                    kv.split_once('=')
                        .map(|(k, v)| (k.to_string(), v.to_string()))
                        .ok_or_else(|| Error::Invalid(format!("--set {kv}: expected KEY=VALUE")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            levelsim::bench::team_leveler_solves(
                &Scenario::load_with(&scenario, &overrides)?,
                seconds,
            )?
        }
        "scaling-bare" => levelsim::bench::bare_plant(&levelsim::bench::scaled(n)?, seconds)?,
        other => {
            return Err(Error::Invalid(format!("unknown bench case `{other}`")));
        }
    };
    super::print_out(&format!("{v}\n"));
    Ok(())
}

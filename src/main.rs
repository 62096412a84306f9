//! The `levelsim` command line.

use clap::{Parser, Subcommand};
use levelsim::scenario::{ControllerImpl, Exchange, MotionImpl, PlantImpl};
use std::path::PathBuf;
use std::process::ExitCode;

/// levelsim: keep a payload level while a team of robots carries it over rough ground
/// (FMI 2.0 co-simulation; controller after Yadav, Agrawal & Karlapalem, ICRA 2020 workshop).
#[derive(Parser)]
#[command(version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (built-in name or .toml file): writes DIR/run.csv, DIR/metrics.json and
    /// PNG plots, prints a one-line summary. Exits non-zero if the run stopped on a fault or ended before the route did.
    Run {
        /// Built-in scenario name (see `levelsim scenarios`) or a scenario file.
        scenario: String,
        /// Output folder (default: out/<scenario>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Plant: the linked-in ODE world, or TransportPlant.fmu through the importer.
        #[arg(long, value_enum)]
        plant: Option<PlantImpl>,
        /// Controller: PayloadLeveler.fmu per robot, or the same model as a Rust library.
        #[arg(long, value_enum)]
        controller: Option<ControllerImpl>,
        /// Order of exchange within a step.
        #[arg(long, value_enum)]
        exchange: Option<Exchange>,
        /// The team's motion: the model as a Rust library (default), or TeamMotion.fmu.
        #[arg(long, value_enum)]
        motion: Option<MotionImpl>,
        /// Physics preset (`[physics] fidelity`): reference | default | fast; a physics step
        /// or iteration count the scenario gives itself still wins.
        #[arg(long, value_parser = ["reference", "default", "fast"])]
        fidelity: Option<String>,
        /// Skip the PNG plots.
        #[arg(long)]
        no_plots: bool,
        /// Folder to take the FMUs from and export them to: a PayloadLeveler.fmu found there is
        /// used as it is (e.g. another build); TransportPlant.fmu is exported per scenario to
        /// DIR/<scenario>/. Default: a temporary folder.
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
        /// Longest one fmi2DoStep of an FMU taken from --fmu-dir may take [s]; a hung FMU
        /// stops the run with its instance name (default 60).
        #[arg(long)]
        step_timeout: Option<f64>,
        /// Write a CSV row every S seconds (a multiple of the step) instead of every step; the
        /// metrics still see every step.
        #[arg(long, value_name = "S")]
        output_interval: Option<f64>,
        /// The per-step table: `csv` (run.csv) or `arrow` (run.arrow, an Arrow IPC file that
        /// pandas.read_feather and polars.read_ipc read; same columns).
        #[arg(long, value_parser = ["csv", "arrow"], default_value = "csv")]
        format: String,
        /// Also write DIR/run.mcap for Foxglove: frame transforms (/tf), the scene with the
        /// terrain (/scene) and every run.csv column (/signals), at 20 Hz.
        #[arg(long)]
        mcap: bool,
        /// Also write DIR/replay.html: the run in 3D in the browser (one self-contained file,
        /// three.js inlined; works offline).
        #[arg(long)]
        replay: bool,
        /// Override a scenario key (dotted, as in the file), e.g. `--set controller.gain=0.4`
        /// or `--set duration=30`; repeatable. The value is TOML (a number, true/false, an
        /// array) or else a string; it goes through the same checks as the file.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// List the built-in scenarios.
    Scenarios,
    /// A sweep's worker process: one JSON case per stdin line, one JSON outcome per stdout line.
    #[command(hide = true)]
    SweepWorker {
        /// The base scenario (a built-in or a file).
        base: String,
    },
    /// Run a sweep (a base scenario and axes of overrides) in parallel: DIR/sweep.csv has one
    /// row per run (its overrides and every metric, the same bytes whatever --jobs), and
    /// DIR/timing.csv the wall times. A run that fails is a row with its error; Ctrl-C keeps
    /// the finished rows.
    Sweep {
        /// The sweep file (TOML: `scenario`, `[set]`, `[axes]`, `[[cases]]`).
        file: PathBuf,
        /// Worker threads (default: every core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Output folder (default: out/sweep).
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
    },
    /// Write DIR/replay.html for a finished run (its run.csv and metrics.json).
    Replay {
        /// The run's folder.
        dir: PathBuf,
        /// The scenario the run was made from (default: metrics.json's `scenario`, a
        /// built-in name); needed for the terrain and the robots' geometry.
        #[arg(long)]
        scenario: Option<String>,
    },
    /// Two finished runs side by side (e.g. a run against its -uncontrolled baseline): their
    /// payload tilt and piston lengths overlaid (DIR/compare_tilt.png, compare_pistons.png; A
    /// solid, B dashed) and their metrics in one table (printed and DIR/compare.md).
    Compare {
        /// The first run's folder (run.csv, metrics.json).
        a: PathBuf,
        /// The second run's folder.
        b: PathBuf,
        /// Output folder (default: out/compare/<A>-vs-<B>, by scenario name).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Accuracy against speed: a converged reference (physics step halved and iterations
    /// doubled until the payload-tilt trace moves by less than 0.005 deg), then a grid of
    /// physics settings (step, iterations, over-relaxation, communication step), each compared
    /// with it; writes DIR/frontier.csv and DIR/frontier.png.
    Frontier {
        /// Built-in scenario name or file.
        scenario: String,
        /// Output folder (default: out/frontier/<scenario>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Simulated time of every run [s] (default: the scenario's duration).
        #[arg(long)]
        duration: Option<f64>,
        /// A three-setting grid (for tests).
        #[arg(long, hide = true)]
        quick: bool,
        /// Only the reference ladder (2 ms -> 0.25 ms) and its verdict, no grid.
        #[arg(long)]
        ladder_only: bool,
        /// Ladder levels to run, coarsest first (2 to 4; fewer for quick checks).
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u8).range(2..=4))]
        levels: u8,
    },
    /// Measurement cases for bench/run (prints one JSON object).
    #[command(hide = true)]
    Bench {
        /// bare | closed | controllers | scaling
        case: String,
        /// Scenario (bare, closed).
        #[arg(long, default_value = "heightmap")]
        scenario: String,
        /// Simulated seconds.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Controller implementation (closed, scaling).
        #[arg(long, value_enum, default_value = "fmu")]
        controller: ControllerImpl,
        /// Plant implementation (closed).
        #[arg(long, value_enum, default_value = "native")]
        plant: PlantImpl,
        /// PayloadLeveler.fmu (controllers).
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// Instances or robots.
        #[arg(long, default_value_t = 3)]
        n: usize,
        /// Steps (controllers).
        #[arg(long, default_value_t = 10000)]
        steps: usize,
    },
    /// Write the closed loop of a scenario as an SSP package (SystemStructure.ssd +
    /// TransportPlant.fmu + PayloadLeveler.fmu, + TeamMotion.fmu when it drives) to
    /// DIR/<scenario>.ssp.
    Ssp {
        /// Built-in scenario name or file.
        scenario: String,
        /// Output folder.
        #[arg(long, default_value = "out/ssp")]
        out: PathBuf,
    },
    /// Step the bare plant of a scenario open-loop (every piston pushed by one constant force,
    /// robots still) and write its outputs under the TransportPlant.fmu variable names: the
    /// reference the plant FMU is compared with.
    Plant {
        /// Built-in scenario name or file.
        scenario: String,
        /// Piston force [N] on every robot.
        #[arg(long, default_value_t = 25.0)]
        force: f64,
        /// Simulated time [s].
        #[arg(long, default_value_t = 2.0)]
        duration: f64,
        /// Communication step [s].
        #[arg(long, default_value_t = 0.001)]
        step: f64,
        /// Output CSV.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write PayloadLeveler.fmu, TransportPlant.fmu and TeamMotion.fmu (FMI 2.0 CS, linux64; with
    /// `--fmi-version 3`: FMI 3.0 CS, x86_64-linux) into DIR.
    Export {
        /// Output folder.
        #[arg(long, default_value = "target/fmu")]
        out: PathBuf,
        /// Folder holding libPayloadLeveler.so / libTransportPlant.so / libTeamMotion.so (default: next to this
        /// executable).
        #[arg(long)]
        lib_dir: Option<PathBuf>,
        /// Scenario whose plant TransportPlant.fmu carries and whose route TeamMotion.fmu
        /// drives (it fixes the robot count).
        #[arg(long, default_value = "heightmap")]
        scenario: String,
        /// FMI version of the FMUs: 2 (FMI 2.0, the default) or 3 (FMI 3.0 Co-Simulation).
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
        fmi_version: u8,
    },
    /// Print an FMU's summary (like `fmpy info`); FILE is an .fmu or a modelDescription.xml.
    Info {
        /// The .fmu file, or a modelDescription.xml.
        file: PathBuf,
        /// Also load the binary, instantiate and free one instance (.fmu only).
        #[arg(long)]
        load: bool,
        /// Write the description as levelsim reads and writes it to this file (a check of the
        /// reader and writer against other tools).
        #[arg(long, hide = true)]
        rewrite_xml: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // an FMU that calls exit() mid-run must not end levelsim with success
    let guard = fmi2_import::ExitGuard::arm();
    let result = run(cli);
    drop(guard);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("levelsim: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), levelsim::Error> {
    match cli.command {
        Command::Run {
            scenario,
            out,
            plant,
            controller,
            exchange,
            motion,
            fidelity,
            no_plots,
            fmu_dir,
            step_timeout,
            output_interval,
            format,
            mcap,
            replay,
            set,
        } => {
            use levelsim::scenario::Scenario;
            let overrides = set
                .iter()
                .map(|kv| {
                    kv.split_once('=')
                        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                        .ok_or_else(|| {
                            levelsim::Error::Invalid(format!("--set {kv}: expected KEY=VALUE"))
                        })
                })
                .collect::<Result<Vec<_>, _>>()?;
            let mut overrides = overrides;
            if let Some(f) = fidelity {
                overrides.push(Scenario::fidelity_override(&f));
            }
            let sc = Scenario::load_with(&scenario, &overrides)?;
            if let Some(w) = sc.limits_warning() {
                eprintln!("levelsim: warning: {}: {w}", sc.name);
            }
            if let Some(w) = sc.envelope_warning() {
                eprintln!("levelsim: warning: {}: {w}", sc.name);
            }
            let out = out.unwrap_or_else(|| levelsim::run::default_out(&sc.name));
            let _ = ctrlc::set_handler(|| {
                levelsim::interrupt_flag().store(true, std::sync::atomic::Ordering::Relaxed)
            });
            let opts = levelsim::run::RunOptions {
                out: out.clone(),
                progress: true,
                plots: !no_plots,
                output_interval,
                mcap,
                replay,
                format: if format == "arrow" {
                    levelsim::run::Format::Arrow
                } else {
                    levelsim::run::Format::Csv
                },
                sim: levelsim::sim::Options {
                    fmu_dir,
                    plant,
                    controller,
                    exchange,
                    motion,
                    step_timeout,
                },
            };
            let m = levelsim::run::run(sc, &opts)?;
            print_out(&format!(
                "{}\nwrote {}\n",
                levelsim::run::summary(&m),
                out.display()
            ));
            match (&m.fault, m.route_completed) {
                (Some(f), _) => Err(levelsim::Error::Invalid(format!("run stopped: {f}"))),
                (None, _) if m.startup_s.is_none() => Err(levelsim::Error::Invalid(format!(
                    "startup_not_done: the run ended at {:.1} s before start-up did (the metrics after start-up are empty; raise `duration`)",
                    m.sim_s
                ))),
                (None, Some(false)) => Err(levelsim::Error::Invalid(format!(
                    "route_not_completed: the run ended at {:.1} s before the team reached the end of its route (raise `duration`)",
                    m.sim_s
                ))),
                _ => Ok(()),
            }
        }
        Command::Plant {
            scenario,
            force,
            duration,
            step,
            out,
        } => {
            let sc = levelsim::scenario::Scenario::load(&scenario)?;
            let mut plant = plant_ode::Plant::new(sc.plant.clone(), sc.base_dir.as_deref())
                .map_err(|e| levelsim::Error::Invalid(e.to_string()))?;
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
                    return Err(levelsim::Error::Invalid(f.to_string()));
                }
                row(&plant, k as f64 * step, &mut text);
            }
            std::fs::write(&out, text).map_err(|e| levelsim::Error::io(&out, e))?;
            Ok(())
        }
        Command::Bench {
            case,
            scenario,
            seconds,
            controller,
            plant,
            fmu,
            n,
            steps,
        } => {
            use levelsim::scenario::Scenario;
            let (ci, pi) = (controller, plant);
            let v = match case.as_str() {
                "bare" => levelsim::bench::bare_plant(&Scenario::load(&scenario)?, seconds)?,
                "closed" => {
                    levelsim::bench::closed_loop(Scenario::load(&scenario)?, seconds, ci, pi)?
                }
                "controllers" => {
                    let f =
                        fmu.ok_or_else(|| levelsim::Error::Invalid("--fmu is required".into()))?;
                    levelsim::bench::controllers_only(&f, n, steps)?
                }
                "scaling" => levelsim::bench::closed_loop(
                    levelsim::bench::scaled(n)?,
                    seconds,
                    ci,
                    PlantImpl::Native,
                )?,
                "scaling-bare" => {
                    levelsim::bench::bare_plant(&levelsim::bench::scaled(n)?, seconds)?
                }
                other => {
                    return Err(levelsim::Error::Invalid(format!(
                        "unknown bench case `{other}`"
                    )));
                }
            };
            print_out(&format!("{v}\n"));
            Ok(())
        }
        Command::Ssp { scenario, out } => {
            let sc = levelsim::scenario::Scenario::load(&scenario)?;
            let p = levelsim::ssp::export(&sc, &out)?;
            println!("{}", p.display());
            Ok(())
        }
        Command::SweepWorker { base } => levelsim::sweep::worker(&base),
        Command::Replay { dir, scenario } => {
            let data = levelsim::compare::RunData::read(&dir)?;
            let name = scenario.unwrap_or_else(|| data.name.clone());
            let sc = levelsim::scenario::Scenario::load(&name)?;
            let frames = levelsim::output::replay::Frames::from_table(&data.columns, &data.rows)?;
            let ground = sc.plant.terrain.ground(sc.base_dir.as_deref()).ok();
            let fault = data.metrics.get("fault").and_then(|v| v.as_str());
            let path = dir.join("replay.html");
            let bytes =
                levelsim::output::replay::write_html(&path, &sc, ground.as_ref(), &frames, fault)?;
            print_out(&format!(
                "wrote {} ({} frames, {:.1} MB)\n",
                path.display(),
                frames.len(),
                bytes as f64 / 1e6
            ));
            Ok(())
        }
        Command::Compare { a, b, out } => {
            // the names come from the runs' metrics.json: one plain folder name each, or no
            // default folder
            let name = |d: &PathBuf| {
                let n = levelsim::compare::RunData::read(d)?.name;
                levelsim::scenario::check_name(&n).map(|()| n).map_err(|e| {
                    levelsim::Error::Invalid(format!(
                        "{}: metrics.json: scenario: {e}; give --out",
                        d.display()
                    ))
                })
            };
            let out = match out {
                Some(o) => o,
                None => {
                    PathBuf::from("out/compare").join(format!("{}-vs-{}", name(&a)?, name(&b)?))
                }
            };
            let table = levelsim::compare::compare(&a, &b, &out)?;
            print_out(&format!(
                "{table}wrote {}/compare_tilt.png, compare_pistons.png, compare.md\n",
                out.display()
            ));
            Ok(())
        }
        Command::Frontier {
            scenario,
            out,
            duration,
            quick,
            ladder_only,
            levels,
        } => {
            let mut sc = levelsim::scenario::Scenario::load(&scenario)?;
            if let Some(d) = duration {
                sc.duration = d;
            }
            let out = out.unwrap_or_else(|| PathBuf::from("out/frontier").join(&sc.name));
            let grid = if ladder_only {
                Vec::new()
            } else {
                levelsim::frontier::grid(quick)
            };
            let pts = levelsim::frontier::frontier(
                &sc,
                &grid,
                usize::from(levels),
                &out,
                |p| {
                    let st = &p.setting;
                    eprintln!(
                        "{:12} {:>7} s {:>4} it  sor {:<4} erp {:<4} cfm {:<6e} contacts {} comm {:>6} s: {:>7.1}x real time, tilt dev {:.4} deg, length dev {:.3} mm, position dev {:.2} mm, end dev {:.4} m",
                        p.kind,
                        st.physics_step,
                        st.iterations,
                        st.sor,
                        st.erp,
                        st.cfm,
                        st.contacts,
                        levelsim::frontier::comm_step(st.step, st.physics_step),
                        p.real_time_factor,
                        p.max_tilt_dev_deg,
                        p.max_length_dev_mm,
                        p.max_pos_dev_mm,
                        p.final_pos_dev_m
                    );
                },
                |ladder| {
                    let mut t = String::from(
                        "reference ladder (each pair after start-up: level N against N + 1)\n\
                         pair          physics step  iterations  tilt [deg]  length [mm]  position [mm]\n",
                    );
                    for p in &ladder.pairs {
                        t.push_str(&format!(
                            "{:12} {:>9.5} s {:>11} {:>11.4} {:>12.3} {:>14.2}\n",
                            p.kind,
                            p.setting.physics_step,
                            p.setting.iterations,
                            p.max_tilt_dev_deg,
                            p.max_length_dev_mm,
                            p.max_pos_dev_mm
                        ));
                    }
                    if ladder.converged {
                        t.push_str("converged\n");
                    } else {
                        t.push_str(&format!("not converged: {}\n", ladder.reason));
                    }
                    print_out(&t);
                },
            )?;
            print_out(&format!(
                "{} settings against the reference; wrote {}/frontier.csv and frontier.png\n",
                pts.iter().filter(|p| p.kind == "grid").count(),
                out.display()
            ));
            Ok(())
        }
        Command::Sweep { file, jobs, out } => {
            let _ = ctrlc::set_handler(|| {
                levelsim::interrupt_flag().store(true, std::sync::atomic::Ordering::Relaxed)
            });
            let jobs = jobs.unwrap_or_else(|| {
                std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
            });
            let max = levelsim::sweep::max_jobs();
            if jobs == 0 {
                return Err(levelsim::Error::Invalid(format!(
                    "--jobs 0 must be in [1, {max}] (4 per core)"
                )));
            }
            let jobs = if jobs > max {
                eprintln!(
                    "levelsim: warning: --jobs {jobs} capped at {max} (4 per core: more workers only queue for the cores)"
                );
                max
            } else {
                jobs
            };
            let exe = std::env::current_exe().map_err(|e| levelsim::Error::io(&file, e))?;
            let runner = levelsim::sweep::Runner::cli(exe);
            let (done, total) = levelsim::sweep::sweep(&file, &runner, jobs, &out, true)?;
            print_out(&format!(
                "sweep: {done} of {total} runs on {jobs} thread(s); wrote {}\n",
                out.join("sweep.csv").display()
            ));
            if done < total {
                return Err(levelsim::Error::Invalid(format!(
                    "interrupted (Ctrl-C): {} runs not done; sweep.csv has the finished rows",
                    total - done
                )));
            }
            Ok(())
        }
        Command::Scenarios => {
            let mut text = String::new();
            for name in levelsim::scenario::Scenario::builtin_names() {
                let s = levelsim::scenario::Scenario::load(&name)?;
                text.push_str(&format!("{name:<26} {}\n", s.description));
            }
            print_out(&text);
            Ok(())
        }
        Command::Export {
            out,
            lib_dir,
            scenario,
            fmi_version,
        } => {
            use levelsim::export::{self as ex, FmiVersion};
            let v = FmiVersion::from_number(fmi_version)?;
            let p = ex::export_payload_leveler_as(&out, lib_dir.as_deref(), v)?;
            println!("{}", p.display());
            let sc = levelsim::scenario::Scenario::load(&scenario)?;
            let p = ex::export_transport_plant_as(&out, &sc, lib_dir.as_deref(), v)?;
            println!("{}", p.display());
            let p = ex::export_team_motion_as(&out, &sc, lib_dir.as_deref(), v)?;
            println!("{}", p.display());
            Ok(())
        }
        Command::Info {
            file,
            load,
            rewrite_xml,
        } => {
            let is_xml = file
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("xml"));
            if load && is_xml {
                return Err(levelsim::Error::Invalid(format!(
                    "{}: --load needs an .fmu (a modelDescription.xml has no binary)",
                    file.display()
                )));
            }
            let md = if is_xml {
                modeldescription::ModelDescription::from_file(&file)
                    .map_err(|e| levelsim::Error::Invalid(e.to_string()))?
            } else {
                fmi2_import::Fmu::read_description(&file)?
            };
            if let Some(out) = rewrite_xml {
                let xml = md
                    .to_xml()
                    .map_err(|e| levelsim::Error::Invalid(e.to_string()))?;
                std::fs::write(&out, xml).map_err(|e| levelsim::Error::io(&out, e))?;
            }
            print_out(&levelsim::info::summary(&md));
            if load {
                let fmu = fmi2_import::Fmu::open(&file)?;
                let inst = fmu.instantiate("levelsim-info", false, false)?;
                drop(inst);
                println!(
                    "\nLoaded {}, instantiated and freed one instance: OK",
                    fmu.identifier
                );
            }
            Ok(())
        }
    }
}

/// Print to stdout; a closed pipe (`| head`) is not an error.
fn print_out(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

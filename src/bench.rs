//! Measurement cases behind `bench/run` (`levelsim bench <case>`, hidden from `--help`). Each
//! prints one JSON object with its wall time; the script repeats them and takes medians.

use crate::Error;
use crate::scenario::{ControllerImpl, MotionImpl, PlantImpl, Scenario};
use crate::sim::{Options, Simulation};
use fmi2_import::Fmu;
use modeldescription::VarType;
use std::time::Instant;

/// Peak resident set size of this process \[MB\] (VmHWM).
pub fn max_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|k| k.parse::<f64>().ok())
            })
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// The bare ODE world of `scenario`, pistons pushed by a constant force (no FMI, no controller).
pub fn bare_plant(scenario: &Scenario, seconds: f64) -> Result<serde_json::Value, Error> {
    let mut plant = plant_ode::Plant::new(scenario.plant.clone(), scenario.base_dir.as_deref())
        .map_err(|e| Error::Invalid(e.to_string()))?;
    let h = scenario.plant.physics.step;
    let n = (seconds / h).round() as u64;
    let t0 = Instant::now();
    for _ in 0..n {
        for i in 0..plant.robot_count() {
            plant.set_inputs(i, 25.0, 0.0, 0.0);
        }
        plant.step(h).map_err(|f| Error::Invalid(f.to_string()))?;
    }
    let wall = t0.elapsed().as_secs_f64();
    Ok(
        serde_json::json!({"case": "bare_plant", "sim_s": seconds, "wall_s": wall, "steps": n,
        "steps_per_s": n as f64 / wall}),
    )
}

/// The closed loop for `seconds` of simulated time.
pub fn closed_loop(
    scenario: Scenario,
    seconds: f64,
    controller: ControllerImpl,
    plant: PlantImpl,
) -> Result<serde_json::Value, Error> {
    let opts = Options {
        controller: Some(controller),
        plant: Some(plant),
        ..Default::default()
    };
    let robots = scenario.robots().len();
    let mut sim = Simulation::new(scenario, &opts)?;
    let t0 = Instant::now();
    let fault = sim.run_until(seconds)?;
    let wall = t0.elapsed().as_secs_f64();
    Ok(
        serde_json::json!({"case": "closed_loop", "controller": format!("{controller:?}"), "plant": format!("{plant:?}"),
        "robots": robots, "sim_s": sim.time(), "wall_s": wall, "rtf": sim.time() / wall,
        "fault": fault, "max_rss_mb": max_rss_mb()}),
    )
}

/// Deterministic input trace for controller-only runs: payload tilt and piston signals shaped
/// like a heightmap run (slow waves plus a small fast component).
pub fn trace(k: usize) -> [f64; 4] {
    let t = k as f64 * 0.001;
    [
        0.01 * (0.3 * t).sin() + 0.0005 * (13.0 * t).sin(),
        0.008 * (0.21 * t + 1.0).cos() + 0.0004 * (11.0 * t).cos(),
        0.125 + 0.02 * (0.25 * t).sin(),
        0.005 * (0.25 * t).cos(),
    ]
}

/// N PayloadLeveler FMU instances stepped `steps` times through levelsim's importer.
pub fn controllers_only(
    fmu_path: &std::path::Path,
    n: usize,
    steps: usize,
) -> Result<serde_json::Value, Error> {
    let fmu = Fmu::open(fmu_path)?;
    let r = |name: &str| fmu.vr(name, VarType::Real);
    let vin = [
        r("payload_roll")?,
        r("payload_pitch")?,
        r("piston_length")?,
        r("piston_velocity")?,
    ];
    let vout = [r("piston_force")?];
    let mut insts = Vec::new();
    for i in 0..n {
        let mut inst = fmu.instantiate(&format!("c{i}"), false, false)?;
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        inst.set_real(
            &[r("robot_x")?, r("robot_y")?],
            &[0.1 * i as f64, -0.1 * i as f64],
        )?;
        inst.exit_initialization_mode()?;
        insts.push(inst);
    }
    let mut out = [0.0];
    let mut sum = 0.0;
    let t0 = Instant::now();
    for k in 0..steps {
        let x = trace(k);
        let t = k as f64 * 0.001;
        for inst in insts.iter_mut() {
            inst.set_real(&vin, &x)?;
            inst.do_step(t, 0.001)?;
            inst.get_real(&vout, &mut out)?;
            sum += out[0];
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    Ok(
        serde_json::json!({"case": "controllers_only", "tool": "levelsim", "instances": n, "steps": steps,
        "wall_s": wall, "checksum": sum}),
    )
}

/// A generated formation of `n` robots on a grid (1 m spacing), a payload sized to fit (mass
/// 5 kg per 3 robots), on the heightmap terrain made large enough.
pub fn scaled(n: usize) -> Result<Scenario, Error> {
    let mut s = Scenario::load("heightmap")?;
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    let mut robots = Vec::new();
    for k in 0..n {
        let (c, r) = (k % cols, k / cols);
        // a small stagger keeps the grid from being collinear for n = 3
        let x = c as f64 - (cols - 1) as f64 / 2.0 + if r % 2 == 1 { 0.25 } else { 0.0 };
        let y = r as f64 - (rows - 1) as f64 / 2.0;
        robots.push([x, y]);
    }
    let sx = cols as f64 + 0.6;
    let sy = rows as f64 + 0.6;
    s.name = format!("scaling-{n}");
    s.plant.robots = robots;
    s.plant.payload.size = [sx, sy, 0.02];
    s.plant.payload.mass = 5.0 * n as f64 / 3.0;
    if let plant_ode::Terrain::Procedural {
        size_x,
        size_y,
        flat_radius,
        ..
    } = &mut s.plant.terrain.kind
    {
        *size_x = (*size_x).max(sx + 10.0);
        *size_y = (*size_y).max(sy + 4.0);
        *flat_radius = 0.5 * sx.hypot(sy) + 0.3;
    }
    Ok(s)
}

/// What isolation costs for the plant (`plant` = true: TransportPlant.fmu) or the motion model
/// (TeamMotion.fmu): `scenario`'s closed loop (the controller levelsim's library, the other
/// model too) for `seconds`, with levelsim's own export of that FMU in process and in a host
/// process (`--isolate`, as a TransportPlant.fmu or TeamMotion.fmu from `--fmu-dir` runs), 3
/// runs each, alternating. Reports the medians, the isolated run's extra wall time per
/// communication step \[us\] (`isolate_overhead_us_per_step`), the wall ratio, and whether both
/// end in the bit-identical payload pose.
pub fn isolate_overhead_model(
    plant: bool,
    scenario: Scenario,
    seconds: f64,
) -> Result<serde_json::Value, Error> {
    let run = |isolate: Option<bool>| {
        let opts = Options {
            controller: Some(ControllerImpl::Library),
            plant: Some(if plant {
                PlantImpl::Fmu
            } else {
                PlantImpl::Native
            }),
            motion: Some(if plant {
                MotionImpl::Library
            } else {
                MotionImpl::Fmu
            }),
            isolate,
            ..Default::default()
        };
        timed_run(&scenario, &opts, seconds)
    };
    let (mut direct, mut iso) = (Vec::new(), Vec::new());
    let (mut same, mut steps) = (true, 0);
    for _ in 0..3 {
        let a = run(None)?;
        let c = run(Some(true))?;
        same &= a.2 == c.2;
        steps = c.1;
        direct.push(a.0);
        iso.push(c.0);
    }
    let (d, c) = (median(&mut direct), median(&mut iso));
    Ok(serde_json::json!({
        "case": if plant { "isolate_overhead_plant" } else { "isolate_overhead_motion" },
        "scenario": scenario.name, "robots": scenario.robots().len(),
        "sim_s": seconds, "steps": steps,
        "direct_wall_s": d, "isolate_wall_s": c,
        "isolate_overhead_us_per_step": (c - d) / steps as f64 * 1e6,
        "isolate_vs_direct": c / d,
        "same_outputs": same,
    }))
}

/// The median of `v` (sorted in place).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `scenario` with `opts` for `seconds`: the wall time of the stepping, the steps and the
/// payload's final roll, pitch and yaw; a run that stops early is an error.
fn timed_run(
    scenario: &Scenario,
    opts: &Options,
    seconds: f64,
) -> Result<(f64, u64, [f64; 3]), Error> {
    let mut sim = Simulation::new(scenario.clone(), opts)?;
    let t0 = Instant::now();
    let fault = sim.run_until(seconds)?;
    let wall = t0.elapsed().as_secs_f64();
    if let Some(f) = fault {
        return Err(Error::Invalid(format!(
            "isolate bench: the run stopped: {f}"
        )));
    }
    let p = sim.plant_outputs().payload_rpy;
    Ok((wall, sim.steps(), [p.0, p.1, p.2]))
}

/// What isolation (`--isolate`) costs: `scenario`'s closed loop (native plant, one
/// PayloadLeveler.fmu instance per robot) for `seconds`, with `fmu` called directly in
/// levelsim's thread (as levelsim's own export is), taken from a `--fmu-dir` (so treated as
/// foreign) in levelsim's process (`--no-isolate`: each instance on a watched thread) and
/// isolated (each instance in a host process), 3 runs each, alternating. Reports the medians,
/// the isolated run's extra wall time per communication step \[us\] against the direct call
/// (`isolate_overhead_us_per_step`) and against `--no-isolate`, the wall ratios, and whether
/// all three end in the bit-identical payload pose.
pub fn isolate_overhead(
    fmu: &std::path::Path,
    scenario: Scenario,
    seconds: f64,
) -> Result<serde_json::Value, Error> {
    let dir = tempfile::tempdir().map_err(|e| Error::io(&std::env::temp_dir(), e))?;
    let foreign = dir.path().join("PayloadLeveler.fmu");
    std::fs::copy(fmu, &foreign).map_err(|e| Error::io(&foreign, e))?;
    let run = |fmu_dir: Option<&std::path::Path>, isolate: Option<bool>| {
        let opts = Options {
            fmu_dir: fmu_dir.map(std::path::Path::to_path_buf),
            controller: Some(ControllerImpl::Fmu),
            plant: Some(PlantImpl::Native),
            isolate,
            ..Default::default()
        };
        timed_run(&scenario, &opts, seconds)
    };
    let (mut direct, mut inproc, mut iso) = (Vec::new(), Vec::new(), Vec::new());
    let mut same = true;
    let mut steps = 0;
    for _ in 0..3 {
        let a = run(None, None)?;
        let b = run(Some(dir.path()), Some(false))?;
        let c = run(Some(dir.path()), Some(true))?;
        same &= a.2 == b.2 && b.2 == c.2;
        steps = c.1;
        direct.push(a.0);
        inproc.push(b.0);
        iso.push(c.0);
    }
    let (d, b, c) = (median(&mut direct), median(&mut inproc), median(&mut iso));
    Ok(serde_json::json!({
        "case": "isolate_overhead", "scenario": scenario.name, "robots": scenario.robots().len(),
        "sim_s": seconds, "steps": steps,
        "direct_wall_s": d, "no_isolate_wall_s": b, "isolate_wall_s": c,
        "isolate_overhead_us_per_step": (c - d) / steps as f64 * 1e6,
        "isolate_minus_no_isolate_us_per_step": (c - b) / steps as f64 * 1e6,
        "isolate_vs_direct": c / d,
        "isolate_vs_no_isolate": c / b,
        "same_outputs": same,
    }))
}

/// TeamLeveler's QP per update in a closed loop: `scenario` (its plant and motion levelsim's
/// library) for `seconds`, the team controller the TeamLeveler model itself (the code of
/// TeamLeveler.fmu, called in process with the parameters levelsim gives the FMU) through the
/// step API's external controller. Reports OSQP's own solve times per update (p50, p99, max
/// \[us\]), the iterations, the updates not solved to tolerance and the run's tilt.
pub fn team_leveler_solves(scenario: &Scenario, seconds: f64) -> Result<serde_json::Value, Error> {
    use fmu::Model;
    use team_leveler::{TeamLevelerModel, robot_var};
    let e = |x: fmu::ModelError| Error::Invalid(x.to_string());
    let table = TeamLevelerModel::table(&()).map_err(|x| Error::Invalid(x.to_string()))?;
    let mut store = table.start_store();
    let vr = |n: &str| {
        table
            .by_name(n)
            .map(|v| (v.vr as usize, v.var_type()))
            .ok_or_else(|| Error::Invalid(format!("TeamLeveler has no variable {n}")))
    };
    let n = scenario.robots().len();
    let per_robot = ["robot_x", "robot_y", "force_bias", "load_share"];
    for k in 0..n {
        let (params, _) = crate::blocks::params::leveler_parameters(scenario, k);
        for (name, value) in params {
            let name = if per_robot.contains(&name) {
                robot_var(k + 1, name)
            } else if k == 0 {
                name.to_string()
            } else {
                continue;
            };
            if let Ok((i, modeldescription::VarType::Real)) = vr(&name) {
                store.reals[i] = value;
            }
        }
    }
    for (name, value) in crate::blocks::params::planning_parameters(scenario) {
        store.reals[vr(name)?.0] = value;
    }
    store.integers[vr("robots")?.0] = n as i32;
    // the scenario's `[controller.parameters]`, by the model's names (as the FMU gets them)
    for (name, value) in &scenario.controller.parameters {
        match vr(name)? {
            (i, modeldescription::VarType::Real) => store.reals[i] = *value,
            (i, modeldescription::VarType::Integer) => store.integers[i] = value.round() as i32,
            (i, modeldescription::VarType::Boolean) => store.booleans[i] = *value != 0.0,
            _ => {}
        }
    }
    let mut model = TeamLevelerModel::new(&(), &table).map_err(e)?;
    struct Quiet;
    impl fmu::Log for Quiet {
        fn warning(&mut self, _: &str) {}
        fn event(&mut self, _: &str) {}
    }
    model.initialize(&mut store, 0.0, &mut Quiet).map_err(e)?;
    let mut sim = Simulation::new(
        scenario.clone(),
        &Options {
            external_controller: true,
            ..Default::default()
        },
    )?;
    let h = scenario.step;
    let mut times = Vec::new();
    let (mut iterations, mut updates) = (Vec::new(), 0);
    let mut acc = crate::run::accumulator(&sim);
    let mut fault = None;
    let inputs = ["piston_length", "piston_velocity", "piston_load"];
    let team = [
        "payload_roll",
        "payload_pitch",
        "target_roll",
        "target_pitch",
        "preview_roll_rate",
        "preview_pitch_rate",
    ];
    while sim.time() < seconds - 1e-9 {
        for k in 0..n {
            let ins = sim.leveler_inputs(k)?.unwrap_or_default();
            for (name, value) in ins {
                let target = if inputs.contains(&name.as_str()) {
                    robot_var(k + 1, &name)
                } else if k == 0 && team.contains(&name.as_str()) {
                    name
                } else {
                    continue;
                };
                store.reals[vr(&target)?.0] = value;
            }
        }
        let t = sim.time();
        model.do_step(&mut store, t, h, &mut Quiet).map_err(e)?;
        let lev = model.leveler().expect("initialised");
        if lev.updates > updates {
            updates = lev.updates;
            if lev.phase == controller::team_leveler::TeamPhase::Leveling
                && scenario.controller.leveling
            {
                times.push(lev.last.time.as_secs_f64() * 1e6);
                iterations.push(f64::from(lev.last.iterations));
            }
        }
        for k in 0..n {
            let get = |name: &str| vr(&robot_var(k + 1, name)).map(|(i, _)| i);
            let force = store.reals[get("piston_force")?];
            let target = store.reals[get("piston_target")?];
            let sat = store.booleans[get("saturated")?];
            let active = store.booleans[get("leveling_active")?];
            sim.set_leveler_outputs(k, force, Some(target), sat, active)?;
        }
        if let Some(f) = sim.step()? {
            fault = Some(f);
            break;
        }
        acc.push(&sim.row(), sim.startup_done);
    }
    let failures = model.leveler().map_or(0, |l| l.failures);
    let metrics = acc.finish(
        scenario.name.clone(),
        sim.startup_done,
        sim.time(),
        sim.plant_outputs().payload_pos,
        0.0,
        fault.clone(),
    );
    let pct = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        v.get(((v.len() as f64 - 1.0) * p).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    Ok(serde_json::json!({
        "case": "team_leveler_solve",
        "scenario": scenario.name, "robots": n, "sim_s": sim.time(),
        "horizon": store.integers[vr("horizon")?.0],
        "update_period_s": 1.0 / scenario.plant.imu.rate,
        "updates": times.len(),
        "solve_p50_us": pct(&mut times, 0.5),
        "solve_p99_us": pct(&mut times, 0.99),
        "solve_max_us": pct(&mut times, 1.0),
        "iterations_p99": pct(&mut iterations, 0.99),
        "not_solved_to_tolerance": failures,
        "fault": fault,
        "tilt_driving_p95_deg": metrics.tilt_driving_p95_deg,
        "tilt_driving_max_deg": metrics.tilt_driving_max_deg,
    }))
}

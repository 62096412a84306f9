//! The `TeamLeveler` FMU model: one controller for the whole team
//! ([`controller::team_leveler`]: a constrained model-predictive leveler over the payload's plane
//! model, the pistons' stroke and speed limits and the look-ahead's preview, a QP per update
//! solved by OSQP), with one piston PID per robot.
//!
//! It is the `topology = "team"` controller of levelsim's contract: the team's signals once
//! (`payload_roll`, `payload_pitch`, the set-points, the preview rates), each robot's as
//! `robot[i].NAME` (1-based, up to [`MAX_ROBOTS`]; `robots` says how many are in use). Every
//! `fmi2DoStep(t, h)` samples the inputs at `t`, updates the plan at the update period, runs
//! the PIDs over `h` and exposes the forces for the next step (no feed-through).
//!
//! Variable names are a public interface; see docs/fmus.md.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

use controller::pid::Pid;
use controller::team_leveler::{SolveReport, TeamInput, TeamLeveler, TeamLevelerConfig, TeamPhase};
use fmu::bytes::{Reader, Writer};
use fmu::{
    BooleanVar, Error, IntegerVar, Log, Model, ModelError, ModelMeta, RealVar, Spec, StepOutcome,
    Store, VarTable,
};
use std::path::Path;

pub use controller::team_leveler::MAX_ROBOTS;

/// The default of `preview_weight`: the share of the look-ahead's announced tilt rate the
/// plan expects to reach the payload. At 1 the plan did worse than on feedback alone (tilt p95
/// while driving on ISO class E, square team: 0.0208 deg against 0.0064); 0.15-0.3 did best
/// (0.0063-0.0074; on heightmap 0.3 gave 0.0007 against 0.0013 without the preview).
pub const PREVIEW_WEIGHT: f64 = 0.3;

/// Robot `i`'s (1-based) variable `name`: `robot[i].name`.
pub fn robot_var(i: usize, name: &str) -> String {
    format!("robot[{i}].{name}")
}

/// Outputs about the QP (the team's): OSQP's solve time of the last update \[s\], its ADMM
/// iterations and the updates not solved to tolerance so far.
pub mod names {
    /// Output: the last update's solve time \[s\] (OSQP's own clock).
    pub const QP_SOLVE_TIME: &str = "qp_solve_time";
    /// Output (Integer): the last update's ADMM iterations.
    pub const QP_ITERATIONS: &str = "qp_iterations";
    /// Output (Integer): updates whose QP stopped before its tolerances.
    pub const QP_FAILURES: &str = "qp_failures";
}

#[derive(Debug, Clone, Copy)]
struct RobotVars {
    robot_x: RealVar,
    robot_y: RealVar,
    force_bias: RealVar,
    load_share: RealVar,
    piston_length: RealVar,
    piston_velocity: RealVar,
    piston_load: RealVar,
    piston_force: RealVar,
    piston_target: RealVar,
    saturated: BooleanVar,
    leveling_active: BooleanVar,
}

#[derive(Debug, Clone)]
struct Vars {
    robots: IntegerVar,
    stroke: RealVar,
    mean_length: RealVar,
    kp: RealVar,
    ki: RealVar,
    kd: RealVar,
    force_max: RealVar,
    leveling_gain: RealVar,
    update_period: RealVar,
    startup_rate: RealVar,
    startup_tolerance: RealVar,
    preview_gain: RealVar,
    preview_lead: RealVar,
    preview_weight: RealVar,
    load_gain: RealVar,
    load_offset_max: RealVar,
    piston_max_speed: RealVar,
    tracking_time_constant: RealVar,
    horizon: IntegerVar,
    tilt_weight: RealVar,
    centre_weight: RealVar,
    move_weight: RealVar,
    stroke_margin: RealVar,
    payload_roll: RealVar,
    payload_pitch: RealVar,
    target_roll: RealVar,
    target_pitch: RealVar,
    preview_roll_rate: RealVar,
    preview_pitch_rate: RealVar,
    qp_solve_time: RealVar,
    qp_iterations: IntegerVar,
    qp_failures: IntegerVar,
    robot: Vec<RobotVars>,
}

/// Robot `i`'s (0-based) default place \[m\]: the heightmap team's three, then the rest of a
/// circle of radius 1 m (set by the master from the scenario; the defaults let the FMU run
/// alone).
fn default_place(i: usize) -> [f64; 2] {
    match i {
        0 => [-0.5, 1.0],
        1 => [-0.5, -1.0],
        2 => [0.5, 0.0],
        _ => {
            let a = std::f64::consts::TAU * (i as f64 + 0.5) / MAX_ROBOTS as f64;
            [a.cos(), a.sin()]
        }
    }
}

fn build(t: &mut VarTable) -> Result<Vars, Error> {
    let p = Spec::PARAMETER;
    let free = (None, None);
    let pos = (Some(0.0), None);
    let d = TeamLevelerConfig::default();
    let pid = Pid::default();
    let mut v = Vars {
        robots: t.integer("robots", p, 3, (Some(3), Some(MAX_ROBOTS as i32)), "Robots in the team (robot[1] .. robot[robots] are used)")?,
        stroke: t.real("stroke", p, d.stroke, Some("m"), (Some(1e-3), Some(10.0)), "Piston stroke; targets stay inside it by stroke_margin")?,
        mean_length: t.real("mean_length", p, d.mean_length, Some("m"), pos, "Length reached at start-up, about which the plan keeps the team's mean")?,
        kp: t.real("kp", p, pid.kp, Some("N/m"), pos, "Piston PID proportional gain")?,
        ki: t.real("ki", p, pid.ki, Some("N/(m.s)"), pos, "Piston PID integral gain")?,
        kd: t.real("kd", p, pid.kd, Some("N.s/m"), pos, "Piston PID derivative gain, on the measured velocity")?,
        force_max: t.real("force_max", p, pid.force_max, Some("N"), (Some(1e-9), None), "Piston force limit")?,
        leveling_gain: t.real("leveling_gain", p, 1.0, None, pos, "0: the pistons hold mean_length after start-up (the uncontrolled team); any other value: the plan levels (its weights are below)")?,
        update_period: t.real("update_period", p, d.update_period, Some("s"), (Some(1e-4), Some(1.0)), "Period of the plan's updates (the IMU period)")?,
        startup_rate: t.real("startup_rate", p, d.startup_rate, Some("m/s"), (Some(1e-6), None), "Speed of the start-up ramp of every target to mean_length")?,
        startup_tolerance: t.real("startup_tolerance", p, d.startup_tolerance, Some("m"), pos, "Leveling starts when every piston is this close to mean_length plus its load offset")?,
        preview_gain: t.real("preview_gain", p, d.preview_gain, None, pos, "Gain on the preview rates over the horizon (0: feedback alone)")?,
        preview_weight: t.real("preview_weight", p, PREVIEW_WEIGHT, None, (Some(0.0), Some(10.0)), "The plan's weight on the preview (times preview_gain, levelsim's on/off): measured best near 0.3 on the campaign's and the suite's ground (docs/team-leveler.md)")?,
        preview_lead: t.real("preview_lead", p, d.preview_lead, Some("s"), (Some(0.0), Some(5.0)), "How far ahead in time the preview rate is (the look-ahead's lead): each step of the horizon takes the rate announced for it")?,
        load_gain: t.real("load_gain", p, d.load_gain, Some("m/(s.N)"), pos, "Admittance gain of the load term (teams of more than three: each target's offset moves at load_gain * (load_share - piston_load)); 0: off")?,
        load_offset_max: t.real("load_offset_max", p, d.load_offset_max, Some("m"), pos, "Largest offset the load term may give a target")?,
        piston_max_speed: t.real("piston_max_speed", p, d.piston_max_speed, Some("m/s"), (Some(1e-6), None), "The pistons' speed limit (a constraint of the plan)")?,
        tracking_time_constant: t.real("tracking_time_constant", p, d.tracking_time_constant, Some("s"), (Some(1e-4), None), "The piston loop's time constant as the plan models it (first-order lag of the length behind its target)")?,
        horizon: t.integer("horizon", p, d.horizon as i32, (Some(1), Some(controller::team_leveler::MAX_HORIZON as i32)), "Plan horizon [updates]")?,
        tilt_weight: t.real("tilt_weight", p, d.tilt_weight, None, (Some(1e-6), None), "Weight on the predicted tilt error (counted as length at the rms lever arm)")?,
        centre_weight: t.real("centre_weight", p, d.centre_weight, None, pos, "Weight on the mean target's distance from mean_length (keeps the stroke centred)")?,
        move_weight: t.real("move_weight", p, d.move_weight, None, (Some(1e-9), None), "Weight on target changes between updates (smoothness)")?,
        stroke_margin: t.real("stroke_margin", p, d.stroke_margin, Some("m"), pos, "Targets stay this far inside [0, stroke]")?,
        payload_roll: t.real("payload_roll", Spec::INPUT, 0.0, Some("rad"), free, "Payload roll from the IMU (REP-103, about x, ZYX)")?,
        payload_pitch: t.real("payload_pitch", Spec::INPUT, 0.0, Some("rad"), free, "Payload pitch from the IMU (REP-103, about y, ZYX)")?,
        target_roll: t.real("target_roll", Spec::INPUT, 0.0, Some("rad"), free, "Desired payload roll")?,
        target_pitch: t.real("target_pitch", Spec::INPUT, 0.0, Some("rad"), free, "Desired payload pitch")?,
        preview_roll_rate: t.real("preview_roll_rate", Spec::INPUT, 0.0, Some("rad/s"), free, "Preview: the roll rate the ground ahead is about to cause (0 = none)")?,
        preview_pitch_rate: t.real("preview_pitch_rate", Spec::INPUT, 0.0, Some("rad/s"), free, "Preview: the pitch rate the ground ahead is about to cause")?,
        qp_solve_time: t.real(names::QP_SOLVE_TIME, Spec::OUTPUT, 0.0, Some("s"), free, "The last update's QP solve time (OSQP's own clock; 0 before the first)")?,
        qp_iterations: t.integer(names::QP_ITERATIONS, Spec::OUTPUT_DISCRETE, 0, (Some(0), None), "The last update's ADMM iterations")?,
        qp_failures: t.integer(names::QP_FAILURES, Spec::OUTPUT_DISCRETE, 0, (Some(0), None), "Updates whose QP stopped before its tolerances (their first targets were clamped to the limits)")?,
        robot: Vec::with_capacity(MAX_ROBOTS),
    };
    for i in 1..=MAX_ROBOTS {
        let [x, y] = default_place(i - 1);
        let r = |n: &str| robot_var(i, n);
        v.robot.push(RobotVars {
            robot_x: t.real(
                &r("robot_x"),
                p,
                x,
                Some("m"),
                free,
                "This robot's piston in the payload frame, forward (REP-103 x)",
            )?,
            robot_y: t.real(
                &r("robot_y"),
                p,
                y,
                Some("m"),
                free,
                "This robot's piston in the payload frame, left",
            )?,
            force_bias: t.real(
                &r("force_bias"),
                p,
                0.0,
                Some("N"),
                free,
                "Feed-forward force added to this piston's PID (its static load)",
            )?,
            load_share: t.real(
                &r("load_share"),
                p,
                0.0,
                Some("N"),
                free,
                "This robot's static share of the payload's weight (the load term's goal)",
            )?,
            piston_length: t.real(
                &r("piston_length"),
                Spec::INPUT,
                d.mean_length,
                Some("m"),
                free,
                "Measured piston length",
            )?,
            piston_velocity: t.real(
                &r("piston_velocity"),
                Spec::INPUT,
                0.0,
                Some("m/s"),
                free,
                "Measured piston velocity, positive extending",
            )?,
            piston_load: t.real(
                &r("piston_load"),
                Spec::INPUT,
                0.0,
                Some("N"),
                free,
                "Measured load of the payload on this piston (used when load_gain > 0)",
            )?,
            piston_force: t.real(
                &r("piston_force"),
                Spec::OUTPUT,
                0.0,
                Some("N"),
                free,
                "Force to apply to this piston, positive extends it",
            )?,
            piston_target: t.real(
                &r("piston_target"),
                Spec::OUTPUT,
                d.mean_length,
                Some("m"),
                free,
                "This piston's length target (the plan's first step plus the load offset)",
            )?,
            saturated: t.boolean(
                &r("saturated"),
                Spec::OUTPUT_DISCRETE,
                false,
                "The plan holds this robot's target at a stroke limit",
            )?,
            leveling_active: t.boolean(
                &r("leveling_active"),
                Spec::OUTPUT_DISCRETE,
                false,
                "Start-up done (the whole team's), the plan levels",
            )?,
        });
    }
    for i in 1..=MAX_ROBOTS {
        let r = |n: &str| robot_var(i, n);
        t.initial_dependencies(&r("piston_target"), &[&r("piston_length"), "stroke"])?;
        for n in ["piston_force", "saturated", "leveling_active"] {
            t.initial_dependencies(&r(n), &[])?;
        }
    }
    for n in [
        names::QP_SOLVE_TIME,
        names::QP_ITERATIONS,
        names::QP_FAILURES,
    ] {
        t.initial_dependencies(n, &[])?;
    }
    Ok(v)
}

/// The model behind `TeamLeveler.fmu`.
#[derive(Debug, Clone)]
pub struct TeamLevelerModel {
    v: Vars,
    lev: Option<TeamLeveler>,
}

impl TeamLevelerModel {
    /// The controller, once initialised.
    pub fn leveler(&self) -> Option<&TeamLeveler> {
        self.lev.as_ref()
    }

    /// The configuration, PID and force biases from the store.
    fn read(&self, s: &Store) -> Result<(TeamLevelerConfig, Pid, Vec<f64>), ModelError> {
        let v = &self.v;
        let n = s.integer(v.robots);
        if !(3..=MAX_ROBOTS as i32).contains(&n) {
            return Err(ModelError::Error(format!(
                "robots = {n}: must be in [3, {MAX_ROBOTS}]"
            )));
        }
        let n = n as usize;
        let rv = &v.robot[..n];
        let horizon = s.integer(v.horizon);
        let cfg = TeamLevelerConfig {
            robots: rv
                .iter()
                .map(|r| [s.real(r.robot_x), s.real(r.robot_y)])
                .collect(),
            stroke: s.real(v.stroke),
            mean_length: s.real(v.mean_length),
            update_period: s.real(v.update_period),
            startup_rate: s.real(v.startup_rate),
            startup_tolerance: s.real(v.startup_tolerance),
            piston_max_speed: s.real(v.piston_max_speed),
            tracking_time_constant: s.real(v.tracking_time_constant),
            horizon: horizon.max(0) as usize,
            tilt_weight: s.real(v.tilt_weight),
            centre_weight: s.real(v.centre_weight),
            move_weight: s.real(v.move_weight),
            stroke_margin: s.real(v.stroke_margin),
            preview_gain: s.real(v.preview_gain) * s.real(v.preview_weight),
            preview_lead: s.real(v.preview_lead),
            leveling: s.real(v.leveling_gain) != 0.0,
            load_share: rv.iter().map(|r| s.real(r.load_share)).collect(),
            load_gain: s.real(v.load_gain),
            load_offset_max: s.real(v.load_offset_max),
        };
        cfg.check().map_err(|e| ModelError::Error(e.to_string()))?;
        let pid = Pid {
            kp: s.real(v.kp),
            ki: s.real(v.ki),
            kd: s.real(v.kd),
            force_max: s.real(v.force_max),
            ..Pid::default()
        };
        Ok((cfg, pid, rv.iter().map(|r| s.real(r.force_bias)).collect()))
    }
}

impl Model for TeamLevelerModel {
    const IDENTIFIER: &'static str = "TeamLeveler";
    type Config = ();

    fn config(_resources: Option<&Path>) -> Result<(), ModelError> {
        Ok(())
    }

    fn meta(_: &()) -> ModelMeta {
        ModelMeta {
            model_name: "TeamLeveler".into(),
            description: "One payload-leveling controller for the whole team: a constrained \
                          model-predictive plan over the payload's plane model, the pistons' \
                          stroke and speed limits and the look-ahead's preview (a QP per update, \
                          OSQP), a PID per piston. One instance for up to 8 robots."
                .into(),
            default_step: 0.002,
            default_stop: 60.0,
        }
    }

    fn table(_: &()) -> Result<VarTable, Error> {
        let mut t = VarTable::new();
        build(&mut t)?;
        Ok(t)
    }

    fn new(_: &(), _table: &VarTable) -> Result<Self, ModelError> {
        let mut t = VarTable::new();
        let v = build(&mut t).map_err(|e| ModelError::Error(e.to_string()))?;
        Ok(Self { v, lev: None })
    }

    fn initialize(
        &mut self,
        s: &mut Store,
        _time: f64,
        _log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        let (cfg, pid, bias) = self.read(s)?;
        let stroke = cfg.stroke;
        let lev =
            TeamLeveler::new(cfg, pid, &bias).map_err(|e| ModelError::Error(e.to_string()))?;
        for r in &self.v.robot {
            s.set_real(r.piston_force, 0.0);
            s.set_real(r.piston_target, s.real(r.piston_length).clamp(0.0, stroke));
            s.set_boolean(r.saturated, false);
            s.set_boolean(r.leveling_active, false);
        }
        self.lev = Some(lev);
        Ok(())
    }

    fn do_step(
        &mut self,
        s: &mut Store,
        t: f64,
        h: f64,
        log: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        let v = &self.v;
        let lev = self
            .lev
            .as_mut()
            .ok_or_else(|| ModelError::Error("not initialised".into()))?;
        let n = lev.robots();
        let rv = &v.robot[..n];
        let input = TeamInput {
            tilt: [s.real(v.payload_roll), s.real(v.payload_pitch)],
            target_tilt: [s.real(v.target_roll), s.real(v.target_pitch)],
            preview_rate: [s.real(v.preview_roll_rate), s.real(v.preview_pitch_rate)],
            length: rv.iter().map(|r| s.real(r.piston_length)).collect(),
            velocity: rv.iter().map(|r| s.real(r.piston_velocity)).collect(),
            load: rv.iter().map(|r| s.real(r.piston_load)).collect(),
        };
        let was = lev.phase;
        let failures = lev.failures;
        let forces = lev
            .step(t, h, &input)
            .map_err(|e| ModelError::Error(e.to_string()))?;
        if was != TeamPhase::Leveling && lev.phase == TeamPhase::Leveling {
            log.event(&format!(
                "start-up done at t = {} s: the team's plan levels",
                lev.leveling_since
            ));
        }
        if lev.failures > failures {
            log.warning(&format!(
                "t = {t} s: the QP stopped after {} iterations before its tolerances; its first targets were clamped to the stroke and speed limits",
                lev.last.iterations
            ));
        }
        let targets = lev.targets();
        let active = lev.phase == TeamPhase::Leveling;
        for (i, r) in rv.iter().enumerate() {
            s.set_real(r.piston_force, forces[i]);
            s.set_real(r.piston_target, targets[i]);
            s.set_boolean(r.saturated, lev.saturated[i]);
            s.set_boolean(r.leveling_active, active);
        }
        s.set_real(v.qp_solve_time, lev.last.time.as_secs_f64());
        s.set_integer(
            v.qp_iterations,
            lev.last.iterations.min(i32::MAX as u32) as i32,
        );
        s.set_integer(v.qp_failures, lev.failures.min(i32::MAX as u64) as i32);
        Ok(StepOutcome::Continue)
    }

    fn save(&self, w: &mut Writer) {
        let Some(l) = &self.lev else {
            w.bool(false);
            return;
        };
        w.bool(true);
        let c = l.config();
        w.u64(c.robots.len() as u64);
        for p in &c.robots {
            w.f64(p[0]);
            w.f64(p[1]);
        }
        for x in [
            c.stroke,
            c.mean_length,
            c.update_period,
            c.startup_rate,
            c.startup_tolerance,
            c.piston_max_speed,
            c.tracking_time_constant,
            c.tilt_weight,
            c.centre_weight,
            c.move_weight,
            c.stroke_margin,
            c.preview_gain,
            c.load_gain,
            c.load_offset_max,
            c.preview_lead,
        ] {
            w.f64(x);
        }
        w.u64(c.horizon as u64);
        w.bool(c.leveling);
        w.f64s(&c.load_share);
        w.u64(l.phase.code());
        w.f64s(&l.target);
        w.f64s(&l.offset);
        for b in &l.saturated {
            w.bool(*b);
        }
        w.f64(l.next_update);
        w.f64(l.leveling_since);
        w.u64(l.updates);
        w.u64(l.failures);
        w.f64s(&l.plan);
        w.f64s(&l.duals);
        w.u64(l.previews.len() as u64);
        for p in &l.previews {
            w.f64(p[0]);
            w.f64(p[1]);
        }
        for p in &l.pid {
            for x in p.numbers() {
                w.f64(x);
            }
            w.bool(p.saturated);
        }
        // (the last solve's wall time is not state: identical runs save identical bytes)
        w.u64(u64::from(l.last.iterations));
        w.bool(l.last.solved);
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), Error> {
        if !r.bool()? {
            self.lev = None;
            return Ok(());
        }
        let bad = |m: String| Error::State(m);
        let n = r.u64()? as usize;
        if !(3..=MAX_ROBOTS).contains(&n) {
            return Err(bad(format!("{n} robots in the state")));
        }
        let mut robots = Vec::with_capacity(n);
        for _ in 0..n {
            robots.push([r.f64()?, r.f64()?]);
        }
        let mut f = [0.0; 15];
        for x in &mut f {
            *x = r.f64()?;
        }
        let horizon = r.u64()? as usize;
        let leveling = r.bool()?;
        let load_share = r.f64s_exact(n, "load shares")?;
        let cfg = TeamLevelerConfig {
            robots,
            stroke: f[0],
            mean_length: f[1],
            update_period: f[2],
            startup_rate: f[3],
            startup_tolerance: f[4],
            piston_max_speed: f[5],
            tracking_time_constant: f[6],
            tilt_weight: f[7],
            centre_weight: f[8],
            move_weight: f[9],
            stroke_margin: f[10],
            preview_gain: f[11],
            load_gain: f[12],
            load_offset_max: f[13],
            preview_lead: f[14],
            horizon,
            leveling,
            load_share,
        };
        let mut l = TeamLeveler::new(cfg, Pid::default(), &vec![0.0; n])
            .map_err(|e| bad(format!("the state's configuration: {e}")))?;
        l.phase = TeamPhase::from_code(r.u64()?).ok_or_else(|| bad("bad phase".into()))?;
        l.target = r.f64s_exact(n, "targets")?;
        l.offset = r.f64s_exact(n, "offsets")?;
        for b in &mut l.saturated {
            *b = r.bool()?;
        }
        l.next_update = r.f64()?;
        l.leveling_since = r.f64()?;
        l.updates = r.u64()?;
        l.failures = r.u64()?;
        let nv = n * horizon;
        l.plan = r.f64s_exact(nv, "plan")?;
        l.duals = r.f64s_exact(2 * nv, "multipliers")?;
        let kept = r.u64()? as usize;
        if kept > l.config().lead_updates() + 1 {
            return Err(bad(format!("{kept} preview announcements in the state")));
        }
        l.previews = (0..kept)
            .map(|_| Ok([r.f64()?, r.f64()?]))
            .collect::<Result<_, Error>>()?;
        for p in &mut l.pid {
            let mut g = [0.0; 6];
            for x in &mut g {
                *x = r.f64()?;
            }
            *p = Pid::from_numbers(g, r.bool()?);
        }
        l.last = SolveReport {
            time: std::time::Duration::ZERO,
            iterations: r.u64()?.min(u64::from(u32::MAX)) as u32,
            solved: r.bool()?,
        };
        self.lev = Some(l);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn description_is_valid_and_has_every_robots_names() {
        let md = fmu::describe::<TeamLevelerModel>(&()).unwrap();
        let xml = md.to_xml().unwrap();
        let back = modeldescription::ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(
            back.variables().len(),
            TeamLevelerModel::table(&()).unwrap().vars().len()
        );
        for i in 1..=MAX_ROBOTS {
            for n in [
                "piston_force",
                "piston_length",
                "robot_x",
                "leveling_active",
            ] {
                assert!(
                    xml.contains(&format!(r#"name="robot[{i}].{n}""#)),
                    "{i} {n}"
                );
            }
        }
        assert!(xml.contains(r#"modelIdentifier="TeamLeveler""#));
    }
}

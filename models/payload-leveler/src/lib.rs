//! The `PayloadLeveler` FMU model: one robot's share of the decentralised leveling scheme.
//!
//! Each instance holds one row of the paper's plane law ([`controller::leveling`]) and one piston
//! PID ([`controller::pid`]). Every `fmi2DoStep(t, h)` samples the inputs at `t`, updates the
//! target (at the IMU rate `update_period`, or the start-up ramp), runs the PID over `h`, and
//! exposes the force to apply during the next step. Outputs therefore depend on inputs only
//! through the step (no direct feed-through, `dependencies=""`): stepping controllers before
//! the plant (Gauss-Seidel) gives zero extra delay, Jacobi one communication step.
//!
//! Variable names are a public interface; see the README's table.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

use controller::leveling::{Leveler, LevelerConfig, LevelerInput, LevelingMode, Phase};
use controller::pid::Pid;
use fmu::bytes::{Reader, Writer};
use fmu::{
    BooleanVar, Error, IntegerVar, Log, Model, ModelError, ModelMeta, RealVar, Spec, StepOutcome,
    Store, VarTable,
};
use std::path::Path;

/// Names of the variables a master exchanges every step (a public interface: the README's
/// table). The variable table below is built from these, and the master, the SSP writer and
/// the bench use them.
pub mod names {
    /// Input: payload roll from the IMU \[rad\].
    pub const PAYLOAD_ROLL: &str = "payload_roll";
    /// Input: payload pitch from the IMU \[rad\].
    pub const PAYLOAD_PITCH: &str = "payload_pitch";
    /// Input: measured piston length \[m\].
    pub const PISTON_LENGTH: &str = "piston_length";
    /// Input: measured piston velocity [m/s].
    pub const PISTON_VELOCITY: &str = "piston_velocity";
    /// Input: desired payload roll \[rad\].
    pub const TARGET_ROLL: &str = "target_roll";
    /// Input: desired payload pitch \[rad\].
    pub const TARGET_PITCH: &str = "target_pitch";
    /// Input: the roll rate the ground ahead is about to cause [rad/s] (the preview; 0 = none).
    pub const PREVIEW_ROLL_RATE: &str = "preview_roll_rate";
    /// Input: the pitch rate the ground ahead is about to cause [rad/s].
    pub const PREVIEW_PITCH_RATE: &str = "preview_pitch_rate";
    /// Input: the payload's measured load on this robot's piston \[N\] (the load term's input).
    pub const PISTON_LOAD: &str = "piston_load";
    /// Output: piston force \[N\].
    pub const PISTON_FORCE: &str = "piston_force";
    /// Output: piston length target \[m\].
    pub const PISTON_TARGET: &str = "piston_target";
    /// Output (Boolean): the target was clamped.
    pub const SATURATED: &str = "saturated";
    /// Output (Boolean): start-up done.
    pub const LEVELING_ACTIVE: &str = "leveling_active";
    /// The default of `robot_x`, `robot_y` \[m\]: the paper's robot 1 (the heightmap team's
    /// first robot), off the default centroid (0, 0), so that the FMU loaded alone in a tool
    /// answers a tilt with a visible correction (at (0, 0) the lever arm would be zero).
    pub const DEFAULT_ROBOT: [f64; 2] = [-0.5, 1.0];
}

/// The exchanged inputs, in the order the master's blocks hold them (all Real).
pub const INPUTS: [&str; 9] = [
    names::PAYLOAD_ROLL,
    names::PAYLOAD_PITCH,
    names::PISTON_LENGTH,
    names::PISTON_VELOCITY,
    names::TARGET_ROLL,
    names::TARGET_PITCH,
    names::PREVIEW_ROLL_RATE,
    names::PREVIEW_PITCH_RATE,
    names::PISTON_LOAD,
];
/// The exchanged Real outputs, in order.
pub const REAL_OUTPUTS: [&str; 2] = [names::PISTON_FORCE, names::PISTON_TARGET];
/// The exchanged Boolean outputs, in order.
pub const BOOLEAN_OUTPUTS: [&str; 2] = [names::SATURATED, names::LEVELING_ACTIVE];

/// Value references of all variables.
#[derive(Debug, Clone, Copy)]
struct Vars {
    robot_x: RealVar,
    robot_y: RealVar,
    centroid_x: RealVar,
    centroid_y: RealVar,
    stroke: RealVar,
    mean_length: RealVar,
    kp: RealVar,
    ki: RealVar,
    kd: RealVar,
    force_max: RealVar,
    force_bias: RealVar,
    leveling_gain: RealVar,
    update_period: RealVar,
    startup_rate: RealVar,
    startup_tolerance: RealVar,
    max_tilt_error: RealVar,
    preview_gain: RealVar,
    load_share: RealVar,
    load_gain: RealVar,
    load_offset_max: RealVar,
    mode: IntegerVar,
    payload_roll: RealVar,
    payload_pitch: RealVar,
    piston_length: RealVar,
    piston_velocity: RealVar,
    target_roll: RealVar,
    target_pitch: RealVar,
    preview_roll_rate: RealVar,
    preview_pitch_rate: RealVar,
    piston_load: RealVar,
    piston_force: RealVar,
    piston_target: RealVar,
    saturated: BooleanVar,
    force_saturated: BooleanVar,
    leveling_active: BooleanVar,
}

fn build(t: &mut VarTable) -> Result<Vars, Error> {
    let p = Spec::PARAMETER;
    let pos = (Some(0.0), None);
    let free = (None, None);
    let d = LevelerConfig::default();
    let pid = Pid::default();
    let vars = Vars {
        robot_x: t.real("robot_x", p, names::DEFAULT_ROBOT[0], Some("m"), free, "This robot's piston in the payload frame, forward (REP-103 x); the default is the paper's robot 1, so the FMU loaded alone corrects a tilt")?,
        robot_y: t.real("robot_y", p, names::DEFAULT_ROBOT[1], Some("m"), free, "This robot's piston in the payload frame, left (REP-103 y); default: the paper's robot 1")?,
        centroid_x: t.real("centroid_x", p, 0.0, Some("m"), free, "Centroid of the formation's pistons, x; 0 gives the paper's law, the true centroid keeps the mean length")?,
        centroid_y: t.real("centroid_y", p, 0.0, Some("m"), free, "Centroid of the formation's pistons, y")?,
        stroke: t.real("stroke", p, d.stroke, Some("m"), (Some(1e-6), None), "Piston stroke; targets are clamped to [0, stroke]")?,
        mean_length: t.real("mean_length", p, d.mean_length, Some("m"), pos, "Length reached at start-up, around which leveling works")?,
        kp: t.real("kp", p, pid.kp, Some("N/m"), pos, "PID proportional gain on the length error")?,
        ki: t.real("ki", p, pid.ki, Some("N/(m.s)"), pos, "PID integral gain")?,
        kd: t.real("kd", p, pid.kd, Some("N.s/m"), pos, "PID derivative gain, on the measured piston velocity")?,
        force_max: t.real("force_max", p, pid.force_max, Some("N"), (Some(1e-9), None), "Piston force limit (output clamped to +/- force_max)")?,
        force_bias: t.real("force_bias", p, 0.0, Some("N"), free, "Feed-forward force added to the PID output (e.g. the static load)")?,
        leveling_gain: t.real("leveling_gain", p, d.gain, None, pos, "Gain on the plane-law correction dL [1]")?,
        update_period: t.real("update_period", p, d.update_period, Some("s"), (Some(1e-6), None), "Period of the plane-law updates (the IMU period)")?,
        startup_rate: t.real("startup_rate", p, d.startup_rate, Some("m/s"), (Some(1e-9), None), "Speed of the start-up ramp of the target to mean_length")?,
        startup_tolerance: t.real("startup_tolerance", p, d.startup_tolerance, Some("m"), (Some(0.0), None), "Leveling starts when |length - (mean_length + the load term's offset)| is below this")?,
        max_tilt_error: t.real("max_tilt_error", p, 0.0, Some("rad"), (Some(0.0), None), "Largest tilt error fed to the law per update (the error vector is scaled; 0 = no limit); piston speed * update_period / (gain * largest lever arm) keeps targets within the pistons' reach")?,
        preview_gain: t.real("preview_gain", p, d.preview_gain, None, pos, "Gain on the preview feed-forward [1]: every update adds preview_gain * update_period * (preview_pitch_rate (robot_x - centroid_x) - preview_roll_rate (robot_y - centroid_y)); 0 turns it off")?,
        load_share: t.real("load_share", p, d.load_share, Some("N"), free, "This robot's static share of the payload's weight (lever rule for 3 robots, minimum-norm distribution with a floor for more; computed by the master from the team geometry and the payload's mass and centre); the load term drives piston_load to it")?,
        load_gain: t.real("load_gain", p, d.load_gain, Some("m/(s.N)"), pos, "Admittance gain of the load term: the length target's offset moves at load_gain * (load_share - piston_load), bounded by load_offset_max and held at the stroke limits; 0 turns load sharing off (the plane law alone)")?,
        load_offset_max: t.real("load_offset_max", p, d.load_offset_max, Some("m"), pos, "Largest offset of the length target the load term may give")?,
        mode: t.integer("mode", p, 0, (Some(0), Some(1)), "0: paper (L = L_prev + dL), 1: measured (L = L_measured + dL)")?,
        payload_roll: t.real(names::PAYLOAD_ROLL, Spec::INPUT, 0.0, Some("rad"), free, "Payload roll from the IMU (REP-103, about x, ZYX)")?,
        payload_pitch: t.real(names::PAYLOAD_PITCH, Spec::INPUT, 0.0, Some("rad"), free, "Payload pitch from the IMU (REP-103, about y, ZYX)")?,
        piston_length: t.real(names::PISTON_LENGTH, Spec::INPUT, d.mean_length, Some("m"), free, "Measured piston length (start: mean_length's default, the operating point, so that the FMU loaded alone starts leveling at once)")?,
        piston_velocity: t.real(names::PISTON_VELOCITY, Spec::INPUT, 0.0, Some("m/s"), free, "Measured piston velocity, positive extending")?,
        target_roll: t.real(names::TARGET_ROLL, Spec::INPUT, 0.0, Some("rad"), free, "Desired payload roll")?,
        target_pitch: t.real(names::TARGET_PITCH, Spec::INPUT, 0.0, Some("rad"), free, "Desired payload pitch")?,
        preview_roll_rate: t.real(names::PREVIEW_ROLL_RATE, Spec::INPUT, 0.0, Some("rad/s"), free, "Preview: the payload roll rate the ground ahead is about to cause (from a look-ahead sensor; 0 = none, the feedback law alone)")?,
        preview_pitch_rate: t.real(names::PREVIEW_PITCH_RATE, Spec::INPUT, 0.0, Some("rad/s"), free, "Preview: the payload pitch rate the ground ahead is about to cause")?,
        piston_load: t.real(names::PISTON_LOAD, Spec::INPUT, 0.0, Some("N"), free, "Measured load of the payload on this robot's piston, along its axis (from the plant's ball-joint force feedback); used only when load_gain > 0")?,
        piston_force: t.real(names::PISTON_FORCE, Spec::OUTPUT, 0.0, Some("N"), free, "Force to apply to the piston, positive extends it")?,
        piston_target: t.real(names::PISTON_TARGET, Spec::OUTPUT, 0.0, Some("m"), free, "Current piston length target")?,
        saturated: t.boolean(names::SATURATED, Spec::OUTPUT_DISCRETE, false, "The last target had to be clamped to [0, stroke]: the tilt is outside this robot's reach")?,
        force_saturated: t.boolean("force_saturated", Spec::OUTPUT_DISCRETE, false, "The last force was clamped to +/- force_max")?,
        leveling_active: t.boolean(names::LEVELING_ACTIVE, Spec::OUTPUT_DISCRETE, false, "Start-up done, the plane law is active")?,
    };
    // In Initialization Mode the target is the measured length, clamped to the stroke
    // (`initialize`); the force and the flags start at 0 / false whatever is set. At
    // communication points no output reads an input without a step (no feed-through).
    t.initial_dependencies(names::PISTON_TARGET, &[names::PISTON_LENGTH, "stroke"])?;
    for name in [
        names::PISTON_FORCE,
        names::SATURATED,
        "force_saturated",
        names::LEVELING_ACTIVE,
    ] {
        t.initial_dependencies(name, &[])?;
    }
    Ok(vars)
}

/// The model behind `PayloadLeveler.fmu`.
#[derive(Debug, Clone)]
pub struct PayloadLeveler {
    v: Vars,
    cfg: LevelerConfig,
    leveler: Leveler,
    pid: Pid,
}

impl PayloadLeveler {
    /// Read parameters from the store and check them together.
    fn read_parameters(&mut self, s: &Store) -> Result<(), ModelError> {
        let v = &self.v;
        let mode_code = s.integer(v.mode);
        let mode = LevelingMode::from_code(mode_code).ok_or_else(|| {
            ModelError::Error(format!(
                "mode = {mode_code}: must be 0 (paper) or 1 (measured)"
            ))
        })?;
        self.cfg = LevelerConfig {
            robot_x: s.real(v.robot_x),
            robot_y: s.real(v.robot_y),
            centroid_x: s.real(v.centroid_x),
            centroid_y: s.real(v.centroid_y),
            stroke: s.real(v.stroke),
            mean_length: s.real(v.mean_length),
            gain: s.real(v.leveling_gain),
            update_period: s.real(v.update_period),
            mode,
            startup_rate: s.real(v.startup_rate),
            startup_tolerance: s.real(v.startup_tolerance),
            max_error: s.real(v.max_tilt_error),
            preview_gain: s.real(v.preview_gain),
            load_share: s.real(v.load_share),
            load_gain: s.real(v.load_gain),
            load_offset_max: s.real(v.load_offset_max),
        };
        if !(0.0..=self.cfg.stroke).contains(&self.cfg.mean_length) {
            return Err(ModelError::Error(format!(
                "mean_length = {} m must lie in [0, stroke = {} m]",
                self.cfg.mean_length, self.cfg.stroke
            )));
        }
        self.pid = Pid {
            kp: s.real(v.kp),
            ki: s.real(v.ki),
            kd: s.real(v.kd),
            force_max: s.real(v.force_max),
            force_bias: s.real(v.force_bias),
            integral: 0.0,
            saturated: false,
        };
        Ok(())
    }
}

impl Model for PayloadLeveler {
    const IDENTIFIER: &'static str = "PayloadLeveler";
    type Config = ();

    fn config(_resources: Option<&Path>) -> Result<(), ModelError> {
        Ok(())
    }

    fn meta(_: &()) -> ModelMeta {
        ModelMeta {
            model_name: "PayloadLeveler".into(),
            description: "One robot's payload-leveling controller (Yadav, Agrawal, Karlapalem, \
                          ICRA 2020 workshop): plane law dL = B theta at the IMU rate, PID on the \
                          piston length. One instance per robot."
                .into(),
            default_step: 0.001,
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
        Ok(Self {
            v,
            cfg: LevelerConfig::default(),
            leveler: Leveler::new(),
            pid: Pid::default(),
        })
    }

    fn initialize(
        &mut self,
        s: &mut Store,
        _time: f64,
        _log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        self.read_parameters(s)?;
        self.leveler = Leveler::new();
        let v = self.v;
        s.set_real(v.piston_force, 0.0);
        s.set_real(
            v.piston_target,
            s.real(v.piston_length).clamp(0.0, self.cfg.stroke),
        );
        s.set_boolean(v.saturated, false);
        s.set_boolean(v.force_saturated, false);
        s.set_boolean(v.leveling_active, false);
        Ok(())
    }

    fn do_step(
        &mut self,
        s: &mut Store,
        t: f64,
        h: f64,
        log: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        let v = self.v;
        let input = LevelerInput {
            payload_roll: s.real(v.payload_roll),
            payload_pitch: s.real(v.payload_pitch),
            target_roll: s.real(v.target_roll),
            target_pitch: s.real(v.target_pitch),
            piston_length: s.real(v.piston_length),
            preview_roll_rate: s.real(v.preview_roll_rate),
            preview_pitch_rate: s.real(v.preview_pitch_rate),
            piston_load: s.real(v.piston_load),
        };
        let was = self.leveler.phase;
        let target = self.leveler.step(&self.cfg, t, h, &input);
        if was != Phase::Leveling && self.leveler.phase == Phase::Leveling {
            log.event(&format!(
                "start-up done at t = {} s: leveling",
                self.leveler.leveling_since
            ));
        }
        let force = self
            .pid
            .update(target, input.piston_length, s.real(v.piston_velocity), h);
        s.set_real(v.piston_force, force);
        s.set_real(v.piston_target, target);
        s.set_boolean(v.saturated, self.leveler.saturated);
        s.set_boolean(v.force_saturated, self.pid.saturated);
        s.set_boolean(v.leveling_active, self.leveler.phase == Phase::Leveling);
        Ok(StepOutcome::Continue)
    }

    fn save(&self, w: &mut Writer) {
        let c = &self.cfg;
        for x in [
            c.robot_x,
            c.robot_y,
            c.centroid_x,
            c.centroid_y,
            c.stroke,
            c.mean_length,
            c.gain,
            c.update_period,
            c.startup_rate,
            c.startup_tolerance,
            c.max_error,
            c.preview_gain,
            c.load_share,
            c.load_gain,
            c.load_offset_max,
        ] {
            w.f64(x);
        }
        w.i32(c.mode.code());
        let l = &self.leveler;
        w.f64(l.target);
        w.f64(l.offset);
        w.u64(match l.phase {
            Phase::Idle => 0,
            Phase::Startup => 1,
            Phase::Leveling => 2,
        });
        w.bool(l.saturated);
        w.f64(l.next_update);
        w.f64(l.leveling_since);
        w.u64(l.updates);
        let p = &self.pid;
        for x in p.numbers() {
            w.f64(x);
        }
        w.bool(p.saturated);
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), Error> {
        let mut f = [0.0; 15];
        for x in &mut f {
            *x = r.f64()?;
        }
        let mode = LevelingMode::from_code(r.i32()?)
            .ok_or_else(|| Error::State("bad leveling mode".into()))?;
        self.cfg = LevelerConfig {
            robot_x: f[0],
            robot_y: f[1],
            centroid_x: f[2],
            centroid_y: f[3],
            stroke: f[4],
            mean_length: f[5],
            gain: f[6],
            update_period: f[7],
            mode,
            startup_rate: f[8],
            startup_tolerance: f[9],
            max_error: f[10],
            preview_gain: f[11],
            load_share: f[12],
            load_gain: f[13],
            load_offset_max: f[14],
        };
        self.leveler.target = r.f64()?;
        self.leveler.offset = r.f64()?;
        self.leveler.phase = match r.u64()? {
            0 => Phase::Idle,
            1 => Phase::Startup,
            2 => Phase::Leveling,
            x => return Err(Error::State(format!("bad leveler phase {x}"))),
        };
        self.leveler.saturated = r.bool()?;
        self.leveler.next_update = r.f64()?;
        self.leveler.leveling_since = r.f64()?;
        self.leveler.updates = r.u64()?;
        let mut g = [0.0; 6];
        for x in &mut g {
            *x = r.f64()?;
        }
        self.pid = Pid::from_numbers(g, r.bool()?);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_has_the_public_names() {
        let t = PayloadLeveler::table(&()).unwrap();
        for name in [
            "robot_x",
            "robot_y",
            "stroke",
            "mean_length",
            "kp",
            "ki",
            "kd",
            "force_max",
            "leveling_gain",
            "update_period",
            "mode",
            "payload_roll",
            "payload_pitch",
            "piston_length",
            "piston_velocity",
            "target_roll",
            "target_pitch",
            "piston_force",
            "piston_target",
            "saturated",
            "piston_load",
            "load_share",
            "load_gain",
            "load_offset_max",
        ] {
            assert!(t.by_name(name).is_some(), "missing {name}");
        }
        assert_eq!(t.by_name("stroke").unwrap().start, fmu::Value::Real(0.25));
        assert_eq!(
            t.by_name("mean_length").unwrap().start,
            fmu::Value::Real(0.125)
        );
        assert_eq!(
            t.by_name("update_period").unwrap().start,
            fmu::Value::Real(0.02)
        );
    }

    #[test]
    fn save_and_restore_round_trip_every_field() {
        let table = PayloadLeveler::table(&()).unwrap();
        let mut a = PayloadLeveler::new(&(), &table).unwrap();
        a.cfg = LevelerConfig {
            robot_x: 0.1,
            robot_y: 0.2,
            centroid_x: 0.3,
            centroid_y: 0.4,
            stroke: 0.5,
            mean_length: 0.25,
            gain: 0.7,
            update_period: 0.01,
            mode: LevelingMode::Measured,
            startup_rate: 0.02,
            startup_tolerance: 0.003,
            max_error: 0.004,
            preview_gain: 0.5,
            load_share: 12.5,
            load_gain: 1e-3,
            load_offset_max: 0.02,
        };
        a.leveler = Leveler {
            target: 0.11,
            offset: -0.003,
            phase: Phase::Leveling,
            saturated: true,
            next_update: 1.23,
            leveling_since: 0.456,
            updates: 77,
        };
        a.pid = Pid {
            kp: 111.0,
            ki: 22.0,
            kd: 3.3,
            force_max: 44.0,
            force_bias: -5.5,
            integral: 3.5,
            saturated: true,
        };
        // every field differs from a fresh model's, so a field the state drops shows
        let fresh = PayloadLeveler::new(&(), &table).unwrap();
        let fl = |l: &Leveler| {
            [
                l.target.to_bits(),
                l.offset.to_bits(),
                l.phase as u64,
                l.saturated as u64,
                l.next_update.to_bits(),
                l.leveling_since.to_bits(),
                l.updates,
            ]
        };
        let fp = |p: &Pid| {
            [
                p.kp.to_bits(),
                p.ki.to_bits(),
                p.kd.to_bits(),
                p.force_max.to_bits(),
                p.force_bias.to_bits(),
                p.integral.to_bits(),
                p.saturated as u64,
            ]
        };
        let fc = |c: &LevelerConfig| {
            [
                c.robot_x,
                c.robot_y,
                c.centroid_x,
                c.centroid_y,
                c.stroke,
                c.mean_length,
                c.gain,
                c.update_period,
                c.mode.code() as f64,
                c.startup_rate,
                c.startup_tolerance,
                c.max_error,
                c.preview_gain,
                c.load_share,
                c.load_gain,
                c.load_offset_max,
            ]
            .map(f64::to_bits)
        };
        for (k, (x, y)) in fl(&a.leveler).iter().zip(fl(&fresh.leveler)).enumerate() {
            assert_ne!(*x, y, "leveler field {k} is at its default");
        }
        for (k, (x, y)) in fp(&a.pid).iter().zip(fp(&fresh.pid)).enumerate() {
            assert_ne!(*x, y, "pid field {k} is at its default");
        }
        for (k, (x, y)) in fc(&a.cfg).iter().zip(fc(&fresh.cfg)).enumerate() {
            assert_ne!(*x, y, "config field {k} is at its default");
        }
        let mut w = Writer::default();
        a.save(&mut w);
        let mut b = PayloadLeveler::new(&(), &table).unwrap();
        let mut r = Reader::new(&w.buf);
        b.restore(&mut r).unwrap();
        assert!(r.at_end(), "restore left bytes unread");
        assert_eq!(fc(&a.cfg), fc(&b.cfg));
        assert_eq!(fl(&a.leveler), fl(&b.leveler));
        assert_eq!(fp(&a.pid), fp(&b.pid));
        // and saving the restored model gives the same bytes
        let mut w2 = Writer::default();
        b.save(&mut w2);
        assert_eq!(w.buf, w2.buf);
    }

    #[test]
    fn description_is_valid_and_consistent() {
        let md = fmu::describe::<PayloadLeveler>(&()).unwrap();
        let xml = md.to_xml().unwrap();
        let back = modeldescription::ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(
            back.variables().len(),
            PayloadLeveler::table(&()).unwrap().vars().len()
        );
        assert!(xml.contains(r#"name="piston_force""#));
        assert!(xml.contains(r#"modelIdentifier="PayloadLeveler""#));
    }
}

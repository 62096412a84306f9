//! TeamMotion.fmu: [`TeamMotion`] behind an FMI variable table (the same
//! export layer as the other models). The route and the team come from
//! `resources/motion.toml` (a [`MotionConfig`], written by `levelsim export`/`ssp` from a
//! scenario); the robot count fixes the table.
//!
//! Semantics of a step `[t, t + h]`: the commands are computed from the inputs at `t` and are
//! the outputs from then on (a sampled controller): a master that exchanges after every step
//! (Jacobi, as fmpy and libcosim do) hands them to the plant for `[t + h, t + 2h]`.

use crate::{
    INPUTS, MotionConfig, MotionLaw, OUTPUTS, TEAM_INPUTS, TEAM_OUTPUTS, TeamMotion, input,
    team_out,
};
use fmu::bytes::{Reader, Writer};
use fmu::{
    BooleanVar, Error, IntegerVar, Log, Model, ModelError, ModelMeta, RealVar, Spec, StepOutcome,
    Store, VarTable,
};
use std::path::Path;

/// Value references.
#[derive(Debug, Clone)]
struct Vars {
    speed: RealVar,
    formation_gain: RealVar,
    compliance: RealVar,
    heading_gain: RealVar,
    settle: RealVar,
    settle_tolerance: RealVar,
    wait_level: BooleanVar,
    law: IntegerVar,
    /// Per robot: the Real inputs of [`INPUTS`] (all but the last, `leveling_active`).
    inputs: Vec<[RealVar; input::ACTIVE]>,
    /// Per robot: `leveling_active`.
    active: Vec<BooleanVar>,
    /// Per robot: `v`, `omega`.
    outputs: Vec<[RealVar; 2]>,
    /// `payload_roll`, `payload_pitch` ([`TEAM_INPUTS`]).
    team_inputs: [RealVar; 2],
    /// The Real team outputs (the first [`team_out::REALS`] of [`TEAM_OUTPUTS`]).
    team: [RealVar; team_out::REALS],
    /// `route_done`, `route_driving`.
    flags: [BooleanVar; 2],
}

const INPUT_DOCS: [(&str, &str); input::ACTIVE] = [
    ("m", "Chassis x, world frame (from the plant)"),
    ("m", "Chassis y, world frame"),
    ("rad", "Chassis yaw"),
    (
        "m/s",
        "Chassis velocity x, world frame (the preview's speed)",
    ),
    ("m/s", "Chassis velocity y, world frame"),
    (
        "m",
        "Ball joint x, world frame (where the plate holds the payload)",
    ),
    ("m", "Ball joint y, world frame"),
    (
        "N",
        "Horizontal force this robot's plate pushes the payload with, x, world frame",
    ),
    (
        "N",
        "Horizontal force this robot's plate pushes the payload with, y, world frame",
    ),
    ("m", "Piston length (the governor's stroke check)"),
    (
        "m",
        "Look-ahead: ground height (world z) at distances[0] ahead (the plant's robot[i].lookahead_h1)",
    ),
    ("m", "Look-ahead: ground height at distances[1] ahead"),
    ("m", "Look-ahead: ground height at distances[2] ahead"),
    ("m", "Look-ahead: ground height at distances[3] ahead"),
    (
        "1",
        "Look-ahead sample good (1) or missing (0: preview off, the governor holds its cap)",
    ),
    (
        "m",
        "Compliant stage deflection x, world frame: where the plate holds the payload less the ball joint (the plant's robot[i].stage_x; 0 without a stage)",
    ),
    ("m", "Compliant stage deflection y, world frame"),
    (
        "m",
        "Look-ahead profile: the largest rise within a wheel radius ahead (the plant's robot[i].lookahead_rise); above climb_height the governor stops the team in front of it",
    ),
    ("m", "Where that rise tops out, ahead of the chassis centre"),
];

fn build(t: &mut VarTable, c: &MotionConfig) -> Result<Vars, Error> {
    let p = Spec::PARAMETER;
    let pos = (Some(0.0), None);
    let path = &c.path;
    let speed = t.real(
        "speed",
        p,
        path.speed,
        Some("m/s"),
        (Some(0.0), Some(1.0)),
        "Route speed (of the payload centre; on turns in place, of the farthest robot)",
    )?;
    let formation_gain = t.real(
        "formation_gain",
        p,
        path.formation_gain,
        Some("1/s"),
        pos,
        "Slot gain (rigid law: each robot's speed; paper law: the followers)",
    )?;
    let compliance = t.real(
        "compliance",
        p,
        path.compliance,
        Some("m/(s.N)"),
        pos,
        "Rigid law: speed a robot yields per newton it pushes the payload with",
    )?;
    let heading_gain = t.real(
        "heading_gain",
        p,
        path.heading_gain,
        Some("1/s"),
        pos,
        "Rigid law: heading gain",
    )?;
    let settle = t.real(
        "settle",
        p,
        c.settle,
        Some("s"),
        pos,
        "Seconds after every leveler finished start-up before the team moves (and then only once the payload is level)",
    )?;
    let settle_tolerance = t.real(
        "settle_tolerance",
        p,
        c.settle_tolerance_deg.to_radians(),
        Some("rad"),
        (Some(0.0), Some(std::f64::consts::PI)),
        "The team moves only once the payload's tilt (low-passed over 0.5 s) is within this of the levelers' set-points; a payload that is not within it path.stall_s after start-up stops the run (startup_not_level)",
    )?;
    let wait_level = t.boolean(
        "wait_level",
        p,
        c.wait_level,
        "Drive off only once the payload is level (false: after settle whatever the tilt, the baseline without leveling)",
    )?;
    let law = t.integer("law", p, if path.law == MotionLaw::LeaderFollower { 1 } else { 0 }, (Some(0), Some(1)), "0: rigid formation (every chassis follows its ball joint), 1: the paper's leader-follower law")?;
    let n = c.robots.len();
    let mut inputs = Vec::with_capacity(n);
    let mut active = Vec::with_capacity(n);
    let mut outputs = Vec::with_capacity(n);
    let (yaw0, (sy, cy)) = (c.start[2].to_radians(), c.start[2].to_radians().sin_cos());
    for i in 1..=n {
        // Start values: the operating point, a team standing level at the route's start (the
        // FMU loaded alone drives off once `settle` has passed).
        let [rx, ry] = c.robots[i - 1];
        let (x0, y0) = (
            c.start[0] + cy * rx - sy * ry,
            c.start[1] + sy * rx + cy * ry,
        );
        let mut start = [0.0; input::ACTIVE];
        start[0] = x0;
        start[1] = y0;
        start[input::YAW] = yaw0;
        start[input::BALL_X] = x0;
        start[input::BALL_X + 1] = y0;
        start[input::PISTON_LENGTH] = 0.5 * c.piston[1];
        let mut ins = [RealVar(0); input::ACTIVE];
        for (k, (unit, doc)) in INPUT_DOCS.iter().enumerate() {
            ins[k] = t.real(
                &format!("robot[{i}].{}", INPUTS[k]),
                Spec::INPUT,
                start[k],
                Some(unit),
                (None, None),
                doc,
            )?;
        }
        inputs.push(ins);
        active.push(t.boolean(
            &format!("robot[{i}].{}", INPUTS[input::ACTIVE]),
            Spec::INPUT_DISCRETE,
            true,
            "This robot's leveler finished start-up (start: true, the operating point)",
        )?);
        outputs.push([
            t.real(
                &format!("robot[{i}].{}", OUTPUTS[0]),
                Spec::OUTPUT,
                0.0,
                Some("m/s"),
                (None, None),
                "Body speed command (skid steer), to the plant",
            )?,
            t.real(
                &format!("robot[{i}].{}", OUTPUTS[1]),
                Spec::OUTPUT,
                0.0,
                Some("rad/s"),
                (None, None),
                "Yaw rate command (skid steer), to the plant",
            )?,
        ]);
    }
    let mut team_inputs = [RealVar(0); 2];
    for (v, name) in team_inputs.iter_mut().zip(TEAM_INPUTS) {
        *v = t.real(
            name,
            Spec::INPUT,
            // start: the levelers' set-points (a level payload)
            if name == "payload_roll" {
                c.target_deg[0]
            } else {
                c.target_deg[1]
            }
            .to_radians(),
            Some("rad"),
            (None, None),
            if name == "payload_roll" {
                "Payload roll (the plant's IMU): the start-up gate"
            } else {
                "Payload pitch (the plant's IMU): the start-up gate"
            },
        )?;
    }
    let mut team = [RealVar(0); team_out::REALS];
    for (k, (name, unit, doc)) in TEAM_OUTPUTS[..team_out::REALS].iter().enumerate() {
        team[k] = t.real(name, Spec::OUTPUT, 0.0, Some(unit), (None, None), doc)?;
    }
    let flag = |t: &mut VarTable, k: usize| {
        t.boolean(
            TEAM_OUTPUTS[k].0,
            Spec::OUTPUT_DISCRETE,
            false,
            TEAM_OUTPUTS[k].2,
        )
    };
    let flags = [flag(t, team_out::DONE)?, flag(t, team_out::DRIVING)?];
    // In Initialization Mode every output is 0 (false) whatever is set: the commands and the
    // team's figures come from the first step on.
    let outputs_by_name: Vec<String> = t
        .vars()
        .iter()
        .filter(|v| v.causality == fmu::Causality::Output)
        .map(|v| v.name.clone())
        .collect();
    for name in outputs_by_name {
        t.initial_dependencies(&name, &[])?;
    }
    Ok(Vars {
        speed,
        formation_gain,
        compliance,
        heading_gain,
        settle,
        settle_tolerance,
        wait_level,
        law,
        inputs,
        active,
        outputs,
        team_inputs,
        team,
        flags,
    })
}

/// Read `motion.toml`.
pub fn read_config(path: &Path) -> Result<MotionConfig, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let c: MotionConfig = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if c.robots.is_empty() || c.robots.len() > 4096 {
        return Err(format!(
            "{}: {} robots; 1 to 4096 are supported",
            path.display(),
            c.robots.len()
        ));
    }
    Ok(c)
}

/// The model behind `TeamMotion.fmu`.
#[derive(Debug, Clone)]
pub struct TeamMotionFmu {
    cfg: MotionConfig,
    v: Vars,
    model: Option<TeamMotion>,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
}

impl TeamMotionFmu {
    fn write_outputs(&self, s: &mut Store) {
        let n = self.v.outputs.len();
        for (vars, o) in self.v.outputs.iter().zip(self.outputs.chunks_exact(2)) {
            s.set_real(vars[0], o[0]);
            s.set_real(vars[1], o[1]);
        }
        let team = &self.outputs[2 * n..];
        for (v, x) in self.v.team.iter().zip(team) {
            s.set_real(*v, *x);
        }
        s.set_boolean(self.v.flags[0], team[team_out::DONE] != 0.0);
        s.set_boolean(self.v.flags[1], team[team_out::DRIVING] != 0.0);
    }

    fn configured(&self, s: &Store) -> Result<MotionConfig, ModelError> {
        let v = &self.v;
        let mut c = self.cfg.clone();
        c.path.speed = s.real(v.speed);
        c.path.formation_gain = s.real(v.formation_gain);
        c.path.compliance = s.real(v.compliance);
        c.path.heading_gain = s.real(v.heading_gain);
        c.settle = s.real(v.settle);
        c.settle_tolerance_deg = s.real(v.settle_tolerance).to_degrees();
        c.wait_level = s.boolean(v.wait_level);
        c.path.law = match s.integer(v.law) {
            0 => MotionLaw::Rigid,
            1 => MotionLaw::LeaderFollower,
            k => {
                return Err(ModelError::Error(format!(
                    "law = {k}: must be 0 (rigid) or 1 (leader-follower)"
                )));
            }
        };
        Ok(c)
    }
}

impl Model for TeamMotionFmu {
    const IDENTIFIER: &'static str = "TeamMotion";
    type Config = MotionConfig;

    fn config(resources: Option<&Path>) -> Result<MotionConfig, ModelError> {
        let res = resources.ok_or_else(|| {
            ModelError::Error("no resource location: resources/motion.toml is needed".into())
        })?;
        read_config(&res.join("motion.toml")).map_err(ModelError::Error)
    }

    fn meta(c: &MotionConfig) -> ModelMeta {
        ModelMeta {
            model_name: "TeamMotion".into(),
            description: format!(
                "Route following and the team's driving law for {} skid-steer robots carrying one rigid payload (rigid formation: every chassis follows its ball joint; or the paper's leader-follower law). One instance for the team.",
                c.robots.len()
            ),
            default_step: 0.002,
            default_stop: 60.0,
        }
    }

    fn table(c: &MotionConfig) -> Result<VarTable, Error> {
        let mut t = VarTable::new();
        build(&mut t, c)?;
        Ok(t)
    }

    fn new(c: &MotionConfig, _t: &VarTable) -> Result<Self, ModelError> {
        let mut t = VarTable::new();
        let v = build(&mut t, c).map_err(|e| ModelError::Error(e.to_string()))?;
        let n = c.robots.len();
        Ok(Self {
            cfg: c.clone(),
            v,
            model: None,
            inputs: vec![0.0; INPUTS.len() * n + TEAM_INPUTS.len()],
            outputs: vec![0.0; 2 * n + TEAM_OUTPUTS.len()],
        })
    }

    fn initialize(&mut self, s: &mut Store, _t: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        let c = self.configured(s)?;
        self.model = Some(TeamMotion::new(c).map_err(ModelError::Error)?);
        self.outputs.iter_mut().for_each(|o| *o = 0.0);
        self.write_outputs(s);
        Ok(())
    }

    fn do_step(
        &mut self,
        s: &mut Store,
        t: f64,
        h: f64,
        _log: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        let model = self
            .model
            .as_mut()
            .ok_or_else(|| ModelError::Error("not initialised".into()))?;
        let k = INPUTS.len();
        for (i, (vars, act)) in self.v.inputs.iter().zip(&self.v.active).enumerate() {
            let u = &mut self.inputs[k * i..k * (i + 1)];
            for (slot, var) in u.iter_mut().zip(vars) {
                *slot = s.real(*var);
            }
            u[input::ACTIVE] = if s.boolean(*act) { 1.0 } else { 0.0 };
        }
        let team_in = self.inputs.len() - TEAM_INPUTS.len();
        for (slot, var) in self.inputs[team_in..].iter_mut().zip(&self.v.team_inputs) {
            *slot = s.real(*var);
        }
        let stop = model.step(t, h, &self.inputs, &mut self.outputs);
        self.write_outputs(s);
        Ok(match stop {
            None => StepOutcome::Continue,
            Some(reason) => StepOutcome::Terminate(reason),
        })
    }

    fn save(&self, w: &mut Writer) {
        w.bool(self.model.is_some());
        if let Some(m) = &self.model {
            let st = m.state();
            w.u64(st.len() as u64);
            for x in st {
                w.f64(x);
            }
            for x in &self.outputs {
                w.f64(*x);
            }
        }
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), Error> {
        if !r.bool()? {
            self.model = None;
            return Ok(());
        }
        let n = r.u64()? as usize;
        // the allocation's bound (the state's own length, from the model); `set_state`
        // refuses any other length
        if n > TeamMotion::state_len(self.v.inputs.len()) {
            return Err(Error::State(format!(
                "{n} state numbers for {} robots",
                self.v.inputs.len()
            )));
        }
        let mut st = Vec::with_capacity(n);
        for _ in 0..n {
            st.push(r.f64()?);
        }
        let mut outs = vec![0.0; self.outputs.len()];
        for o in &mut outs {
            *o = r.f64()?;
        }
        if self.model.is_none() {
            // saved after initialisation: rebuild from the exported configuration
            self.model = Some(TeamMotion::new(self.cfg.clone()).map_err(Error::State)?);
        }
        self.model
            .as_mut()
            .expect("set")
            .set_state(&st)
            .map_err(Error::State)?;
        self.outputs = outs;
        Ok(())
    }
}

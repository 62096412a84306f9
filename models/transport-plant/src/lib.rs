//! `TransportPlant`: the ODE world behind FMI variables, exported through the `fmu` layer.
//!
//! The number of robots fixes the variable table, so an FMU is exported for one configuration:
//! `resources/plant.toml` (a [`PlantConfig`]). The String parameter `scenario` may name another
//! configuration with the same number of robots: a file in `resources/scenarios/<name>.toml`
//! (built-ins are shipped there), or a path (absolute, or relative to `resources/`).
//!
//! Variables (i = 1..N, structured naming): inputs `robot[i].piston_force` [N, + extends],
//! `robot[i].v` [m/s], `robot[i].omega` [rad/s]; outputs `payload_roll`, `payload_pitch` [rad,
//! the IMU's held samples], `payload_imu_yaw` \[rad\], `payload_roll_rate`, `payload_pitch_rate`,
//! `payload_yaw_rate` [rad/s, body rates, held], `payload_true_roll`, `payload_true_pitch`, `payload_yaw` \[rad\],
//! `payload_x`, `payload_y`, `payload_z` \[m\], `robot[i].piston_length` \[m\],
//! `robot[i].piston_velocity` [m/s], `robot[i].x`, `robot[i].y` \[m\], `robot[i].yaw`,
//! `robot[i].roll`, `robot[i].pitch` \[rad\].
#![warn(missing_docs)]
#![forbid(unsafe_code)]

use fmu::bytes::{Reader, Writer};
use fmu::{
    Error, Log, Model, ModelError, ModelMeta, RealVar, Spec, StepOutcome, Store, StringVar,
    VarTable,
};
use plant_ode::{Plant, PlantConfig, PlantState};
use std::path::{Path, PathBuf};

/// Configuration read at instantiation.
#[derive(Debug, Clone)]
pub struct Config {
    /// The default plant.
    pub plant: PlantConfig,
    /// The unpacked `resources/` folder.
    pub resources: Option<PathBuf>,
}

/// Per-robot inputs: `robot[i].<name>`, unit, description.
const ROBOT_INPUTS: [(&str, &str, &str); 3] = [
    ("piston_force", "N", "Piston force, positive extends"),
    ("v", "m/s", "Body speed command (skid steer)"),
    ("omega", "rad/s", "Yaw rate command (skid steer)"),
];

/// Per-robot outputs: `robot[i].<name>`, unit, description (order of [`output_values`]).
pub const ROBOT_OUTPUTS: [(&str, &str, &str); 26] = [
    ("piston_length", "m", "Piston length"),
    (
        "piston_velocity",
        "m/s",
        "Piston velocity, positive extending",
    ),
    ("x", "m", "Chassis x"),
    ("y", "m", "Chassis y"),
    ("yaw", "rad", "Chassis yaw"),
    ("roll", "rad", "Chassis roll (REP-103, ZYX)"),
    ("pitch", "rad", "Chassis pitch (REP-103, ZYX)"),
    ("vx", "m/s", "Chassis velocity x, world frame"),
    ("vy", "m/s", "Chassis velocity y, world frame"),
    (
        "wheel_left",
        "rad/s",
        "Mean rate of the left wheels, positive forward",
    ),
    (
        "wheel_right",
        "rad/s",
        "Mean rate of the right wheels, positive forward",
    ),
    (
        "coupling_fx",
        "N",
        "Horizontal force of the plate on the payload, x, world frame (ball-joint feedback)",
    ),
    (
        "coupling_fy",
        "N",
        "Horizontal force of the plate on the payload, y, world frame (ball-joint feedback)",
    ),
    (
        "ball_x",
        "m",
        "Ball joint (where the plate holds the payload) x, world frame",
    ),
    ("ball_y", "m", "Ball joint y, world frame"),
    (
        "plate_slide",
        "m",
        "How far the plate has slid from where it started under the payload",
    ),
    (
        "lookahead_h1",
        "m",
        "Look-ahead sensor: ground height (world z) lookahead.distances[0] ahead of the chassis centre along its heading (behind while reversing); held, the last good reading while lookahead_ok = 0",
    ),
    (
        "lookahead_h2",
        "m",
        "Look-ahead sensor: ground height lookahead.distances[1] ahead",
    ),
    (
        "lookahead_h3",
        "m",
        "Look-ahead sensor: ground height lookahead.distances[2] ahead",
    ),
    (
        "lookahead_h4",
        "m",
        "Look-ahead sensor: ground height lookahead.distances[3] ahead",
    ),
    (
        "lookahead_ok",
        "1",
        "1 when the last look-ahead sample was good; 0: no sensor, a dropout, or a ray missed",
    ),
    (
        "piston_load",
        "N",
        "The payload's load on the piston along its axis (ball-joint force feedback on the plate, less the plate's weight); the leveler's load-sharing input",
    ),
    (
        "stage_x",
        "m",
        "Compliant stage deflection x, world frame: where the plate holds the payload less the ball joint (0 without travel; robot.stage_travel bounds it along the chassis' axes)",
    ),
    (
        "stage_y",
        "m",
        "Compliant stage deflection y, world frame (0 without travel)",
    ),
    (
        "lookahead_rise",
        "m",
        "Look-ahead profile: the largest rise of the ground within one wheel radius along the look-ahead line (chassis centre to the farthest look-ahead distance, every 1 cm, noise-free): what a wheel would climb there; held like the heights",
    ),
    (
        "lookahead_rise_at",
        "m",
        "Where that rise tops out, ahead of the chassis centre along the look-ahead line",
    ),
];

/// Payload outputs: name, unit, description (first in [`output_values`]).
pub const PAYLOAD_OUTPUTS: [(&str, &str, &str); 12] = [
    (
        "payload_roll",
        "rad",
        "IMU roll of the payload (held sample)",
    ),
    (
        "payload_pitch",
        "rad",
        "IMU pitch of the payload (held sample)",
    ),
    (
        "payload_imu_yaw",
        "rad",
        "IMU yaw of the payload (held sample)",
    ),
    (
        "payload_roll_rate",
        "rad/s",
        "IMU rate about the payload's x axis (held sample)",
    ),
    (
        "payload_pitch_rate",
        "rad/s",
        "IMU rate about the payload's y axis (held sample)",
    ),
    (
        "payload_yaw_rate",
        "rad/s",
        "IMU rate about the payload's z axis (held sample)",
    ),
    ("payload_true_roll", "rad", "True payload roll"),
    ("payload_true_pitch", "rad", "True payload pitch"),
    ("payload_yaw", "rad", "True payload yaw"),
    ("payload_x", "m", "Payload centre x"),
    ("payload_y", "m", "Payload centre y"),
    ("payload_z", "m", "Payload centre z"),
];

/// Outputs (payload names, or the per-robot name after `robot[i].`) that are 0 in the initial
/// state of every world, whatever the scenario: the world is built level (chassis and payload
/// roll and pitch 0; only the IMU's bias shows), at rest (rates and velocities 0), with the
/// stages undeflected, the plates where they start and no contact force computed yet (the
/// coupling forces need a step). Every other output depends on the `scenario` parameter in
/// Initialization Mode (the declared initial dependencies).
pub const AT_REST_OUTPUTS: [&str; 17] = [
    "payload_roll_rate",
    "payload_pitch_rate",
    "payload_yaw_rate",
    "payload_true_roll",
    "payload_true_pitch",
    "piston_velocity",
    "roll",
    "pitch",
    "vx",
    "vy",
    "wheel_left",
    "wheel_right",
    "plate_slide",
    "coupling_fx",
    "coupling_fy",
    "stage_x",
    "stage_y",
];

/// Index of the first robot's outputs in [`output_values`]; robot `i` (0-based) starts at
/// `ROBOT_BASE + i * ROBOT_STRIDE`.
pub const ROBOT_BASE: usize = PAYLOAD_OUTPUTS.len();
/// Outputs per robot.
pub const ROBOT_STRIDE: usize = ROBOT_OUTPUTS.len();
/// Total number of outputs for `n` robots.
pub const fn output_count(n: usize) -> usize {
    ROBOT_BASE + n * ROBOT_STRIDE
}

/// Positions in the output vector of [`output_values`] (payload part; per-robot offsets are in
/// [`robot_out`]).
pub mod out {
    /// IMU roll, pitch (held) \[rad\].
    pub const IMU_ROLL: usize = 0;
    /// IMU pitch \[rad\].
    pub const IMU_PITCH: usize = 1;
    /// True payload roll \[rad\].
    pub const TRUE_ROLL: usize = 6;
    /// True payload pitch \[rad\].
    pub const TRUE_PITCH: usize = 7;
    /// True payload yaw \[rad\].
    pub const YAW: usize = 8;
    /// Payload centre x \[m\] (y, z follow).
    pub const X: usize = 9;
}

/// Offsets inside one robot's block of outputs (order of [`ROBOT_OUTPUTS`]).
pub mod robot_out {
    /// Piston length \[m\].
    pub const PISTON_LENGTH: usize = 0;
    /// Piston velocity [m/s].
    pub const PISTON_VELOCITY: usize = 1;
    /// Chassis x \[m\].
    pub const X: usize = 2;
    /// Chassis y \[m\].
    pub const Y: usize = 3;
    /// Chassis yaw \[rad\].
    pub const YAW: usize = 4;
    /// Chassis roll \[rad\].
    pub const ROLL: usize = 5;
    /// Chassis pitch \[rad\].
    pub const PITCH: usize = 6;
    /// Chassis velocity x [m/s], world frame (y follows).
    pub const VX: usize = 7;
    /// Chassis velocity y [m/s], world frame.
    pub const VY: usize = 8;
    /// Left wheels' rate [rad/s].
    pub const WHEEL_LEFT: usize = 9;
    /// Right wheels' rate [rad/s].
    pub const WHEEL_RIGHT: usize = 10;
    /// Coupling force x \[N\], world frame.
    pub const COUPLING_FX: usize = 11;
    /// Coupling force y \[N\], world frame.
    pub const COUPLING_FY: usize = 12;
    /// Ball joint x \[m\], world frame.
    pub const BALL_X: usize = 13;
    /// Ball joint y \[m\], world frame.
    pub const BALL_Y: usize = 14;
    /// Plate slide \[m\].
    pub const PLATE_SLIDE: usize = 15;
    /// First look-ahead height \[m\] (`plant_ode::LOOKAHEAD_POINTS` of them follow in order).
    pub const LOOKAHEAD: usize = 16;
    /// Look-ahead sample good (0/1).
    pub const LOOKAHEAD_OK: usize = 20;
    /// The payload's load on the piston \[N\].
    pub const PISTON_LOAD: usize = 21;
    /// Stage deflection x \[m\], world frame (y follows).
    pub const STAGE_X: usize = 22;
    /// Look-ahead profile's rise \[m\] (where it tops out follows).
    pub const LOOKAHEAD_RISE: usize = 24;
}

/// Per-robot input names, `robot[i].<name>` (order of the FMU's inputs).
pub const ROBOT_INPUT_NAMES: [&str; 3] = [ROBOT_INPUTS[0].0, ROBOT_INPUTS[1].0, ROBOT_INPUTS[2].0];

/// The structured name of robot `i`'s (1-based) variable `name`: `robot[i].name`.
pub fn robot_var(i: usize, name: &str) -> String {
    format!("robot[{i}].{name}")
}

/// Names of all outputs for `n` robots, in the order of [`output_values`].
pub fn output_names(n: usize) -> Vec<String> {
    let mut v: Vec<String> = PAYLOAD_OUTPUTS.iter().map(|o| o.0.to_string()).collect();
    for i in 1..=n {
        v.extend(ROBOT_OUTPUTS.iter().map(|o| format!("robot[{i}].{}", o.0)));
    }
    v
}

/// The plant's current outputs, in the order of [`output_names`]. The FMU, the master's FMU
/// plant block and `levelsim plant` all use this one list.
pub fn output_values(p: &Plant, out: &mut Vec<f64>) {
    out.clear();
    let (r, q) = p.imu();
    let [iy, wr, wp, wy] = p.imu_yaw_and_rates();
    let (tr, tp, ty) = p.payload_orientation();
    let pos = p.payload_position();
    out.extend_from_slice(&[r, q, iy, wr, wp, wy, tr, tp, ty, pos[0], pos[1], pos[2]]);
    for i in 0..p.robot_count() {
        let s = p.robot(i);
        out.extend_from_slice(&[
            s.piston_length,
            s.piston_velocity,
            s.x,
            s.y,
            s.yaw,
            s.roll,
            s.pitch,
            s.vx,
            s.vy,
            s.wheel_left,
            s.wheel_right,
            s.coupling_fx,
            s.coupling_fy,
            s.ball_x,
            s.ball_y,
            s.plate_slide,
        ]);
        out.extend(s.lookahead);
        out.push(if s.lookahead_ok { 1.0 } else { 0.0 });
        out.push(s.piston_load);
        out.extend(s.stage);
        out.push(s.lookahead_rise);
        out.push(s.lookahead_rise_at);
    }
}

#[derive(Debug, Clone)]
struct Vars {
    scenario: StringVar,
    /// Per robot: piston_force, v, omega.
    inputs: Vec<[RealVar; 3]>,
    /// All outputs, in the order of [`output_values`].
    outputs: Vec<RealVar>,
}

/// `robot[i].piston_force`'s start value: the force of a team standing on its ground, so that
/// the FMU loaded alone with nothing set stays at its operating point \[N\]. With pistons that
/// start on their bottom stops (`initial_length = 0`, every built-in) that is 0: the stops
/// carry the payload (a force would lift it, since the actuator is a speed-limited motor that
/// moves whenever it pushes harder than its load). With pistons that start extended, it is each
/// robot's static share of the payload's weight ([`controller::shares`]: the lever rule for 3,
/// minimum norm for more) plus its plate, rod and stage carriages, which holds them where
/// they start (0 for a team without shares: collinear).
pub fn standing_forces(c: &PlantConfig) -> Vec<f64> {
    if c.initial_length <= 0.0 {
        return vec![0.0; c.robots.len()];
    }
    let g = c.physics.gravity;
    let own = (c.robot.plate_mass + c.robot.rod_mass + c.robot.stage_carriages_mass()) * g;
    match controller::shares(&c.robots, [0.0, 0.0], c.payload.mass * g, 0.0) {
        Ok(s) => s.into_iter().map(|x| x + own).collect(),
        Err(_) => vec![0.0; c.robots.len()],
    }
}

fn build(t: &mut VarTable, c: &PlantConfig) -> Result<Vars, Error> {
    let n = c.robots.len();
    let standing = standing_forces(c);
    let f = (None, None);
    let scenario = t.string("scenario", Spec::PARAMETER, "", "Plant configuration: \"\" = resources/plant.toml; a name in resources/scenarios/; or a .toml path (same robot count)")?;
    let mut inputs = Vec::new();
    let mut robot_outputs = Vec::new();
    for i in 1..=n {
        let mut ins = [RealVar(0); 3];
        for (k, (name, unit, desc)) in ROBOT_INPUTS.iter().enumerate() {
            ins[k] = t.real(
                &format!("robot[{i}].{name}"),
                Spec::INPUT,
                if k == 0 { standing[i - 1] } else { 0.0 },
                Some(unit),
                f,
                desc,
            )?;
        }
        inputs.push(ins);
        for (name, unit, desc) in ROBOT_OUTPUTS {
            robot_outputs.push(t.real(
                &format!("robot[{i}].{name}"),
                Spec::OUTPUT,
                0.0,
                Some(unit),
                f,
                desc,
            )?);
        }
    }
    let mut outputs = Vec::new();
    for (name, unit, desc) in PAYLOAD_OUTPUTS {
        outputs.push(t.real(name, Spec::OUTPUT, 0.0, Some(unit), f, desc)?);
    }
    outputs.extend(robot_outputs);
    // In Initialization Mode the world is built from the `scenario` named (`initialize`): every
    // output of where things are depends on it; the rates start at 0 in every world (it starts
    // at rest), and no input acts before the first step.
    for name in output_names(n) {
        let short = name.rsplit('.').next().unwrap_or(&name);
        let deps: &[&str] = if AT_REST_OUTPUTS.contains(&short) {
            &[]
        } else {
            &["scenario"]
        };
        t.initial_dependencies(&name, deps)?;
    }
    Ok(Vars {
        scenario,
        inputs,
        outputs,
    })
}

/// The model behind `TransportPlant.fmu`.
pub struct TransportPlant {
    cfg: Config,
    v: Vars,
    plant: Option<Plant>,
    scenario: String,
    scratch: Vec<f64>,
}

/// Parse a plant configuration file.
pub fn read_config(path: &Path) -> Result<PlantConfig, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

impl TransportPlant {
    fn write_outputs(&mut self, s: &mut Store) {
        let Some(p) = &self.plant else { return };
        output_values(p, &mut self.scratch);
        for (v, x) in self.v.outputs.iter().zip(&self.scratch) {
            s.set_real(*v, *x);
        }
    }

    fn resolve(&self, name: &str) -> Result<PlantConfig, String> {
        if name.is_empty() {
            return Ok(self.cfg.plant.clone());
        }
        let res = self.cfg.resources.clone().unwrap_or_default();
        let named = res.join("scenarios").join(format!("{name}.toml"));
        let path = if named.is_file() {
            named
        } else if Path::new(name).is_absolute() {
            PathBuf::from(name)
        } else {
            res.join(name)
        };
        read_config(&path)
    }
}

impl Model for TransportPlant {
    const IDENTIFIER: &'static str = "TransportPlant";
    type Config = Config;

    fn config(resources: Option<&Path>) -> Result<Config, ModelError> {
        let res = resources.ok_or_else(|| {
            ModelError::Error("no resource location: resources/plant.toml is needed".into())
        })?;
        let plant = read_config(&res.join("plant.toml")).map_err(ModelError::Error)?;
        Ok(Config {
            plant,
            resources: Some(res.to_path_buf()),
        })
    }

    fn meta(c: &Config) -> ModelMeta {
        ModelMeta {
            model_name: "TransportPlant".into(),
            description: format!(
                "ODE world of the payload-leveling experiment: {} skid-steer robots with pistons and ball-jointed plates carrying a rigid payload; IMU on the payload",
                c.plant.robots.len()
            ),
            default_step: c.plant.physics.step,
            default_stop: 60.0,
        }
    }

    fn table(c: &Config) -> Result<VarTable, Error> {
        let mut t = VarTable::new();
        build(&mut t, &c.plant)?;
        Ok(t)
    }

    fn new(c: &Config, _t: &VarTable) -> Result<Self, ModelError> {
        let mut t = VarTable::new();
        let v = build(&mut t, &c.plant).map_err(|e| ModelError::Error(e.to_string()))?;
        Ok(Self {
            cfg: c.clone(),
            v,
            plant: None,
            scenario: String::new(),
            scratch: Vec::new(),
        })
    }

    fn initialize(
        &mut self,
        s: &mut Store,
        _time: f64,
        _log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        let name = s.string(self.v.scenario).to_string();
        let cfg = self.resolve(&name).map_err(ModelError::Error)?;
        if cfg.robots.len() != self.v.inputs.len() {
            return Err(ModelError::Error(format!(
                "scenario `{name}` has {} robots; this FMU was exported for {}",
                cfg.robots.len(),
                self.v.inputs.len()
            )));
        }
        let base = self.cfg.resources.clone();
        let plant =
            Plant::new(cfg, base.as_deref()).map_err(|e| ModelError::Error(e.to_string()))?;
        self.plant = Some(plant);
        self.scenario = name;
        self.write_outputs(s);
        Ok(())
    }

    fn do_step(
        &mut self,
        s: &mut Store,
        t: f64,
        h: f64,
        log: &mut dyn Log,
    ) -> Result<StepOutcome, ModelError> {
        let plant = self
            .plant
            .as_mut()
            .ok_or_else(|| ModelError::Error("not initialised".into()))?;
        let dt = plant.config().physics.step;
        let n = plant_ode::physics_steps(h, dt).map_err(|_| {
            ModelError::Discard(format!(
                "communicationStepSize {h} s must be a multiple of the physics step {dt} s \
                 (within {} of a step; a sliver below that is taken as no step)",
                plant_ode::GRID_TOLERANCE
            ))
        })?;
        if n == 0 {
            // a drifting master clock's remainder: time moves on, the physics does not
            log.event(&format!(
                "step of {h} s from t = {t} s is a sliver of the physics step {dt} s: accepted, the physics does not advance"
            ));
            return Ok(StepOutcome::Continue);
        }
        for (i, [f, v, w]) in self.v.inputs.iter().enumerate() {
            plant.set_inputs(i, s.real(*f), s.real(*v), s.real(*w));
        }
        let r = plant.step(h);
        self.write_outputs(s);
        Ok(match r {
            Ok(()) => StepOutcome::Continue,
            Err(f) => StepOutcome::Terminate(f.to_string()),
        })
    }

    fn save(&self, w: &mut Writer) {
        w.bool(self.plant.is_some());
        w.str(&self.scenario);
        if let Some(p) = &self.plant {
            write_state(&p.save(), w);
        }
    }

    fn restore(&mut self, r: &mut Reader<'_>) -> Result<(), Error> {
        let built = r.bool()?;
        let name = r.str()?.to_string();
        if built {
            if self.plant.is_none() || name != self.scenario {
                // Saved after initialisation: rebuild the same world, then load its state.
                let cfg = self.resolve(&name).map_err(Error::State)?;
                self.plant = Some(
                    Plant::new(cfg, self.cfg.resources.as_deref())
                        .map_err(|e| Error::State(e.to_string()))?,
                );
                self.scenario = name;
            }
            let bodies = self.plant.as_ref().expect("set").body_count();
            let st = read_state(r, self.v.inputs.len(), bodies)?;
            self.plant
                .as_mut()
                .expect("set")
                .restore(&st)
                .map_err(|e| Error::State(e.to_string()))?;
        } else {
            self.plant = None;
        }
        Ok(())
    }
}

/// Serialise a [`PlantState`] (the FMU state's model section).
fn write_state(st: &PlantState, w: &mut Writer) {
    w.u64(st.steps);
    for x in st.imu_held.iter().chain(&st.imu_extra) {
        w.f64(*x);
    }
    w.u64(st.imu_rng);
    w.u64(st.ode_seed);
    w.u64(st.bodies.len() as u64);
    for b in &st.bodies {
        for x in b {
            w.f64(*x);
        }
    }
    for i in &st.inputs {
        for x in i {
            w.f64(*x);
        }
    }
    for l in &st.locked {
        w.f64(l.unwrap_or(f64::NAN));
    }
    for l in &st.stage_lock {
        let [x, y] = l.unwrap_or([f64::NAN; 2]);
        w.f64(x);
        w.f64(y);
    }
    for c in &st.coupling {
        for x in c {
            w.f64(*x);
        }
    }
    for (h, ok) in &st.lookahead {
        for x in h {
            w.f64(*x);
        }
        w.bool(*ok);
    }
    for r in &st.lookahead_rise {
        w.f64(r[0]);
        w.f64(r[1]);
    }
    w.u64(st.lookahead_rng);
    w.u64(st.touching.len() as u64);
    for &(a, b) in &st.touching {
        w.u64(a as u64);
        w.u64(b as u64);
    }
    w.u64(st.devices.len() as u64);
    for x in &st.devices {
        w.f64(*x);
    }
    w.u64(st.link_rng);
    w.u64(st.command_rng);
}

/// Read what [`write_state`] wrote for a plant of `robots` robots and `bodies` bodies.
fn read_state(r: &mut Reader<'_>, robots: usize, bodies: usize) -> Result<PlantState, Error> {
    let steps = r.u64()?;
    let imu_held = [r.f64()?, r.f64()?];
    let imu_extra = [r.f64()?, r.f64()?, r.f64()?, r.f64()?];
    let imu_rng = r.u64()?;
    let ode_seed = r.u64()?;
    let n = r.u64()? as usize;
    // the plant's own count (7 bodies per robot with wheel bodies, 3 with ray wheels, + the
    // payload)
    if n != bodies {
        return Err(Error::State(format!(
            "{n} bodies; this plant of {robots} robots has {bodies}"
        )));
    }
    let mut bodies = Vec::with_capacity(n);
    for _ in 0..n {
        let mut s = [0.0; 13];
        for x in &mut s {
            *x = r.f64()?;
        }
        bodies.push(s);
    }
    let mut inputs = Vec::with_capacity(robots);
    for _ in 0..robots {
        inputs.push([r.f64()?, r.f64()?, r.f64()?]);
    }
    let mut locked = Vec::with_capacity(robots);
    for _ in 0..robots {
        let l = r.f64()?;
        locked.push((!l.is_nan()).then_some(l));
    }
    let mut stage_lock = Vec::with_capacity(robots);
    for _ in 0..robots {
        let (x, y) = (r.f64()?, r.f64()?);
        // released (both NaN) or held at finite deflections
        if x.is_nan() != y.is_nan() || x.is_infinite() || y.is_infinite() {
            return Err(Error::State(format!(
                "a stage brake held at ({x}, {y}): both finite or both NaN expected"
            )));
        }
        stage_lock.push((!x.is_nan()).then_some([x, y]));
    }
    let mut coupling = Vec::with_capacity(robots);
    for _ in 0..robots {
        coupling.push([r.f64()?, r.f64()?, r.f64()?]);
    }
    let mut lookahead = Vec::with_capacity(robots);
    for _ in 0..robots {
        let mut h = [0.0; plant_ode::LOOKAHEAD_POINTS];
        for x in &mut h {
            *x = r.f64()?;
        }
        lookahead.push((h, r.bool()?));
    }
    let mut lookahead_rise = Vec::with_capacity(robots);
    for _ in 0..robots {
        lookahead_rise.push([r.f64()?, r.f64()?]);
    }
    let lookahead_rng = r.u64()?;
    let nt = r.u64()? as usize;
    let mut touching = Vec::new();
    for _ in 0..nt.min(1 << 16) {
        touching.push((r.u64()? as usize, r.u64()? as usize));
    }
    // the IMU device's and the drives' numbers (bounded: queues of up to two seconds at
    // 4 kHz per robot and the IMU's)
    let nd = r.u64()? as usize;
    if nd > (robots + 1) * 32768 {
        return Err(Error::State(format!(
            "{nd} device numbers; at most {} for {robots} robots",
            (robots + 1) * 32768
        )));
    }
    let mut devices = Vec::with_capacity(nd);
    for _ in 0..nd {
        devices.push(r.f64()?);
    }
    let link_rng = r.u64()?;
    let command_rng = r.u64()?;
    Ok(PlantState {
        steps,
        imu_held,
        imu_extra,
        imu_rng,
        ode_seed,
        bodies,
        inputs,
        locked,
        stage_lock,
        coupling,
        lookahead,
        lookahead_rise,
        lookahead_rng,
        touching,
        devices,
        link_rng,
        command_rng,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use plant_ode::Terrain;

    /// The paper's three robots on flat ground at the default preset, the users' default
    /// stage and its brake, pistons extended.
    fn config() -> PlantConfig {
        let &(_, step, iterations, sor) = plant_ode::config::PRESETS
            .iter()
            .find(|p| p.0 == "default")
            .unwrap();
        PlantConfig {
            terrain: Terrain::Flat.into(),
            robots: vec![[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]],
            robot: Default::default(),
            payload: Default::default(),
            imu: Default::default(),
            actuator: Default::default(),
            lookahead: Default::default(),
            physics: plant_ode::PhysicsSpec {
                step,
                iterations,
                sor,
                ..Default::default()
            },
            start: [0.0, 0.0, 0.0],
            initial_length: 0.125,
            faults: Default::default(),
            limits: Default::default(),
        }
    }

    /// The output names and the values are one list: as many, in one order, for any team.
    #[test]
    fn output_names_and_values_have_one_layout() {
        for n in [3usize, 4, 6] {
            let mut c = config();
            c.robots = (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    [0.8 * a.cos(), 0.8 * a.sin()]
                })
                .collect();
            let plant = Plant::new(c, None).unwrap();
            let names = output_names(n);
            let mut values = Vec::new();
            output_values(&plant, &mut values);
            assert_eq!(names.len(), output_count(n));
            assert_eq!(values.len(), names.len(), "{n} robots");
            assert_eq!(names[ROBOT_BASE], robot_var(1, ROBOT_OUTPUTS[0].0));
            assert_eq!(
                names[ROBOT_BASE + (n - 1) * ROBOT_STRIDE],
                robot_var(n, ROBOT_OUTPUTS[0].0)
            );
            // the rest outputs: every one named, and 0 on a plant built level and at rest
            for r in AT_REST_OUTPUTS {
                let hits: Vec<usize> = names
                    .iter()
                    .enumerate()
                    .filter(|(_, x)| *x == r || x.ends_with(&format!("].{r}")))
                    .map(|(k, _)| k)
                    .collect();
                assert!(!hits.is_empty(), "{r} is not an output");
                for k in hits {
                    assert_eq!(values[k], 0.0, "{} at rest", names[k]);
                }
            }
        }
    }

    /// The standing forces: 0 on the bottom stops; extended, each robot's share of the weight
    /// plus what it carries of its own (the shares sum to the payload's weight); 0 for a team
    /// on one line (no shares).
    #[test]
    fn standing_forces_are_the_shares_plus_the_robots_own_weight() {
        let mut c = config();
        c.initial_length = 0.0;
        assert_eq!(standing_forces(&c), vec![0.0; 3]);
        let c = config();
        let g = c.physics.gravity;
        let own = (c.robot.plate_mass + c.robot.rod_mass + c.robot.stage_carriages_mass()) * g;
        let f = standing_forces(&c);
        let w = c.payload.mass * g;
        let sum: f64 = f.iter().map(|x| x - own).sum();
        assert!((sum - w).abs() < 1e-9 * w, "{f:?}");
        // the lever rule for the paper's triangle: robot 3 at (0.5, 0.5) carries half
        assert!((f[2] - own - 0.5 * w).abs() < 1e-9 * w, "{f:?}");
        let mut line = config();
        line.robots = vec![[-0.6, 0.0], [0.0, 0.0], [0.6, 0.0]];
        assert_eq!(standing_forces(&line), vec![0.0; 3]);
    }

    /// The FMU state's model section round-trips bit for bit with the brake holding some
    /// stages and not others; a brake half held, a wrong body count and a cut-short section
    /// are refused.
    #[test]
    fn the_plant_state_round_trips_and_broken_ones_are_refused() {
        let c = config();
        let mut plant = Plant::new(c, None).unwrap();
        for k in 0..50 {
            for i in 0..3 {
                // robot 1 drives (its brake released: its plate carries the payload by step
                // 50), the others stand (braked)
                let v = if i == 0 { 0.05 } else { 0.0 };
                plant.set_inputs(i, 20.0 + k as f64 * 0.1, v, 0.0);
            }
            plant.step(0.002).unwrap();
        }
        let st = plant.save();
        assert!(st.stage_lock[0].is_none() && st.stage_lock[1].is_some());
        let mut w = Writer::default();
        write_state(&st, &mut w);
        let bodies = st.bodies.len();
        let back = read_state(&mut Reader::new(&w.buf), 3, bodies).unwrap();
        let mut w2 = Writer::default();
        write_state(&back, &mut w2);
        assert_eq!(w.buf, w2.buf);
        assert_eq!(back, st);
        // a wrong body count
        let e = read_state(&mut Reader::new(&w.buf), 3, bodies + 1).unwrap_err();
        assert!(e.to_string().contains("bodies"), "{e}");
        // a brake held on one axis and released on the other
        let mut half = st.clone();
        half.stage_lock[1] = Some([0.01, f64::NAN]);
        let mut w3 = Writer::default();
        write_state(&half, &mut w3);
        let e = read_state(&mut Reader::new(&w3.buf), 3, bodies).unwrap_err();
        assert!(e.to_string().contains("stage brake held at"), "{e}");
        // cut short
        assert!(read_state(&mut Reader::new(&w.buf[..w.buf.len() / 2]), 3, bodies).is_err());
    }
}

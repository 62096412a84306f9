//! The blocks the master wires together. A block has named input and output ports, named after
//! the FMU variables they stand for (`robot[2].piston_force`, `payload_roll`, ...), and holds
//! one `f64` per port (Booleans as 0 / 1). The master ([`crate::sim`]) copies outputs to inputs
//! along the connections of [`crate::wiring`] and steps the blocks; it knows nothing else about
//! them.
//!
//! Adapters, one file each: [`plant_native`] (plant-ode linked in), [`plant_fmu`]
//! (TransportPlant.fmu), [`leveler_fmu`] (PayloadLeveler.fmu), [`leveler_lib`] (the same model
//! as a library), [`motion`] (route following and formation, from `controller`). [`factory`]
//! makes them for a scenario, opening or exporting the FMUs; [`params`] maps a scenario to the
//! PayloadLeveler parameters; [`calls`] is the FMI 2 interface an FMU block steps its instance
//! through (in this process or in a host process, [`isolate`]).

pub mod calls;
pub mod contract;
pub mod factory;
pub mod isolate;
pub mod leveler_external;
pub mod leveler_fmu;
pub mod leveler_lib;
pub mod motion;
pub mod motion_fmu;
pub mod params;
pub mod plant_fmu;
pub mod plant_native;

use crate::Error;
use plant_ode::RobotSensors;
use transport_plant::{ROBOT_BASE, ROBOT_STRIDE, out, robot_out};

/// What a step reports.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Go on.
    Continue,
    /// The block stopped the run (a plant fault), with the reason.
    Stop(String),
}

/// A block's name and ports: the names, and one value per port.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ports {
    /// Its name in the diagram (`plant`, `robot1`, `motion`): the SSP component name.
    pub name: String,
    /// Input port names, in the order of `inputs`.
    pub input_names: Vec<String>,
    /// Output port names, in the order of `outputs`.
    pub output_names: Vec<String>,
    /// Input values (written by the master before each step).
    pub inputs: Vec<f64>,
    /// Output values at the current time.
    pub outputs: Vec<f64>,
}

impl Ports {
    /// Ports named `inputs` and `outputs`, all values 0.
    pub fn new(name: &str, inputs: Vec<String>, outputs: Vec<String>) -> Self {
        Self {
            name: name.to_string(),
            inputs: vec![0.0; inputs.len()],
            outputs: vec![0.0; outputs.len()],
            input_names: inputs,
            output_names: outputs,
        }
    }
}

/// One block of the diagram.
pub trait Block: Send {
    /// Name and ports.
    fn ports(&self) -> &Ports;
    /// Name and ports, to write inputs.
    fn ports_mut(&mut self) -> &mut Ports;
    /// Direct feed-through: the outputs at `t` are a function of the inputs at `t` (the motion
    /// law). Such blocks are evaluated before the stepped ones, and their outputs count as
    /// values at `t` in either exchange order.
    fn feedthrough(&self) -> bool {
        false
    }
    /// Step `[t, t + h]` on the current inputs; afterwards the outputs are the values at
    /// `t + h`.
    fn step(&mut self, t: f64, h: f64) -> Result<Status, Error>;
    /// Initialization Mode: per output port, the input ports its initial value depends on
    /// (`None`: not declared, so on every input, as FMI reads a missing `dependencies`). The
    /// default: on none (a block without an initialization mode, whose outputs at
    /// construction are its initial ones whatever its inputs).
    fn initial_dependencies(&self) -> Vec<Option<Vec<usize>>> {
        vec![Some(Vec::new()); self.ports().outputs.len()]
    }
    /// Initialization Mode: hand the current input ports to the model and read its initial
    /// outputs into the output ports ([`crate::sim::Diagram`] calls it in the order of the
    /// declared dependencies). The default does nothing.
    fn update_initial(&mut self) -> Result<(), Error> {
        Ok(())
    }
    /// Leave Initialization Mode (after the last [`Block::update_initial`]); the output
    /// ports are then the values at the start time. The default does nothing.
    fn exit_initialization(&mut self) -> Result<(), Error> {
        Ok(())
    }
    /// What the block runs, for the run's summary and metrics (the controller's file,
    /// standard, topology, isolation); `None`: nothing worth naming.
    fn describe(&self) -> Option<String> {
        None
    }
    /// This block as a leveler driven from outside ([`leveler_external::ExternalLeveler`]),
    /// if it is one.
    fn as_external(&mut self) -> Option<&mut leveler_external::ExternalLeveler> {
        None
    }
    /// Warnings about the block made when it was built (a scenario's feature the model cannot
    /// take); empty by default.
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Port names of a block: `names` as owned strings.
pub fn ports<S: AsRef<str>>(names: impl IntoIterator<Item = S>) -> Vec<String> {
    names.into_iter().map(|s| s.as_ref().to_string()).collect()
}

/// Plant outputs at the current time (decoded from the plant block's outputs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlantOutputs {
    /// IMU roll, pitch \[rad\] (held samples).
    pub imu: (f64, f64),
    /// True payload roll, pitch, yaw \[rad\] (world frame, ZYX).
    pub payload_rpy: (f64, f64, f64),
    /// Payload centre \[m\], world frame.
    pub payload_pos: [f64; 3],
    /// Per robot.
    pub robots: Vec<RobotSensors>,
}

impl PlantOutputs {
    /// Fill from the plant block's outputs (the layout of `transport_plant::output_values`).
    pub fn decode(&mut self, o: &[f64]) {
        let n = (o.len() - ROBOT_BASE) / ROBOT_STRIDE;
        self.imu = (o[out::IMU_ROLL], o[out::IMU_PITCH]);
        self.payload_rpy = (o[out::TRUE_ROLL], o[out::TRUE_PITCH], o[out::YAW]);
        self.payload_pos = [o[out::X], o[out::X + 1], o[out::X + 2]];
        self.robots.resize(n, RobotSensors::default());
        for (i, r) in self.robots.iter_mut().enumerate() {
            let b = &o[ROBOT_BASE + ROBOT_STRIDE * i..ROBOT_BASE + ROBOT_STRIDE * (i + 1)];
            *r = RobotSensors {
                piston_length: b[robot_out::PISTON_LENGTH],
                piston_velocity: b[robot_out::PISTON_VELOCITY],
                x: b[robot_out::X],
                y: b[robot_out::Y],
                yaw: b[robot_out::YAW],
                roll: b[robot_out::ROLL],
                pitch: b[robot_out::PITCH],
                vx: b[robot_out::VX],
                vy: b[robot_out::VY],
                wheel_left: b[robot_out::WHEEL_LEFT],
                wheel_right: b[robot_out::WHEEL_RIGHT],
                coupling_fx: b[robot_out::COUPLING_FX],
                coupling_fy: b[robot_out::COUPLING_FY],
                ball_x: b[robot_out::BALL_X],
                ball_y: b[robot_out::BALL_Y],
                plate_slide: b[robot_out::PLATE_SLIDE],
                lookahead: std::array::from_fn(|k| b[robot_out::LOOKAHEAD + k]),
                lookahead_ok: b[robot_out::LOOKAHEAD_OK] != 0.0,
                piston_load: b[robot_out::PISTON_LOAD],
                stage: [b[robot_out::STAGE_X], b[robot_out::STAGE_X + 1]],
                lookahead_rise: b[robot_out::LOOKAHEAD_RISE],
                lookahead_rise_at: b[robot_out::LOOKAHEAD_RISE + 1],
            };
        }
    }
}

/// The motion block's outputs, decoded.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MotionOutputs {
    /// Per robot: commanded speed [m/s] and yaw rate [rad/s].
    pub cmd: Vec<(f64, f64)>,
    /// The team's progress along the route \[m\].
    pub progress_m: f64,
    /// The reference's progress \[m\].
    pub reference_m: f64,
    /// The reference's speed [m/s].
    pub speed: f64,
    /// The route's planned speed at the team's progress [m/s].
    pub planned_speed: f64,
    /// Largest distance of a robot from its slot on the estimated payload \[m\].
    pub formation_error_m: f64,
    /// Preview: roll and pitch rate the ground ahead is about to cause [rad/s].
    pub preview_rate: (f64, f64),
    /// Every look-ahead sample good (the preview is on).
    pub preview_ok: bool,
    /// The governor's speed cap [m/s].
    pub governor_speed: f64,
    /// What the governor limits: 0 nothing, 1 a piston's rate, 2 the stroke ahead.
    pub governor_limit: u8,
    /// The team reached the route's end.
    pub done: bool,
    /// The team is told to drive.
    pub driving: bool,
}

impl MotionOutputs {
    /// Fill from the motion block's outputs (`robot[i].v`, `robot[i].omega`, then
    /// [`team_motion::TEAM_OUTPUTS`]).
    pub fn decode(&mut self, o: &[f64]) {
        use team_motion::team_out as t;
        let n = (o.len() - team_motion::TEAM_OUTPUTS.len()) / 2;
        self.cmd.clear();
        self.cmd
            .extend(o[..2 * n].chunks_exact(2).map(|c| (c[0], c[1])));
        let b = &o[2 * n..];
        self.progress_m = b[t::PROGRESS];
        self.reference_m = b[t::REFERENCE];
        self.speed = b[t::SPEED];
        self.planned_speed = b[t::PLANNED_SPEED];
        self.formation_error_m = b[t::FORMATION_ERROR];
        self.preview_rate = (b[t::PREVIEW_ROLL_RATE], b[t::PREVIEW_PITCH_RATE]);
        self.preview_ok = b[t::PREVIEW_OK] != 0.0;
        self.governor_speed = b[t::GOVERNOR_SPEED];
        self.governor_limit = b[t::GOVERNOR_LIMIT] as u8;
        self.done = b[t::DONE] != 0.0;
        self.driving = b[t::DRIVING] != 0.0;
    }
}

/// One controller's outputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LevelerOutputs {
    /// Force \[N\].
    pub force: f64,
    /// Target \[m\].
    pub target: f64,
    /// Target clamped.
    pub saturated: bool,
    /// Start-up done.
    pub active: bool,
}

impl LevelerOutputs {
    /// From a leveler block's outputs (the order of [`leveler_ports`]).
    pub fn decode(o: &[f64]) -> Self {
        Self {
            force: o[0],
            target: o[1],
            saturated: o[2] != 0.0,
            active: o[3] != 0.0,
        }
    }
}

/// A leveler block's ports: inputs `payload_leveler::INPUTS`; outputs the Real outputs, then
/// the Boolean ones.
pub fn leveler_ports(name: &str) -> Ports {
    Ports::new(
        name,
        ports(payload_leveler::INPUTS),
        ports(
            payload_leveler::REAL_OUTPUTS
                .iter()
                .chain(&payload_leveler::BOOLEAN_OUTPUTS),
        ),
    )
}

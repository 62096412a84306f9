//! The master: one plant block and one PayloadLeveler block per robot, wired plant -> IMU ->
//! controllers -> piston forces -> plant, stepped with a fixed communication step.
//!
//! # Order of exchange in one step `[t, t + h]`
//! - Gauss-Seidel (default): read plant outputs `y(t)`; compute formation commands; set them
//!   and `y(t)` into every controller; step the controllers over `[t, t + h]`; read their forces
//!   `u`; set `u` into the plant; step the plant over `[t, t + h]`.
//! - Jacobi: as above, but the plant gets the forces the controllers produced in the previous
//!   step (all blocks step on the outputs of `t`).
//!
//! ```no_run
//! use levelsim::scenario::Scenario;
//! use levelsim::sim::{Options, Simulation};
//! let scenario = Scenario::load("tilt-5-0").unwrap();
//! let mut sim = Simulation::new(scenario, &Options::default()).unwrap();
//! sim.run_until(2.0).unwrap();
//! println!("payload roll {:.3} rad", sim.plant_outputs().payload_rpy.0);
//! ```

use crate::Error;
use crate::importer::{Fmu, Instance};
use crate::scenario::{ControllerImpl, Exchange, Mode, PlantImpl, Scenario};
use controller::formation::{FormationLaw, Pose};
use fmu::{Model, Store, VarTable};
use modeldescription::VarType;
use payload_leveler::PayloadLeveler;
use plant_ode::{Plant, RobotSensors};
use std::path::PathBuf;
use std::sync::Arc;

/// Where blocks come from.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Folder with `PayloadLeveler.fmu` / `TransportPlant.fmu`; default: export them to a
    /// temporary folder from the libraries next to this executable.
    pub fmu_dir: Option<PathBuf>,
    /// Override the scenario's plant implementation.
    pub plant: Option<PlantImpl>,
    /// Override the scenario's controller implementation.
    pub controller: Option<ControllerImpl>,
    /// Override the exchange order.
    pub exchange: Option<Exchange>,
}

/// Plant outputs at the current time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlantOutputs {
    /// IMU roll, pitch [rad] (held samples).
    pub imu: (f64, f64),
    /// True payload roll, pitch, yaw [rad].
    pub payload_rpy: (f64, f64, f64),
    /// Payload centre [m].
    pub payload_pos: [f64; 3],
    /// Per robot.
    pub robots: Vec<RobotSensors>,
}

/// Controller inputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LevelerInputs {
    /// IMU roll [rad].
    pub roll: f64,
    /// IMU pitch [rad].
    pub pitch: f64,
    /// Piston length [m].
    pub length: f64,
    /// Piston velocity [m/s].
    pub velocity: f64,
    /// Desired roll [rad].
    pub target_roll: f64,
    /// Desired pitch [rad].
    pub target_pitch: f64,
}

/// Controller outputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LevelerOutputs {
    /// Force [N].
    pub force: f64,
    /// Target [m].
    pub target: f64,
    /// Target clamped.
    pub saturated: bool,
    /// Start-up done.
    pub active: bool,
}

/// A plant block.
pub trait PlantBlock: Send {
    /// Set robot `i`'s inputs.
    fn set_inputs(&mut self, i: usize, force: f64, v: f64, omega: f64) -> Result<(), Error>;
    /// Step `[t, t + h]`; `Ok(Some(reason))` if the plant stopped (fault).
    fn step(&mut self, t: f64, h: f64) -> Result<Option<String>, Error>;
    /// Current outputs.
    fn outputs(&mut self) -> Result<PlantOutputs, Error>;
}

/// A controller block.
pub trait LevelerBlock: Send {
    /// Set inputs, step `[t, t + h]`, return outputs.
    fn step(&mut self, t: f64, h: f64, input: &LevelerInputs) -> Result<LevelerOutputs, Error>;
}

/// The native plant.
pub struct NativePlant(pub Plant);

impl PlantBlock for NativePlant {
    fn set_inputs(&mut self, i: usize, force: f64, v: f64, omega: f64) -> Result<(), Error> {
        self.0.set_inputs(i, force, v, omega);
        Ok(())
    }
    fn step(&mut self, _t: f64, h: f64) -> Result<Option<String>, Error> {
        Ok(self.0.step(h).err().map(|f| f.to_string()))
    }
    fn outputs(&mut self) -> Result<PlantOutputs, Error> {
        let p = &self.0;
        Ok(PlantOutputs {
            imu: p.imu(),
            payload_rpy: p.payload_orientation(),
            payload_pos: p.payload_position(),
            robots: (0..p.robot_count()).map(|i| p.robot(i)).collect(),
        })
    }
}

/// Parameters of one PayloadLeveler instance, by variable name.
pub fn leveler_parameters(s: &Scenario, i: usize) -> (Vec<(&'static str, f64)>, i32) {
    let c = &s.controller;
    let n = s.robots.len() as f64;
    let (cx, cy) = if c.centroid {
        (
            s.robots.iter().map(|p| p[0]).sum::<f64>() / n,
            s.robots.iter().map(|p| p[1]).sum::<f64>() / n,
        )
    } else {
        (0.0, 0.0)
    };
    let bias = if c.force_bias < 0.0 {
        (s.payload.mass / n + s.robot.plate_mass + s.robot.rod_mass) * s.physics.gravity
    } else {
        c.force_bias
    };
    let lever = s
        .robots
        .iter()
        .map(|p| (p[0] - cx).hypot(p[1] - cy))
        .fold(0.0, f64::max)
        .max(1e-6);
    let max_err = if c.max_tilt_error < 0.0 && c.gain > 0.0 {
        s.robot.piston_max_speed / s.imu.rate / (c.gain * lever)
    } else {
        c.max_tilt_error.max(0.0)
    };
    let mode = match c.mode {
        Mode::Paper => 0,
        Mode::Measured => 1,
    };
    (
        vec![
            ("robot_x", s.robots[i][0]),
            ("robot_y", s.robots[i][1]),
            ("centroid_x", cx),
            ("centroid_y", cy),
            ("stroke", s.robot.stroke),
            ("mean_length", c.mean_length),
            ("kp", c.kp),
            ("ki", c.ki),
            ("kd", c.kd),
            ("force_max", c.force_max),
            ("force_bias", bias),
            ("leveling_gain", if c.leveling { c.gain } else { 0.0 }),
            ("update_period", 1.0 / s.imu.rate),
            ("startup_rate", c.startup_rate),
            ("max_tilt_error", max_err),
        ],
        mode,
    )
}

/// Value references of the PayloadLeveler variables the master exchanges; the FMU and library
/// blocks resolve them by name, in one place.
#[derive(Debug, Clone, Copy)]
struct LevelerVrs {
    /// payload_roll, payload_pitch, piston_length, piston_velocity, target_roll, target_pitch.
    inputs: [u32; 6],
    /// piston_force, piston_target.
    outputs: [u32; 2],
    /// saturated, leveling_active (Boolean).
    flags: [u32; 2],
}

impl LevelerVrs {
    fn resolve(vr: impl Fn(&str, VarType) -> Result<u32, Error>) -> Result<Self, Error> {
        let r = |n| vr(n, VarType::Real);
        let b = |n| vr(n, VarType::Boolean);
        Ok(Self {
            inputs: [
                r("payload_roll")?,
                r("payload_pitch")?,
                r("piston_length")?,
                r("piston_velocity")?,
                r("target_roll")?,
                r("target_pitch")?,
            ],
            outputs: [r("piston_force")?, r("piston_target")?],
            flags: [b("saturated")?, b("leveling_active")?],
        })
    }
}

impl LevelerInputs {
    /// In the order of `LevelerVrs::inputs`.
    fn values(&self) -> [f64; 6] {
        [
            self.roll,
            self.pitch,
            self.length,
            self.velocity,
            self.target_roll,
            self.target_pitch,
        ]
    }
}

/// PayloadLeveler through its FMU.
pub struct FmuLeveler {
    inst: Instance,
    vr: LevelerVrs,
}

impl FmuLeveler {
    /// Instantiate and initialise robot `i`'s controller.
    pub fn new(fmu: &Arc<Fmu>, s: &Scenario, i: usize) -> Result<Self, Error> {
        let mut inst = fmu.instantiate(&format!("robot{}", i + 1), false, false)?;
        inst.setup_experiment(0.0, None)?;
        inst.enter_initialization_mode()?;
        let (params, mode) = leveler_parameters(s, i);
        for (name, value) in params {
            inst.set_real(&[fmu.vr(name, VarType::Real)?], &[value])?;
        }
        inst.set_integer(&[fmu.vr("mode", VarType::Integer)?], &[mode])?;
        inst.exit_initialization_mode()?;
        Ok(Self {
            vr: LevelerVrs::resolve(|n, t| Ok(fmu.vr(n, t)?))?,
            inst,
        })
    }
}

impl LevelerBlock for FmuLeveler {
    fn step(&mut self, t: f64, h: f64, x: &LevelerInputs) -> Result<LevelerOutputs, Error> {
        self.inst.set_real(&self.vr.inputs, &x.values())?;
        if !self.inst.do_step(t, h)? {
            return Err(Error::Invalid(format!(
                "PayloadLeveler discarded the step at t = {t}"
            )));
        }
        let mut o = [0.0; 2];
        self.inst.get_real(&self.vr.outputs, &mut o)?;
        let mut f = [false; 2];
        self.inst.get_boolean(&self.vr.flags, &mut f)?;
        Ok(LevelerOutputs {
            force: o[0],
            target: o[1],
            saturated: f[0],
            active: f[1],
        })
    }
}

/// PayloadLeveler called as a Rust library: the same model code the FMU runs.
pub struct LibLeveler {
    model: PayloadLeveler,
    store: Store,
    vr: LevelerVrs,
}

struct NoLog;
impl fmu::Log for NoLog {
    fn warning(&mut self, _: &str) {}
    fn event(&mut self, _: &str) {}
}

impl LibLeveler {
    /// Robot `i`'s controller.
    pub fn new(s: &Scenario, i: usize) -> Result<Self, Error> {
        let table: VarTable =
            PayloadLeveler::table(&()).map_err(|e| Error::Invalid(e.to_string()))?;
        let mut store = table.start_store();
        let vr = |n: &str| {
            table
                .by_name(n)
                .map(|v| v.vr)
                .ok_or_else(|| Error::Invalid(format!("no variable {n}")))
        };
        let (params, mode) = leveler_parameters(s, i);
        for (name, value) in params {
            store.reals[vr(name)? as usize] = value;
        }
        store.integers[vr("mode")? as usize] = mode;
        let mut model =
            PayloadLeveler::new(&(), &table).map_err(|e| Error::Invalid(e.to_string()))?;
        model
            .initialize(&mut store, 0.0, &mut NoLog)
            .map_err(|e| Error::Invalid(e.to_string()))?;
        Ok(Self {
            vr: LevelerVrs::resolve(|n, _| vr(n))?,
            model,
            store,
        })
    }
}

impl LevelerBlock for LibLeveler {
    fn step(&mut self, t: f64, h: f64, x: &LevelerInputs) -> Result<LevelerOutputs, Error> {
        for (vr, v) in self.vr.inputs.iter().zip(x.values()) {
            self.store.reals[*vr as usize] = v;
        }
        self.model
            .do_step(&mut self.store, t, h, &mut NoLog)
            .map_err(|e| Error::Invalid(e.to_string()))?;
        Ok(LevelerOutputs {
            force: self.store.reals[self.vr.outputs[0] as usize],
            target: self.store.reals[self.vr.outputs[1] as usize],
            saturated: self.store.booleans[self.vr.flags[0] as usize],
            active: self.store.booleans[self.vr.flags[1] as usize],
        })
    }
}

/// The leader's path follower (pure pursuit on a polyline) and the followers' formation law.
#[derive(Debug, Clone)]
pub struct Motion {
    path: Vec<[f64; 2]>,
    speed: f64,
    lookahead: f64,
    law: FormationLaw,
    slots: Vec<(f64, f64)>,
    /// Leader command of the last step.
    pub leader_cmd: (f64, f64),
    done: bool,
}

impl Motion {
    /// From the scenario: the leader (robot 1) follows the path shifted by its own offset.
    pub fn new(s: &Scenario) -> Self {
        let yaw = s.start[2].to_radians();
        let (c, sn) = (yaw.cos(), yaw.sin());
        let off = s.robots[0];
        let shift = [c * off[0] - sn * off[1], sn * off[0] + c * off[1]];
        let path = s
            .path
            .waypoints
            .iter()
            .map(|w| [w[0] + shift[0], w[1] + shift[1]])
            .collect();
        let slots = s
            .robots
            .iter()
            .map(|p| (p[0] - off[0], p[1] - off[1]))
            .collect();
        Self {
            path,
            speed: s.path.speed,
            lookahead: s.path.lookahead,
            law: FormationLaw {
                k: s.path.formation_gain,
                ..Default::default()
            },
            slots,
            leader_cmd: (0.0, 0.0),
            done: false,
        }
    }

    /// Commands `(v, omega)` for every robot; `go` = false holds everyone.
    pub fn commands(&mut self, robots: &[RobotSensors], go: bool) -> Vec<(f64, f64)> {
        let n = robots.len();
        if !go || self.path.len() < 2 || self.done {
            self.leader_cmd = (0.0, 0.0);
            return vec![(0.0, 0.0); n];
        }
        let l = &robots[0];
        let leader = Pose {
            x: l.x,
            y: l.y,
            yaw: l.yaw,
        };
        let end = *self.path.last().expect("two points");
        if (end[0] - l.x).hypot(end[1] - l.y) < 0.05 {
            self.done = true;
            self.leader_cmd = (0.0, 0.0);
            return vec![(0.0, 0.0); n];
        }
        let goal = self.lookahead_point(l.x, l.y);
        let (dx, dy) = (goal[0] - l.x, goal[1] - l.y);
        let (c, s) = (l.yaw.cos(), l.yaw.sin());
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        let dist = lx.hypot(ly).max(1e-6);
        let v = self.speed;
        let omega = (2.0 * v * ly / (dist * dist)).clamp(-0.5, 0.5);
        self.leader_cmd = (v, omega);
        let mut out = vec![(v, omega)];
        for (j, r) in robots.iter().enumerate().skip(1) {
            let f = Pose {
                x: r.x,
                y: r.y,
                yaw: r.yaw,
            };
            out.push(
                self.law
                    .follower_command(&leader, v, omega, self.slots[j], &f),
            );
        }
        out
    }

    fn lookahead_point(&self, x: f64, y: f64) -> [f64; 2] {
        // closest point on the polyline, then walk `lookahead` along it
        let mut best = (f64::INFINITY, 0usize, 0.0f64);
        for k in 0..self.path.len() - 1 {
            let (a, b) = (self.path[k], self.path[k + 1]);
            let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = (ux * ux + uy * uy).max(1e-12);
            let t = (((x - a[0]) * ux + (y - a[1]) * uy) / len2).clamp(0.0, 1.0);
            let (px, py) = (a[0] + t * ux, a[1] + t * uy);
            let d = (px - x).hypot(py - y);
            if d < best.0 {
                best = (d, k, t);
            }
        }
        let (_, mut k, t) = best;
        let a = self.path[k];
        let b = self.path[k + 1];
        let mut p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        let mut left = self.lookahead;
        loop {
            let b = self.path[k + 1];
            let seg = (b[0] - p[0]).hypot(b[1] - p[1]);
            if seg >= left || k + 2 >= self.path.len() {
                let f = if seg > 1e-12 {
                    (left / seg).min(1.0)
                } else {
                    0.0
                };
                return [p[0] + f * (b[0] - p[0]), p[1] + f * (b[1] - p[1])];
            }
            left -= seg;
            p = b;
            k += 1;
        }
    }
}

/// The signals at the current time (borrowed from the simulation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<'a> {
    /// Time [s].
    pub time: f64,
    /// Plant outputs.
    pub plant: &'a PlantOutputs,
    /// Controller outputs.
    pub ctrl: &'a [LevelerOutputs],
}

/// A running co-simulation.
pub struct Simulation {
    /// The scenario.
    pub scenario: Scenario,
    plant: Box<dyn PlantBlock>,
    controllers: Vec<Box<dyn LevelerBlock>>,
    motion: Motion,
    exchange: Exchange,
    time: f64,
    steps: u64,
    last_out: PlantOutputs,
    last_ctrl: Vec<LevelerOutputs>,
    /// Time at which all controllers finished start-up [s].
    pub startup_done: Option<f64>,
    _fmu_dir: Option<tempfile::TempDir>,
}

impl Simulation {
    /// Build all blocks for `scenario`.
    pub fn new(scenario: Scenario, opts: &Options) -> Result<Self, Error> {
        let plant_impl = opts.plant.unwrap_or(scenario.plant);
        let ctrl_impl = opts.controller.unwrap_or(scenario.controller_impl);
        let exchange = opts.exchange.unwrap_or(scenario.exchange);
        let mut tmp = None;
        let fmu_dir = |tmp: &mut Option<tempfile::TempDir>| -> Result<PathBuf, Error> {
            if let Some(d) = &opts.fmu_dir {
                return Ok(d.clone());
            }
            if tmp.is_none() {
                *tmp = Some(tempfile::tempdir().map_err(|e| Error::io(&std::env::temp_dir(), e))?);
            }
            Ok(tmp.as_ref().expect("set").path().to_path_buf())
        };
        let plant: Box<dyn PlantBlock> = match plant_impl {
            PlantImpl::Native => Box::new(NativePlant(
                Plant::new(scenario.plant_config(), scenario.base_dir.as_deref())
                    .map_err(|e| Error::Invalid(e.to_string()))?,
            )),
            PlantImpl::Fmu => {
                let dir = fmu_dir(&mut tmp)?;
                Box::new(crate::fmu_plant::FmuPlant::new(&scenario, &dir)?)
            }
        };
        let mut controllers: Vec<Box<dyn LevelerBlock>> = Vec::new();
        match ctrl_impl {
            ControllerImpl::Fmu => {
                let dir = fmu_dir(&mut tmp)?;
                let path = dir.join("PayloadLeveler.fmu");
                if !path.exists() {
                    crate::export::export_payload_leveler(&dir, None)?;
                }
                let fmu = Fmu::open(&path)?;
                for i in 0..scenario.robots.len() {
                    controllers.push(Box::new(FmuLeveler::new(&fmu, &scenario, i)?));
                }
            }
            ControllerImpl::Library => {
                for i in 0..scenario.robots.len() {
                    controllers.push(Box::new(LibLeveler::new(&scenario, i)?));
                }
            }
        }
        let motion = Motion::new(&scenario);
        let mut sim = Self {
            last_ctrl: vec![LevelerOutputs::default(); scenario.robots.len()],
            scenario,
            plant,
            controllers,
            motion,
            exchange,
            time: 0.0,
            steps: 0,
            last_out: PlantOutputs::default(),
            startup_done: None,
            _fmu_dir: tmp,
        };
        sim.last_out = sim.plant.outputs()?;
        Ok(sim)
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Plant outputs at the current time.
    pub fn plant_outputs(&self) -> &PlantOutputs {
        &self.last_out
    }

    /// Controller outputs of the last step.
    pub fn controller_outputs(&self) -> &[LevelerOutputs] {
        &self.last_ctrl
    }

    /// One communication step. `Ok(Some(reason))` if the plant reported a fault.
    pub fn step(&mut self) -> Result<Option<String>, Error> {
        let h = self.scenario.step;
        let t = self.time;
        let y = &self.last_out;
        let go = self
            .startup_done
            .is_some_and(|ts| t >= ts + self.scenario.settle);
        let cmds = self.motion.commands(&y.robots, go);
        let (tr, tp) = (
            self.scenario.controller.target_roll_deg.to_radians(),
            self.scenario.controller.target_pitch_deg.to_radians(),
        );
        let mut outs = Vec::with_capacity(self.controllers.len());
        for (i, c) in self.controllers.iter_mut().enumerate() {
            let r = &y.robots[i];
            outs.push(c.step(
                t,
                h,
                &LevelerInputs {
                    roll: y.imu.0,
                    pitch: y.imu.1,
                    length: r.piston_length,
                    velocity: r.piston_velocity,
                    target_roll: tr,
                    target_pitch: tp,
                },
            )?);
        }
        let applied = match self.exchange {
            Exchange::GaussSeidel => &outs,
            Exchange::Jacobi => &self.last_ctrl,
        };
        for (i, o) in applied.iter().enumerate() {
            self.plant.set_inputs(i, o.force, cmds[i].0, cmds[i].1)?;
        }
        let fault = self.plant.step(t, h)?;
        self.steps += 1;
        self.time = self.steps as f64 * h;
        self.last_out = self.plant.outputs()?;
        if self.startup_done.is_none() && outs.iter().all(|o| o.active) {
            self.startup_done = Some(self.time);
        }
        self.last_ctrl = outs;
        Ok(fault)
    }

    /// Step until `t_end` (or a fault).
    pub fn run_until(&mut self, t_end: f64) -> Result<Option<String>, Error> {
        while self.time < t_end - 1e-9 {
            if let Some(f) = self.step()? {
                return Ok(Some(f));
            }
        }
        Ok(None)
    }

    /// The current row.
    pub fn row(&self) -> Row<'_> {
        Row {
            time: self.time,
            plant: &self.last_out,
            ctrl: &self.last_ctrl,
        }
    }
}

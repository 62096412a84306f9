//! The physical world of the experiment: terrain, skid-steer robots with pistons and ball-jointed
//! plates, the payload, and the IMU on it.

use crate::PlantError;
use crate::ode::{BodyId, JointId, Ode, Surface};
use crate::rng::Rng;
use crate::terrain::{Ground, Terrain};
use controller::frame::{matrix_from_euler, roll_pitch_from_matrix};
use controller::kinematics::SkidSteer;
use serde::{Deserialize, Serialize};

/// One robot's geometry and actuators (paper Table 1 defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// Chassis length x width x height [m].
    pub chassis: [f64; 3],
    /// Chassis mass [kg].
    pub mass: f64,
    /// Wheel radius [m] (spheres).
    pub wheel_radius: f64,
    /// Wheel mass [kg].
    pub wheel_mass: f64,
    /// Wheel centres at (±wheelbase/2, ±track/2) [m].
    pub wheelbase: f64,
    /// Track width [m].
    pub track: f64,
    /// Wheel motor torque limit [N m].
    pub wheel_torque: f64,
    /// Wheel-ground friction coefficient.
    pub wheel_mu: f64,
    /// Skid-steer effective/geometric track ratio.
    pub track_factor: f64,
    /// Piston stroke [m].
    pub stroke: f64,
    /// Piston rod mass [kg].
    pub rod_mass: f64,
    /// Piston top speed [m/s] (a real linear actuator's limit).
    pub piston_max_speed: f64,
    /// Plate side [m] (square) and thickness.
    pub plate: [f64; 2],
    /// Plate mass [kg].
    pub plate_mass: f64,
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self {
            chassis: [0.30, 0.20, 0.10],
            mass: 5.0,
            wheel_radius: 0.05,
            wheel_mass: 0.2,
            wheelbase: 0.20,
            track: 0.26,
            wheel_torque: 5.0,
            wheel_mu: 1.0,
            track_factor: 1.5,
            stroke: 0.25,
            rod_mass: 0.3,
            piston_max_speed: 0.03,
            plate: [0.16, 0.01],
            plate_mass: 0.2,
        }
    }
}

/// The payload: a rigid plate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PayloadSpec {
    /// Mass [kg].
    pub mass: f64,
    /// Size x, y, thickness [m].
    pub size: [f64; 3],
    /// Plate-payload friction.
    pub mu: f64,
}

impl Default for PayloadSpec {
    fn default() -> Self {
        Self {
            mass: 5.0,
            size: [1.6, 2.6, 0.02],
            mu: 0.8,
        }
    }
}

/// The IMU on the payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImuSpec {
    /// Sample rate [Hz]; outputs are held between samples.
    pub rate: f64,
    /// Standard deviation of white noise on roll and pitch [rad].
    pub noise: f64,
    /// Constant bias on roll and pitch [rad].
    pub bias: [f64; 2],
    /// Noise seed.
    pub seed: u64,
}

impl Default for ImuSpec {
    fn default() -> Self {
        Self {
            rate: 50.0,
            noise: 0.0,
            bias: [0.0, 0.0],
            seed: 1,
        }
    }
}

/// Solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsSpec {
    /// Internal step [s].
    pub step: f64,
    /// QuickStep iterations (Gazebo's heightmap world: 50).
    pub iterations: i32,
    /// Contact stiffness [N/m].
    pub contact_kp: f64,
    /// Contact damping [N s/m].
    pub contact_kd: f64,
    /// Gravity [m/s2].
    pub gravity: f64,
    /// QuickStep's constraint-reordering seed.
    pub seed: u64,
}

impl Default for PhysicsSpec {
    fn default() -> Self {
        Self {
            step: 0.001,
            iterations: 50,
            contact_kp: 2e5,
            contact_kd: 2e3,
            gravity: 9.81,
            seed: 1,
        }
    }
}

/// A piston that locks at its current length from time `at` on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StuckPiston {
    /// Robot number (1-based).
    pub robot: usize,
    /// From this time [s].
    pub at: f64,
}

/// A piston slower than the others.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlowPiston {
    /// Robot number (1-based).
    pub robot: usize,
    /// Its top speed [m/s].
    pub max_speed: f64,
}

/// Injected faults (IMU noise and bias are in [`ImuSpec`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultSpec {
    /// A stuck piston.
    pub stuck_piston: Option<StuckPiston>,
    /// A slow piston.
    pub slow_piston: Option<SlowPiston>,
    /// IMU dropouts [from, to] [s]: the IMU holds its last sample.
    pub imu_dropout: Vec<[f64; 2]>,
}

/// Everything needed to build the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// Ground.
    pub terrain: Terrain,
    /// Robot positions (x, y) [m] in the payload frame: where each piston meets the payload.
    pub robots: Vec<[f64; 2]>,
    /// Robot geometry.
    #[serde(default)]
    pub robot: RobotSpec,
    /// Payload.
    #[serde(default)]
    pub payload: PayloadSpec,
    /// IMU.
    #[serde(default)]
    pub imu: ImuSpec,
    /// Solver.
    #[serde(default)]
    pub physics: PhysicsSpec,
    /// Start pose of the payload centre: x, y [m], yaw [deg].
    #[serde(default)]
    pub start: [f64; 3],
    /// Initial piston length [m].
    #[serde(default)]
    pub initial_length: f64,
    /// Injected faults.
    #[serde(default)]
    pub faults: FaultSpec,
}

/// Per-robot sensor readings.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotSensors {
    /// Piston length [m].
    pub piston_length: f64,
    /// Piston velocity [m/s], + extending.
    pub piston_velocity: f64,
    /// Chassis x, y [m].
    pub x: f64,
    /// Chassis y [m].
    pub y: f64,
    /// Chassis yaw, roll, pitch [rad].
    pub yaw: f64,
    /// Roll [rad].
    pub roll: f64,
    /// Pitch [rad].
    pub pitch: f64,
}

/// What stopped a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// NaN/inf or a runaway speed.
    BlowUp(String),
    /// The payload fell off or touched the ground.
    PayloadFell(String),
    /// A robot tipped over.
    RobotTipped(usize, String),
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::BlowUp(m) => write!(f, "physics blew up: {m}"),
            Fault::PayloadFell(m) => write!(f, "payload fell: {m}"),
            Fault::RobotTipped(i, m) => write!(f, "robot {} tipped over: {m}", i + 1),
        }
    }
}

struct Robot {
    chassis: BodyId,
    rod: BodyId,
    plate: BodyId,
    wheels: [BodyId; 4],
    wheel_joints: [JointId; 4],
    slider: JointId,
    force: f64,
    v: f64,
    omega: f64,
}

const TERRAIN: u64 = 1;
const WHEEL: u64 = 2;
const CHASSIS: u64 = 4;
const PLATE: u64 = 8;
const PAYLOAD: u64 = 16;

/// The world.
pub struct Plant {
    ode: Ode,
    cfg: PlantConfig,
    ground: Ground,
    robots: Vec<Robot>,
    payload: BodyId,
    kin: SkidSteer,
    time: f64,
    steps: u64,
    imu_every: u64,
    imu_held: (f64, f64),
    /// Held IMU yaw [rad] and body rates about the payload's x, y, z [rad/s].
    imu_extra: [f64; 4],
    imu_rng: Rng,
    surf_terrain: usize,
    surf_payload: usize,
}

fn rot_yaw(yaw: f64) -> [[f64; 3]; 3] {
    matrix_from_euler(0.0, 0.0, yaw)
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn mul(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

impl PlantConfig {
    /// Check the values; errors name the field.
    pub fn validate(&self) -> Result<(), PlantError> {
        let bad = |f: &str, m: String| Err(PlantError::Config(format!("{f}: {m}")));
        if self.robots.len() < 3 {
            return bad(
                "robots",
                format!(
                    "{} robots; at least 3 are needed to carry a plate",
                    self.robots.len()
                ),
            );
        }
        let pts: Vec<(f64, f64)> = self.robots.iter().map(|p| (p[0], p[1])).collect();
        if !controller::Envelope::controllable(&pts) {
            return bad(
                "robots",
                "all robots lie on one line: roll or pitch cannot be controlled".into(),
            );
        }
        let [sx, sy, _] = self.payload.size;
        for (i, p) in self.robots.iter().enumerate() {
            if p[0].abs() > sx / 2.0 || p[1].abs() > sy / 2.0 {
                return bad(
                    &format!("robots[{i}]"),
                    format!(
                        "({}, {}) m lies outside the payload ({sx} x {sy} m)",
                        p[0], p[1]
                    ),
                );
            }
        }
        if self.payload.mass <= 0.0 {
            return bad(
                "payload.mass",
                format!("{} kg must be > 0", self.payload.mass),
            );
        }
        if self.robot.mass <= 0.0 || self.robot.stroke <= 0.0 || self.robot.piston_max_speed <= 0.0
        {
            return bad(
                "robot",
                "mass, stroke and piston_max_speed must be > 0".into(),
            );
        }
        if !(0.0..=self.robot.stroke).contains(&self.initial_length) {
            return bad(
                "initial_length",
                format!("{} m must lie in [0, stroke]", self.initial_length),
            );
        }
        if !(self.physics.step > 0.0 && self.physics.step <= 0.01) {
            return bad(
                "physics.step",
                format!("{} s must be in (0, 0.01]", self.physics.step),
            );
        }
        if self.physics.iterations < 1 {
            return bad(
                "physics.iterations",
                format!("{} must be >= 1", self.physics.iterations),
            );
        }
        let n = self.robots.len();
        for (f, r) in [
            (
                "faults.stuck_piston.robot",
                self.faults.stuck_piston.as_ref().map(|s| s.robot),
            ),
            (
                "faults.slow_piston.robot",
                self.faults.slow_piston.as_ref().map(|s| s.robot),
            ),
        ] {
            if let Some(r) = r
                && !(1..=n).contains(&r)
            {
                return bad(f, format!("{r} must be in 1..={n}"));
            }
        }
        if let Some(s) = &self.faults.slow_piston
            && (s.max_speed.is_nan() || s.max_speed <= 0.0)
        {
            return bad(
                "faults.slow_piston.max_speed",
                format!("{} m/s must be > 0", s.max_speed),
            );
        }
        for (k, w) in self.faults.imu_dropout.iter().enumerate() {
            if w[0].is_nan() || w[1].is_nan() || w[0] > w[1] {
                return bad(
                    &format!("faults.imu_dropout[{k}]"),
                    format!("[{}, {}] must have from <= to", w[0], w[1]),
                );
            }
        }
        if !(self.imu.rate > 0.0 && self.imu.rate <= 1.0 / self.physics.step) {
            return bad(
                "imu.rate",
                format!(
                    "{} Hz must be in (0, {}] (the physics rate)",
                    self.imu.rate,
                    1.0 / self.physics.step
                ),
            );
        }
        Ok(())
    }
}

impl Plant {
    /// Build the world. `base` resolves relative terrain paths.
    pub fn new(cfg: PlantConfig, base: Option<&std::path::Path>) -> Result<Self, PlantError> {
        cfg.validate()?;
        let ground = cfg.terrain.ground(base)?;
        let ph = &cfg.physics;
        let mut ode = Ode::new(ph.gravity, ph.iterations, ph.step, ph.seed);
        let soft = |mu: f64| Surface {
            mu,
            kp: ph.contact_kp,
            kd: ph.contact_kd,
        };
        let surf_terrain = ode.add_surface(soft(1.0));
        let surf_wheel = ode.add_surface(soft(cfg.robot.wheel_mu));
        let surf_body = ode.add_surface(soft(0.5));
        let surf_plate = ode.add_surface(soft(cfg.payload.mu));
        let surf_payload = ode.add_surface(soft(cfg.payload.mu));
        match &ground {
            Ground::Plane { n } => {
                ode.add_plane(
                    *n,
                    0.0,
                    surf_terrain,
                    TERRAIN,
                    WHEEL | CHASSIS | PAYLOAD | PLATE,
                );
            }
            Ground::Planks(planks) => {
                ode.add_plane(
                    [0.0, 0.0, 1.0],
                    0.0,
                    surf_terrain,
                    TERRAIN,
                    WHEEL | CHASSIS | PAYLOAD | PLATE,
                );
                for p in planks {
                    let r =
                        matrix_from_euler(p.roll_deg.to_radians(), p.pitch_deg.to_radians(), 0.0);
                    let t = 0.2;
                    let c = add([p.x, p.y, p.z], mul(&r, [0.0, 0.0, -t / 2.0]));
                    ode.add_box(
                        None,
                        [p.length, p.width, t],
                        c,
                        &r,
                        surf_terrain,
                        TERRAIN,
                        WHEEL | CHASSIS | PAYLOAD | PLATE,
                    );
                }
            }
            Ground::Grid(g) => {
                let sx = g.dx * (g.nx - 1) as f64;
                let sy = g.dy * (g.ny - 1) as f64;
                ode.add_heightfield(
                    &g.h,
                    g.nx,
                    g.ny,
                    sx,
                    sy,
                    [g.x0 + sx / 2.0, g.y0 + sy / 2.0],
                    surf_terrain,
                    TERRAIN,
                    WHEEL | CHASSIS | PAYLOAD | PLATE,
                );
            }
        }
        let spec = cfg.robot.clone();
        let yaw0 = cfg.start[2].to_radians();
        let r0 = rot_yaw(yaw0);
        let chh = spec.chassis[2];
        let rod_len = 0.05;
        let mut robots = Vec::new();
        let mut plate_top_max: f64 = f64::NEG_INFINITY;
        for p in &cfg.robots {
            let c_xy = add(
                [cfg.start[0], cfg.start[1], 0.0],
                mul(&r0, [p[0], p[1], 0.0]),
            );
            let wheel_off = [
                [spec.wheelbase / 2.0, spec.track / 2.0],
                [spec.wheelbase / 2.0, -spec.track / 2.0],
                [-spec.wheelbase / 2.0, spec.track / 2.0],
                [-spec.wheelbase / 2.0, -spec.track / 2.0],
            ];
            let ground_max = wheel_off
                .iter()
                .map(|w| {
                    let q = add(c_xy, mul(&r0, [w[0], w[1], 0.0]));
                    ground.height(q[0], q[1])
                })
                .fold(f64::NEG_INFINITY, f64::max);
            // chassis bottom at the wheel centres, wheels 5 mm above the highest ground under them
            let cz = ground_max + spec.wheel_radius + 0.005 + chh / 2.0;
            let cpos = [c_xy[0], c_xy[1], cz];
            let chassis = ode.add_body_box(spec.mass, spec.chassis, cpos, &r0);
            ode.add_box(
                Some(chassis),
                spec.chassis,
                cpos,
                &r0,
                surf_body,
                CHASSIS,
                TERRAIN | PAYLOAD | CHASSIS,
            );
            let mut wheels = [BodyId(0); 4];
            let mut wheel_joints = [JointId(0); 4];
            let axis = mul(&r0, [0.0, 1.0, 0.0]);
            for (k, w) in wheel_off.iter().enumerate() {
                let wp = add(cpos, mul(&r0, [w[0], w[1], -chh / 2.0]));
                let wb = ode.add_body_sphere(spec.wheel_mass, spec.wheel_radius, wp, &r0);
                ode.add_sphere(wb, spec.wheel_radius, surf_wheel, WHEEL, TERRAIN);
                wheel_joints[k] = ode.add_hinge(wb, chassis, wp, axis);
                ode.set_hinge_motor(wheel_joints[k], 0.0, spec.wheel_torque);
                wheels[k] = wb;
            }
            // rod: a 4 x 4 cm column whose top is the ball joint; slider position 0 = retracted
            let up = mul(&r0, [0.0, 0.0, 1.0]);
            let top0 = cz + chh / 2.0;
            let rod_pos = [cpos[0], cpos[1], top0 + rod_len / 2.0 - 0.02];
            let rod = ode.add_body_box(spec.rod_mass, [0.04, 0.04, rod_len], rod_pos, &r0);
            let slider = ode.add_slider(rod, chassis, up, 0.0, spec.stroke);
            // The slider's zero is where the rod is when the joint is made (retracted); an
            // initial length is set by moving the rod up after that.
            let rod_top = rod_pos[2] + rod_len / 2.0 + cfg.initial_length;
            if cfg.initial_length > 0.0 {
                let mut s = ode.body_state(rod);
                s[2] += cfg.initial_length;
                ode.set_body_state(rod, &s);
            }
            let plate_c = [cpos[0], cpos[1], rod_top + spec.plate[1] / 2.0];
            let plate = ode.add_body_box(
                spec.plate_mass,
                [spec.plate[0], spec.plate[0], spec.plate[1]],
                plate_c,
                &r0,
            );
            ode.add_box(
                Some(plate),
                [spec.plate[0], spec.plate[0], spec.plate[1]],
                plate_c,
                &r0,
                surf_plate,
                PLATE,
                PAYLOAD | TERRAIN,
            );
            ode.add_ball(plate, rod, [cpos[0], cpos[1], rod_top]);
            plate_top_max = plate_top_max.max(rod_top + spec.plate[1]);
            robots.push(Robot {
                chassis,
                rod,
                plate,
                wheels,
                wheel_joints,
                slider,
                force: 0.0,
                v: 0.0,
                omega: 0.0,
            });
        }
        let pz = plate_top_max + 0.002 + cfg.payload.size[2] / 2.0;
        let ppos = [cfg.start[0], cfg.start[1], pz];
        let payload = ode.add_body_box(cfg.payload.mass, cfg.payload.size, ppos, &r0);
        ode.add_box(
            Some(payload),
            cfg.payload.size,
            ppos,
            &r0,
            surf_payload,
            PAYLOAD,
            PLATE | TERRAIN | CHASSIS,
        );
        let imu_every = ((1.0 / cfg.imu.rate) / ph.step).round().max(1.0) as u64;
        let kin = SkidSteer {
            track_width: spec.track,
            wheel_radius: spec.wheel_radius,
            track_factor: spec.track_factor,
        };
        let imu_rng = Rng(cfg.imu.seed);
        let mut plant = Self {
            ode,
            ground,
            robots,
            payload,
            kin,
            time: 0.0,
            steps: 0,
            imu_every,
            imu_held: (0.0, 0.0),
            imu_extra: [0.0; 4],
            imu_rng,
            surf_terrain,
            surf_payload,
            cfg,
        };
        plant.sample_imu();
        Ok(plant)
    }

    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }

    /// The ground (for analysis: heights under the robots).
    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Set robot `i`'s inputs: piston force [N, + extends], body speed [m/s], yaw rate [rad/s].
    pub fn set_inputs(&mut self, i: usize, piston_force: f64, v: f64, omega: f64) {
        let r = &mut self.robots[i];
        r.force = if piston_force.is_finite() {
            piston_force
        } else {
            0.0
        };
        r.v = if v.is_finite() { v } else { 0.0 };
        r.omega = if omega.is_finite() { omega } else { 0.0 };
    }

    fn apply_inputs(&mut self) {
        let stroke = self.cfg.robot.stroke;
        let faults = &self.cfg.faults;
        let torque = self.cfg.robot.wheel_torque;
        for i in 0..self.robots.len() {
            let (force, v, omega, slider, wj) = {
                let r = &self.robots[i];
                (r.force, r.v, r.omega, r.slider, r.wheel_joints)
            };
            // A speed-limited linear actuator: it pushes with |force| until it moves at
            // piston_max_speed in the force's direction (ODE's slider motor does exactly that).
            // At an end stop, pushing further only holds (an end switch): driving the motor into
            // the stop makes the stop constraint and the motor fight, and the rate chatters.
            let vmax = match &faults.slow_piston {
                Some(s) if s.robot == i + 1 => s.max_speed,
                _ => self.cfg.robot.piston_max_speed,
            };
            let (len, _) = self.ode.slider(slider);
            let stuck = faults
                .stuck_piston
                .as_ref()
                .is_some_and(|s| s.robot == i + 1 && self.time >= s.at);
            if stuck {
                // a jammed actuator: holds against any load
                self.ode.set_slider_motor(slider, 0.0, 1e5);
            } else {
                let at_end = (len >= stroke - 1e-4 && force > 0.0) || (len <= 1e-4 && force < 0.0);
                let vel = if at_end { 0.0 } else { vmax * force.signum() };
                self.ode.set_slider_motor(slider, vel, force.abs());
            }
            let (wl, wr) = self.kin.wheel_speeds(v, omega);
            // wheels 0, 2 are on the left (+y), 1, 3 on the right
            self.ode.set_hinge_motor(wj[0], wl, torque);
            self.ode.set_hinge_motor(wj[2], wl, torque);
            self.ode.set_hinge_motor(wj[1], wr, torque);
            self.ode.set_hinge_motor(wj[3], wr, torque);
        }
    }

    fn sample_imu(&mut self) {
        let t = self.time;
        if self
            .cfg
            .faults
            .imu_dropout
            .iter()
            .any(|w| t >= w[0] && t < w[1])
        {
            return; // dropout: hold the last sample
        }
        let (r, p) = roll_pitch_from_matrix(&self.ode.rotation(self.payload));
        let imu = &self.cfg.imu;
        let (mut nr, mut np) = (0.0, 0.0);
        if imu.noise > 0.0 {
            nr = imu.noise * self.imu_rng.normal();
            np = imu.noise * self.imu_rng.normal();
        }
        self.imu_held = (r + imu.bias[0] + nr, p + imu.bias[1] + np);
        // yaw and the angular rates in the payload's own frame (a gyro): R^T w
        let rot = self.ode.rotation(self.payload);
        let w = self.ode.angular_velocity(self.payload);
        let body = |k: usize| rot[0][k] * w[0] + rot[1][k] * w[1] + rot[2][k] * w[2];
        self.imu_extra = [rot[1][0].atan2(rot[0][0]), body(0), body(1), body(2)];
    }

    /// Advance by `dt` [s] (a whole number of internal steps); stops early on a fault.
    pub fn step(&mut self, dt: f64) -> Result<(), Fault> {
        let h = self.cfg.physics.step;
        let n = (dt / h).round();
        if n < 1.0 || ((n * h) - dt).abs() > 1e-9 * dt.max(1.0) {
            return Err(Fault::BlowUp(format!(
                "step {dt} s is not a multiple of the physics step {h} s"
            )));
        }
        for _ in 0..n as u64 {
            self.apply_inputs();
            self.ode.step();
            self.steps += 1;
            self.time = self.steps as f64 * h;
            if self.steps % self.imu_every == 0 {
                self.sample_imu();
            }
        }
        self.check()
    }

    /// Faults in the current state.
    pub fn check(&self) -> Result<(), Fault> {
        for b in 0..self.ode.body_count() {
            let s = self.ode.body_state(BodyId(b));
            if s.iter().any(|x| !x.is_finite()) {
                return Err(Fault::BlowUp(format!(
                    "body {b} has a non-finite state at t = {:.3} s",
                    self.time
                )));
            }
            let v = (s[7] * s[7] + s[8] * s[8] + s[9] * s[9]).sqrt();
            if v > 20.0 {
                return Err(Fault::BlowUp(format!(
                    "body {b} moves at {v:.1} m/s at t = {:.3} s",
                    self.time
                )));
            }
        }
        let touching = |a: usize, b: usize| self.ode.touching.contains(&(a.min(b), a.max(b)));
        if touching(self.surf_terrain, self.surf_payload) {
            return Err(Fault::PayloadFell(format!(
                "it touches the ground at t = {:.3} s",
                self.time
            )));
        }
        let (r, p) = roll_pitch_from_matrix(&self.ode.rotation(self.payload));
        if r.abs().max(p.abs()) > 45f64.to_radians() {
            return Err(Fault::PayloadFell(format!(
                "tilted {:.1} deg at t = {:.3} s",
                r.abs().max(p.abs()).to_degrees(),
                self.time
            )));
        }
        let pz = self.ode.position(self.payload)[2];
        let low = self
            .robots
            .iter()
            .map(|rb| self.ode.position(rb.plate)[2])
            .fold(f64::INFINITY, f64::min);
        if pz < low - 0.3 {
            return Err(Fault::PayloadFell(format!(
                "it is {:.2} m below the lowest plate at t = {:.3} s",
                low - pz,
                self.time
            )));
        }
        for (i, rb) in self.robots.iter().enumerate() {
            let rot = self.ode.rotation(rb.chassis);
            if rot[2][2] < 60f64.to_radians().cos() {
                return Err(Fault::RobotTipped(
                    i,
                    format!(
                        "chassis tilted {:.0} deg at t = {:.3} s",
                        rot[2][2].acos().to_degrees(),
                        self.time
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The IMU's held roll and pitch [rad].
    pub fn imu(&self) -> (f64, f64) {
        self.imu_held
    }

    /// The IMU's held yaw [rad] and body rates about the payload's x, y, z axes [rad/s]
    /// (noise and bias apply to roll and pitch only).
    pub fn imu_yaw_and_rates(&self) -> [f64; 4] {
        self.imu_extra
    }

    /// The payload's true roll, pitch, yaw [rad].
    pub fn payload_orientation(&self) -> (f64, f64, f64) {
        let r = self.ode.rotation(self.payload);
        let (roll, pitch) = roll_pitch_from_matrix(&r);
        (roll, pitch, r[1][0].atan2(r[0][0]))
    }

    /// Payload centre [m].
    pub fn payload_position(&self) -> [f64; 3] {
        self.ode.position(self.payload)
    }

    /// Robot `i`'s sensors.
    pub fn robot(&self, i: usize) -> RobotSensors {
        let rb = &self.robots[i];
        let (len, vel) = self.ode.slider(rb.slider);
        let p = self.ode.position(rb.chassis);
        let r = self.ode.rotation(rb.chassis);
        let (roll, pitch) = roll_pitch_from_matrix(&r);
        RobotSensors {
            piston_length: len,
            piston_velocity: vel,
            x: p[0],
            y: p[1],
            yaw: r[1][0].atan2(r[0][0]),
            roll,
            pitch,
        }
    }

    /// Plate top centre of robot `i` [m] (where it meets the payload).
    pub fn plate_position(&self, i: usize) -> [f64; 3] {
        self.ode.position(self.robots[i].plate)
    }

    /// Rod position of robot `i` [m].
    pub fn rod_position(&self, i: usize) -> [f64; 3] {
        self.ode.position(self.robots[i].rod)
    }

    /// Wheel positions of robot `i` [m].
    pub fn wheel_positions(&self, i: usize) -> [[f64; 3]; 4] {
        self.robots[i].wheels.map(|w| self.ode.position(w))
    }

    /// Serialise the dynamic state (bodies, time, IMU, seeds, inputs).
    pub fn save(&self, w: &mut fmu::bytes::Writer) {
        w.u64(self.steps);
        w.f64(self.imu_held.0);
        w.f64(self.imu_held.1);
        for x in self.imu_extra {
            w.f64(x);
        }
        w.u64(self.imu_rng.0);
        w.u64(self.ode.seed());
        w.u64(self.ode.body_count() as u64);
        for b in 0..self.ode.body_count() {
            for x in self.ode.body_state(BodyId(b)) {
                w.f64(x);
            }
        }
        for r in &self.robots {
            w.f64(r.force);
            w.f64(r.v);
            w.f64(r.omega);
        }
        w.u64(self.ode.touching.len() as u64);
        for &(a, b) in &self.ode.touching {
            w.u64(a as u64);
            w.u64(b as u64);
        }
    }

    /// Restore what [`Plant::save`] wrote (into a plant built from the same config).
    pub fn restore(&mut self, r: &mut fmu::bytes::Reader<'_>) -> Result<(), fmu::Error> {
        let steps = r.u64()?;
        let held = (r.f64()?, r.f64()?);
        let extra = [r.f64()?, r.f64()?, r.f64()?, r.f64()?];
        let rng = r.u64()?;
        let seed = r.u64()?;
        let n = r.u64()? as usize;
        if n != self.ode.body_count() {
            return Err(fmu::Error::State(format!(
                "{n} bodies, this plant has {}",
                self.ode.body_count()
            )));
        }
        let mut states = Vec::with_capacity(n);
        for _ in 0..n {
            let mut s = [0.0; 13];
            for x in &mut s {
                *x = r.f64()?;
            }
            states.push(s);
        }
        let mut inputs = Vec::new();
        for _ in 0..self.robots.len() {
            inputs.push((r.f64()?, r.f64()?, r.f64()?));
        }
        let nt = r.u64()? as usize;
        let mut touching = Vec::new();
        for _ in 0..nt.min(1 << 16) {
            touching.push((r.u64()? as usize, r.u64()? as usize));
        }
        for (b, s) in states.iter().enumerate() {
            self.ode.set_body_state(BodyId(b), s);
        }
        for (rb, (f, v, w)) in self.robots.iter_mut().zip(inputs) {
            rb.force = f;
            rb.v = v;
            rb.omega = w;
        }
        self.steps = steps;
        self.time = steps as f64 * self.cfg.physics.step;
        self.imu_held = held;
        self.imu_extra = extra;
        self.imu_rng = Rng(rng);
        self.ode.set_seed(seed);
        self.ode.touching = touching;
        Ok(())
    }
}

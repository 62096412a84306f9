//! What builds a world: robot geometry and actuators (paper Table 1 defaults), payload, IMU,
//! solver, injected faults, and the checks of their values.

use crate::PlantError;
use crate::features::TerrainSpec;
use serde::{Deserialize, Serialize};

/// One robot's geometry and actuators (paper Table 1 defaults, plus the compliant stage the
/// paper's robot does not have: `stage_travel` [`STAGE_TRAVEL`]; `[0, 0]` is the paper's rod).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// Chassis length x width x height \[m\].
    pub chassis: [f64; 3],
    /// Chassis mass \[kg\].
    pub mass: f64,
    /// Wheel radius \[m\] (spheres).
    pub wheel_radius: f64,
    /// Wheel mass \[kg\].
    pub wheel_mass: f64,
    /// Wheel centres at (±wheelbase/2, ±track/2) \[m\].
    pub wheelbase: f64,
    /// Track width \[m\].
    pub track: f64,
    /// Wheel motor torque limit [N m].
    pub wheel_torque: f64,
    /// Wheel-ground friction coefficient.
    pub wheel_mu: f64,
    /// Longitudinal slip compliance of a wheel \[1\]: the slip ratio (sliding speed over rolling
    /// speed along the wheel) per unit of friction used (longitudinal force over the wheel's
    /// static load). Gazebo's `slip_compliance_longitudinal`; 0 is Coulomb stick.
    pub wheel_slip_longitudinal: f64,
    /// Lateral slip compliance of a wheel \[1\]: tan(slip angle) per unit of friction used
    /// (lateral force over the wheel's static load); 1 / this is the cornering stiffness per
    /// unit load [1/rad] of a linear tyre. Gazebo's `slip_compliance_lateral`.
    pub wheel_slip_lateral: f64,
    /// Skid-steer effective/geometric track ratio.
    pub track_factor: f64,
    /// Piston stroke \[m\].
    pub stroke: f64,
    /// Piston rod mass \[kg\].
    pub rod_mass: f64,
    /// Piston top speed [m/s] (a real linear actuator's limit).
    pub piston_max_speed: f64,
    /// The highest step the wheels climb \[m\] (the look-ahead's limit: the team stops in front
    /// of a higher rise, `impassable`); default 0.7 of `wheel_radius` (measured with the default
    /// robot, r = 5 cm: a 4 cm step crossed at 0.08 m/s but stalled the team at 0.04 m/s, 6 cm
    /// slid the payload off a plate in the climb).
    pub climb_height: Option<f64>,
    /// Plate side \[m\] (square) and thickness.
    pub plate: [f64; 2],
    /// Plate mass \[kg\].
    pub plate_mass: f64,
    /// The compliant stage between the ball joint and the plate (a passive XY stage under the
    /// plate): travel \[m\] either way from centre along the plate's x and y (the payload's
    /// axes), each an end-stopped carriage on a linear guide in the plate's plane. 0 on an
    /// axis: no guide, the plate sits rigidly on the ball joint along it (both 0: no stage, the
    /// paper's rigid rod). Default [`STAGE_TRAVEL`] on both axes.
    pub stage_travel: [f64; 2],
    /// The stage's centring spring, per axis [N/m] (the force at a deflection `d` is `-k d`).
    pub stage_stiffness: f64,
    /// The stage's damper, per axis [N s/m].
    pub stage_damping: f64,
    /// Mass of one stage carriage \[kg\] (per axis with travel; it rides on the rod).
    pub stage_mass: f64,
    /// The stage's brake: it holds the carriages where they are while the robot is commanded
    /// to stand (both speeds exactly 0) or its plate is unloaded (under 0.2 of its even share
    /// of the payload's weight, `plant_ode::world::UNLOADED_SHARE`), and
    /// releases them otherwise (default true). A free stage under a standing team lets the
    /// payload swing down a tilted start; a free stage under an unloaded plate moves the plate
    /// across under the payload.
    pub stage_brake: bool,
    /// Delay of the radio link that carries the team's motion commands (speed, yaw rate) to
    /// each robot \[s\] (a whole number of physics steps; 0: none, the paper's).
    pub command_delay: f64,
    /// Probability that a motion command is lost on that link \[1\] (the robot keeps the last
    /// one it received; seeded from `imu.seed`, independent per robot).
    pub command_loss: f64,
}

impl RobotSpec {
    /// The highest step the wheels climb \[m\]: `climb_height`, or 0.7 of the wheel radius.
    pub fn climb_height(&self) -> f64 {
        self.climb_height
            .unwrap_or(CLIMB_FRACTION * self.wheel_radius)
    }

    /// Height of the chassis centre above flat ground under it \[m\] (the wheel centres' height
    /// plus half the chassis: the chassis' bottom is at the wheel centres, as `Plant` builds it).
    pub fn chassis_centre_height(&self) -> f64 {
        self.wheel_radius + self.chassis[2] / 2.0
    }

    /// Height of the plate's centre above the chassis centre along the chassis' z axis at
    /// piston `length` \[m\]: half the chassis, the rod's 3 cm above the chassis top at length 0,
    /// half the plate.
    pub fn plate_centre_above_chassis(&self, length: f64) -> f64 {
        self.chassis[2] / 2.0 + 0.03 + length + self.plate[1] / 2.0
    }

    /// Mass of the stage's carriages \[kg\] (one per axis with travel; 0 without a stage): what
    /// the piston lifts besides its rod, the plate and the payload.
    pub fn stage_carriages_mass(&self) -> f64 {
        let carriages = self.stage_travel.iter().filter(|t| **t > 0.0).count() as f64;
        carriages * self.stage_mass
    }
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
            wheel_slip_longitudinal: 0.1,
            wheel_slip_lateral: 0.1,
            track_factor: 1.5,
            stroke: 0.25,
            rod_mass: 0.3,
            piston_max_speed: 0.03,
            climb_height: None,
            plate: [0.16, 0.01],
            plate_mass: 0.2,
            stage_travel: [STAGE_TRAVEL, STAGE_TRAVEL],
            stage_stiffness: 50.0,
            stage_damping: 5.0,
            stage_mass: 0.1,
            stage_brake: true,
            command_delay: 0.0,
            command_loss: 0.0,
        }
    }
}

/// The payload: a rigid plate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PayloadSpec {
    /// Mass \[kg\].
    pub mass: f64,
    /// Size x, y, thickness \[m\].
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

/// Which IMU the payload carries (`imu.model`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImuModel {
    /// The paper's attitude sensor: the payload's true roll and pitch plus white noise
    /// (`noise`) and a constant bias (`bias`), held at `rate` (every built-in keeps it).
    #[default]
    Ideal,
    /// A MEMS IMU as built: an accelerometer (specific force) and a gyro (body rates), each
    /// with noise density, bias random walk, bias instability and scale error, sampled at
    /// `rate`, and an on-board attitude filter (`filter`) whose roll and pitch are the output.
    Mems,
}

/// The on-board attitude filter of a MEMS IMU (`imu.filter`), from `controller::attitude`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImuFilter {
    /// First-order complementary filter of time constant `filter_time_constant`.
    #[default]
    Complementary,
    /// Mahony's explicit complementary filter, gains `mahony_kp`, `mahony_ki`.
    Mahony,
}

/// The IMU on the payload. `model = "ideal"` reads `rate`, `noise`, `bias`, `seed` (and the
/// delays); `model = "mems"` reads `rate`, `seed`, the `accel_*`, `gyro_*`, `bias_*` and
/// filter keys (and the delays): their defaults are a consumer MEMS IMU class (orders of
/// magnitude of current 6-axis MEMS datasheets: 150 ug/sqrt(Hz), 0.005 deg/s/sqrt(Hz), a
/// few deg/h of gyro bias instability), calibrated to a residual bias of 0.5 mg and 0.05 deg/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImuSpec {
    /// Which sensor: `"ideal"` (the paper's, default) or `"mems"`.
    pub model: ImuModel,
    /// Sample rate \[Hz\]; outputs are held between samples.
    pub rate: f64,
    /// Ideal model: standard deviation of white noise on roll and pitch \[rad\].
    pub noise: f64,
    /// Ideal model: constant bias on roll and pitch \[rad\].
    pub bias: [f64; 2],
    /// Noise seed.
    pub seed: u64,
    /// Latency from sampling to output \[s\] (either model; a whole number of physics steps):
    /// the output at t is the sample taken at t - latency - link_delay.
    pub latency: f64,
    /// Delay of the radio link that carries the payload's IMU reading to the robots \[s\]
    /// (adds to `latency`).
    pub link_delay: f64,
    /// Probability that a sample is lost on the link \[1\] (the robots hold the last one
    /// received; seeded by `seed`).
    pub link_loss: f64,
    /// MEMS: the on-board attitude filter, `"complementary"` (default) or `"mahony"`.
    pub filter: ImuFilter,
    /// MEMS, complementary filter: crossover time constant \[s\].
    pub filter_time_constant: f64,
    /// MEMS, Mahony filter: proportional gain \[1/s\].
    pub mahony_kp: f64,
    /// MEMS, Mahony filter: integral gain \[1/s2\] (its gyro-bias estimate).
    pub mahony_ki: f64,
    /// MEMS accelerometer: white-noise density \[m/s2/sqrt(Hz)\] (per-sample sigma:
    /// density * sqrt(rate)).
    pub accel_noise_density: f64,
    /// MEMS accelerometer: bias random walk \[m/s2/sqrt(s)\] (the bias' sigma grows as
    /// this * sqrt(t)).
    pub accel_random_walk: f64,
    /// MEMS accelerometer: bias instability \[m/s2\], a first-order Gauss-Markov bias of this
    /// standard deviation and correlation time `bias_correlation_time` (the usual stand-in for
    /// the Allan deviation's flicker floor).
    pub accel_bias_instability: f64,
    /// MEMS accelerometer: turn-on bias per axis x, y, z \[m/s2\].
    pub accel_bias: [f64; 3],
    /// MEMS accelerometer: scale error per axis x, y, z \[1\] (reading = (1 + e) * true).
    pub accel_scale_error: [f64; 3],
    /// MEMS gyro: white-noise density (angle random walk) \[rad/s/sqrt(Hz)\].
    pub gyro_noise_density: f64,
    /// MEMS gyro: bias random walk (rate random walk) \[rad/s/sqrt(s)\]; its Allan deviation
    /// at an averaging time T is this * sqrt(T / 3).
    pub gyro_random_walk: f64,
    /// MEMS gyro: bias instability \[rad/s\] (a Gauss-Markov bias, as for the accelerometer).
    pub gyro_bias_instability: f64,
    /// MEMS gyro: turn-on bias per axis x, y, z \[rad/s\].
    pub gyro_bias: [f64; 3],
    /// MEMS gyro: scale error per axis x, y, z \[1\].
    pub gyro_scale_error: [f64; 3],
    /// MEMS: correlation time of the Gauss-Markov bias-instability processes \[s\].
    pub bias_correlation_time: f64,
}

impl Default for ImuSpec {
    fn default() -> Self {
        Self {
            model: ImuModel::Ideal,
            rate: 50.0,
            noise: 0.0,
            bias: [0.0, 0.0],
            seed: 1,
            latency: 0.0,
            link_delay: 0.0,
            link_loss: 0.0,
            filter: ImuFilter::Complementary,
            filter_time_constant: 1.0,
            mahony_kp: 1.0,
            mahony_ki: 0.02,
            accel_noise_density: 1.5e-3,
            accel_random_walk: 1e-4,
            accel_bias_instability: 4e-4,
            accel_bias: [0.005, -0.004, 0.003],
            accel_scale_error: [0.003, -0.002, 0.001],
            gyro_noise_density: 8.7e-5,
            gyro_random_walk: 2e-5,
            gyro_bias_instability: 2.5e-5,
            gyro_bias: [8.7e-4, -6e-4, 4e-4],
            gyro_scale_error: [0.003, -0.003, 0.002],
            bias_correlation_time: 100.0,
        }
    }
}

impl ImuSpec {
    /// A MEMS IMU at `rate` \[Hz\] without sensor errors (no noise, bias, drift or scale error):
    /// its filter and delays alone, what tests and error budgets start from.
    pub fn error_free_mems(rate: f64) -> Self {
        Self {
            model: ImuModel::Mems,
            rate,
            accel_noise_density: 0.0,
            accel_random_walk: 0.0,
            accel_bias_instability: 0.0,
            accel_bias: [0.0; 3],
            accel_scale_error: [0.0; 3],
            gyro_noise_density: 0.0,
            gyro_random_walk: 0.0,
            gyro_bias_instability: 0.0,
            gyro_bias: [0.0; 3],
            gyro_scale_error: [0.0; 3],
            ..Default::default()
        }
    }
}

/// Rays per robot of the look-ahead sensor (fixed: it sets the plant's output layout).
pub const LOOKAHEAD_POINTS: usize = 4;

/// The default compliant stage's travel either way \[m\] (`robot.stage_travel`, both axes).
/// On by default since round six (issue 24): on rigid rods a chassis pitching or rolling on
/// real ground swings its ball joint 5-9 cm, which a skid-steer cannot follow across its heading,
/// and the plate with the least load slides; measured on 12 windows of real topography at two
/// relief scales (24 runs, `bench/real_dem.py`), rigid rods completed 14, the stage (with its
/// brake and the law's seats) 22.
pub const STAGE_TRAVEL: f64 = 0.05;

/// A wheel climbs a step of this fraction of its radius (the default `robot.climb_height`).
pub const CLIMB_FRACTION: f64 = 0.7;

/// The look-ahead terrain sensor every robot carries: rays cast straight down at points ahead
/// of the chassis centre, along its heading (behind it while it reverses), giving the ground
/// height under where the robot will be.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LookaheadSpec {
    /// Carry the sensor; false removes it (no rays; heights 0, `lookahead_ok` 0).
    pub enabled: bool,
    /// Distances ahead of the chassis centre along its heading \[m\], one ray each, increasing.
    pub distances: [f64; LOOKAHEAD_POINTS],
    /// Sample rate \[Hz\]; readings are held between samples.
    pub rate: f64,
    /// Standard deviation of white noise on each height \[m\].
    pub noise: f64,
    /// Probability that one robot's sample is lost \[1\] (its readings hold, `lookahead_ok` 0).
    pub dropout_probability: f64,
    /// Windows [from, to] \[s\] in which no robot gets a reading.
    pub dropout: Vec<[f64; 2]>,
    /// Seed of the noise and the dropouts.
    pub seed: u64,
}

impl Default for LookaheadSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            distances: [0.0, 0.15, 0.3, 0.45],
            rate: 50.0,
            noise: 0.0,
            dropout_probability: 0.0,
            dropout: Vec::new(),
            seed: 7,
        }
    }
}

/// Solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsSpec {
    /// Internal step \[s\].
    pub step: f64,
    /// QuickStep iterations (Gazebo's heightmap world: 50).
    pub iterations: i32,
    /// QuickStep's successive over-relaxation factor (ODE's default 1.3).
    #[serde(default = "default_sor")]
    pub sor: f64,
    /// ODE's global error reduction parameter (joints: ball, sliders, hinges) \[1\].
    pub erp: f64,
    /// ODE's global constraint force mixing (joint softness) \[1\].
    pub cfm: f64,
    /// Most contact points per colliding pair of geoms ODE's collider makes \[1\] (a wheel on a
    /// heightfield only with `wheel_contact = "mesh"`).
    pub contacts: usize,
    /// How a wheel touches the ground: `smooth` (one contact per wheel from the bilinear
    /// surface, continuous normal) or `mesh` (ODE's triangulated heightfield, up to `contacts`
    /// points whose normals jump at triangle edges; the model before 2026-12) on sampled
    /// terrain, wheels as bodies on hinge motors either way; or `ray` (no wheel bodies: one
    /// contact per wheel between the chassis and the ground, the smooth one on sampled terrain,
    /// the wheel's rolling as the contact's surface motion; see [`WheelContact::Ray`]).
    pub wheel_contact: WheelContact,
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
            sor: 1.3,
            erp: 0.2,
            cfm: 1e-7,
            contacts: 8,
            wheel_contact: WheelContact::Ray,
            contact_kp: 2e5,
            contact_kd: 2e3,
            gravity: 9.81,
            seed: 1,
        }
    }
}

/// The physics presets (`[physics] fidelity`, `levelsim run --fidelity`): name, physics step
/// \[s\], QuickStep iterations, over-relaxation. `default` is what every scenario gets unless it
/// says otherwise; `reference` is for publication numbers; chosen on `levelsim frontier`
/// (README, "Speed and accuracy").
pub const PRESETS: [(&str, f64, i32, f64); 3] = [
    ("reference", 0.0005, 100, 1.3),
    ("default", 0.002, 20, 1.6),
    ("fast", 0.005, 20, 1.6),
];

/// How a wheel touches a sampled terrain (`physics.wheel_contact`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum WheelContact {
    /// One contact per wheel on the smooth surface: bilinear height, gradient interpolated
    /// bilinearly between the samples' central differences (continuous normal); wheels are
    /// bodies on hinge motors (the default before 2026-12-19).
    Smooth,
    /// ODE's sphere-heightfield collider on the triangulated samples.
    Mesh,
    /// "Raycast" wheels, as vehicle simulators make them: no wheel bodies and no hinges. Each
    /// wheel is a sphere geom on the chassis at the wheel centre; its one contact with the
    /// ground (the smooth contact on sampled terrain, ODE's sphere collider on planes and
    /// planks) joins the chassis to the ground. The wheel's rolling is the contact's surface
    /// motion along the rolling direction (`dContactMotion1` = commanded wheel rate x radius),
    /// with the same force-dependent slip and mu as `smooth`; the rolling-direction friction
    /// is capped at the motor's `wheel_torque / wheel_radius` (through its friction
    /// coefficient, against the contact spring's force); the wheels' mass and inertia are the
    /// chassis'. The wheel-rate sensors read the commanded rates. The default: 1.5 times as
    /// fast as `smooth` at every preset, and the only one whose parked creep at `default`
    /// stays under 1 mm in 10 s on a 15 deg slope (docs/plant.md).
    #[default]
    Ray,
}

fn default_sor() -> f64 {
    1.3
}

/// A piston that locks at its current length from time `at` on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StuckPiston {
    /// Robot number (1-based).
    pub robot: usize,
    /// From this time \[s\].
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
    /// IMU dropouts [from, to] \[s\]: the IMU holds its last sample.
    pub imu_dropout: Vec<[f64; 2]>,
}

/// Everything needed to build the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// Ground (with its features).
    pub terrain: TerrainSpec,
    /// Robot positions (x, y) \[m\] in the payload frame: where each piston meets the payload.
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
    /// The piston drives (every robot's the same).
    #[serde(default)]
    pub actuator: crate::drive::ActuatorSpec,
    /// The look-ahead terrain sensor on every robot.
    #[serde(default)]
    pub lookahead: LookaheadSpec,
    /// Solver.
    #[serde(default)]
    pub physics: PhysicsSpec,
    /// Start pose of the payload centre: x, y \[m\], yaw \[deg\].
    #[serde(default)]
    pub start: [f64; 3],
    /// Initial piston length \[m\].
    #[serde(default)]
    pub initial_length: f64,
    /// Injected faults.
    #[serde(default)]
    pub faults: FaultSpec,
    /// Bounds on what the configuration makes (raise them in `[limits]` if you mean it).
    #[serde(default)]
    pub limits: Limits,
}

pub use crate::limits::{Limits, check_range};

impl PlantConfig {
    /// The static load of one wheel on level ground \[N\]: a quarter of one robot's weight
    /// (chassis, wheels, rod, plate) plus a quarter of its even share of the payload.
    pub fn static_wheel_load(&self) -> f64 {
        let rb = &self.robot;
        let robot = rb.mass + 4.0 * rb.wheel_mass + rb.rod_mass + rb.plate_mass;
        let share = self.payload.mass / self.robots.len().max(1) as f64;
        ((robot + share) * self.physics.gravity / 4.0).max(1e-3)
    }

    /// Check every value and what they make together; errors name the field, the value and
    /// the valid range.
    pub fn validate(&self) -> Result<(), PlantError> {
        self.check().map_err(PlantError::Config)
    }

    fn check(&self) -> Result<(), String> {
        let r = check_range;
        let n = self.robots.len();
        if n < 3 {
            return Err(format!(
                "robots: {n} robots; at least 3 are needed to carry a plate"
            ));
        }
        if n > self.limits.robots {
            return Err(format!(
                "robots: {n} robots exceed limits.robots = {}; raise it in [limits] if you mean it",
                self.limits.robots
            ));
        }
        // robot geometry and actuators (paper Table 1 scale: cm to m, kg to tens of kg)
        let rb = &self.robot;
        for (k, x) in rb.chassis.iter().enumerate() {
            r(&format!("robot.chassis[{k}]"), *x, 0.01, 10.0, "m")?;
        }
        r("robot.mass", rb.mass, 0.01, 1e4, "kg")?;
        r("robot.wheel_radius", rb.wheel_radius, 0.005, 2.0, "m")?;
        r("robot.wheel_mass", rb.wheel_mass, 0.001, 1e3, "kg")?;
        r("robot.wheelbase", rb.wheelbase, 0.01, 10.0, "m")?;
        r("robot.track", rb.track, 0.01, 10.0, "m")?;
        r("robot.wheel_torque", rb.wheel_torque, 0.0, 1e5, "N m")?;
        r("robot.wheel_mu", rb.wheel_mu, 0.0, 100.0, "")?;
        r("robot.track_factor", rb.track_factor, 0.1, 10.0, "")?;
        r(
            "robot.wheel_slip_longitudinal",
            rb.wheel_slip_longitudinal,
            0.0,
            10.0,
            "",
        )?;
        r(
            "robot.wheel_slip_lateral",
            rb.wheel_slip_lateral,
            0.0,
            10.0,
            "",
        )?;
        r("robot.stroke", rb.stroke, 0.001, 10.0, "m")?;
        r("robot.command_delay", rb.command_delay, 0.0, 1.0, "s")?;
        r(
            "robot.command_loss",
            rb.command_loss,
            0.0,
            0.99,
            "(a probability)",
        )?;
        crate::limits::check_whole_steps(
            "robot.command_delay",
            rb.command_delay,
            self.physics.step,
        )?;
        if let Some(c) = rb.climb_height {
            r("robot.climb_height", c, 0.0, 1.0, "m")?;
        }
        r("robot.rod_mass", rb.rod_mass, 0.001, 1e3, "kg")?;
        r(
            "robot.piston_max_speed",
            rb.piston_max_speed,
            1e-6,
            10.0,
            "m/s",
        )?;
        r("robot.plate[0]", rb.plate[0], 0.005, 10.0, "m")?;
        r("robot.plate[1]", rb.plate[1], 0.001, 1.0, "m")?;
        r("robot.plate_mass", rb.plate_mass, 0.001, 1e3, "kg")?;
        for (k, t) in rb.stage_travel.iter().enumerate() {
            r(
                &format!("robot.stage_travel[{k}]"),
                *t,
                0.0,
                rb.plate[0],
                "m (at most the plate's side)",
            )?;
        }
        r("robot.stage_stiffness", rb.stage_stiffness, 0.0, 1e6, "N/m")?;
        r("robot.stage_damping", rb.stage_damping, 0.0, 1e4, "N s/m")?;
        r("robot.stage_mass", rb.stage_mass, 0.001, 1e3, "kg")?;
        let p = &self.payload;
        r("payload.mass", p.mass, 1e-3, 1e5, "kg")?;
        for (k, x) in p.size.iter().enumerate() {
            r(&format!("payload.size[{k}]"), *x, 0.001, 1000.0, "m")?;
        }
        r("payload.mu", p.mu, 0.0, 100.0, "")?;
        // masses ODE can integrate together: its iterative solver copes with mass ratios up
        // to about 1e4 between bodies that share a joint or a contact
        let light = rb.plate_mass.min(rb.rod_mass).min(rb.wheel_mass);
        let ratio = p.mass.max(rb.mass) / light;
        if ratio > 1e5 {
            return Err(format!(
                "payload.mass: {} kg against a {light} kg plate, rod or wheel is a mass ratio of {ratio:.0}; ODE's iterative solver cannot hold ratios above 1e5",
                p.mass
            ));
        }
        let [sx, sy, _] = p.size;
        for (i, q) in self.robots.iter().enumerate() {
            // on the payload: x within its length, y within its width
            let f = format!("robots[{i}]");
            r(&f, q[0], -sx / 2.0, sx / 2.0, "m (x, on the payload)")?;
            r(&f, q[1], -sy / 2.0, sy / 2.0, "m (y, on the payload)")?;
        }
        let pts: Vec<(f64, f64)> = self.robots.iter().map(|q| (q[0], q[1])).collect();
        if !controller::Envelope::controllable(&pts) {
            return Err(
                "robots: all robots lie on one line: roll or pitch cannot be controlled".into(),
            );
        }
        r(
            "initial_length",
            self.initial_length,
            0.0,
            rb.stroke,
            "m (the stroke)",
        )?;
        let ph = &self.physics;
        r("physics.step", ph.step, 1e-5, 0.01, "s")?;
        r("physics.sor", ph.sor, 0.1, 2.0, "")?;
        if rb.stage_travel.iter().any(|t| *t > 0.0) {
            // the stage's spring and damper are explicit forces: stable while one physics step
            // changes the lightest moving part (a carriage and the plate) by little
            let m = rb.stage_mass + rb.plate_mass;
            let h = ph.step;
            r(
                "robot.stage_stiffness",
                rb.stage_stiffness,
                0.0,
                0.25 * m / (h * h),
                "N/m (k h^2 / m <= 0.25 for the explicit spring at this physics step, carriage and plate)",
            )?;
            r(
                "robot.stage_damping",
                rb.stage_damping,
                0.0,
                0.5 * m / h,
                "N s/m (c h / m <= 0.5 for the explicit damper at this physics step, carriage and plate)",
            )?;
        }
        if !(1..=10_000).contains(&ph.iterations) {
            return Err(format!(
                "physics.iterations: {} must be in [1, 10000]",
                ph.iterations
            ));
        }
        r("physics.erp", ph.erp, 0.01, 1.0, "")?;
        r("physics.cfm", ph.cfm, 0.0, 1.0, "")?;
        if !(1..=crate::ode::MAX_CONTACTS).contains(&ph.contacts) {
            return Err(format!(
                "physics.contacts: {} must be in [1, {}]",
                ph.contacts,
                crate::ode::MAX_CONTACTS
            ));
        }
        r("physics.contact_kp", ph.contact_kp, 1.0, 1e12, "N/m")?;
        r("physics.contact_kd", ph.contact_kd, 0.0, 1e9, "N s/m")?;
        r("physics.gravity", ph.gravity, 0.0, 100.0, "m/s2")?;
        let imu = &self.imu;
        r(
            "imu.rate",
            imu.rate,
            1e-3,
            1.0 / ph.step,
            "Hz (up to the physics rate)",
        )?;
        r("imu.noise", imu.noise, 0.0, 1.0, "rad")?;
        for (k, b) in imu.bias.iter().enumerate() {
            r(&format!("imu.bias[{k}]"), *b, -1.0, 1.0, "rad")?;
        }
        if imu.model == ImuModel::Mems {
            r(
                "imu.rate",
                imu.rate,
                50.0,
                1000.0,
                "Hz (a MEMS IMU's output rates)",
            )?;
        }
        // the delays are held in a queue of one entry per physics step: bounded
        r("imu.latency", imu.latency, 0.0, 1.0, "s")?;
        r("imu.link_delay", imu.link_delay, 0.0, 1.0, "s")?;
        r("imu.link_loss", imu.link_loss, 0.0, 0.99, "(a probability)")?;
        crate::limits::check_whole_steps(
            "imu.latency + imu.link_delay",
            imu.latency + imu.link_delay,
            ph.step,
        )?;
        r(
            "imu.filter_time_constant",
            imu.filter_time_constant,
            1e-3,
            1e3,
            "s",
        )?;
        r("imu.mahony_kp", imu.mahony_kp, 0.0, 100.0, "1/s")?;
        r("imu.mahony_ki", imu.mahony_ki, 0.0, 100.0, "1/s2")?;
        r(
            "imu.accel_noise_density",
            imu.accel_noise_density,
            0.0,
            1.0,
            "m/s2/sqrt(Hz)",
        )?;
        r(
            "imu.accel_random_walk",
            imu.accel_random_walk,
            0.0,
            1.0,
            "m/s2/sqrt(s)",
        )?;
        r(
            "imu.accel_bias_instability",
            imu.accel_bias_instability,
            0.0,
            1.0,
            "m/s2",
        )?;
        r(
            "imu.gyro_noise_density",
            imu.gyro_noise_density,
            0.0,
            0.1,
            "rad/s/sqrt(Hz)",
        )?;
        r(
            "imu.gyro_random_walk",
            imu.gyro_random_walk,
            0.0,
            0.1,
            "rad/s/sqrt(s)",
        )?;
        r(
            "imu.gyro_bias_instability",
            imu.gyro_bias_instability,
            0.0,
            0.1,
            "rad/s",
        )?;
        r(
            "imu.bias_correlation_time",
            imu.bias_correlation_time,
            1e-3,
            1e6,
            "s",
        )?;
        for k in 0..3 {
            r(
                &format!("imu.accel_bias[{k}]"),
                imu.accel_bias[k],
                -2.0,
                2.0,
                "m/s2",
            )?;
            r(
                &format!("imu.gyro_bias[{k}]"),
                imu.gyro_bias[k],
                -0.2,
                0.2,
                "rad/s",
            )?;
            let e = imu.accel_scale_error[k];
            r(&format!("imu.accel_scale_error[{k}]"), e, -0.2, 0.2, "")?;
            let e = imu.gyro_scale_error[k];
            r(&format!("imu.gyro_scale_error[{k}]"), e, -0.2, 0.2, "")?;
        }
        self.actuator.check(ph.step)?;
        let la = &self.lookahead;
        for (k, d) in la.distances.iter().enumerate() {
            let lo = if k == 0 { 0.0 } else { la.distances[k - 1] };
            r(
                &format!("lookahead.distances[{k}]"),
                *d,
                lo,
                5.0,
                "m (ahead, increasing)",
            )?;
        }
        r(
            "lookahead.rate",
            la.rate,
            1e-3,
            1.0 / ph.step,
            "Hz (up to the physics rate)",
        )?;
        r("lookahead.noise", la.noise, 0.0, 1.0, "m")?;
        r(
            "lookahead.dropout_probability",
            la.dropout_probability,
            0.0,
            1.0,
            "",
        )?;
        for (k, w) in la.dropout.iter().enumerate() {
            let f = format!("lookahead.dropout[{k}]");
            r(&f, w[0], 0.0, 1e9, "s")?;
            r(&f, w[1], w[0], 1e9, "s (from <= to)")?;
        }
        r("start[0]", self.start[0], -1e6, 1e6, "m")?;
        r("start[1]", self.start[1], -1e6, 1e6, "m")?;
        r("start[2]", self.start[2], -360.0, 360.0, "deg")?;
        for (f, robot) in [
            (
                "faults.stuck_piston.robot",
                self.faults.stuck_piston.as_ref().map(|s| s.robot),
            ),
            (
                "faults.slow_piston.robot",
                self.faults.slow_piston.as_ref().map(|s| s.robot),
            ),
        ] {
            if let Some(robot) = robot
                && !(1..=n).contains(&robot)
            {
                return Err(format!("{f}: {robot} must be in 1..={n}"));
            }
        }
        if let Some(s) = &self.faults.stuck_piston {
            r("faults.stuck_piston.at", s.at, 0.0, 1e9, "s")?;
        }
        if let Some(s) = &self.faults.slow_piston {
            r(
                "faults.slow_piston.max_speed",
                s.max_speed,
                1e-6,
                10.0,
                "m/s",
            )?;
        }
        for (k, w) in self.faults.imu_dropout.iter().enumerate() {
            let f = format!("faults.imu_dropout[{k}]");
            r(&f, w[0], 0.0, 1e9, "s")?;
            r(&f, w[1], w[0], 1e9, "s (from <= to)")?;
        }
        self.terrain
            .check(&self.limits)
            .map_err(|e| format!("terrain.{e}"))
    }
}

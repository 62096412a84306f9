//! What builds a world: robot geometry and actuators (paper Table 1 defaults), payload, IMU,
//! solver, injected faults, and the checks of their values.

use crate::PlantError;
use crate::terrain::Terrain;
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

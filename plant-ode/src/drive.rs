//! The piston drives: what turns a controller's force command into the slider's motion.
//!
//! `actuator.model = "ideal"` (the paper's, every built-in's) is the speed-limited force source
//! of `robot.piston_max_speed`: it pushes with the commanded force until it moves at that speed.
//! `actuator.model = "dc-screw"` is an electric linear actuator as built: a DC motor through a
//! lead screw, driven by a PWM bridge. Per physics step `h`, for each robot:
//!
//! 1. the force command `F` \[N\] sets the bridge's duty `u = clamp(F / stall_force, -1, 1)`
//!    (the force the drive would give at rest), delayed by `latency` (the bus and the driver);
//! 2. the motor's electrical and mechanical lag, a first-order response of time constant
//!    `time_constant`: `u_m += (u - u_m) (1 - exp(-h / tau))`;
//! 3. the DC motor's force-speed line at the rod: `F_rod = stall_force (u_m - v / no_load_speed)`,
//!    capped at `current_limit_force` (the driver's current limit): ODE's slider motor with a
//!    target speed `u_m no_load_speed` and a constraint-force-mixing `no_load_speed /
//!    stall_force`, which is exactly that line, solved implicitly;
//! 4. the screw: with `efficiency <= 0.5` the screw is self-locking, so a load can neither
//!    back-drive it nor overhaul it: while the load pushes against the motor harder than the
//!    line can (the last step's load), or the duty is 0, the rod holds (up to `holding_force`),
//!    and a load that helps the motion does not make it faster than the unloaded speed;
//!    above 0.5 (a ball screw) the line alone, either way;
//! 5. backlash, the play operator: after the motor reverses, the nut crosses the dead band
//!    `backlash` \[m\] at the unloaded speed while the rod stands (held by the screw's friction
//!    and its preload), then drives it again;
//! 6. the length the controller reads is the encoder's, quantised to `encoder_resolution`
//!    (`piston_length`; `piston_velocity` stays the rod's true rate, a tachometer's).
//!
//! Not modelled: the rod moving freely inside the dead band under a load that reverses, the
//! motor's heating, the supply voltage sagging. Defaults: a common 12 V linear-actuator class
//! (a brushed motor and an acme screw; 250 N stall, 32 mm/s unloaded, a 200 N driver limit,
//! 20 ms to 63 %, 0.3 mm of backlash, 10 ms of command latency, a 0.1 mm encoder).

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Which drive the pistons have (`actuator.model`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ActuatorModel {
    /// The paper's speed-limited force source (`robot.piston_max_speed`).
    #[default]
    #[serde(rename = "ideal")]
    Ideal,
    /// A DC motor and lead screw with lag, backlash, latency and an encoder.
    #[serde(rename = "dc-screw")]
    DcScrew,
}

/// The piston drives (`[actuator]`); the `dc-screw` keys are read only by that model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorSpec {
    /// `"ideal"` (default) or `"dc-screw"`.
    pub model: ActuatorModel,
    /// Force at the rod at full duty and rest \[N\] (the force-speed line's intercept).
    pub stall_force: f64,
    /// Speed at full duty and no load [m/s] (the line's other intercept).
    pub no_load_speed: f64,
    /// The driver's current limit, as force at the rod \[N\].
    pub current_limit_force: f64,
    /// The motor's electrical and mechanical time constant \[s\] (to 63 % of a step).
    pub time_constant: f64,
    /// The screw's efficiency \[1\]: at most 0.5 it is self-locking (an acme screw), above it
    /// back-drivable (a ball screw).
    pub efficiency: f64,
    /// The most a self-locking screw holds against a load \[N\].
    pub holding_force: f64,
    /// Backlash: the dead band the nut crosses after a reversal \[m\].
    pub backlash: f64,
    /// Command latency \[s\] (a whole number of physics steps).
    pub latency: f64,
    /// Encoder resolution of the measured length \[m\] (0: exact).
    pub encoder_resolution: f64,
}

impl Default for ActuatorSpec {
    fn default() -> Self {
        Self {
            model: ActuatorModel::Ideal,
            stall_force: 250.0,
            no_load_speed: 0.032,
            current_limit_force: 200.0,
            time_constant: 0.02,
            efficiency: 0.35,
            holding_force: 1000.0,
            backlash: 0.0003,
            latency: 0.01,
            encoder_resolution: 1e-4,
        }
    }
}

impl ActuatorSpec {
    /// Check the values (the message names the key and its range); `step` is the physics step.
    pub fn check(&self, step: f64) -> Result<(), String> {
        let r = crate::check_range;
        r("actuator.stall_force", self.stall_force, 1.0, 1e5, "N")?;
        r(
            "actuator.no_load_speed",
            self.no_load_speed,
            1e-4,
            1.0,
            "m/s",
        )?;
        r(
            "actuator.current_limit_force",
            self.current_limit_force,
            0.0,
            1e5,
            "N",
        )?;
        r("actuator.time_constant", self.time_constant, 0.0, 10.0, "s")?;
        r("actuator.efficiency", self.efficiency, 0.01, 1.0, "")?;
        r("actuator.holding_force", self.holding_force, 0.0, 1e6, "N")?;
        r("actuator.backlash", self.backlash, 0.0, 0.05, "m")?;
        r("actuator.latency", self.latency, 0.0, 1.0, "s")?;
        r(
            "actuator.encoder_resolution",
            self.encoder_resolution,
            0.0,
            0.01,
            "m",
        )?;
        // (the ideal drive has no latency: its default figure does not have to fit the step)
        if self.model == ActuatorModel::DcScrew {
            crate::limits::check_whole_steps("actuator.latency", self.latency, step)?;
        }
        Ok(())
    }

    /// The latency in physics steps of `step` \[s\].
    pub fn latency_steps(&self, step: f64) -> usize {
        (self.latency / step).round() as usize
    }
}

/// What one physics step asks of a slider's motor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorCommand {
    /// Target speed [m/s].
    pub vel: f64,
    /// Force bound \[N\].
    pub fmax: f64,
    /// Constraint force mixing of the motor row [m/s/N]: the force-speed line's slope (0: rigid).
    pub cfm: f64,
}

/// One robot's drive state (`dc-screw`).
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// Duty commands in flight, oldest first (`latency` steps of them).
    pub queue: VecDeque<f64>,
    /// The motor's lagged duty \[1\].
    pub duty: f64,
    /// Where the nut sits in the dead band \[m\]: `-backlash/2` drives the rod out, `+backlash/2`
    /// in.
    pub play: f64,
}

impl Drive {
    /// A drive at rest, the nut against the extending flank (the rod's weight rests on it).
    pub fn new(spec: &ActuatorSpec, step: f64) -> Self {
        Self {
            queue: std::iter::repeat_n(0.0, spec.latency_steps(step)).collect(),
            duty: 0.0,
            play: -0.5 * spec.backlash,
        }
    }

    /// One physics step of `h` \[s\]: the force command `force` \[N\] and the rod's axial
    /// load `load` \[N\], compressive positive (the last step's); returns the slider's motor
    /// for this step.
    pub fn step(&mut self, spec: &ActuatorSpec, h: f64, force: f64, load: f64) -> MotorCommand {
        let u = (force / spec.stall_force).clamp(-1.0, 1.0);
        let u = if self.queue.is_empty() {
            u
        } else {
            self.queue.push_back(u);
            self.queue.pop_front().unwrap_or(0.0)
        };
        self.duty = if spec.time_constant > 0.0 {
            self.duty + (u - self.duty) * (1.0 - (-h / spec.time_constant).exp())
        } else {
            u
        };
        let (vs, fs) = (spec.no_load_speed, spec.stall_force);
        let target = self.duty * vs;
        let hold = MotorCommand {
            vel: 0.0,
            fmax: spec.holding_force,
            cfm: 0.0,
        };
        // the play operator: the nut crosses the dead band before it drives the rod
        let half = 0.5 * spec.backlash;
        if spec.backlash > 0.0 {
            if target > 0.0 && self.play > -half {
                self.play = (self.play - target * h).max(-half);
                return hold;
            }
            if target < 0.0 && self.play < half {
                self.play = (self.play - target * h).min(half);
                return hold;
            }
        }
        let line = MotorCommand {
            vel: target,
            fmax: spec.current_limit_force,
            cfm: vs / fs,
        };
        if spec.efficiency > 0.5 {
            return line;
        }
        // a self-locking screw: neither back-driven nor overhauled
        if self.duty == 0.0 {
            return hold;
        }
        // the load against the motion (compressive opposes extending)
        let against = if target > 0.0 { load } else { -load };
        if against > fs * self.duty.abs() {
            hold
        } else if against < 0.0 {
            // the load helps: the rod goes at the unloaded speed, the screw's friction holds
            // the rest
            MotorCommand {
                vel: target,
                fmax: spec.holding_force,
                cfm: 0.0,
            }
        } else {
            line
        }
    }

    /// The encoder's reading of `length` \[m\].
    pub fn encoder(spec: &ActuatorSpec, length: f64) -> f64 {
        let q = spec.encoder_resolution;
        if q > 0.0 {
            (length / q).round() * q
        } else {
            length
        }
    }

    /// The state as plain numbers: duty, play, then the queue.
    pub fn state(&self) -> Vec<f64> {
        let mut s = vec![self.duty, self.play];
        s.extend(self.queue.iter().copied());
        s
    }

    /// Restore [`Drive::state`]'s numbers; `false` if the queue's length is not this drive's.
    pub fn restore(&mut self, s: &[f64]) -> bool {
        if s.len() != 2 + self.queue.len() {
            return false;
        }
        self.duty = s[0];
        self.play = s[1];
        self.queue = s[2..].iter().copied().collect();
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> ActuatorSpec {
        ActuatorSpec {
            model: ActuatorModel::DcScrew,
            ..Default::default()
        }
    }

    #[test]
    fn the_lag_is_first_order_and_the_latency_a_pure_shift() {
        let s = ActuatorSpec {
            backlash: 0.0,
            ..spec()
        };
        let h = 0.002;
        let mut d = Drive::new(&s, h);
        let n_lat = s.latency_steps(h);
        assert_eq!(n_lat, 5);
        let mut duty = Vec::new();
        for _ in 0..200 {
            d.step(&s, h, 100.0, 0.0);
            duty.push(d.duty);
        }
        // nothing before the latency, then 1 - exp(-t/tau) of the step (0.4)
        assert!(duty[..n_lat].iter().all(|x| *x == 0.0));
        for (k, x) in duty.iter().enumerate().skip(n_lat) {
            let t = (k + 1 - n_lat) as f64 * h;
            let want = 0.4 * (1.0 - (-t / s.time_constant).exp());
            assert!((x - want).abs() < 1e-12, "step {k}: {x} vs {want}");
        }
    }

    #[test]
    fn the_checks_name_the_key_and_its_range_and_refuse_nan() {
        let e = ActuatorSpec {
            latency: 0.003,
            ..spec()
        }
        .check(0.002)
        .unwrap_err();
        assert!(
            e.contains("actuator.latency") && e.contains("whole number"),
            "{e}"
        );
        let e = ActuatorSpec {
            time_constant: f64::NAN,
            ..spec()
        }
        .check(0.002)
        .unwrap_err();
        assert!(
            e.contains("actuator.time_constant") && e.contains("[0, 10]"),
            "{e}"
        );
        assert!(spec().check(0.002).is_ok());
        // the ideal drive's default latency need not fit a coarse step (the frontier's 4 ms)
        assert!(ActuatorSpec::default().check(0.004).is_ok());
        assert!(spec().check(0.004).is_err());
    }

    #[test]
    fn a_reversal_crosses_the_dead_band_before_the_rod_moves() {
        let s = ActuatorSpec {
            latency: 0.0,
            time_constant: 0.0,
            ..spec()
        };
        let h = 0.002;
        let mut d = Drive::new(&s, h);
        // driving out: engaged at once (the nut starts on the extending flank)
        assert!(d.step(&s, h, 125.0, 0.0).vel > 0.0);
        // reversed at half duty: the nut crosses 0.3 mm at 16 mm/s, 18.75 ms, ~10 steps held
        let mut held = 0;
        while d.step(&s, h, -125.0, -1.0).vel == 0.0 {
            held += 1;
            assert!(held < 100);
        }
        let want = s.backlash / (0.5 * s.no_load_speed) / h;
        assert!((held as f64 - want).abs() <= 1.0, "{held} vs {want}");
    }
}

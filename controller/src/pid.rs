//! PID on the piston length: error = target - measured \[m\], output = force \[N\], positive extends.
//!
//! - Derivative on measurement: the D term is `-kd * measured_velocity`, so a step in the target
//!   gives no derivative kick (and no numerical differentiation: the piston's velocity is measured).
//! - Output clamped to `±force_max`.
//! - Anti-windup by conditional integration: the integral does not grow while the output is
//!   saturated in the direction the error pushes, and it is bounded by `±force_max`.
//! - `force_bias` is a constant feed-forward \[N\] (e.g. the static load the piston carries).

/// Gains, limits and state of one piston PID. Plain data, like rapier's `PidController`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// Proportional gain [N/m].
    pub kp: f64,
    /// Integral gain [N/(m s)].
    pub ki: f64,
    /// Derivative gain [N s/m].
    pub kd: f64,
    /// Output limit \[N\].
    pub force_max: f64,
    /// Feed-forward force \[N\].
    pub force_bias: f64,
    /// Integral term (already multiplied by `ki`) \[N\].
    pub integral: f64,
    /// True if the last output was clamped.
    pub saturated: bool,
}

impl Default for Pid {
    fn default() -> Self {
        Self {
            kp: 4000.0,
            ki: 20000.0,
            kd: 200.0,
            force_max: 200.0,
            force_bias: 0.0,
            integral: 0.0,
            saturated: false,
        }
    }
}

impl Pid {
    /// One update over `dt` \[s\]; returns the force \[N\].
    pub fn update(&mut self, target: f64, measured: f64, measured_velocity: f64, dt: f64) -> f64 {
        let error = target - measured;
        let unclamped_without_i = self.kp * error - self.kd * measured_velocity + self.force_bias;
        let candidate_integral =
            (self.integral + self.ki * error * dt).clamp(-self.force_max, self.force_max);
        let out = unclamped_without_i + candidate_integral;
        // Integrate only if that does not push further into a saturated output.
        let pushing_out =
            (out > self.force_max && error > 0.0) || (out < -self.force_max && error < 0.0);
        if !pushing_out {
            self.integral = candidate_integral;
        }
        let raw = unclamped_without_i + self.integral;
        let force = raw.clamp(-self.force_max, self.force_max);
        self.saturated = force != raw;
        force
    }

    /// The gains, limits and integral as numbers, in field order (`kp`, `ki`, `kd`,
    /// `force_max`, `force_bias`, `integral`), for a model's saved state; with
    /// [`Pid::from_numbers`] the state round-trips bit for bit.
    pub fn numbers(&self) -> [f64; 6] {
        [
            self.kp,
            self.ki,
            self.kd,
            self.force_max,
            self.force_bias,
            self.integral,
        ]
    }

    /// A PID from [`Pid::numbers`] and its `saturated` flag.
    pub fn from_numbers(g: [f64; 6], saturated: bool) -> Self {
        Self {
            kp: g[0],
            ki: g[1],
            kd: g[2],
            force_max: g[3],
            force_bias: g[4],
            integral: g[5],
            saturated,
        }
    }

    /// Forget the integral.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.saturated = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A piston: mass m \[kg\] with viscous friction c [N s/m] and a constant load \[N\].
    fn simulate(pid: &mut Pid, target: f64, load: f64, seconds: f64) -> (Vec<f64>, f64) {
        let (m, c, dt) = (2.0, 20.0, 0.001);
        let (mut x, mut v) = (0.0, 0.0);
        let mut xs = vec![];
        let mut fmax_seen: f64 = 0.0;
        for _ in 0..(seconds / dt) as usize {
            let f = pid.update(target, x, v, dt);
            fmax_seen = fmax_seen.max(f.abs());
            let a = (f - c * v - load) / m;
            v += a * dt;
            x += v * dt;
            xs.push(x);
        }
        (xs, fmax_seen)
    }

    #[test]
    fn step_response_settles_without_offset_under_load() {
        let mut pid = Pid::default();
        let (xs, fmax) = simulate(&mut pid, 0.05, 20.0, 3.0);
        let last = *xs.last().unwrap();
        assert!((last - 0.05).abs() < 1e-4, "settled at {last}");
        let overshoot = xs.iter().cloned().fold(f64::MIN, f64::max) - 0.05;
        assert!(overshoot < 0.01, "overshoot {overshoot}");
        assert!(fmax <= pid.force_max);
    }

    #[test]
    fn output_is_clamped() {
        let mut pid = Pid::default();
        let f = pid.update(10.0, 0.0, 0.0, 0.001);
        assert_eq!(f, pid.force_max);
        assert!(pid.saturated);
        let f = pid.update(-10.0, 0.0, 0.0, 0.001);
        assert_eq!(f, -pid.force_max);
    }

    #[test]
    fn no_windup_while_saturated() {
        // Hold a huge error for 10 s against a wall: the integral must not grow.
        let mut pid = Pid {
            force_max: 50.0,
            ..Default::default()
        };
        for _ in 0..10_000 {
            pid.update(1.0, 0.0, 0.0, 0.001);
        }
        assert_eq!(pid.integral, 0.0, "integral wound up");
        // When the error flips, the output leaves the limit at once.
        let f = pid.update(-0.001, 0.0, 0.0, 0.001);
        assert!(f < 0.0);
    }

    #[test]
    fn derivative_acts_on_measurement_only() {
        let mut pid = Pid {
            ki: 0.0,
            ..Default::default()
        };
        let a = pid.update(0.01, 0.0, 0.0, 0.001);
        let b = pid.update(0.02, 0.0, 0.0, 0.001); // target step: no derivative kick
        assert!((b - 2.0 * a).abs() < 1e-9);
        let c = pid.update(0.02, 0.0, 0.1, 0.001); // moving out: damped
        assert!((b - c - pid.kd * 0.1).abs() < 1e-9);
    }
}

//! Skid-steer kinematics: a four-wheeled robot whose two wheels on a side turn at one speed.
//!
//! Treated as a unicycle with an effective track width: `v_left = v - omega W/2`,
//! `v_right = v + omega W/2`, wheel speed = side speed / radius. Skidding makes the effective
//! track wider than the geometric one; `track_factor >= 1` scales it.

/// Geometry of a skid-steer robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkidSteer {
    /// Distance between left and right wheel centres \[m\].
    pub track_width: f64,
    /// Wheel radius \[m\].
    pub wheel_radius: f64,
    /// Effective/geometric track width \[1\] (>= 1 for skidding).
    pub track_factor: f64,
}

impl Default for SkidSteer {
    fn default() -> Self {
        Self {
            track_width: 0.22,
            wheel_radius: 0.05,
            track_factor: 1.0,
        }
    }
}

impl SkidSteer {
    /// Wheel angular speeds `(left, right)` [rad/s] for body speed `v` [m/s], yaw rate `omega`
    /// [rad/s].
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> (f64, f64) {
        let half = 0.5 * self.track_width * self.track_factor;
        (
            (v - omega * half) / self.wheel_radius,
            (v + omega * half) / self.wheel_radius,
        )
    }

    /// Body `(v, omega)` from wheel speeds [rad/s]; inverse of [`SkidSteer::wheel_speeds`].
    pub fn body_velocity(&self, left: f64, right: f64) -> (f64, f64) {
        let w = self.track_width * self.track_factor;
        (
            0.5 * self.wheel_radius * (left + right),
            self.wheel_radius * (right - left) / w,
        )
    }
}

/// The paper's discrete unicycle step `q(t+dt) = q(t) + B(q) u dt` (exact arc when omega != 0).
pub fn unicycle_step(x: f64, y: f64, yaw: f64, v: f64, omega: f64, dt: f64) -> (f64, f64, f64) {
    if omega.abs() < 1e-12 {
        (x + v * yaw.cos() * dt, y + v * yaw.sin() * dt, yaw)
    } else {
        let yaw2 = yaw + omega * dt;
        let r = v / omega;
        (
            x + r * (yaw2.sin() - yaw.sin()),
            y - r * (yaw2.cos() - yaw.cos()),
            yaw2,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_speeds_round_trip_and_signs() {
        let k = SkidSteer {
            track_factor: 1.3,
            ..Default::default()
        };
        let (l, r) = k.wheel_speeds(0.1, 0.5);
        assert!(
            r > l,
            "turning left (positive omega) needs the right side faster"
        );
        let (v, w) = k.body_velocity(l, r);
        assert!((v - 0.1).abs() < 1e-12 && (w - 0.5).abs() < 1e-12);
        let (l, r) = k.wheel_speeds(0.2, 0.0);
        assert_eq!(l, r);
        assert!((l - 4.0).abs() < 1e-12);
    }

    #[test]
    fn unicycle_circle_closes() {
        let (mut x, mut y, mut yaw) = (0.0, 0.0, 0.0);
        let omega = 0.5;
        let n = 1000;
        let dt = 2.0 * std::f64::consts::PI / omega / n as f64;
        for _ in 0..n {
            (x, y, yaw) = unicycle_step(x, y, yaw, 0.1, omega, dt);
        }
        assert!(x.abs() < 1e-9 && y.abs() < 1e-9);
        assert!((yaw - 2.0 * std::f64::consts::PI).abs() < 1e-9);
    }
}

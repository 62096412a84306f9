//! Attitude estimation from an IMU's accelerometer and gyro: roll and pitch of the body the
//! IMU is fixed to, as an on-board estimator computes them (no magnetometer: yaw is not
//! observed). Pure functions and plain data, stepped at the IMU's sample rate.
//!
//! Frames (REP-103, see the crate docs): the body's x forward, y left, z up; `R` maps body to
//! world. The accelerometer measures the specific force in the body frame, `f = R^T (a - g)`
//! with `g = (0, 0, -9.81)` m/s2: at rest `f = R^T (0, 0, 9.81)`, whose direction gives the tilt
//! ([`accel_tilt`]); under an acceleration `a` that direction errs by `atan(|a_h| / g)`. The gyro
//! measures the body rates `w = R^T omega` \[rad/s\]; integrated they hold the tilt through
//! accelerations but drift with the gyro's bias. The two filters here blend the two:
//!
//! - [`Complementary`]: the gyro-integrated Euler angles high-passed, the accelerometer's
//!   tilt low-passed, one time constant `tau` \[s\] between them (the classic first-order
//!   complementary filter: below `1 / (2 pi tau)` Hz the estimate follows the accelerometer).
//! - [`Mahony`]: a quaternion integrated from the gyro rates plus a proportional-integral
//!   correction `kp e + ki int(e)` by the error `e = f/|f| x v` between the measured and the
//!   estimated gravity direction (Mahony, Hamel & Pflimlin 2008, the "explicit complementary
//!   filter"); `ki` also estimates the gyro bias.
//!
//! Both start from the first sample's accelerometer tilt (as a device does at power-up).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Roll and pitch \[rad\] (ZYX) of a body whose accelerometer reads the specific force `f` in
/// its own frame, taking `f` for gravity alone: `atan2(f_y, f_z)`, `atan2(-f_x, |f_yz|)`.
pub fn accel_tilt(f: &Vector3<f64>) -> (f64, f64) {
    let roll = f.y.atan2(f.z);
    let pitch = (-f.x).atan2((f.y * f.y + f.z * f.z).sqrt());
    (roll, pitch)
}

/// The first-order complementary filter on roll and pitch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Complementary {
    /// Crossover time constant \[s\]: the accelerometer's weight per sample is `dt / (tau + dt)`.
    pub tau: f64,
    /// Estimated roll, pitch \[rad\]; `None` before the first sample.
    pub angles: Option<(f64, f64)>,
}

impl Complementary {
    /// A filter of time constant `tau` \[s\], not started.
    pub fn new(tau: f64) -> Self {
        Self { tau, angles: None }
    }

    /// One sample: specific force `f` [m/s2] and body rates `w` [rad/s] over `dt` \[s\];
    /// returns roll, pitch \[rad\].
    pub fn update(&mut self, f: &Vector3<f64>, w: &Vector3<f64>, dt: f64) -> (f64, f64) {
        let (ra, pa) = accel_tilt(f);
        let (r, p) = match self.angles {
            None => (ra, pa),
            Some((r, p)) => {
                // ZYX Euler rates from body rates
                let rd = w.x + (w.y * r.sin() + w.z * r.cos()) * p.tan();
                let pd = w.y * r.cos() - w.z * r.sin();
                let a = self.tau / (self.tau + dt);
                (
                    a * (r + rd * dt) + (1.0 - a) * ra,
                    a * (p + pd * dt) + (1.0 - a) * pa,
                )
            }
        };
        self.angles = Some((r, p));
        (r, p)
    }
}

/// Mahony's explicit complementary filter (no magnetometer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mahony {
    /// Proportional gain [1/s].
    pub kp: f64,
    /// Integral gain [1/s2] (0: no gyro bias estimate).
    pub ki: f64,
    /// Estimated attitude (body to world); `None` before the first sample.
    pub q: Option<UnitQuaternion<f64>>,
    /// The integral of the error: minus the gyro bias estimate [rad/s].
    pub integral: Vector3<f64>,
}

impl Mahony {
    /// A filter of gains `kp`, `ki`, not started.
    pub fn new(kp: f64, ki: f64) -> Self {
        Self {
            kp,
            ki,
            q: None,
            integral: Vector3::zeros(),
        }
    }

    /// One sample: specific force `f` [m/s2] and body rates `w` [rad/s] over `dt` \[s\];
    /// returns roll, pitch \[rad\].
    pub fn update(&mut self, f: &Vector3<f64>, w: &Vector3<f64>, dt: f64) -> (f64, f64) {
        let q = match self.q {
            None => {
                let (r, p) = accel_tilt(f);
                UnitQuaternion::from_euler_angles(r, p, 0.0)
            }
            Some(q) => {
                let mut w = *w;
                let n = f.norm();
                if n > 1e-9 {
                    // measured against estimated "up" in the body frame
                    let up = q.inverse_transform_vector(&Vector3::z());
                    let e = (f / n).cross(&up);
                    self.integral += self.ki * e * dt;
                    w += self.kp * e + self.integral;
                }
                // q <- q (x) exp(w dt / 2)
                let half = w * (0.5 * dt);
                let dq = UnitQuaternion::from_quaternion(Quaternion::from_parts(1.0, half));
                q * dq
            }
        };
        self.q = Some(q);
        let (r, p, _) = q.euler_angles();
        (r, p)
    }
}

/// A selectable estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimator {
    /// [`Complementary`].
    Complementary(Complementary),
    /// [`Mahony`].
    Mahony(Mahony),
}

impl Estimator {
    /// One sample (see [`Complementary::update`]).
    pub fn update(&mut self, f: &Vector3<f64>, w: &Vector3<f64>, dt: f64) -> (f64, f64) {
        match self {
            Estimator::Complementary(c) => c.update(f, w, dt),
            Estimator::Mahony(m) => m.update(f, w, dt),
        }
    }

    /// The filter's state as plain numbers (for a saved state): started flag, then
    /// roll, pitch (complementary) or the quaternion w, x, y, z and the integral (Mahony).
    pub fn state(&self) -> Vec<f64> {
        match self {
            Estimator::Complementary(c) => {
                let (r, p) = c.angles.unwrap_or((0.0, 0.0));
                vec![f64::from(u8::from(c.angles.is_some())), r, p]
            }
            Estimator::Mahony(m) => {
                let q = m.q.unwrap_or_else(UnitQuaternion::identity);
                let i = m.integral;
                vec![
                    f64::from(u8::from(m.q.is_some())),
                    q.w,
                    q.i,
                    q.j,
                    q.k,
                    i.x,
                    i.y,
                    i.z,
                ]
            }
        }
    }

    /// Restore what [`Estimator::state`] gave; `false` if `s` is not one of this filter's.
    pub fn restore(&mut self, s: &[f64]) -> bool {
        match self {
            Estimator::Complementary(c) if s.len() == 3 => {
                c.angles = (s[0] != 0.0).then_some((s[1], s[2]));
                true
            }
            Estimator::Mahony(m) if s.len() == 8 => {
                // the stored components of a unit quaternion, taken as they are (bit for bit)
                m.q = (s[0] != 0.0).then(|| {
                    UnitQuaternion::new_unchecked(Quaternion::new(s[1], s[2], s[3], s[4]))
                });
                m.integral = Vector3::new(s[5], s[6], s[7]);
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    const G: f64 = 9.81;

    /// The specific force a level-free IMU at attitude (roll, pitch) reads at rest.
    fn at_rest(roll: f64, pitch: f64) -> Vector3<f64> {
        let r = Rotation3::from_euler_angles(roll, pitch, 0.3);
        r.inverse() * Vector3::new(0.0, 0.0, G)
    }

    #[test]
    fn the_accelerometer_tilt_of_a_body_at_rest_is_its_attitude() {
        for (r, p) in [
            (0.0, 0.0),
            (0.1, -0.2),
            (-0.3, 0.05),
            (0.0, 5f64.to_radians()),
        ] {
            let (er, ep) = accel_tilt(&at_rest(r, p));
            assert!(
                (er - r).abs() < 1e-12 && (ep - p).abs() < 1e-12,
                "{r} {p}: {er} {ep}"
            );
        }
        // pitched 5 deg: the x axis reads g sin(5 deg) (nose down positive pitch: -x)
        let f = at_rest(0.0, 5f64.to_radians());
        assert!(
            (f.x.abs() - G * 5f64.to_radians().sin()).abs() < 1e-12,
            "{f}"
        );
    }

    /// A level IMU under a constant forward acceleration `a` for `t` seconds, sampled at 200 Hz:
    /// the accelerometer-only pitch errs by atan(a/g); each filter's by its bound.
    #[test]
    fn under_a_forward_acceleration_the_filters_err_less_than_the_accelerometer() {
        let (a, t, dt) = (1.0, 0.5, 0.005);
        let moving = Vector3::new(a, 0.0, G);
        let accel_only = accel_tilt(&moving).1.abs();
        assert!((accel_only - (a / G).atan()).abs() < 1e-12);
        let run = |mut e: Estimator| {
            // level and at rest for 2 s, then accelerating
            for _ in 0..400 {
                e.update(&Vector3::new(0.0, 0.0, G), &Vector3::zeros(), dt);
            }
            let mut worst = 0.0f64;
            for _ in 0..(t / dt) as usize {
                worst = worst.max(e.update(&moving, &Vector3::zeros(), dt).1.abs());
            }
            worst
        };
        // complementary, tau = 2 s: a first-order low-pass of the accelerometer's error,
        // atan(a/g) (1 - exp(-t/tau)) = 0.22 of it after 0.5 s (stated bound: 0.25)
        let c = run(Estimator::Complementary(Complementary::new(2.0)));
        assert!(c < 0.25 * accel_only, "complementary {c} vs {accel_only}");
        assert!(
            c > 0.1 * accel_only,
            "complementary {c}: it should follow slowly"
        );
        // Mahony, kp = 0.5: the same order (the error's rate about kp times the angle error)
        let m = run(Estimator::Mahony(Mahony::new(0.5, 0.0)));
        assert!(m < 0.3 * accel_only, "mahony {m} vs {accel_only}");
    }

    #[test]
    fn a_rotation_is_tracked_through_the_gyro() {
        // rolling at 0.2 rad/s for 2 s from level, the accelerometer agreeing all along
        for e0 in [
            Estimator::Complementary(Complementary::new(1.0)),
            Estimator::Mahony(Mahony::new(1.0, 0.1)),
        ] {
            let mut e = e0;
            let dt = 0.01;
            let mut out = (0.0, 0.0);
            for k in 0..=200 {
                let r = 0.2 * k as f64 * dt;
                out = e.update(&at_rest(r, 0.0), &Vector3::new(0.2, 0.0, 0.0), dt);
            }
            assert!(
                (out.0 - 0.4).abs() < 2e-3 && out.1.abs() < 1e-3,
                "{e0:?}: {out:?}"
            );
            // its state restores bit for bit
            let mut f = e0;
            assert!(f.restore(&e.state()));
            assert_eq!(f.state(), e.state());
        }
    }

    #[test]
    fn mahony_integral_learns_a_gyro_bias() {
        let mut m = Mahony::new(1.0, 0.3);
        let bias = Vector3::new(0.01, -0.02, 0.0);
        let mut out = (1.0, 1.0);
        for _ in 0..6000 {
            out = m.update(&at_rest(0.0, 0.0), &bias, 0.01);
        }
        assert!(out.0.abs() < 1e-4 && out.1.abs() < 1e-4, "{out:?}");
        assert!((m.integral + bias).norm() < 1e-3, "{}", m.integral);
    }
}

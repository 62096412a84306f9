//! The payload's IMU as a device: what it measures, its errors, its on-board attitude filter,
//! and the delays between a sample and the robots that use it (`[imu]`, see [`ImuSpec`]).
//!
//! The MEMS model samples at `rate`: the accelerometer reads the specific force in the
//! payload frame, `f = R^T (a - g)`, with `a` the payload's mean acceleration over the sample
//! interval (the velocity change over it: what a delta-velocity IMU integrates), the gyro the
//! body rates `R^T omega`; each axis then `(1 + scale_error) * true + bias + noise`, where the
//! bias is the turn-on bias plus a random walk plus a Gauss-Markov bias instability, and the
//! noise is white of the configured density (sigma = density * sqrt(rate)). The filter
//! (`controller::attitude`) turns them into roll and pitch. Both models' readings then wait
//! `latency + link_delay` (a queue, one entry per sample) and a lost sample
//! (`link_loss`) leaves the last one held.

use crate::config::{ImuFilter, ImuModel, ImuSpec};
use crate::rng::Rng;
use controller::attitude::{Complementary, Estimator, Mahony};
use nalgebra::Vector3;
use std::collections::VecDeque;

/// A reading: roll, pitch, yaw \[rad\], body rates x, y, z [rad/s].
pub type Reading = [f64; 6];

/// The MEMS model's error processes and filter (absent for the ideal model).
#[derive(Debug, Clone, PartialEq)]
pub struct Mems {
    /// Accelerometer bias: random walk part, Gauss-Markov part, per axis [m/s2].
    pub accel_walk: [f64; 3],
    /// The accelerometer's Gauss-Markov bias [m/s2].
    pub accel_gm: [f64; 3],
    /// Gyro bias, random walk part [rad/s].
    pub gyro_walk: [f64; 3],
    /// Gyro Gauss-Markov bias [rad/s].
    pub gyro_gm: [f64; 3],
    /// The payload's velocity at the last sample [m/s] (world), once there is one.
    pub last_v: Option<[f64; 3]>,
    /// The accelerometer's last reading (specific force, payload frame) [m/s2].
    pub last_f: [f64; 3],
    /// The attitude filter.
    pub filter: Estimator,
}

/// One sensor triad's error figures (see [`ImuSpec`]).
struct Errors {
    noise_density: f64,
    random_walk: f64,
    instability: f64,
    bias: [f64; 3],
    scale: [f64; 3],
}

impl Errors {
    /// The reading of `truth` over a sample of `dt`: each axis `(1 + scale) truth + bias +
    /// walk + gm + noise`, stepping the random walk `walk` and the Gauss-Markov bias `gm`
    /// (`phi = exp(-dt / T)`); draws three deviates per axis, x to z.
    fn read(
        &self,
        truth: &Vector3<f64>,
        walk: &mut [f64; 3],
        gm: &mut [f64; 3],
        dt: f64,
        phi: f64,
        rng: &mut Rng,
    ) -> Vector3<f64> {
        let drive = (1.0 - phi * phi).sqrt();
        Vector3::from_fn(|k, _| {
            walk[k] += self.random_walk * dt.sqrt() * rng.normal();
            gm[k] = phi * gm[k] + self.instability * drive * rng.normal();
            let noise = self.noise_density * (1.0 / dt).sqrt() * rng.normal();
            (1.0 + self.scale[k]) * truth[k] + self.bias[k] + walk[k] + gm[k] + noise
        })
    }
}

/// The device: the error processes, the filter and the delay queue.
#[derive(Debug, Clone, PartialEq)]
pub struct Imu {
    /// The MEMS model's part.
    pub mems: Option<Mems>,
    /// Readings waiting for their time: (sample time \[s\], reading).
    pub queue: VecDeque<(f64, Reading)>,
    /// Link-loss generator.
    pub link_rng: Rng,
}

impl Imu {
    /// A device as `spec` makes it.
    pub fn new(spec: &ImuSpec) -> Self {
        let mems = (spec.model == ImuModel::Mems).then(|| Mems {
            accel_walk: [0.0; 3],
            accel_gm: [0.0; 3],
            gyro_walk: [0.0; 3],
            gyro_gm: [0.0; 3],
            last_v: None,
            last_f: [0.0; 3],
            filter: match spec.filter {
                ImuFilter::Complementary => {
                    Estimator::Complementary(Complementary::new(spec.filter_time_constant))
                }
                ImuFilter::Mahony => Estimator::Mahony(Mahony::new(spec.mahony_kp, spec.mahony_ki)),
            },
        });
        Self {
            mems,
            queue: VecDeque::new(),
            link_rng: Rng(spec.seed ^ 0x4c49_4e4b),
        }
    }

    /// The total delay from a sample to its use \[s\].
    pub fn delay(spec: &ImuSpec) -> f64 {
        spec.latency + spec.link_delay
    }

    /// Does this device do more than the paper's sensor (a delay, a lossy link, MEMS)?
    pub fn is_plain(spec: &ImuSpec) -> bool {
        spec.model == ImuModel::Ideal && Self::delay(spec) == 0.0 && spec.link_loss == 0.0
    }

    /// One MEMS sample: the true attitude `rot` (body to world), the payload's velocity `v`
    /// and angular velocity `omega` (world) at the sample, `gravity` \[m/s2\], the interval `dt`;
    /// draws from `rng` in a fixed order. Returns the filter's roll, pitch and the gyro's rates.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_mems(
        &mut self,
        spec: &ImuSpec,
        rot: &nalgebra::Rotation3<f64>,
        v: Vector3<f64>,
        omega: Vector3<f64>,
        gravity: f64,
        dt: f64,
        rng: &mut Rng,
    ) -> (f64, f64, [f64; 3]) {
        let m = self.mems.as_mut().expect("a MEMS device");
        let a = m
            .last_v
            .map_or(Vector3::zeros(), |p| (v - Vector3::from(p)) / dt);
        m.last_v = Some([v.x, v.y, v.z]);
        let f_true = rot.inverse() * (a + Vector3::new(0.0, 0.0, gravity));
        let w_true = rot.inverse() * omega;
        // the bias processes: random walk (sigma grows as K sqrt(t)) and Gauss-Markov
        let phi = (-dt / spec.bias_correlation_time).exp();
        let accel = Errors {
            noise_density: spec.accel_noise_density,
            random_walk: spec.accel_random_walk,
            instability: spec.accel_bias_instability,
            bias: spec.accel_bias,
            scale: spec.accel_scale_error,
        };
        let gyro = Errors {
            noise_density: spec.gyro_noise_density,
            random_walk: spec.gyro_random_walk,
            instability: spec.gyro_bias_instability,
            bias: spec.gyro_bias,
            scale: spec.gyro_scale_error,
        };
        let f = accel.read(&f_true, &mut m.accel_walk, &mut m.accel_gm, dt, phi, rng);
        let w = gyro.read(&w_true, &mut m.gyro_walk, &mut m.gyro_gm, dt, phi, rng);
        m.last_f = [f.x, f.y, f.z];
        let (r, p) = m.filter.update(&f, &w, dt);
        (r, p, [w.x, w.y, w.z])
    }

    /// Queue `reading` taken at `t` (dropped with probability `link_loss`: the link lost it).
    pub fn send(&mut self, spec: &ImuSpec, t: f64, reading: Reading) {
        let lost = spec.link_loss > 0.0 && self.link_rng.uniform() < spec.link_loss;
        if !lost {
            self.queue.push_back((t, reading));
        }
    }

    /// The newest reading due at `t` (taken at or before `t - delay`), if one came due.
    pub fn receive(&mut self, spec: &ImuSpec, t: f64) -> Option<Reading> {
        let due = t - Self::delay(spec) + 1e-9;
        let mut out = None;
        while self.queue.front().is_some_and(|(ts, _)| *ts <= due) {
            out = self.queue.pop_front().map(|(_, r)| r);
        }
        out
    }

    /// The state as plain numbers (for a saved state).
    pub fn state(&self) -> Vec<f64> {
        let mut s = vec![f64::from(u8::from(self.mems.is_some()))];
        if let Some(m) = &self.mems {
            s.extend(m.accel_walk);
            s.extend(m.accel_gm);
            s.extend(m.gyro_walk);
            s.extend(m.gyro_gm);
            s.push(f64::from(u8::from(m.last_v.is_some())));
            s.extend(m.last_v.unwrap_or([0.0; 3]));
            s.extend(m.last_f);
            let f = m.filter.state();
            s.push(f.len() as f64);
            s.extend(f);
        }
        s.push(self.queue.len() as f64);
        for (t, r) in &self.queue {
            s.push(*t);
            s.extend(r);
        }
        s
    }

    /// Restore [`Imu::state`]'s numbers into a device built from the same spec.
    pub fn restore(&mut self, s: &[f64]) -> Result<(), String> {
        let mut it = s.iter().copied();
        let mut next = || {
            it.next()
                .ok_or_else(|| "the IMU state is short".to_string())
        };
        let has_mems = next()? != 0.0;
        if has_mems != self.mems.is_some() {
            return Err("the IMU state is of another IMU model".into());
        }
        if let Some(m) = &mut self.mems {
            for arr in [
                &mut m.accel_walk,
                &mut m.accel_gm,
                &mut m.gyro_walk,
                &mut m.gyro_gm,
            ] {
                for x in arr.iter_mut() {
                    *x = next()?;
                }
            }
            let has_v = next()? != 0.0;
            let v = [next()?, next()?, next()?];
            m.last_v = has_v.then_some(v);
            m.last_f = [next()?, next()?, next()?];
            let n = next()?;
            if !(0.0..=16.0).contains(&n) {
                return Err(format!("an IMU filter state of {n} numbers"));
            }
            let f: Vec<f64> = (0..n as usize).map(|_| next()).collect::<Result<_, _>>()?;
            if !m.filter.restore(&f) {
                return Err("the IMU filter state is of another filter".into());
            }
        }
        let n = next()?;
        if !(0.0..=1e6).contains(&n) {
            return Err(format!("an IMU queue of {n} readings"));
        }
        self.queue.clear();
        for _ in 0..n as usize {
            let t = next()?;
            let mut r = [0.0; 6];
            for x in &mut r {
                *x = next()?;
            }
            self.queue.push_back((t, r));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn mems_only(f: impl FnOnce(&mut ImuSpec)) -> ImuSpec {
        let mut s = ImuSpec::error_free_mems(100.0);
        f(&mut s);
        s
    }

    /// Overlapping Allan deviation of rate samples `x` (interval `dt`) at averaging time
    /// `m * dt`.
    fn allan(x: &[f64], m: usize, dt: f64) -> f64 {
        // from the integrated angle: sigma^2 = sum (th[k+2m] - 2 th[k+m] + th[k])^2 /
        // (2 tau^2 (N - 2m))
        let mut th = vec![0.0];
        for v in x {
            th.push(th.last().unwrap() + v * dt);
        }
        let tau = m as f64 * dt;
        let n = th.len() - 2 * m;
        let s: f64 = (0..n)
            .map(|k| (th[k + 2 * m] - 2.0 * th[k + m] + th[k]).powi(2))
            .sum();
        (s / (2.0 * tau * tau * n as f64)).sqrt()
    }

    #[test]
    fn a_gyro_bias_random_walk_has_its_allan_deviation_at_one_second() {
        let dt = 0.01;
        let mut rng = Rng(7);
        // `n` gyro samples (axis `axis`) of a level IMU at rest
        let mut rates = |spec: &ImuSpec, n: usize, axis: usize| -> Vec<f64> {
            let mut imu = Imu::new(spec);
            let (rot, zero) = (Rotation3::identity(), Vector3::zeros());
            (0..n)
                .map(|_| {
                    imu.sample_mems(spec, &rot, zero, zero, 9.81, dt, &mut rng)
                        .2[axis]
                })
                .collect()
        };
        let k = 2e-4;
        let got = allan(
            &rates(&mems_only(|s| s.gyro_random_walk = k), 200_000, 0),
            100,
            dt,
        );
        let want = k * (1.0f64 / 3.0).sqrt();
        assert!(
            (got / want - 1.0).abs() < 0.2,
            "Allan deviation at 1 s: {got} vs {want}"
        );
        // and white noise of density N: N / sqrt(tau) at tau = 1 s
        let n = 1e-3;
        let got = allan(
            &rates(&mems_only(|s| s.gyro_noise_density = n), 100_000, 1),
            100,
            dt,
        );
        assert!((got / n - 1.0).abs() < 0.2, "white noise: {got} vs {n}");
    }

    #[test]
    fn the_accelerometer_reads_gravity_and_the_acceleration_in_the_body_frame() {
        let spec = mems_only(|s| s.filter_time_constant = 1e-12);
        let mut imu = Imu::new(&spec);
        let mut rng = Rng(1);
        let pitch = 5f64.to_radians();
        let rot = Rotation3::from_euler_angles(0.0, pitch, 0.0);
        // at rest: the filter (tau 1 ps: the accelerometer's tilt) reads the pitch
        let (_, p, _) = imu.sample_mems(
            &spec,
            &rot,
            Vector3::zeros(),
            Vector3::zeros(),
            9.81,
            0.01,
            &mut rng,
        );
        assert!((p - pitch).abs() < 1e-12, "{p}");
        // a level IMU accelerating forward at 1 m/s2: the accelerometer-only pitch errs by
        // atan(a / g)
        let level = Rotation3::identity();
        let v0 = Vector3::zeros();
        let mut imu = Imu::new(&spec);
        imu.sample_mems(&spec, &level, v0, v0, 9.81, 0.01, &mut rng);
        let (_, p, _) = imu.sample_mems(
            &spec,
            &level,
            Vector3::new(0.01, 0.0, 0.0),
            v0,
            9.81,
            0.01,
            &mut rng,
        );
        assert!((p.abs() - (1.0f64 / 9.81).atan()).abs() < 1e-3, "{p}");
    }

    #[test]
    fn a_delay_shifts_the_readings_by_exactly_it_and_a_lossy_link_holds() {
        let spec = ImuSpec {
            latency: 0.03,
            link_delay: 0.02,
            ..Default::default()
        };
        let mut imu = Imu::new(&spec);
        let mut got = Vec::new();
        for k in 0..100 {
            let t = k as f64 * 0.01;
            imu.send(&spec, t, [t, 0.0, 0.0, 0.0, 0.0, 0.0]);
            got.push(imu.receive(&spec, t).map(|r| r[0]));
        }
        assert!(got[..5].iter().all(Option::is_none), "{got:?}");
        for (k, g) in got.iter().enumerate().skip(5) {
            let want = (k - 5) as f64 * 0.01;
            assert!((g.unwrap() - want).abs() < 1e-12, "{k}: {g:?}");
        }
        let lossy = ImuSpec {
            link_loss: 0.3,
            ..Default::default()
        };
        let mut imu = Imu::new(&lossy);
        let lost = (0..10_000)
            .filter(|k| {
                imu.send(&lossy, *k as f64, [0.0; 6]);
                imu.receive(&lossy, *k as f64).is_none()
            })
            .count();
        assert!((lost as f64 / 1e4 - 0.3).abs() < 0.02, "{lost}");
    }

    #[test]
    fn the_state_restores() {
        let spec = ImuSpec {
            model: ImuModel::Mems,
            filter: ImuFilter::Mahony,
            latency: 0.04,
            ..Default::default()
        };
        let mut imu = Imu::new(&spec);
        let mut rng = Rng(3);
        let rot = Rotation3::from_euler_angles(0.1, -0.05, 0.2);
        for k in 0..10 {
            let r = imu.sample_mems(
                &spec,
                &rot,
                Vector3::zeros(),
                Vector3::zeros(),
                9.81,
                0.01,
                &mut rng,
            );
            imu.send(
                &spec,
                k as f64 * 0.01,
                [r.0, r.1, 0.0, r.2[0], r.2[1], r.2[2]],
            );
        }
        let mut other = Imu::new(&spec);
        other.restore(&imu.state()).unwrap();
        assert_eq!(other, imu);
        assert!(Imu::new(&ImuSpec::default()).restore(&imu.state()).is_err());
    }
}

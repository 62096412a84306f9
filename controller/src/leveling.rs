//! The plane law: one robot's piston length target from the payload's roll and pitch.
//!
//! A tilt `(roll, pitch)` raises the payload above robot `i` at `(x_i, y_i)` by about
//! `-pitch x_i + roll y_i` (see [`crate::frame`]). The paper's law `dL = B theta` cancels that rise,
//! so with REP-103 signs each robot's row of `B` is `(-(y_i - y_c), x_i - x_c)` applied to
//! `(roll - roll_d, pitch - pitch_d)`:
//!
//! `dL_i = gain * ((pitch - pitch_d) (x_i - x_c) - (roll - roll_d) (y_i - y_c))`
//!
//! `(x_c, y_c)` is the centroid of the formation's pistons (default 0, the paper's form). Tilting
//! about the centroid instead of the payload origin changes no angle, but makes the corrections of
//! the team sum to zero, so the mean piston length stays at `mean_length` instead of drifting to a
//! stroke limit (the paper's `B` has no constant column).
//!
//! Two ways to apply `dL` every IMU sample:
//! - [`LevelingMode::Paper`]: `L = L_prev + dL` (Algorithm 1 of the paper). It integrates the
//!   correction, so a piston that lags its target accumulates corrections.
//! - [`LevelingMode::Measured`]: `L = L_measured + dL`: a proportional law on the measured
//!   length, which does not pile up corrections when the piston lags.
//!
//! Preview feed-forward ([`crate::preview`]): with `preview_gain` > 0 every update adds
//! `preview_gain * T * (pitch' (x_i - x_c) - roll' (y_i - y_c))`, the piston's share of the
//! tilt rate `(roll', pitch')` the ground ahead is about to cause (`T` the update period). In
//! [`LevelingMode::Paper`] the target integrates it (the piston follows the ground before the
//! payload tilts; the feedback only sees what the preview missed); in
//! [`LevelingMode::Measured`] it is one sample's worth of rate on top of the measured length.
//! A preview of zero (no sensor, a dropout) leaves the feedback law alone.
//!
//! Start-up: the target first ramps from the length measured at the first update to
//! `mean_length` at `startup_rate`; leveling starts once the piston is within `startup_tolerance`
//! of the mean (the paper's plots: pistons rise from 0 to the mean, then balance), plus the load
//! term's offset with more than three robots (below).
//!
//! Limits: targets are clamped to `[0, stroke]`. A clamped target sets `saturated`; because the
//! stored target is the clamped one, nothing winds up.
//!
//! # Load sharing (more than three robots)
//!
//! With `n > 3` supports under a rigid payload the loads are statically indeterminate
//! ([`crate::sharing`]): the plane law fixes the payload's plane (height and two tilts, three
//! of the `n` piston lengths' degrees of freedom), and the other `n - 3` length combinations,
//! which a rigid payload cannot follow, decide who carries what. Held at their length
//! targets, the pistons leave that to millimetre errors: a leg unloads and the payload rocks
//! between support triangles. The load term closes those `n - 3` directions on force
//! (hybrid position/force control, an admittance law): with `load_gain = k` > 0, every step
//! `dt` (start-up and leveling) moves an offset `o` of this robot's target by
//!
//! `do/dt = k (load_share - piston_load)`, `|o| <= load_offset_max`,
//!
//! and the piston tracks `clamp(L_plane + o, 0, stroke)` (`L_plane` the plane law's target
//! above). Why the two laws do not fight: write the loads' static equilibrium as `A F = b`
//! with `A = [1; x; y]` ([`crate::sharing`]). The shares satisfy the same equations, so at rest
//! the load errors `e = share - F` obey `A e = 0`: the load term moves the pistons only in the
//! null space of `A`, the directions that change no height and no tilt of a rigid payload (to
//! first order), only the loads. The plane law's corrections `(x_i - x_c, y_i - y_c)` lie in
//! the row space of `A`: a rigid motion of the payload's plane, which (statically) changes no
//! load. The two are orthogonal: position control in the 3 directions the payload's pose
//! lives in, force control in the `n - 3` it does not. With three robots the null space is
//! empty: the lever rule gives the loads whatever the lengths, so the term has nothing to do
//! (and is off by default; off, the leveler is the one above bit for bit).
//!
//! Dynamics of the term: over the internal directions the piston length is pinned by the
//! payload, so the PID's force is `kp (T - L) + I`, with `dI/dt = ki (T - L)`. With
//! `dT/dt = k (share - F)` the error `T - L` obeys `s^2 + k kp s + k ki = 0`: stable for every
//! `k > 0`, natural frequency `sqrt(k ki)`, damping `kp sqrt(k) / (2 sqrt(ki))`. The
//! equilibrium is `T = L` and `F = share`: the piston carries its share and no length error
//! is left. Under way the ground's height under each robot has internal components too (the
//! terrain is not one plane); the term follows them at that bandwidth, which is what the
//! position law alone cannot do. Anti-windup: the offset stops integrating in the direction
//! that pushes the target past a stroke limit, and is bounded by `load_offset_max`.
//! The term runs in start-up too (a touch-down: the common ramp to `mean_length` plus each
//! piston's offset, and start-up ends when the piston is within `startup_tolerance` of the
//! two): under a team standing on uneven ground the ramp alone lifts the payload on three of
//! its legs, and a plate with no load on it slides under the payload as its tilted chassis
//! swings it (measured on the suite's runs on real topography: of the 45 runs of four or six
//! robots that start, 7 did not complete, 4 with the term in start-up; on ISO 8608 ground
//! no change over 120 runs, tilt within 1 %; an offset that may only rise in start-up did
//! worse: 9 of the 45 not completed). A gain so high that the term oscillates keeps
//! start-up from ending: the run stops `startup_failed`, named. Dynamic loads (the
//! payload's vertical acceleration) add a common error `W - sum F` to every robot: it moves
//! the mean height by `k` times the payload's momentum change, small and bounded.

/// How the correction is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LevelingMode {
    /// `L = L_prev + dL` (the paper's Algorithm 1).
    #[default]
    Paper,
    /// `L = L_measured + dL`.
    Measured,
}

impl LevelingMode {
    /// From the FMU's Integer encoding (0 paper, 1 measured).
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(Self::Paper),
            1 => Some(Self::Measured),
            _ => None,
        }
    }
    /// The FMU's Integer encoding.
    pub fn code(self) -> i32 {
        match self {
            Self::Paper => 0,
            Self::Measured => 1,
        }
    }
}

/// Parameters of one robot's leveling law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelerConfig {
    /// This robot's piston in the payload frame, forward \[m\].
    pub robot_x: f64,
    /// This robot's piston in the payload frame, left \[m\].
    pub robot_y: f64,
    /// Centroid of the formation's pistons, forward \[m\] (0 = the paper's law).
    pub centroid_x: f64,
    /// Centroid of the formation's pistons, left \[m\].
    pub centroid_y: f64,
    /// Piston stroke \[m\]; targets are clamped to `[0, stroke]`.
    pub stroke: f64,
    /// Length at which leveling starts and around which it works \[m\].
    pub mean_length: f64,
    /// Gain on the correction \[1\].
    pub gain: f64,
    /// Time between two leveling updates (the IMU period) \[s\].
    pub update_period: f64,
    /// How the correction is applied.
    pub mode: LevelingMode,
    /// Speed of the start-up ramp of the target [m/s].
    pub startup_rate: f64,
    /// Leveling starts when |length - (mean + the load term's offset)| is below this \[m\].
    pub startup_tolerance: f64,
    /// Largest tilt error fed to the law per update \[rad\]; 0 = no limit. The error vector is
    /// scaled, not clipped per axis, and every robot sees the same IMU, so the team's
    /// corrections shrink by one common factor and still sum to zero (the mean length holds).
    /// Set it to `piston speed * update_period / (gain * largest lever arm)` and the targets
    /// never run ahead of what the pistons can follow (the paper mode's pile-up).
    pub max_error: f64,
    /// Gain on the preview feed-forward \[1\]: 1 applies it as derived, 0 turns it off.
    pub preview_gain: f64,
    /// This robot's static share of the payload's weight \[N\] ([`crate::sharing`]): the load
    /// term drives `piston_load` to it.
    pub load_share: f64,
    /// Admittance gain of the load term [m/(N s)]: the target's offset moves at
    /// `load_gain * (load_share - piston_load)`; 0 turns the term off.
    pub load_gain: f64,
    /// Largest offset the load term may give the target \[m\].
    pub load_offset_max: f64,
}

impl Default for LevelerConfig {
    fn default() -> Self {
        Self {
            robot_x: 0.0,
            robot_y: 0.0,
            centroid_x: 0.0,
            centroid_y: 0.0,
            stroke: 0.25,
            mean_length: 0.125,
            gain: 1.0,
            update_period: 0.02,
            mode: LevelingMode::Paper,
            startup_rate: 0.05,
            startup_tolerance: 0.002,
            max_error: 0.0,
            preview_gain: 1.0,
            load_share: 0.0,
            load_gain: 0.0,
            load_offset_max: 0.05,
        }
    }
}

/// Where the leveler is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    /// No update yet.
    #[default]
    Idle,
    /// Target ramping to the mean length.
    Startup,
    /// Plane law active.
    Leveling,
}

/// One robot's leveling state. Plain data: copy it to save it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Leveler {
    /// The plane law's piston length target \[m\] (the load term's offset not included).
    pub target: f64,
    /// The load term's offset of the target \[m\] (0 with the term off).
    pub offset: f64,
    /// Phase.
    pub phase: Phase,
    /// True if the last target had to be clamped to the stroke.
    pub saturated: bool,
    /// Time of the next plane-law update \[s\].
    pub next_update: f64,
    /// Time at which leveling started \[s\], or NaN before.
    pub leveling_since: f64,
    /// Number of plane-law updates done.
    pub updates: u64,
}

/// Inputs of one leveler update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LevelerInput {
    /// Payload roll from the IMU \[rad\].
    pub payload_roll: f64,
    /// Payload pitch from the IMU \[rad\].
    pub payload_pitch: f64,
    /// Desired payload roll \[rad\].
    pub target_roll: f64,
    /// Desired payload pitch \[rad\].
    pub target_pitch: f64,
    /// Measured piston length \[m\].
    pub piston_length: f64,
    /// Preview: the roll rate the ground ahead is about to cause [rad/s] (0: none).
    pub preview_roll_rate: f64,
    /// Preview: the pitch rate the ground ahead is about to cause [rad/s].
    pub preview_pitch_rate: f64,
    /// Measured load of the payload on this robot's piston \[N\] (the load term's input).
    pub piston_load: f64,
}

impl LevelerConfig {
    /// This robot's piston rate [m/s] that cancels a tilt rate `(roll', pitch')` [rad/s]
    /// (the plane law's row without gain or limit: the feed-forward).
    pub fn rate_for(&self, roll_rate: f64, pitch_rate: f64) -> f64 {
        pitch_rate * (self.robot_x - self.centroid_x) - roll_rate * (self.robot_y - self.centroid_y)
    }

    /// The plane-law correction `dL` \[m\] for a tilt error (see the module docs).
    pub fn correction(&self, roll_error: f64, pitch_error: f64) -> f64 {
        let norm = roll_error.hypot(pitch_error);
        let scale = if self.max_error > 0.0 && norm > self.max_error {
            self.max_error / norm
        } else {
            1.0
        };
        let (roll_error, pitch_error) = (roll_error * scale, pitch_error * scale);
        self.gain
            * (pitch_error * (self.robot_x - self.centroid_x)
                - roll_error * (self.robot_y - self.centroid_y))
    }
}

/// The load term's offset after one step \[m\]: `offset` moved by `delta`, within
/// `±offset_max`, and (anti-windup) not carrying the target `plane + offset` further past a
/// stroke limit (`[0, stroke]`). The per-robot leveler's and the team leveler's.
pub fn load_offset_step(offset: f64, delta: f64, plane: f64, offset_max: f64, stroke: f64) -> f64 {
    let next = (offset + delta).clamp(-offset_max, offset_max);
    if next > offset {
        next.min((stroke - plane).max(offset))
    } else {
        next.max((-plane).min(offset))
    }
}

impl Leveler {
    /// A fresh leveler (phase [`Phase::Idle`]).
    pub fn new() -> Self {
        Self {
            leveling_since: f64::NAN,
            ..Default::default()
        }
    }

    /// Advance the leveler over `[t, t + dt]` with inputs sampled at `t`; returns the target \[m\]
    /// to track during that interval: the plane law's target plus the load term's offset,
    /// clamped to the stroke.
    pub fn step(&mut self, cfg: &LevelerConfig, t: f64, dt: f64, input: &LevelerInput) -> f64 {
        let plane = self.step_plane(cfg, t, dt, input);
        // (in start-up too: a plate the ramp leaves unloaded touches down on the payload
        // instead of sliding under it as its tilted chassis swings it)
        if cfg.load_gain == 0.0 {
            return plane;
        }
        let rate = cfg.load_gain * (cfg.load_share - input.piston_load);
        self.offset = load_offset_step(
            self.offset,
            rate * dt,
            plane,
            cfg.load_offset_max,
            cfg.stroke,
        );
        let out = plane + self.offset;
        let clamped = out.clamp(0.0, cfg.stroke);
        self.saturated |= clamped != out;
        clamped
    }

    /// The plane law alone (and start-up): the target without the load term's offset.
    fn step_plane(&mut self, cfg: &LevelerConfig, t: f64, dt: f64, input: &LevelerInput) -> f64 {
        // Tolerance on sample times, so that t = k * period hits its sample despite rounding.
        let eps = 1e-9 * cfg.update_period.max(1e-9);
        match self.phase {
            Phase::Idle => {
                self.target = input.piston_length.clamp(0.0, cfg.stroke);
                self.phase = Phase::Startup;
                self.next_update = t;
                self.startup(cfg, t, dt, input);
            }
            Phase::Startup => self.startup(cfg, t, dt, input),
            Phase::Leveling => {
                if t + eps >= self.next_update {
                    let dl = cfg.correction(
                        input.payload_roll - input.target_roll,
                        input.payload_pitch - input.target_pitch,
                    );
                    let base = match cfg.mode {
                        LevelingMode::Paper => self.target,
                        // (the measured length carries the load term's offset: not twice)
                        LevelingMode::Measured => input.piston_length - self.offset,
                    };
                    let ff = cfg.preview_gain
                        * cfg.update_period
                        * cfg.rate_for(input.preview_roll_rate, input.preview_pitch_rate);
                    self.set_clamped(cfg, base + dl + ff);
                    self.updates += 1;
                    // Keep to the sample grid even if a step was long.
                    while self.next_update <= t + eps {
                        self.next_update += cfg.update_period;
                    }
                }
            }
        }
        self.target
    }

    fn startup(&mut self, cfg: &LevelerConfig, t: f64, dt: f64, input: &LevelerInput) {
        let goal = cfg.mean_length.clamp(0.0, cfg.stroke);
        let max_move = cfg.startup_rate * dt;
        let delta = (goal - self.target).clamp(-max_move, max_move);
        self.target += delta;
        if (goal - self.target).abs() <= 1e-12 {
            self.target = goal;
        }
        self.saturated = false;
        // (the piston tracks the ramp plus the load term's offset)
        if self.target == goal
            && (input.piston_length - (goal + self.offset).clamp(0.0, cfg.stroke)).abs()
                <= cfg.startup_tolerance
        {
            self.phase = Phase::Leveling;
            self.leveling_since = t + dt;
            // First plane-law update at the next IMU sample.
            // (robust to the rounding of accumulated communication points: t + dt a hair above
            // a sample time must not skip that sample)
            let k = ((t + dt) / cfg.update_period - 1e-9).ceil();
            self.next_update = k * cfg.update_period;
        }
    }

    fn set_clamped(&mut self, cfg: &LevelerConfig, target: f64) {
        let clamped = target.clamp(0.0, cfg.stroke);
        self.saturated = clamped != target;
        self.target = clamped;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::point_height;

    fn leveling(cfg: &LevelerConfig) -> Leveler {
        let mut l = Leveler::new();
        let inp = LevelerInput {
            piston_length: cfg.mean_length,
            ..Default::default()
        };
        l.step(cfg, 0.0, 0.001, &inp);
        assert_eq!(l.phase, Phase::Leveling);
        l
    }

    #[test]
    fn correction_cancels_the_rise_for_rep103() {
        // A robot in front (x > 0): positive pitch lowers it, so its piston must extend.
        let front = LevelerConfig {
            robot_x: 0.5,
            ..Default::default()
        };
        assert!(front.correction(0.0, 0.05) > 0.0);
        // A robot on the left (y > 0): positive roll raises it, so its piston must retract.
        let left = LevelerConfig {
            robot_y: 1.0,
            ..Default::default()
        };
        assert!(left.correction(0.05, 0.0) < 0.0);
        // Size: dL = -rise to first order, for every corner and tilt.
        for &(x, y) in &[(-0.5, 1.0), (-0.5, -1.0), (0.5, 0.5)] {
            let cfg = LevelerConfig {
                robot_x: x,
                robot_y: y,
                ..Default::default()
            };
            for &(r, p) in &[(0.01, 0.0), (0.0, -0.02), (0.015, 0.01)] {
                let rise = point_height(x, y, r, p);
                assert!((cfg.correction(r, p) + rise).abs() < 1e-5 * (x.abs() + y.abs()));
            }
        }
    }

    #[test]
    fn closed_loop_on_a_rigid_plane_undoes_the_tilt() {
        // Three pistons under a rigid plate on ground tilted by (gr, gp): the plate's plane goes
        // through the three piston tops. The law must drive the plate level, not double the tilt.
        let pts = [(-0.5, 1.0), (-0.5, -1.0), (0.5, 0.5)];
        let (gr, gp) = (0.05, -0.04);
        let cx = pts.iter().map(|p| p.0).sum::<f64>() / 3.0;
        let cy = pts.iter().map(|p| p.1).sum::<f64>() / 3.0;
        for mode in [LevelingMode::Paper, LevelingMode::Measured] {
            let cfgs: Vec<_> = pts
                .iter()
                .map(|&(x, y)| LevelerConfig {
                    robot_x: x,
                    robot_y: y,
                    centroid_x: cx,
                    centroid_y: cy,
                    mode,
                    ..Default::default()
                })
                .collect();
            let mut lev: Vec<_> = cfgs.iter().map(leveling).collect();
            let mut lengths = [0.125; 3];
            let tilt = |l: &[f64; 3]| {
                // Heights of the tops; fit the plane z = a + b x + c y exactly.
                let z: Vec<f64> = (0..3)
                    .map(|i| point_height(pts[i].0, pts[i].1, gr, gp) + l[i])
                    .collect();
                let (x1, y1, x2, y2, x3, y3) =
                    (pts[0].0, pts[0].1, pts[1].0, pts[1].1, pts[2].0, pts[2].1);
                let det = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1);
                let b = ((z[1] - z[0]) * (y3 - y1) - (z[2] - z[0]) * (y2 - y1)) / det;
                let c = ((x2 - x1) * (z[2] - z[0]) - (x3 - x1) * (z[1] - z[0])) / det;
                // z = -pitch x + roll y to first order
                (c.atan(), -b.atan())
            };
            let (r0, p0) = tilt(&lengths);
            let mut t = 0.02;
            for _ in 0..50 {
                let (r, p) = tilt(&lengths);
                for i in 0..3 {
                    let inp = LevelerInput {
                        payload_roll: r,
                        payload_pitch: p,
                        piston_length: lengths[i],
                        ..Default::default()
                    };
                    lengths[i] = lev[i].step(&cfgs[i], t, 0.02, &inp);
                }
                t += 0.02;
            }
            let (r, p) = tilt(&lengths);
            assert!(r0.abs() > 0.04 && p0.abs() > 0.03);
            assert!(r.abs() < 1e-4 && p.abs() < 1e-4, "{mode:?}: left {r} {p}");
            // centroid form keeps the mean length
            let mean = lengths.iter().sum::<f64>() / 3.0;
            assert!((mean - 0.125).abs() < 1e-9, "mean drifted to {mean}");
        }
    }

    #[test]
    fn startup_ramps_then_levels() {
        let cfg = LevelerConfig::default();
        let mut l = Leveler::new();
        let mut length = 0.0;
        let mut t = 0.0;
        let dt = 0.001;
        let mut max_step = 0.0f64;
        while l.phase != Phase::Leveling && t < 10.0 {
            let prev = l.target;
            let inp = LevelerInput {
                piston_length: length,
                payload_pitch: 0.1, // ignored during start-up
                ..Default::default()
            };
            let target = l.step(&cfg, t, dt, &inp);
            max_step = max_step.max((target - prev).abs());
            length += (target - length) * 0.5; // a piston that tracks with lag
            t += dt;
        }
        assert_eq!(l.phase, Phase::Leveling);
        assert!((l.target - 0.125).abs() < 1e-12);
        // 0.125 m at 0.05 m/s takes 2.5 s
        assert!(
            (2.4..2.7).contains(&l.leveling_since),
            "{}",
            l.leveling_since
        );
        assert!(max_step <= cfg.startup_rate * dt + 1e-12);
        assert_eq!(l.updates, 0);
    }

    #[test]
    fn updates_only_at_the_imu_rate() {
        let cfg = LevelerConfig {
            robot_x: 1.0,
            ..Default::default()
        };
        let mut l = leveling(&cfg);
        let inp = LevelerInput {
            payload_pitch: 0.01,
            piston_length: 0.125,
            ..Default::default()
        };
        // time accumulated as a master does (t += h): communication points drift off the
        // sample grid by rounding, and every sample must still be taken at its own step
        let mut t = 0.001;
        let mut at = Vec::new();
        for k in 1..=20_000 {
            let before = l.updates;
            l.step(&cfg, t, 0.001, &inp);
            if l.updates > before {
                at.push(k);
            }
            t += 0.001;
        }
        // 20 s from t = 0.001 (long enough for the drift to matter: in about 600 of these
        // samples the accumulated time lies a hair below the sample time): the samples at
        // 0.02, 0.04, ..., 20.00 s, each at the step that starts there (step k starts at k ms)
        assert_eq!(l.updates, 1000);
        assert_eq!(at, (1..=1000).map(|j| 20 * j).collect::<Vec<_>>());
        // and a leveler whose start-up ends a hair after a sample time (t accumulated to
        // 0.020000000000000004) takes that sample, not the one after
        // (a fast ramp reaches the mean at once; the piston arrives at step 19)
        let cfg = LevelerConfig {
            startup_rate: 100.0,
            ..cfg
        };
        let mut l = Leveler::new();
        let mut t = 0.0;
        for k in 0..20 {
            let off = if k == 19 { 0.0 } else { 0.01 };
            let inp = LevelerInput {
                piston_length: cfg.mean_length + off,
                ..Default::default()
            };
            l.step(&cfg, t, 0.001, &inp);
            assert_eq!(l.phase == Phase::Leveling, k == 19, "step {k}");
            t += 0.001;
        }
        assert!(t > 0.02, "the accumulated time is past the sample: {t}");
        assert_eq!(
            l.next_update, 0.02,
            "first plane-law update at the next sample"
        );
    }

    #[test]
    fn targets_clamp_and_do_not_wind_up() {
        let cfg = LevelerConfig {
            robot_x: 1.0,
            ..Default::default()
        };
        let mut l = leveling(&cfg);
        let mut t = 0.02;
        // A tilt the piston cannot cancel: saturates at the stroke.
        for _ in 0..200 {
            let inp = LevelerInput {
                payload_pitch: 0.2,
                piston_length: l.target,
                ..Default::default()
            };
            l.step(&cfg, t, 0.02, &inp);
            t += 0.02;
        }
        assert_eq!(l.target, cfg.stroke);
        assert!(l.saturated);
        // The tilt reverses: the very next update leaves the limit (no stored excess).
        let inp = LevelerInput {
            payload_pitch: -0.01,
            piston_length: l.target,
            ..Default::default()
        };
        l.step(&cfg, t, 0.02, &inp);
        assert!(l.target < cfg.stroke);
        assert!(!l.saturated);
        assert!((l.target - (cfg.stroke - 0.01)).abs() < 1e-12);
    }

    #[test]
    fn error_limit_scales_all_robots_alike() {
        let mk = |x: f64, y: f64| LevelerConfig {
            robot_x: x,
            robot_y: y,
            max_error: 0.01,
            ..Default::default()
        };
        // an asymmetric team: robots at (0.5, 1.0) and (-0.3, -0.2), gain 1, centroid 0
        let (a, b) = (mk(0.5, 1.0), mk(-0.3, -0.2));
        let (r, p) = (0.08, -0.06); // norm 0.1 > 0.01: both errors scaled by 0.1
        // dL = gain (pitch x - roll y) with (roll, pitch) = (0.008, -0.006)
        assert!((a.correction(r, p) - (-0.006 * 0.5 - 0.008 * 1.0)).abs() < 1e-15);
        assert!((b.correction(r, p) - (-0.006 * -0.3 - 0.008 * -0.2)).abs() < 1e-15);
        assert!((a.correction(r, p) - (-0.011)).abs() < 1e-15);
        assert!((b.correction(r, p) - 0.0034).abs() < 1e-15);
        // below the limit: unchanged
        assert_eq!(
            a.correction(0.005, 0.0),
            LevelerConfig {
                max_error: 0.0,
                ..a
            }
            .correction(0.005, 0.0)
        );
    }

    #[test]
    fn preview_moves_the_target_by_its_rate_and_can_be_turned_off() {
        let cfg = LevelerConfig {
            robot_x: 0.5,
            robot_y: -1.0,
            centroid_x: 0.1,
            ..Default::default()
        };
        let mut l = leveling(&cfg);
        let inp = LevelerInput {
            piston_length: 0.125,
            preview_roll_rate: 0.01,
            preview_pitch_rate: -0.02,
            ..Default::default()
        };
        l.step(&cfg, 0.02, 0.02, &inp);
        // one period of -0.02 * 0.4 - 0.01 * -1.0 = 0.002 m/s
        assert!(
            (l.target - (0.125 + 0.02 * 0.002)).abs() < 1e-15,
            "{}",
            l.target
        );
        let off = LevelerConfig {
            preview_gain: 0.0,
            ..cfg
        };
        let mut l = leveling(&off);
        l.step(&off, 0.02, 0.02, &inp);
        assert_eq!(l.target, 0.125);
    }

    #[test]
    fn load_term_drives_the_load_to_its_share_without_winding_up() {
        // a piston pinned by the payload: its load grows 5 N per mm of target above 0.125 m
        let cfg = LevelerConfig {
            robot_x: 0.5,
            load_share: 20.0,
            load_gain: 2e-3,
            ..Default::default()
        };
        let mut l = leveling(&cfg);
        let load = |target: f64| 10.0 + 5000.0 * (target - 0.125);
        let (mut t, dt) = (0.02, 0.001);
        let mut out = l.target;
        for _ in 0..5000 {
            let inp = LevelerInput {
                piston_length: 0.125,
                piston_load: load(out),
                ..Default::default()
            };
            out = l.step(&cfg, t, dt, &inp);
            t += dt;
        }
        assert!((load(out) - 20.0).abs() < 1e-6, "load {}", load(out));
        assert!((l.offset - 0.002).abs() < 1e-9, "offset {}", l.offset);
        // the plane law's own target is untouched (no tilt)
        assert_eq!(l.target, 0.125);
        // a share the piston cannot reach: the offset stops at the stroke, not beyond
        let cfg = LevelerConfig {
            load_share: 1e6,
            load_offset_max: 1.0,
            ..cfg
        };
        let mut l = leveling(&cfg);
        for _ in 0..5000 {
            let inp = LevelerInput {
                piston_length: 0.125,
                piston_load: 0.0,
                ..Default::default()
            };
            out = l.step(&cfg, t, dt, &inp);
            t += dt;
        }
        assert!((out - cfg.stroke).abs() < 1e-12, "{out}");
        assert!(l.offset <= cfg.stroke - 0.125 + 1e-12, "{}", l.offset);
        // and the first step of a reversed error leaves the limit
        let inp = LevelerInput {
            piston_length: 0.125,
            piston_load: 2e6,
            ..Default::default()
        };
        assert!(l.step(&cfg, t, dt, &inp) < cfg.stroke);
        // gain 0: the plane law alone, the offset never moves
        let off = LevelerConfig {
            load_gain: 0.0,
            ..cfg
        };
        let mut l = leveling(&off);
        assert_eq!(l.step(&off, 0.02, dt, &inp), 0.125);
        assert_eq!(l.offset, 0.0);
    }

    #[test]
    fn an_unloaded_leg_touches_down_in_start_up() {
        // start-up from a retracted piston: the ramp alone would lift every piston alike; with
        // no load on this one, the load term raises its target faster (and start-up waits for
        // the piston to reach the ramp plus that offset)
        let cfg = LevelerConfig {
            load_share: 20.0,
            load_gain: 2e-3,
            ..Default::default()
        };
        let (mut l, mut ramp) = (Leveler::new(), Leveler::new());
        let off = LevelerConfig {
            load_gain: 0.0,
            ..cfg
        };
        let (mut t, dt) = (0.0, 0.01);
        let inp = LevelerInput {
            piston_load: 0.0,
            ..Default::default()
        };
        let (mut a, mut b) = (0.0, 0.0);
        for _ in 0..100 {
            a = l.step(&cfg, t, dt, &inp);
            b = ramp.step(&off, t, dt, &inp);
            t += dt;
        }
        assert_eq!(l.phase, Phase::Startup);
        assert!((b - 100.0 * cfg.startup_rate * dt).abs() < 1e-12, "{b}");
        // 1 s at 2e-3 m/(N s) x 20 N: 4 cm above the ramp
        assert!((a - b - 0.04).abs() < 1e-9, "{a} {b}");
        // at the ramp's end a piston at the plain ramp's length has not finished start-up...
        let mut at = LevelerInput {
            piston_length: cfg.mean_length,
            piston_load: 20.0,
            ..Default::default()
        };
        for _ in 0..400 {
            l.step(&cfg, t, dt, &at);
            t += dt;
        }
        assert_eq!(l.phase, Phase::Startup, "offset {}", l.offset);
        // ...one at the ramp plus the offset has
        at.piston_length = cfg.mean_length + l.offset;
        l.step(&cfg, t, dt, &at);
        assert_eq!(l.phase, Phase::Leveling);
    }

    #[test]
    fn desired_orientation_is_tracked() {
        let cfg = LevelerConfig {
            robot_y: 1.0,
            ..Default::default()
        };
        let mut l = leveling(&cfg);
        let inp = LevelerInput {
            payload_roll: 0.03,
            target_roll: 0.03,
            piston_length: 0.125,
            ..Default::default()
        };
        l.step(&cfg, 0.02, 0.02, &inp);
        assert_eq!(l.target, 0.125);
    }
}

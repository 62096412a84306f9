//! Leader-follower formation law for unicycle (skid-steer) robots, derived by feedback
//! linearisation of an offset control point.
//!
//! # Derivation
//! A unicycle `x' = v cos psi, y' = v sin psi, psi' = omega` cannot move sideways, so its centre
//! cannot track an arbitrary point. A point `p = (x, y) + d (cos psi, sin psi)` at distance
//! `d > 0` ahead of the axle can: `p' = M(psi) (v, omega)` with
//! `M = [[cos psi, -d sin psi], [sin psi, d cos psi]]`, `det M = d != 0`, so
//! `(v, omega) = M^-1 w`, `M^-1 = [[cos psi, sin psi], [-sin psi / d, cos psi / d]]` makes
//! `p' = w` for any chosen `w`.
//!
//! Follower j keeps its slot `s_j` (the offset from the leader's control point to the
//! follower's, in the leader's frame; `s_j = rho (cos psi_d, sin psi_d)` with the paper's desired
//! distance `rho` and bearing `psi_d`). Its desired control point and velocity are
//! `p_j* = p_i + R(psi_i) s_j`, `p_j*' = p_i' + omega_i R(psi_i) J s_j` (`J` = +90 deg rotation).
//! With `w = p_j*' + K (p_j* - p_j)` the error `e = p_j* - p_j` obeys `e' = -K e`: each component
//! decays as `exp(-k t)`, on straight and curved leader paths alike. Written out in the leader's
//! frame this is the paper's law: `alpha`, `beta` are the components of `e`, `k1 = k2 = k`, and the
//! `v_i cos(..)`, `rho omega_i sin(..)` terms are the feed-forward `p_j*'`. The heading is the
//! internal dynamics `psi_j' = v_i sin(psi_i - psi_j) / d` on a straight line, stable for forward
//! motion (`v_i > 0`), so followers also line up with the leader.
//!
//! For a rigid team carrying one payload, all robots share one rigid body: the slot of robot j is
//! `s_j = c_j - c_i` where `c` are the robots' centres in the payload frame (at equal headings the
//! control-point offset is the same for all robots and cancels).

use crate::kinematics::unicycle_step;

/// A planar pose: position \[m\] and heading \[rad\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// x \[m\].
    pub x: f64,
    /// y \[m\].
    pub y: f64,
    /// Heading \[rad\].
    pub yaw: f64,
}

impl Pose {
    /// The control point `d` ahead of the axle.
    pub fn control_point(&self, d: f64) -> (f64, f64) {
        (self.x + d * self.yaw.cos(), self.y + d * self.yaw.sin())
    }

    /// Advance by `(v, omega)` for `dt`.
    pub fn step(&self, v: f64, omega: f64, dt: f64) -> Pose {
        let (x, y, yaw) = unicycle_step(self.x, self.y, self.yaw, v, omega, dt);
        Pose { x, y, yaw }
    }
}

/// Gains of the leader-follower law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormationLaw {
    /// Control point offset ahead of the axle \[m\] (> 0).
    pub d: f64,
    /// Error gain [1/s].
    pub k: f64,
    /// Follower speed limit [m/s].
    pub v_max: f64,
    /// Follower yaw-rate limit [rad/s].
    pub omega_max: f64,
}

impl Default for FormationLaw {
    fn default() -> Self {
        Self {
            d: 0.15,
            k: 1.0,
            v_max: 0.5,
            omega_max: 1.5,
        }
    }
}

impl FormationLaw {
    /// Command `(v, omega)` [m/s, rad/s] for a follower at `follower` to keep slot `slot` (x
    /// forward, y left, in the leader's frame \[m\]) behind a leader at `leader` moving with
    /// `(v_leader, omega_leader)`.
    pub fn follower_command(
        &self,
        leader: &Pose,
        v_leader: f64,
        omega_leader: f64,
        slot: (f64, f64),
        follower: &Pose,
    ) -> (f64, f64) {
        let d = self.d;
        let (ci, si) = (leader.yaw.cos(), leader.yaw.sin());
        let (pix, piy) = leader.control_point(d);
        // leader control point velocity M(psi_i) u_i
        let vix = ci * v_leader - d * si * omega_leader;
        let viy = si * v_leader + d * ci * omega_leader;
        // R(psi_i) s and R(psi_i) J s
        let rsx = ci * slot.0 - si * slot.1;
        let rsy = si * slot.0 + ci * slot.1;
        let (rjsx, rjsy) = (-rsy, rsx);
        let (px_star, py_star) = (pix + rsx, piy + rsy);
        let vx_star = vix + omega_leader * rjsx;
        let vy_star = viy + omega_leader * rjsy;
        let (pjx, pjy) = follower.control_point(d);
        let wx = vx_star + self.k * (px_star - pjx);
        let wy = vy_star + self.k * (py_star - pjy);
        let (cj, sj) = (follower.yaw.cos(), follower.yaw.sin());
        let v = cj * wx + sj * wy;
        let omega = (-sj * wx + cj * wy) / d;
        (
            v.clamp(-self.v_max, self.v_max),
            omega.clamp(-self.omega_max, self.omega_max),
        )
    }

    /// Error \[m\] of the follower's control point from its slot.
    pub fn slot_error(&self, leader: &Pose, slot: (f64, f64), follower: &Pose) -> f64 {
        let (pix, piy) = leader.control_point(self.d);
        let (c, s) = (leader.yaw.cos(), leader.yaw.sin());
        let px = pix + c * slot.0 - s * slot.1;
        let py = piy + s * slot.0 + c * slot.1;
        let (pjx, pjy) = follower.control_point(self.d);
        (px - pjx).hypot(py - pjy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs 60 s; returns (slot error at 5 s, at 60 s, |heading - expected heading| at 60 s).
    fn run(omega_leader: f64) -> (f64, f64, f64) {
        let law = FormationLaw::default();
        let mut leader = Pose::default();
        let slot = (-1.0, 1.0); // 1 m behind, 1 m to the left
        let mut follower = Pose {
            x: -1.3,
            y: 0.8,
            yaw: 0.3,
        };
        let dt = 0.001;
        let v_leader = 0.1;
        let e0 = law.slot_error(&leader, slot, &follower);
        let mut e_mid = 0.0;
        for k in 0..60_000 {
            let (v, w) = law.follower_command(&leader, v_leader, omega_leader, slot, &follower);
            follower = follower.step(v, w, dt);
            leader = leader.step(v_leader, omega_leader, dt);
            if k == 5_000 {
                e_mid = law.slot_error(&leader, slot, &follower);
            }
        }
        let e_end = law.slot_error(&leader, slot, &follower);
        assert!(e0 > 0.3);
        // Expected steady heading: the slot point moves with the rigid leader frame at
        // velocity p*'; the follower turns at omega_leader, so p' = v t + d omega_leader n gives
        // heading = angle(p*') - asin(d omega_leader / |p*'|). On a straight line: the leader's.
        let d = law.d;
        let (c, s) = (leader.yaw.cos(), leader.yaw.sin());
        let vx = c * v_leader - d * s * omega_leader + omega_leader * -(s * slot.0 + c * slot.1);
        let vy = s * v_leader + d * c * omega_leader + omega_leader * (c * slot.0 - s * slot.1);
        let speed = vx.hypot(vy);
        let expected = vy.atan2(vx) - (d * omega_leader / speed).asin();
        let diff = (follower.yaw - expected).sin().abs();
        (e_mid, e_end, diff)
    }

    #[test]
    fn converges_on_a_straight_path() {
        let (e_mid, e_end, yaw_err) = run(0.0);
        // e' = -k e: after 5 s about exp(-5) of the initial error
        assert!(e_mid < 0.01, "{e_mid}");
        assert!(e_end < 1e-6, "{e_end}");
        assert!(yaw_err < 1e-3, "heading error {yaw_err}");
    }

    #[test]
    fn converges_on_a_curved_path() {
        let (e_mid, e_end, yaw_err) = run(0.05);
        assert!(e_mid < 0.01, "{e_mid}");
        assert!(e_end < 1e-6, "{e_end}");
        assert!(yaw_err < 1e-3, "heading error {yaw_err}");
    }

    #[test]
    fn in_slot_and_aligned_gives_leader_speed() {
        let law = FormationLaw::default();
        let leader = Pose::default();
        let follower = Pose {
            x: -1.0,
            y: 0.0,
            yaw: 0.0,
        };
        let (v, w) = law.follower_command(&leader, 0.1, 0.0, (-1.0, 0.0), &follower);
        assert!((v - 0.1).abs() < 1e-12 && w.abs() < 1e-12);
    }
}

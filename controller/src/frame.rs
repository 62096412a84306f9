//! Geometry of the REP-103 frame convention used everywhere in levelsim (rotations are
//! nalgebra's `Rotation3`, body frame to world frame).

use nalgebra::Rotation3;

/// Height \[m\] of the point `(x, y)` \[m\] of a rigid plane after tilting it by `roll`, `pitch` \[rad\]
/// (ZYX Euler, REP-103), relative to the plane's origin. Exact, not small-angle.
///
/// ```
/// use controller::frame::point_height;
/// // positive pitch lowers the front (x > 0)
/// assert!(point_height(1.0, 0.0, 0.0, 0.1) < 0.0);
/// // positive roll raises the left (y > 0)
/// assert!(point_height(0.0, 1.0, 0.1, 0.0) > 0.0);
/// ```
pub fn point_height(x: f64, y: f64, roll: f64, pitch: f64) -> f64 {
    -pitch.sin() * x + pitch.cos() * roll.sin() * y
}

/// Small-angle form of [`point_height`]: `-pitch x + roll y`.
pub fn point_height_linear(x: f64, y: f64, roll: f64, pitch: f64) -> f64 {
    -pitch * x + roll * y
}

/// The rotation of ZYX Euler angles \[rad\]: `R = Rz(yaw) Ry(pitch) Rx(roll)` (REP-103).
pub fn euler_rotation(roll: f64, pitch: f64, yaw: f64) -> Rotation3<f64> {
    Rotation3::from_euler_angles(roll, pitch, yaw)
}

/// Roll and pitch \[rad\] (ZYX, REP-103) of a body with rotation `r` (body to world):
/// roll = atan2(r21, r22), pitch = -asin(r20).
pub fn roll_pitch(r: &Rotation3<f64>) -> (f64, f64) {
    let m = r.matrix();
    let roll = m[(2, 1)].atan2(m[(2, 2)]);
    let pitch = -(m[(2, 0)].clamp(-1.0, 1.0)).asin();
    (roll, pitch)
}

/// Yaw \[rad\] (ZYX, REP-103) of a body with rotation `r`: atan2(r10, r00).
pub fn yaw(r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    m[(1, 0)].atan2(m[(0, 0)])
}

#[cfg(test)]
mod tests {
    use super::*;

    use nalgebra::{Unit, UnitQuaternion, Vector3};

    /// `Rz(yaw) Ry(pitch) Rx(roll)` composed from three rotations about the world axes (axis
    /// and angle, as a quaternion product): independent of any Euler-angle formula.
    fn elementary(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
        let about = |axis: Vector3<f64>, a: f64| {
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), a)
        };
        about(Vector3::z(), yaw) * about(Vector3::y(), pitch) * about(Vector3::x(), roll)
    }

    const ANGLES: [(f64, f64, f64); 5] = [
        (0.1, 0.0, 0.0),
        (0.0, 0.1, 0.0),
        (-0.07, 0.12, 0.4),
        (0.2, -0.3, -2.0),
        (0.5, 0.4, 3.0),
    ];

    #[test]
    fn euler_rotation_is_rz_ry_rx_of_elementary_rotations() {
        for (r, p, y) in ANGLES {
            let want = elementary(r, p, y).to_rotation_matrix();
            let got = euler_rotation(r, p, y);
            assert!(
                (got.matrix() - want.matrix()).abs().max() < 1e-14,
                "{r} {p} {y}"
            );
        }
    }

    #[test]
    fn point_height_matches_the_elementary_rotation() {
        for (roll, pitch, yaw) in ANGLES {
            let q = elementary(roll, pitch, yaw);
            for &(x, y) in &[(1.0, 0.0), (0.0, 1.0), (-0.5, 0.7)] {
                // the rotated point's height; yaw does not change heights
                let z = (q * Vector3::new(x, y, 0.0)).z;
                assert!((z - point_height(x, y, roll, pitch)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn yaw_and_roll_pitch_read_back_the_elementary_angles() {
        for (r, p, y) in ANGLES {
            let m = elementary(r, p, y).to_rotation_matrix();
            let (r2, p2) = roll_pitch(&m);
            assert!((r2 - r).abs() < 1e-12 && (p2 - p).abs() < 1e-12);
            assert!((yaw(&m) - y).abs() < 1e-12);
        }
    }

    #[test]
    fn euler_round_trip() {
        let (roll, pitch) = (0.123, -0.321);
        let (r2, p2) = roll_pitch(&euler_rotation(roll, pitch, 1.0));
        assert!((r2 - roll).abs() < 1e-12 && (p2 - pitch).abs() < 1e-12);
    }

    #[test]
    fn rep103_signs() {
        // Right hand about +x: +roll takes +y up.
        let r = euler_rotation(0.1, 0.0, 0.0);
        assert!(r[(2, 1)] > 0.0);
        // Right hand about +y: +pitch takes +x down.
        let r = euler_rotation(0.0, 0.1, 0.0);
        assert!(r[(2, 0)] < 0.0);
    }
}

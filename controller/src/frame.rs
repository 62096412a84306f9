//! Geometry of the REP-103 frame convention used everywhere in levelsim.

/// Height [m] of the point `(x, y)` [m] of a rigid plane after tilting it by `roll`, `pitch` [rad]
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

/// Roll and pitch [rad] (ZYX, REP-103) of a body whose rotation matrix is `r` (row-major).
/// Roll = atan2(r21, r22), pitch = -asin(r20).
pub fn roll_pitch_from_matrix(r: &[[f64; 3]; 3]) -> (f64, f64) {
    let roll = r[2][1].atan2(r[2][2]);
    let pitch = -(r[2][0].clamp(-1.0, 1.0)).asin();
    (roll, pitch)
}

/// Rotation matrix (row-major) of ZYX Euler angles [rad].
pub fn matrix_from_euler(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_height_matches_rotation_matrix() {
        for &(roll, pitch) in &[(0.1, 0.0), (0.0, 0.1), (-0.07, 0.12), (0.2, -0.3)] {
            let r = matrix_from_euler(roll, pitch, 0.4);
            for &(x, y) in &[(1.0, 0.0), (0.0, 1.0), (-0.5, 0.7)] {
                // z row of R applied to (x, y, 0); yaw does not change heights
                let z = r[2][0] * x + r[2][1] * y;
                assert!((z - point_height(x, y, roll, pitch)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn euler_round_trip() {
        let (roll, pitch) = (0.123, -0.321);
        let (r2, p2) = roll_pitch_from_matrix(&matrix_from_euler(roll, pitch, 1.0));
        assert!((r2 - roll).abs() < 1e-12 && (p2 - pitch).abs() < 1e-12);
    }

    #[test]
    fn rep103_signs() {
        // Right hand about +x: +roll takes +y up.
        let r = matrix_from_euler(0.1, 0.0, 0.0);
        assert!(r[2][1] > 0.0);
        // Right hand about +y: +pitch takes +x down.
        let r = matrix_from_euler(0.0, 0.1, 0.0);
        assert!(r[2][0] < 0.0);
    }
}

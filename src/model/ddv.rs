//! The ideal differentially driven vehicle (DDV): no slip (docs/model.md; paper eqs. 12–19).
//!
//! **Advanced API**: the closed forms the physics tests compare against; plan and profile with
//! [`crate::TurningModel`].

use super::motion::{BodyMotion, SprocketSpeeds};

/// DDV yaw rate `w_zdd = r (w_r - w_l) / d` (rad/s), eq. 14.
pub fn yaw_rate(gauge: f64, sprocket_radius: f64, s: SprocketSpeeds) -> f64 {
    sprocket_radius * (s.right - s.left) / gauge
}

/// DDV ICR `R_ydd = (d/2) (w_r + w_l) / (w_r - w_l)` (m), eq. 15; infinite when straight.
pub fn icr_y(gauge: f64, s: SprocketSpeeds) -> f64 {
    let diff = s.right - s.left;
    let sum = s.right + s.left;
    if diff == 0.0 {
        if sum == 0.0 {
            0.0
        } else {
            sum.signum() * f64::INFINITY
        }
    } else {
        0.5 * gauge * sum / diff
    }
}

/// DDV yaw rate from `v = w_r - w_l` (rad/s): `w_zdd = r v / d`, eq. 18.
pub fn yaw_rate_of_v(gauge: f64, sprocket_radius: f64, v: f64) -> f64 {
    sprocket_radius * v / gauge
}

/// DDV ICR from `u = w_r / w_l`: `R_ydd = (d/2) (u + 1) / (u - 1)` (m), eq. 19.
pub fn icr_y_of_u(gauge: f64, u: f64) -> f64 {
    0.5 * gauge * (u + 1.0) / (u - 1.0)
}

/// The full no-slip body motion: `v_x = r (w_l + w_r) / 2`, `v_y = 0`, `w_z = w_zdd`.
pub fn motion(gauge: f64, sprocket_radius: f64, s: SprocketSpeeds) -> BodyMotion {
    BodyMotion {
        forward_speed: 0.5 * sprocket_radius * (s.left + s.right),
        lateral_speed: 0.0,
        yaw_rate: yaw_rate(gauge, sprocket_radius, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u_v_forms_agree_with_sprocket_forms() {
        let s = SprocketSpeeds::new(3.0, 7.0);
        let (d, r) = (0.5, 0.05);
        assert!((icr_y(d, s) - icr_y_of_u(d, 7.0 / 3.0)).abs() < 1e-12);
        assert!((yaw_rate(d, r, s) - yaw_rate_of_v(d, r, 4.0)).abs() < 1e-12);
        // Eqs. 12–13: each track's surface speed equals w_z (R_y -+ d/2).
        let wz = yaw_rate(d, r, s);
        let ry = icr_y(d, s);
        assert!((wz * (ry - d / 2.0) - r * 3.0).abs() < 1e-12);
        assert!((wz * (ry + d / 2.0) - r * 7.0).abs() < 1e-12);
    }
}

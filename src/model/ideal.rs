//! The ideal differential drive as a turning model (no slip).

use super::ddv;
use super::kind::{check_limit, ModelError};
use super::motion::{BodyMotion, SprocketSpeeds};
use super::vehicle::Vehicle;

/// No-slip kinematics: `v_x = r (w_l + w_r) / 2`, `w_z = r (w_r - w_l) / d`, `v_y = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealModel {
    /// Track gauge `d` (m).
    pub gauge: f64,
    /// Sprocket radius `r` (m).
    pub sprocket_radius: f64,
    /// Sprocket speed limit (rad/s).
    pub max_sprocket_speed: f64,
}

impl IdealModel {
    /// The ideal drive of `vehicle`.
    pub fn new(vehicle: &Vehicle) -> Self {
        Self {
            gauge: vehicle.gauge,
            sprocket_radius: vehicle.sprocket_radius,
            max_sprocket_speed: vehicle.max_sprocket_speed,
        }
    }

    /// Body motion for `s` (eqs. 12–14).
    pub fn forward(&self, s: SprocketSpeeds) -> Result<BodyMotion, ModelError> {
        check_limit(s, self.max_sprocket_speed)?;
        Ok(ddv::motion(self.gauge, self.sprocket_radius, s))
    }

    /// Sprockets for curvature `kappa` (1/m) at forward speed `speed` (m/s):
    /// track speeds `v (1 -+ kappa d / 2)`.
    pub fn inverse(&self, curvature: f64, speed: f64) -> Result<SprocketSpeeds, ModelError> {
        let half = 0.5 * self.gauge * curvature;
        let s = SprocketSpeeds::new(
            speed * (1.0 - half) / self.sprocket_radius,
            speed * (1.0 + half) / self.sprocket_radius,
        );
        check_limit(s, self.max_sprocket_speed)
    }

    /// `w_r = -w_l = w_z d / (2 r)`.
    pub fn pivot(&self, yaw_rate: f64) -> Result<SprocketSpeeds, ModelError> {
        let w = yaw_rate * self.gauge / (2.0 * self.sprocket_radius);
        check_limit(SprocketSpeeds::new(-w, w), self.max_sprocket_speed)
    }

    /// One track stopped: radius `d / 2`, curvature `2 / d` (1/m).
    pub fn max_curvature(&self) -> f64 {
        2.0 / self.gauge
    }
}

//! Value types for track commands and the body motion they produce.

use serde::{Deserialize, Serialize};

/// Left and right sprocket angular speeds (rad/s); positive drives the track forward.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SprocketSpeeds {
    /// Left sprocket speed `w_l` (rad/s).
    pub left: f64,
    /// Right sprocket speed `w_r` (rad/s).
    pub right: f64,
}

impl SprocketSpeeds {
    /// Sprocket speeds `(w_l, w_r)` in rad/s.
    pub const fn new(left: f64, right: f64) -> Self {
        Self { left, right }
    }

    /// The same command with the tracks swapped (the mirror image of the motion).
    pub fn mirrored(self) -> Self {
        Self::new(self.right, self.left)
    }

    /// Both sprockets negated (the same path driven backwards).
    pub fn reversed(self) -> Self {
        Self::new(-self.left, -self.right)
    }

    /// The larger magnitude of the two (rad/s).
    pub fn max_abs(self) -> f64 {
        self.left.abs().max(self.right.abs())
    }

    /// True when both are finite.
    pub fn is_finite(self) -> bool {
        self.left.is_finite() && self.right.is_finite()
    }
}

/// Steady-state body motion at the centre of mass, in the body frame (x forward, y left).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BodyMotion {
    /// Forward velocity `v_x = w_z R_y` (m/s).
    pub forward_speed: f64,
    /// Lateral (leftward) velocity `v_y = -w_z R_x` (m/s): side slip.
    pub lateral_speed: f64,
    /// Yaw rate `w_z` (rad/s, CCW positive).
    pub yaw_rate: f64,
}

impl BodyMotion {
    /// ICR x coordinate `R_x = -v_y / w_z` in the body frame (m); infinite when straight.
    pub fn icr_x(&self) -> f64 {
        if self.yaw_rate == 0.0 {
            if self.lateral_speed == 0.0 {
                0.0
            } else {
                -self.lateral_speed.signum() * f64::INFINITY
            }
        } else {
            -self.lateral_speed / self.yaw_rate
        }
    }

    /// ICR y coordinate `R_y = v_x / w_z` in the body frame (m, left positive); infinite
    /// when straight, 0 when pivoting in place.
    pub fn icr_y(&self) -> f64 {
        if self.yaw_rate == 0.0 {
            if self.forward_speed == 0.0 {
                0.0
            } else {
                self.forward_speed.signum() * f64::INFINITY
            }
        } else {
            self.forward_speed / self.yaw_rate
        }
    }

    /// Path radius of the centre of mass `R = sqrt(R_x² + R_y²)` (m); infinite when straight.
    pub fn path_radius(&self) -> f64 {
        if self.yaw_rate == 0.0 {
            if self.speed() == 0.0 {
                0.0
            } else {
                f64::INFINITY
            }
        } else {
            self.speed() / self.yaw_rate.abs()
        }
    }

    /// Speed of the centre of mass `|v|` (m/s).
    pub fn speed(&self) -> f64 {
        self.forward_speed.hypot(self.lateral_speed)
    }

    /// Signed curvature with respect to the forward motion, `w_z / v_x = 1 / R_y` (1/m);
    /// infinite for a pivot in place.
    pub fn curvature(&self) -> f64 {
        if self.forward_speed == 0.0 {
            if self.yaw_rate == 0.0 {
                0.0
            } else {
                self.yaw_rate.signum() * f64::INFINITY
            }
        } else {
            self.yaw_rate / self.forward_speed
        }
    }

    /// Side-slip angle `alpha = atan(R_x / R_y) = atan(-v_y / v_x)` (rad), the paper's eq. 11;
    /// 0 at rest and for a pivot.
    pub fn side_slip(&self) -> f64 {
        if self.forward_speed == 0.0 {
            0.0
        } else {
            (-self.lateral_speed / self.forward_speed).atan()
        }
    }
}

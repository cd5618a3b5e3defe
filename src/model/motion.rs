//! Value types for actuator commands (a tracked vehicle's sprocket speeds, a tricycle's
//! steering and drive) and the body motion they produce.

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

/// The actuator command of a tricycle.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SteerCommand {
    /// Steering angle `gamma` of the front wheel (rad, left positive).
    pub steering_angle: f64,
    /// Front (drive) wheel speed `w_s` (rad/s, forward positive).
    pub drive_speed: f64,
}

/// What one vehicle kind's actuators are told: the sprocket speeds of a tracked vehicle or
/// the steering angle and drive-wheel speed of a tricycle. It serialises as
/// `{"sprockets": {"left", "right"}}` or `{"steering": {"steering_angle", "drive_speed"}}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Actuation {
    /// Left and right sprocket speeds (rad/s).
    #[serde(rename = "sprockets")]
    Tracks(SprocketSpeeds),
    /// Steering angle (rad) and drive-wheel speed (rad/s).
    #[serde(rename = "steering")]
    Steer(SteerCommand),
}

impl Default for Actuation {
    /// Both tracks stopped.
    fn default() -> Self {
        Actuation::Tracks(SprocketSpeeds::default())
    }
}

impl Actuation {
    /// The sprocket speeds, when this is a tracked vehicle's command.
    pub fn sprockets(self) -> Option<SprocketSpeeds> {
        match self {
            Actuation::Tracks(s) => Some(s),
            Actuation::Steer(_) => None,
        }
    }

    /// The steering command, when this is a tricycle's.
    pub fn steering(self) -> Option<SteerCommand> {
        match self {
            Actuation::Steer(s) => Some(s),
            Actuation::Tracks(_) => None,
        }
    }

    /// The fastest wheel speed it asks for (rad/s): the faster sprocket, or the drive wheel.
    pub fn max_wheel_speed(self) -> f64 {
        match self {
            Actuation::Tracks(s) => s.max_abs(),
            Actuation::Steer(s) => s.drive_speed.abs(),
        }
    }

    /// The wheel speeds its limits apply to (rad/s): the left and right sprockets, or the
    /// drive wheel twice.
    pub fn wheel_speeds(self) -> [f64; 2] {
        match self {
            Actuation::Tracks(s) => [s.left, s.right],
            Actuation::Steer(s) => [s.drive_speed, s.drive_speed],
        }
    }

    /// True when every field is finite.
    pub fn is_finite(self) -> bool {
        match self {
            Actuation::Tracks(s) => s.is_finite(),
            Actuation::Steer(s) => s.steering_angle.is_finite() && s.drive_speed.is_finite(),
        }
    }
}

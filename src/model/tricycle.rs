//! The three-wheel front-steer robot's kinematics (the second paper's eqs. 1-2): one front
//! wheel that steers (angle `gamma`, left positive) and drives (hub motor, wheel speed `w_s`,
//! radius `r`), two passive rear wheels, wheel base `d` from the front wheel to the rear-axle
//! midpoint, which is the reference point.
//!
//! `V_s = w_s r` is the front wheel's speed along its own heading. Without slip the rear-axle
//! midpoint moves along the body x axis at `V = V_s cos(gamma)` and the body turns at
//! `w = V_s sin(gamma) / d`, about the point on the rear axle at `R = d tan(pi/2 - gamma)` to
//! the left, so the path curvature is `kappa = tan(gamma) / d`. At `gamma = +-pi/2` the front
//! wheel pushes sideways: `V = 0` and the robot spins about the rear-axle midpoint, its pivot,
//! possible only when the steering reaches a right angle.

use super::motion::BodyMotion;
pub use super::motion::SteerCommand;
use serde::Serialize;
use std::f64::consts::FRAC_PI_2;
use thiserror::Error;

/// Steering angles within this of a right angle count as one (rad).
const RIGHT_ANGLE_TOLERANCE: f64 = 1e-9;

/// Why a tricycle command or geometry was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TricycleError {
    /// A geometry value out of range.
    #[error("tricycle {field} = {value} {allowed}")]
    Geometry {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The rule.
        allowed: &'static str,
    },
    /// An input that is not a finite number.
    #[error("{what} = {value} is not a finite number")]
    NonFinite {
        /// What it is.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The arc needs more steering than the wheel has.
    #[error("curvature {curvature} 1/m needs a steering angle of {angle} rad, beyond the {max} rad limit (tightest radius {min_radius} m)")]
    SteeringLimit {
        /// The curvature asked for (1/m).
        curvature: f64,
        /// The steering angle it needs (rad).
        angle: f64,
        /// The limit (rad).
        max: f64,
        /// The tightest radius the limit allows (m).
        min_radius: f64,
    },
    /// The drive wheel would turn faster than its limit.
    #[error("drive wheel speed {speed} rad/s is beyond the {max} rad/s limit")]
    DriveSpeedLimit {
        /// The speed it needs (rad/s).
        speed: f64,
        /// The limit (rad/s).
        max: f64,
    },
    /// A turn in place with steering that cannot reach a right angle.
    #[error("a turn in place needs the steering at +-pi/2; this tricycle steers to {max_steering_angle} rad")]
    NoPivot {
        /// The steering limit (rad).
        max_steering_angle: f64,
    },
}

/// A tricycle's steering geometry and drive limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TricycleKinematics {
    /// Wheel base `d`: front wheel contact to the rear-axle midpoint (m).
    pub wheel_base: f64,
    /// Front wheel radius `r` (m).
    pub wheel_radius: f64,
    /// Largest steering angle magnitude (rad, in (0, pi/2]).
    pub max_steering_angle: f64,
    /// Largest drive wheel speed magnitude (rad/s).
    pub max_drive_speed: f64,
}

fn finite(what: &'static str, value: f64) -> Result<f64, TricycleError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(TricycleError::NonFinite { what, value })
    }
}

impl TricycleKinematics {
    /// Checks the geometry: positive finite lengths and speed limit, steering within
    /// `(0, pi/2]`.
    pub fn new(
        wheel_base: f64,
        wheel_radius: f64,
        max_steering_angle: f64,
        max_drive_speed: f64,
    ) -> Result<Self, TricycleError> {
        let positive = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(TricycleError::Geometry {
                    field,
                    value,
                    allowed: "must be positive and finite",
                })
            }
        };
        positive("wheel_base", wheel_base)?;
        positive("wheel_radius", wheel_radius)?;
        positive("max_drive_speed", max_drive_speed)?;
        if !(max_steering_angle > 0.0 && max_steering_angle <= FRAC_PI_2 + RIGHT_ANGLE_TOLERANCE) {
            return Err(TricycleError::Geometry {
                field: "max_steering_angle",
                value: max_steering_angle,
                allowed: "must be within (0, pi/2] rad",
            });
        }
        Ok(Self {
            wheel_base,
            wheel_radius,
            max_steering_angle: max_steering_angle.min(FRAC_PI_2),
            max_drive_speed,
        })
    }

    /// The second paper's robot: wheel base 0.73 m and a 6 in (0.0762 m radius) wheel from the
    /// paper; steering to a right angle and a drive limit of 73 rad/s (its 5.56 m/s top speed
    /// on that wheel) chosen, since the paper states neither limit.
    pub fn paper_example() -> Self {
        Self::new(0.73, 0.0762, FRAC_PI_2, 73.0).expect("valid")
    }

    /// True when the steering reaches a right angle, so the robot can turn in place.
    pub fn can_pivot(&self) -> bool {
        self.max_steering_angle >= FRAC_PI_2 - RIGHT_ANGLE_TOLERANCE
    }

    /// The body motion of the rear-axle midpoint (body frame) for `command`: eqs. 1-2,
    /// `V = r w_s cos(gamma)`, `w = r w_s sin(gamma) / d`, no lateral motion.
    pub fn forward(&self, command: SteerCommand) -> Result<BodyMotion, TricycleError> {
        let gamma = finite("steering angle", command.steering_angle)?;
        let speed = finite("drive wheel speed", command.drive_speed)?;
        if gamma.abs() > self.max_steering_angle + RIGHT_ANGLE_TOLERANCE {
            return Err(TricycleError::SteeringLimit {
                curvature: self.curvature(gamma),
                angle: gamma,
                max: self.max_steering_angle,
                min_radius: self.min_radius(),
            });
        }
        if speed.abs() > self.max_drive_speed * (1.0 + 1e-12) {
            return Err(TricycleError::DriveSpeedLimit {
                speed,
                max: self.max_drive_speed,
            });
        }
        let v_s = speed * self.wheel_radius;
        let (sin, cos) = gamma.sin_cos();
        Ok(BodyMotion {
            forward_speed: v_s * cos,
            lateral_speed: 0.0,
            yaw_rate: v_s * sin / self.wheel_base,
        })
    }

    /// Signed radius about the rear-axle midpoint, `R = d tan(pi/2 - gamma)` (m, left
    /// positive; infinite straight ahead, zero at a right angle).
    pub fn turning_radius(&self, steering_angle: f64) -> f64 {
        if steering_angle == 0.0 {
            return f64::INFINITY;
        }
        self.wheel_base * (FRAC_PI_2 - steering_angle.abs()).tan() * steering_angle.signum()
    }

    /// Path curvature of the rear-axle midpoint, `kappa = tan(gamma) / d` (1/m, left positive).
    pub fn curvature(&self, steering_angle: f64) -> f64 {
        steering_angle.tan() / self.wheel_base
    }

    /// The tightest driving radius, `d tan(pi/2 - gamma_max)` (m; 0 when it can pivot).
    pub fn min_radius(&self) -> f64 {
        if self.can_pivot() {
            0.0
        } else {
            self.wheel_base * (FRAC_PI_2 - self.max_steering_angle).tan()
        }
    }

    /// The command that drives the rear-axle midpoint at `speed` (m/s, negative reversing)
    /// on an arc of `curvature` (1/m): `gamma = atan(d kappa)`, `w_s = speed / (r cos gamma)`.
    pub fn inverse(&self, curvature: f64, speed: f64) -> Result<SteerCommand, TricycleError> {
        let curvature = finite("curvature", curvature)?;
        let speed = finite("speed", speed)?;
        let gamma = (self.wheel_base * curvature).atan();
        if gamma.abs() > self.max_steering_angle + RIGHT_ANGLE_TOLERANCE {
            return Err(TricycleError::SteeringLimit {
                curvature,
                angle: gamma,
                max: self.max_steering_angle,
                min_radius: self.min_radius(),
            });
        }
        // 1 / cos(atan(x)) = sqrt(1 + x²), exact and without a division by a small cosine.
        let drive_speed = speed * (self.wheel_base * curvature).hypot(1.0) / self.wheel_radius;
        if drive_speed.abs() > self.max_drive_speed * (1.0 + 1e-12) {
            return Err(TricycleError::DriveSpeedLimit {
                speed: drive_speed,
                max: self.max_drive_speed,
            });
        }
        Ok(SteerCommand {
            steering_angle: gamma,
            drive_speed,
        })
    }

    /// The command that turns in place about the rear-axle midpoint at `yaw_rate` (rad/s,
    /// CCW positive): steering at `+pi/2` and `w_s = yaw_rate d / r`.
    pub fn pivot(&self, yaw_rate: f64) -> Result<SteerCommand, TricycleError> {
        let yaw_rate = finite("yaw rate", yaw_rate)?;
        if !self.can_pivot() {
            return Err(TricycleError::NoPivot {
                max_steering_angle: self.max_steering_angle,
            });
        }
        let drive_speed = yaw_rate * self.wheel_base / self.wheel_radius;
        if drive_speed.abs() > self.max_drive_speed * (1.0 + 1e-12) {
            return Err(TricycleError::DriveSpeedLimit {
                speed: drive_speed,
                max: self.max_drive_speed,
            });
        }
        Ok(SteerCommand {
            steering_angle: FRAC_PI_2,
            drive_speed,
        })
    }

    /// How fast the curvature may change along the path when the steering turns at
    /// `steering_rate` (rad/s) while the midpoint drives at `speed` (m/s, nonzero):
    /// `d kappa / d s = (d gamma / d t) / (d cos² gamma |v|)` (1/m²), the smoother's clothoid
    /// sharpness at that speed.
    pub fn sharpness(&self, steering_angle: f64, steering_rate: f64, speed: f64) -> f64 {
        let cos = steering_angle.cos();
        steering_rate / (self.wheel_base * cos * cos * speed.abs())
    }
}

/// The steering angle a pivot-capable tricycle plans its tightest arc at (rad): 60 degrees,
/// radius `d tan(30°)` about the rear-axle midpoint, the front wheel twice as fast as the
/// midpoint. Tighter turns are pivots, which cost no more time and sweep less.
pub const PIVOT_CAPABLE_ARC_STEERING: f64 = std::f64::consts::FRAC_PI_3;

/// A tricycle's turning model: its kinematics and the limits planning and timing need.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TricycleModel {
    /// Geometry, steering and drive-speed limits.
    pub kinematics: TricycleKinematics,
    /// Largest steering rate magnitude (rad/s).
    pub max_steering_rate: f64,
    /// Largest drive-wheel angular acceleration magnitude (rad/s²).
    pub max_drive_accel: f64,
}

impl TricycleModel {
    /// The tightest arc planned (1/m): `tan(gamma_max) / d`, with `gamma_max` capped at
    /// [`PIVOT_CAPABLE_ARC_STEERING`] when the steering reaches a right angle.
    pub fn max_curvature(&self) -> f64 {
        let k = &self.kinematics;
        let gamma = if k.can_pivot() {
            PIVOT_CAPABLE_ARC_STEERING
        } else {
            k.max_steering_angle
        };
        gamma.tan() / k.wheel_base
    }

    /// The steering angle that drives curvature `kappa` (1/m): `atan(d kappa)` (rad).
    pub fn steering_angle(&self, curvature: f64) -> f64 {
        (self.kinematics.wheel_base * curvature).atan()
    }
}

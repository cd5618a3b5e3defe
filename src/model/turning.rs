//! The turning-model abstraction the planner and profiler use: forward
//! (`(w_l, w_r) -> (R_y, w_z, alpha)`) and inverse (wanted arc -> sprocket speeds).
//!
//! Arcs are driven with both tracks turning the same way (or one stopped); anything tighter
//! than [`TurningModel::max_curvature`] needs counter-rotating tracks and is a pivot, asked
//! for with [`TurningModel::pivot`]. Curvature is signed with respect to forward motion,
//! `kappa = w_z / v_x = 1 / R_y` (1/m, left positive), so a reverse arc with the same
//! `kappa` traces the same circle backwards.
//!
//! A front-steer tricycle is the fourth variant: its command is a steering angle and a
//! drive-wheel speed ([`Actuation::Steer`]), and the kind-agnostic methods ([`TurningModel::command`],
//! [`TurningModel::pivot_command`], [`TurningModel::motion`], [`TurningModel::max_wheel_speed`])
//! serve both kinds, so the planner and profiler never ask which one they drive. The
//! sprocket methods refuse a tricycle with [`ModelError::WrongCommand`].

use super::fitted::FittedModel;
use super::ideal::IdealModel;
pub(crate) use super::kind::check_finite;
pub use super::kind::{ModelError, ModelKind};
use super::motion::{Actuation, BodyMotion, SprocketSpeeds};
use super::profile::VehicleProfile;
use super::table::PhysicsTable;
use super::tricycle::{TricycleError, TricycleModel};
use super::vehicle::Vehicle;

/// A turning model bound to one vehicle.
#[derive(Debug, Clone)]
pub enum TurningModel {
    /// See [`ModelKind::Ideal`].
    Ideal(IdealModel),
    /// See [`ModelKind::Fitted`].
    Fitted(FittedModel),
    /// See [`ModelKind::Physics`].
    Physics(Box<PhysicsTable>),
    /// See [`ModelKind::Kinematic`].
    Tricycle(TricycleModel),
}

impl TurningModel {
    /// Builds the model of `kind` for `vehicle`; `Fitted` takes the profile's measured
    /// `[turning]` constants when it has them and otherwise runs the fit over the paper's grid
    /// (about a millisecond), `Physics` solves a table (tens of milliseconds) of the profile's
    /// physics, which measured constants do not change.
    pub fn build(kind: ModelKind, vehicle: &Vehicle) -> Result<Self, ModelError> {
        Ok(match kind {
            ModelKind::Ideal => TurningModel::Ideal(IdealModel::new(vehicle)),
            ModelKind::Fitted => TurningModel::Fitted(FittedModel::for_vehicle(vehicle)?),
            ModelKind::Physics => TurningModel::Physics(Box::new(PhysicsTable::new(vehicle)?)),
            ModelKind::Kinematic => {
                return Err(ModelError::WrongCommand {
                    model: ModelKind::Kinematic,
                    takes: "a tricycle profile",
                    given: "a tracked vehicle",
                })
            }
        })
    }

    /// The model of `kind` for a profile of either kind; a tricycle has one model, its
    /// kinematics, whichever `kind` is asked for.
    pub fn for_profile(kind: ModelKind, profile: &VehicleProfile) -> Result<Self, ModelError> {
        match profile {
            VehicleProfile::Tracked(v) => Self::build(kind, v),
            VehicleProfile::Tricycle(t) => Ok(TurningModel::Tricycle(TricycleModel {
                kinematics: t.kinematics()?,
                max_steering_rate: t.max_steering_rate,
                max_drive_accel: t.max_drive_accel,
            })),
        }
    }

    fn not_tracked(&self) -> ModelError {
        ModelError::WrongCommand {
            model: self.kind(),
            takes: "a steering angle and drive-wheel speed",
            given: "sprocket speeds",
        }
    }

    /// Which kind this is.
    pub fn kind(&self) -> ModelKind {
        match self {
            TurningModel::Ideal(_) => ModelKind::Ideal,
            TurningModel::Fitted(_) => ModelKind::Fitted,
            TurningModel::Physics(_) => ModelKind::Physics,
            TurningModel::Tricycle(_) => ModelKind::Kinematic,
        }
    }

    /// Steady body motion for sprocket speeds `s`.
    pub fn forward(&self, s: SprocketSpeeds) -> Result<BodyMotion, ModelError> {
        check_finite("w_l", s.left)?;
        check_finite("w_r", s.right)?;
        match self {
            TurningModel::Ideal(m) => m.forward(s),
            TurningModel::Fitted(m) => m.forward(s),
            TurningModel::Physics(m) => m.forward(s),
            TurningModel::Tricycle(_) => Err(self.not_tracked()),
        }
    }

    /// Sprocket speeds for an arc of signed `curvature` (1/m, `w_z / v_x`) driven at forward
    /// speed `speed` (m/s, negative = reverse). `curvature = 0` is a straight line.
    pub fn inverse(&self, curvature: f64, speed: f64) -> Result<SprocketSpeeds, ModelError> {
        check_finite("curvature", curvature)?;
        check_finite("speed", speed)?;
        let max = self.max_curvature();
        if curvature.abs() > max * (1.0 + 1e-12) {
            return Err(ModelError::NeedsCounterRotation {
                model: self.kind(),
                curvature,
                max_curvature: max,
                min_radius: 1.0 / max,
            });
        }
        match self {
            TurningModel::Ideal(m) => m.inverse(curvature, speed),
            TurningModel::Fitted(m) => m.inverse(curvature, speed),
            TurningModel::Physics(m) => m.inverse(curvature, speed),
            TurningModel::Tricycle(_) => Err(self.not_tracked()),
        }
    }

    /// Sprocket speeds `(-w, w)` that turn in place at `yaw_rate` (rad/s, CCW positive).
    pub fn pivot(&self, yaw_rate: f64) -> Result<SprocketSpeeds, ModelError> {
        check_finite("yaw rate", yaw_rate)?;
        match self {
            TurningModel::Ideal(m) => m.pivot(yaw_rate),
            TurningModel::Fitted(m) => m.pivot(yaw_rate),
            TurningModel::Physics(m) => m.pivot(yaw_rate),
            TurningModel::Tricycle(_) => Err(self.not_tracked()),
        }
    }

    /// The largest arc curvature the inverse accepts (1/m): same-direction tracks, within
    /// the model's valid domain.
    pub fn max_curvature(&self) -> f64 {
        match self {
            TurningModel::Ideal(m) => m.max_curvature(),
            TurningModel::Fitted(m) => m.max_curvature(),
            TurningModel::Physics(m) => m.max_curvature(),
            TurningModel::Tricycle(m) => m.max_curvature(),
        }
    }

    /// The vehicle's wheel speed limit (rad/s): per sprocket of a tracked vehicle, of the
    /// drive wheel of a tricycle.
    pub fn max_wheel_speed(&self) -> f64 {
        match self {
            TurningModel::Ideal(m) => m.max_sprocket_speed,
            TurningModel::Fitted(m) => m.max_sprocket_speed,
            TurningModel::Physics(m) => m.max_sprocket_speed(),
            TurningModel::Tricycle(m) => m.kinematics.max_drive_speed,
        }
    }

    /// The command that drives an arc of signed `curvature` (1/m) at forward speed `speed`
    /// (m/s, negative = reverse), for either kind: [`Self::inverse`] or the tricycle's
    /// `gamma = atan(d kappa)`, `w_s = v / (r cos gamma)`.
    pub fn command(&self, curvature: f64, speed: f64) -> Result<Actuation, ModelError> {
        match self {
            TurningModel::Tricycle(m) => {
                let max = self.max_curvature();
                if curvature.abs() > max * (1.0 + 1e-12) {
                    // Beyond the arcs planned; a tighter turn is a pivot.
                    return Err(ModelError::Tricycle(TricycleError::SteeringLimit {
                        curvature,
                        angle: m.steering_angle(curvature),
                        max: m.steering_angle(max),
                        min_radius: 1.0 / max,
                    }));
                }
                Ok(Actuation::Steer(m.kinematics.inverse(curvature, speed)?))
            }
            _ => self.inverse(curvature, speed).map(Actuation::Tracks),
        }
    }

    /// The command that turns in place at `yaw_rate` (rad/s, CCW positive), for either kind.
    pub fn pivot_command(&self, yaw_rate: f64) -> Result<Actuation, ModelError> {
        match self {
            TurningModel::Tricycle(m) => {
                check_finite("yaw rate", yaw_rate)?;
                Ok(Actuation::Steer(m.kinematics.pivot(yaw_rate)?))
            }
            _ => self.pivot(yaw_rate).map(Actuation::Tracks),
        }
    }

    /// Steady body motion for `command`, for either kind (the command must be this model's
    /// kind of command).
    pub fn motion(&self, command: Actuation) -> Result<BodyMotion, ModelError> {
        match (self, command) {
            (TurningModel::Tricycle(m), Actuation::Steer(s)) => Ok(m.kinematics.forward(s)?),
            (TurningModel::Tricycle(_), Actuation::Tracks(_)) => Err(self.not_tracked()),
            (_, Actuation::Tracks(s)) => self.forward(s),
            (_, Actuation::Steer(_)) => Err(ModelError::WrongCommand {
                model: self.kind(),
                takes: "sprocket speeds",
                given: "a steering command",
            }),
        }
    }

    /// Wheel speeds per unit forward speed (rad/s per m/s) on an arc of `curvature` (1/m),
    /// driven in the direction of `speed` (m/s, nonzero, small enough for every model's
    /// limit): [`Actuation::wheel_speeds`] of [`Self::command`] over `|speed|`.
    pub fn wheel_gains(&self, curvature: f64, speed: f64) -> Result<[f64; 2], ModelError> {
        let [a, b] = self.command(curvature, speed)?.wheel_speeds();
        Ok([a / speed.abs(), b / speed.abs()])
    }

    /// True when the vehicle can turn in place: always for tracks, for a tricycle when its
    /// steering reaches a right angle.
    pub fn can_pivot(&self) -> bool {
        match self {
            TurningModel::Tricycle(m) => m.kinematics.can_pivot(),
            _ => true,
        }
    }

    /// A steering vehicle's `(wheel base d (m), steering rate limit (rad/s))`, which bound how
    /// fast the curvature may change (`gamma = atan(d kappa)`); `None` for tracks.
    pub fn steering_limit(&self) -> Option<(f64, f64)> {
        self.tricycle()
            .map(|t| (t.kinematics.wheel_base, t.max_steering_rate))
    }

    /// False for a model whose wheels never slide sideways (the tricycle's), whose body
    /// heading is always the path's; true for every tracked model.
    pub fn may_slip(&self) -> bool {
        self.tricycle().is_none()
    }

    /// The steering model, when this is a tricycle's.
    pub fn tricycle(&self) -> Option<&TricycleModel> {
        match self {
            TurningModel::Tricycle(m) => Some(m),
            _ => None,
        }
    }

    /// One sentence on where the model is valid.
    pub fn domain(&self) -> &'static str {
        match self {
            TurningModel::Ideal(_) => "any sprocket speeds within the limit; exact only without slip (b -> 0 or k = 1)",
            TurningModel::Fitted(_) => "tracks turning the same way with slow/fast speed ratio at least that of the fit grid (1/20 by default), within the limit; pivots use the fitted yaw gain c3",
            TurningModel::Physics(_) => "any sprocket speeds within the limit, including counter-rotation; arcs limited to same-direction tracks",
            TurningModel::Tricycle(_) => "steering within its limit and the drive wheel within its speed limit; no wheel slip",
        }
    }
}

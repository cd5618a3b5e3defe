//! The turning-model abstraction the planner and profiler use: forward
//! (`(w_l, w_r) -> (R_y, w_z, alpha)`) and inverse (wanted arc -> sprocket speeds).
//!
//! Arcs are driven with both tracks turning the same way (or one stopped); anything tighter
//! than [`TurningModel::max_curvature`] needs counter-rotating tracks and is a pivot, asked
//! for with [`TurningModel::pivot`]. Curvature is signed with respect to forward motion,
//! `kappa = w_z / v_x = 1 / R_y` (1/m, left positive), so a reverse arc with the same
//! `kappa` traces the same circle backwards.

use super::fitted::FittedModel;
use super::ideal::IdealModel;
pub(crate) use super::kind::check_finite;
pub use super::kind::{ModelError, ModelKind};
use super::motion::{BodyMotion, SprocketSpeeds};
use super::table::PhysicsTable;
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
        })
    }

    /// Which kind this is.
    pub fn kind(&self) -> ModelKind {
        match self {
            TurningModel::Ideal(_) => ModelKind::Ideal,
            TurningModel::Fitted(_) => ModelKind::Fitted,
            TurningModel::Physics(_) => ModelKind::Physics,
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
        }
    }

    /// Sprocket speeds `(-w, w)` that turn in place at `yaw_rate` (rad/s, CCW positive).
    pub fn pivot(&self, yaw_rate: f64) -> Result<SprocketSpeeds, ModelError> {
        check_finite("yaw rate", yaw_rate)?;
        match self {
            TurningModel::Ideal(m) => m.pivot(yaw_rate),
            TurningModel::Fitted(m) => m.pivot(yaw_rate),
            TurningModel::Physics(m) => m.pivot(yaw_rate),
        }
    }

    /// The largest arc curvature the inverse accepts (1/m): same-direction tracks, within
    /// the model's valid domain.
    pub fn max_curvature(&self) -> f64 {
        match self {
            TurningModel::Ideal(m) => m.max_curvature(),
            TurningModel::Fitted(m) => m.max_curvature(),
            TurningModel::Physics(m) => m.max_curvature(),
        }
    }

    /// The vehicle's sprocket speed limit (rad/s).
    pub fn max_sprocket_speed(&self) -> f64 {
        match self {
            TurningModel::Ideal(m) => m.max_sprocket_speed,
            TurningModel::Fitted(m) => m.max_sprocket_speed,
            TurningModel::Physics(m) => m.max_sprocket_speed(),
        }
    }

    /// One sentence on where the model is valid.
    pub fn domain(&self) -> &'static str {
        match self {
            TurningModel::Ideal(_) => "any sprocket speeds within the limit; exact only without slip (b -> 0 or k = 1)",
            TurningModel::Fitted(_) => "tracks turning the same way with slow/fast speed ratio at least that of the fit grid (1/20 by default), within the limit; pivots use the fitted yaw gain c3",
            TurningModel::Physics(_) => "any sprocket speeds within the limit, including counter-rotation; arcs limited to same-direction tracks",
        }
    }
}

//! The turning-model abstraction the planner and profiler use: forward
//! (`(w_l, w_r) -> (R_y, w_z, alpha)`) and inverse (wanted arc -> sprocket speeds).
//!
//! Arcs are driven with both tracks turning the same way (or one stopped); anything tighter
//! than [`TurningModel::max_curvature`] needs counter-rotating tracks and is a pivot, asked
//! for with [`TurningModel::pivot`]. Curvature is signed with respect to forward motion,
//! `kappa = w_z / v_x = 1 / R_y` (1/m, left positive), so a reverse arc with the same
//! `kappa` traces the same circle backwards.

use super::fit::{fit, FitError, FitGrid};
use super::fitted::FittedModel;
use super::ideal::IdealModel;
use super::motion::{BodyMotion, SprocketSpeeds};
use super::physics::PhysicsError;
use super::table::PhysicsTable;
use super::vehicle::Vehicle;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Which turning model to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Ideal differential drive, no slip (eqs. 12–19). Valid only for `b -> 0` or `k = 1`.
    Ideal,
    /// The fitted closed form `c1..c4` (eqs. 21, 22, 27); the planner's default.
    #[default]
    Fitted,
    /// A dense lookup table of the MWD physics, interpolated.
    Physics,
}

impl ModelKind {
    /// Every kind, in a stable order.
    pub const ALL: [ModelKind; 3] = [ModelKind::Ideal, ModelKind::Fitted, ModelKind::Physics];

    /// The lowercase name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Ideal => "ideal",
            ModelKind::Fitted => "fitted",
            ModelKind::Physics => "physics",
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ModelKind {
    type Err = ModelError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ModelKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| ModelError::UnknownKind(s.to_string()))
    }
}

/// Why a model could not be built or evaluated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A model name that is not `ideal`, `fitted` or `physics`.
    #[error("unknown turning model `{0}`; expected ideal, fitted or physics")]
    UnknownKind(String),
    /// An input was NaN or infinite.
    #[error("{what} must be finite, got {value}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The command needs a sprocket faster than the vehicle allows.
    #[error("needs sprocket speeds w_l = {left:.4} rad/s, w_r = {right:.4} rad/s, beyond the limit of {limit} rad/s")]
    SprocketLimit {
        /// Needed `w_l` (rad/s).
        left: f64,
        /// Needed `w_r` (rad/s).
        right: f64,
        /// The vehicle's `max_sprocket_speed` (rad/s).
        limit: f64,
    },
    /// The arc is tighter than same-direction tracks can drive; it needs counter-rotation.
    #[error("curvature {curvature:.4} 1/m is tighter than the {model} model's arc limit of {max_curvature:.4} 1/m (radius {min_radius:.4} m); it needs counter-rotating tracks: use a pivot")]
    NeedsCounterRotation {
        /// The model asked.
        model: ModelKind,
        /// Requested signed curvature (1/m).
        curvature: f64,
        /// The model's largest arc curvature (1/m).
        max_curvature: f64,
        /// `1 / max_curvature` (m).
        min_radius: f64,
    },
    /// Sprocket speeds outside where the model is valid.
    #[error(
        "w_l = {left} rad/s, w_r = {right} rad/s is outside the {model} model's domain: {reason}"
    )]
    OutsideDomain {
        /// The model asked.
        model: ModelKind,
        /// `w_l` (rad/s).
        left: f64,
        /// `w_r` (rad/s).
        right: f64,
        /// Which rule it breaks.
        reason: &'static str,
    },
    /// The numerical inverse did not converge (Physics model).
    #[error("no sprocket command found for curvature {curvature:.4} 1/m at {speed:.4} m/s (relative residual {residual:.2e})")]
    NoInverse {
        /// Requested curvature (1/m).
        curvature: f64,
        /// Requested forward speed (m/s).
        speed: f64,
        /// Best relative residual reached.
        residual: f64,
    },
    /// The physics solver failed.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// The fit failed.
    #[error(transparent)]
    Fit(#[from] FitError),
}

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
    /// Builds the model of `kind` for `vehicle`; `Fitted` runs the fit over the paper's grid
    /// (about a millisecond), `Physics` solves a table (tens of milliseconds).
    pub fn build(kind: ModelKind, vehicle: &Vehicle) -> Result<Self, ModelError> {
        Ok(match kind {
            ModelKind::Ideal => TurningModel::Ideal(IdealModel::new(vehicle)),
            ModelKind::Fitted => {
                let grid = FitGrid::default();
                let report = fit(vehicle, &grid)?;
                TurningModel::Fitted(FittedModel::new(vehicle, report.coefficients, &grid))
            }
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

pub(crate) fn check_finite(what: &'static str, value: f64) -> Result<(), ModelError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ModelError::NonFinite { what, value })
    }
}

/// Rejects sprocket speeds beyond `limit` (rad/s), with a little slack for round-off.
pub(crate) fn check_limit(s: SprocketSpeeds, limit: f64) -> Result<SprocketSpeeds, ModelError> {
    if s.max_abs() > limit * (1.0 + 1e-12) {
        Err(ModelError::SprocketLimit {
            left: s.left,
            right: s.right,
            limit,
        })
    } else {
        Ok(s)
    }
}

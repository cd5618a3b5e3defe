//! The turning models' kinds and errors, shared by every model so that none imports another.

use super::fit::FitError;
use super::motion::SprocketSpeeds;
use super::physics::PhysicsError;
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
    /// The front-steer tricycle's no-slip kinematics (second paper, eqs. 1-2): the one model
    /// of a tricycle, whichever kind is asked for.
    Kinematic,
}

impl ModelKind {
    /// Every tracked vehicle's kind, in a stable order (what `--model` chooses from).
    pub const ALL: [ModelKind; 3] = [ModelKind::Ideal, ModelKind::Fitted, ModelKind::Physics];

    /// The lowercase name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Ideal => "ideal",
            ModelKind::Fitted => "fitted",
            ModelKind::Physics => "physics",
            ModelKind::Kinematic => "kinematic",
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
    /// A tracked vehicle's command asked of a tricycle, or the other way round.
    #[error("the {model} model takes {takes}, not {given}")]
    WrongCommand {
        /// The model asked.
        model: ModelKind,
        /// What it takes.
        takes: &'static str,
        /// What it was given.
        given: &'static str,
    },
    /// The tricycle's kinematics refused the command.
    #[error(transparent)]
    Tricycle(#[from] super::tricycle::TricycleError),
    /// The physics solver failed.
    #[error(transparent)]
    Physics(#[from] PhysicsError),
    /// The fit failed.
    #[error(transparent)]
    Fit(#[from] FitError),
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

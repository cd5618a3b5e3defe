//! Motion primitives generated from the vehicle's turning model.
//!
//! Each driving primitive is an actuator command (sprocket speeds, or a tricycle's steering
//! and drive) inside the vehicle's limits and the model's valid domain, integrated through
//! the model's forward map: its arc has the real radius
//! `R_y` and yaw change the tracks will produce (for the fitted model, the `c1, c2, c3`
//! relations), not the ideal differential drive's. Curvatures are chosen so one primitive of
//! length `L` (just over a lattice cell diagonal, so every primitive leaves its cell) turns
//! a whole number of heading bins, which keeps headings on the lattice.
//!
//! **Advanced API**: reached through [`crate::Planner::primitives`], public for the tests that
//! check every primitive against the turning model.

use crate::model::tricycle::TricycleError;
use crate::model::{Actuation, ModelError, SprocketSpeeds, SteerCommand, TurningModel};
use crate::plan::request::{PlanMode, PlannerConfig};
use std::f64::consts::TAU;

/// One move of the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    /// Signed curvature (1/m) from the model; 0 for a line or a pivot.
    pub curvature: f64,
    /// Travelled length (m) for driving; 0 for a pivot.
    pub length: f64,
    /// +1 forward, -1 reverse; for a pivot the rotation sense.
    pub direction: i8,
    /// Heading change of a pivot (rad); 0 when driving.
    pub pivot: f64,
    /// The actuator command, faster wheel at its limit.
    pub command: Actuation,
}

impl Primitive {
    /// The sprocket command, for a tracked vehicle's primitive (rad/s).
    pub fn sprockets(&self) -> Option<SprocketSpeeds> {
        self.command.sprockets()
    }

    /// True for a pivot in place.
    pub fn is_pivot(&self) -> bool {
        self.pivot != 0.0
    }
}

/// The primitive set for one model, lattice and mode.
#[derive(Debug, Clone)]
pub struct PrimitiveSet {
    /// All primitives, drive first, then pivots.
    pub primitives: Vec<Primitive>,
    /// Driving primitive length (m).
    pub step: f64,
    /// Tightest curvature used (1/m).
    pub max_curvature: f64,
}

/// Scales `c` so its faster wheel runs at `limit` (rad/s), keeping the curve it drives.
pub(crate) fn at_limit(c: Actuation, limit: f64) -> Actuation {
    let m = c.max_wheel_speed();
    if m == 0.0 {
        return c;
    }
    match c {
        Actuation::Tracks(s) => {
            Actuation::Tracks(SprocketSpeeds::new(s.left * limit / m, s.right * limit / m))
        }
        Actuation::Steer(s) => Actuation::Steer(SteerCommand {
            steering_angle: s.steering_angle,
            drive_speed: s.drive_speed * limit / m,
        }),
    }
}

/// The command for an arc of `curvature` (1/m) in `direction`, at a slow speed (0.1 m/s,
/// halved while it needs more than the wheel limit) so any vehicle can drive it. For the
/// `Physics` model the sprocket ratio changes slightly with speed; this is the slow one.
pub(crate) fn slow_arc_command(
    model: &TurningModel,
    curvature: f64,
    direction: i8,
) -> Result<Actuation, ModelError> {
    let mut speed = 0.1;
    loop {
        match model.command(curvature, f64::from(direction) * speed) {
            Ok(c) => return Ok(c),
            Err(ModelError::SprocketLimit { .. })
            | Err(ModelError::Tricycle(TricycleError::DriveSpeedLimit { .. }))
                if speed > 1e-6 =>
            {
                speed *= 0.5
            }
            Err(e) => return Err(e),
        }
    }
}

/// The slow arc command scaled so the faster wheel runs at its limit: the ratio (or the
/// steering angle) the arc needs.
pub fn arc_command(
    model: &TurningModel,
    curvature: f64,
    direction: i8,
) -> Result<Actuation, ModelError> {
    slow_arc_command(model, curvature, direction).map(|c| at_limit(c, model.max_wheel_speed()))
}

/// The command for a pivot with sense `direction` (+1 CCW), at the wheel limit.
pub(crate) fn pivot_command(model: &TurningModel, direction: i8) -> Result<Actuation, ModelError> {
    let c = model.pivot_command(f64::from(direction) * 1e-3)?;
    Ok(at_limit(c, model.max_wheel_speed()))
}

impl PrimitiveSet {
    /// Builds the set for `model` on the lattice of `config`, restricted to `mode`.
    pub fn new(
        model: &TurningModel,
        config: &PlannerConfig,
        mode: PlanMode,
    ) -> Result<Self, ModelError> {
        let bin = TAU / config.yaw_bins as f64;
        let step = std::f64::consts::SQRT_2 * config.cell * 1.01;
        // Largest whole number of bins the tightest model arc turns over one step.
        let max_bins = ((model.max_curvature() * step / bin).floor() as i64).max(1);
        let levels = config.turn_levels.clamp(1, max_bins as usize) as i64;
        let mut bins: Vec<i64> = (0..=levels)
            .map(|k| (k * max_bins + levels - 1) / levels)
            .collect();
        bins.sort_unstable();
        bins.dedup();
        let mut primitives = Vec::new();
        let directions: &[i8] = if mode.allows_reverse() {
            &[1, -1]
        } else {
            &[1]
        };
        let mut max_curvature = 0.0f64;
        for &dir in directions {
            for &k in &bins {
                for sign in [1.0, -1.0] {
                    if k == 0 && sign < 0.0 {
                        continue;
                    }
                    let wanted = sign * k as f64 * bin / step;
                    let wanted = wanted.clamp(-model.max_curvature(), model.max_curvature());
                    // The command for the arc, then the arc that command really drives.
                    let slow = slow_arc_command(model, wanted, dir)?;
                    let motion = model.motion(slow)?;
                    let s = at_limit(slow, model.max_wheel_speed());
                    let curvature = if k == 0 { 0.0 } else { motion.curvature() };
                    max_curvature = max_curvature.max(curvature.abs());
                    primitives.push(Primitive {
                        curvature,
                        length: step,
                        direction: dir,
                        pivot: 0.0,
                        command: s,
                    });
                }
            }
        }
        if mode.allows_pivot() && model.can_pivot() {
            for &k in &config.pivot_bins {
                for sign in [1.0, -1.0] {
                    let delta = sign * k as f64 * bin;
                    primitives.push(Primitive {
                        curvature: 0.0,
                        length: 0.0,
                        direction: sign as i8,
                        pivot: delta,
                        command: pivot_command(model, sign as i8)?,
                    });
                }
            }
        }
        Ok(Self {
            primitives,
            step,
            max_curvature,
        })
    }
}

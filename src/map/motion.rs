//! Swept checks: straight or arc motions and pivots in place.
//!
//! A motion is walked in steps. At each sample the footprint's cheap clearance lower bound
//! `c` is taken; no footprint point moves farther than its path length, so when `c` is at
//! least one step the next `c` metres of travel of the fastest point (a corner) are
//! skipped outright. Otherwise the next sample is one step of corner travel away and the
//! footprint grown by half a step is checked exactly: every intermediate footprint point
//! is within half a step of its position at one of the two neighbouring samples, so the
//! grown footprints at the samples cover the whole swept area. The step is half a cell,
//! capped at the checker's [`CollisionChecker::sweep_step`] (2.5 cm by default) so that
//! coarse maps (MovingAI grids at 1 m per cell) are not checked with a 25 cm grown footprint.
//!
//! Guarantee of [`CollisionChecker::motion_free`]: `true` means the area swept by the
//! footprint is free (no false "free", no gaps between samples). It may answer `false` for
//! a motion that passes within half a step (a quarter cell, at most 1.25 cm) of an obstacle
//! (and so for an end pose that close, even if [`CollisionChecker::pose_free`] accepts it).

use super::{CollisionChecker, Estimate};
use crate::geometry::{wrap_angle, Direction, DriveStart, Pose2, Shape, Trig};
use std::f64::consts::TAU;

/// The default largest corner travel between exact checks along a motion (m); see
/// [`CollisionChecker::with_sweep_step`].
pub const DEFAULT_SWEEP_STEP: f64 = 0.025;

/// The parameter range `[0, extent]` a sweep walks: travelled length (m) or heading change
/// (rad), capped at one full turn for arcs and pivots (later turns sweep nothing new).
pub(crate) fn sweep_extent(shape: &Shape) -> f64 {
    match *shape {
        Shape::Drive {
            length,
            curvature,
            curvature_end,
            ..
        } if curvature == curvature_end && curvature != 0.0 => length.min(TAU / curvature.abs()),
        // A clothoid's heading is not periodic in its length: walk all of it.
        Shape::Drive { length, .. } => length,
        Shape::Pivot { angle } => angle.abs().min(TAU),
    }
}

/// True when every number of `start` and `shape` is finite.
pub(crate) fn finite(start: Pose2, shape: &Shape) -> bool {
    start.is_finite()
        && match *shape {
            Shape::Drive {
                length,
                curvature,
                curvature_end,
                ..
            } => length.is_finite() && curvature.is_finite() && curvature_end.is_finite(),
            Shape::Pivot { angle } => angle.is_finite(),
        }
}

/// +1 forward, -1 reverse; 0 for a pivot.
fn direction(shape: &Shape) -> i8 {
    match *shape {
        Shape::Drive { direction, .. } => direction.sign() as i8,
        Shape::Pivot { .. } => 0,
    }
}

/// Largest |curvature| (1/m) along a drive; 0 for a pivot.
fn max_abs_curvature(shape: &Shape) -> f64 {
    match *shape {
        Shape::Drive {
            curvature,
            curvature_end,
            ..
        } => curvature.abs().max(curvature_end.abs()),
        Shape::Pivot { .. } => 0.0,
    }
}

/// The start of swept checks by one checker: its pose (with its heading's sine and cosine)
/// and, once read, that checker's quick clearance bound of the unslipped footprint there (the
/// first sample of every sweep).
pub(crate) struct SweepStart {
    start: DriveStart,
    quick: std::cell::Cell<Option<f64>>,
}

impl SweepStart {
    /// Sweeps from `pose`.
    pub(crate) fn new(pose: Pose2) -> Self {
        Self {
            start: DriveStart::new(pose),
            quick: std::cell::Cell::new(None),
        }
    }

    /// The start, with its heading's trigonometry kept for every motion placed from it.
    pub(crate) fn drive_start(&self) -> &DriveStart {
        &self.start
    }

    /// [`CollisionChecker::quick_clearance`] at the first sample of a sweep at slip scale 0:
    /// the pose with its heading wrapped, as every shape's `pose_at(start, 0)` gives it.
    fn quick(&self, checker: &CollisionChecker) -> f64 {
        if let Some(c) = self.quick.get() {
            return c;
        }
        let p = self.start.pose();
        let c = checker
            .quick_clearance(Pose2::new(p.x, p.y, wrap_angle(p.yaw)))
            .0;
        self.quick.set(Some(c));
        c
    }
}

impl CollisionChecker {
    /// Fastest footprint point speed per unit of the motion parameter (m/m or m/rad),
    /// including the turn of the body relative to the path as the side slip changes.
    pub(crate) fn point_speed(&self, shape: &Shape) -> f64 {
        match *shape {
            Shape::Pivot { .. } => self.footprint().circumscribed_radius(),
            Shape::Drive {
                length,
                curvature,
                curvature_end,
                ..
            } => {
                let slip_rate = match self.slip() {
                    Some(s) if curvature_end != curvature => {
                        s.max_slope() * ((curvature_end - curvature) / length).abs()
                    }
                    _ => 0.0,
                };
                self.footprint()
                    .corner_speed_per_metre(max_abs_curvature(shape))
                    + slip_rate * self.footprint().circumscribed_radius()
            }
        }
    }

    /// The footprint's pose after `u` (m, or rad for a pivot) along `shape` from `start`: the
    /// path pose, turned by the side slip the checker's [`crate::map::SlipCurve`] predicts for
    /// the curvature there (none on pivots).
    #[inline]
    pub fn footprint_pose(&self, start: Pose2, shape: &Shape, u: f64) -> Pose2 {
        self.footprint_pose_scaled(start, shape, u, 1.0)
    }

    /// [`CollisionChecker::footprint_pose`] with the side slip scaled by `scale` (0 = the
    /// path heading, 1 = the planned speed's slip).
    #[inline]
    pub fn footprint_pose_scaled(&self, start: Pose2, shape: &Shape, u: f64, scale: f64) -> Pose2 {
        self.footprint_pose_from(&DriveStart::new(start), shape, u, scale)
    }

    /// [`CollisionChecker::footprint_pose_scaled`] from a start whose trigonometry is kept.
    #[inline]
    fn footprint_pose_from(&self, start: &DriveStart, shape: &Shape, u: f64, scale: f64) -> Pose2 {
        let p = shape.pose_from(start, u);
        match self.slip_turn(shape, u, scale) {
            Some(turn) => Pose2::new(p.x, p.y, p.yaw + turn),
            None => p,
        }
    }

    /// [`CollisionChecker::footprint_pose_from`] with the `(sin, cos)` of its heading, which
    /// the checks at that pose need: the shape's own where no slip turns it.
    #[inline]
    pub(crate) fn footprint_pose_trig_from(
        &self,
        start: &DriveStart,
        shape: &Shape,
        u: f64,
        scale: f64,
    ) -> (Pose2, Trig) {
        match self.slip_turn(shape, u, scale) {
            Some(turn) => {
                let p = shape.pose_from(start, u);
                let yaw = p.yaw + turn;
                (Pose2::new(p.x, p.y, yaw), yaw.sin_cos())
            }
            None => shape.pose_trig_from(start, u),
        }
    }

    /// How far (rad) the side slip turns the footprint `u` along `shape` at slip scale
    /// `scale`; `None` where nothing turns it (no slip curve, a pivot, scale 0).
    #[inline]
    fn slip_turn(&self, shape: &Shape, u: f64, scale: f64) -> Option<f64> {
        match (self.slip(), shape) {
            (Some(slip), Shape::Drive { .. }) if scale != 0.0 => {
                Some(scale * slip.at(shape.curvature_at(u), direction(shape)))
            }
            _ => None,
        }
    }

    /// The slip scales a swept check must pass: the vehicle drives a curve with its planned
    /// side slip, and starts and stops it with none (slip grows with speed), so a drive with
    /// slip is checked at both; anything else once.
    pub fn slip_scales(&self, shape: &Shape) -> &'static [f64] {
        let Some(slip) = self.slip() else {
            return &[0.0];
        };
        let dir = direction(shape);
        let slips = match *shape {
            Shape::Pivot { .. } => false,
            Shape::Drive {
                curvature,
                curvature_end,
                ..
            } => [curvature, curvature_end]
                .iter()
                .any(|&k| slip.at(k, dir).abs() > 1e-6),
        };
        if slips {
            &[1.0, 0.0]
        } else {
            &[0.0]
        }
    }

    /// True when the swept footprint along `shape` from `start` is free (see the module
    /// docs), at every slip scale of [`CollisionChecker::slip_scales`]. Non-finite input is
    /// never free.
    pub fn motion_free(&self, start: Pose2, shape: &Shape) -> bool {
        self.motion_free_from(&SweepStart::new(start), shape)
    }

    /// [`CollisionChecker::motion_free`] from `start`, whose first reading is shared by every
    /// motion checked from it (the same answers, one clearance bound fewer per motion).
    pub(crate) fn motion_free_from(&self, start: &SweepStart, shape: &Shape) -> bool {
        self.slip_scales(shape)
            .iter()
            .all(|&scale| self.sweep_free(start, shape, scale))
    }

    /// The swept check at one slip scale.
    fn sweep_free(&self, first: &SweepStart, shape: &Shape, scale: f64) -> bool {
        if !finite(first.start.pose(), shape) {
            return false;
        }
        let ext = sweep_extent(shape);
        let speed = self.point_speed(shape);
        let step = (0.5 * self.map().grid().resolution()).min(self.sweep_step());
        let mut u = 0.0;
        loop {
            let (pose, trig) = self.footprint_pose_trig_from(&first.start, shape, u, scale);
            let c = if u == 0.0 && scale == 0.0 {
                first.quick(self)
            } else {
                self.quick_clearance_trig(pose, trig).0
            };
            let travel = if c >= step {
                c
            } else {
                if !self.pose_free_with_margin_trig(pose, trig, 0.5 * step) {
                    return false;
                }
                step
            };
            if u >= ext {
                return true;
            }
            u = (u + travel / speed).min(ext);
        }
    }

    /// True when driving from `start` along signed `curvature` (1/m) for signed `length`
    /// (m, negative = reverse) is free.
    pub fn arc_free(&self, start: Pose2, curvature: f64, length: f64) -> bool {
        if length == 0.0 {
            return self.pose_free(start);
        }
        let shape = Shape::arc(length.abs(), curvature, Direction::of(length));
        self.motion_free(start, &shape)
    }

    /// True when turning in place from `pose` by `delta_yaw` (rad) is free.
    pub fn pivot_free(&self, pose: Pose2, delta_yaw: f64) -> bool {
        if delta_yaw == 0.0 {
            return self.pose_free(pose);
        }
        self.motion_free(pose, &Shape::Pivot { angle: delta_yaw })
    }

    /// The smallest [`CollisionChecker::pose_clearance`] (m) over poses sampled along
    /// `shape` from `start` so that no footprint point moves more than half a cell between samples
    /// (the continuous minimum can be up to a quarter cell lower). 0 when any sample
    /// collides or the input is not finite; a positive value proves those samples free.
    pub fn motion_min_clearance(&self, start: Pose2, shape: &Shape) -> Estimate {
        Estimate(self.sampled_min_clearance(start, shape))
    }

    fn sampled_min_clearance(&self, start: Pose2, shape: &Shape) -> f64 {
        if !finite(start, shape) {
            return 0.0;
        }
        let ext = sweep_extent(shape);
        let step = 0.5 * self.map().grid().resolution() / self.point_speed(shape);
        let n = (ext / step).ceil().max(1.0);
        let origin = DriveStart::new(start);
        let mut lowest = f64::INFINITY;
        let mut k = 0.0;
        while k <= n {
            let u = if k == n { ext } else { k * step };
            for &scale in self.slip_scales(shape) {
                let pose = self.footprint_pose_from(&origin, shape, u, scale);
                if !self.pose_free(pose) {
                    return 0.0;
                }
                lowest = lowest.min(self.pose_clearance(pose).0);
            }
            k += 1.0;
        }
        lowest
    }
}

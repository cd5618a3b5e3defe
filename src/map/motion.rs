//! Swept checks: straight or arc motions and pivots in place.
//!
//! A motion is walked in steps. At each sample the footprint's cheap clearance lower bound
//! `c` is taken; no footprint point moves farther than its path length, so when `c` is at
//! least one step the next `c` metres of travel of the fastest point (a corner) are
//! skipped outright. Otherwise the next sample is one step of corner travel away and the
//! footprint grown by half a step is checked exactly: every intermediate footprint point
//! is within half a step of its position at one of the two neighbouring samples, so the
//! grown footprints at the samples cover the whole swept area. The step is half a cell,
//! capped at [`MAX_SWEEP_STEP`] so that coarse maps (MovingAI grids at 1 m per cell) are not
//! checked with a 25 cm grown footprint.
//!
//! Guarantee of [`CollisionChecker::motion_free`]: `true` means the area swept by the
//! footprint is free (no false "free", no gaps between samples). It may answer `false` for
//! a motion that passes within half a step (a quarter cell, at most 1.25 cm) of an obstacle
//! (and so for an end pose that close, even if [`CollisionChecker::pose_free`] accepts it).

use super::CollisionChecker;
use crate::geometry::Pose2;
use std::f64::consts::TAU;

/// Largest corner travel between exact checks along a motion (m).
pub(crate) const MAX_SWEEP_STEP: f64 = 0.025;

/// A motion of the body origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Drive along a circular arc (or a line when `curvature == 0`).
    Arc {
        /// Pose at the start.
        start: Pose2,
        /// Signed curvature (1/m, positive turns left).
        curvature: f64,
        /// Signed arc length (m, negative drives in reverse).
        length: f64,
    },
    /// Drive along a clothoid: curvature changes linearly with the distance travelled.
    Clothoid {
        /// Pose at the start.
        start: Pose2,
        /// Signed curvature at the start (1/m).
        curvature: f64,
        /// Change of signed curvature per metre travelled (1/m²).
        sharpness: f64,
        /// Signed length (m, negative drives in reverse).
        length: f64,
    },
    /// Turn in place.
    Pivot {
        /// Pose at the start.
        pose: Pose2,
        /// Signed heading change (rad, positive CCW).
        delta_yaw: f64,
    },
}

impl Motion {
    /// True when every number is finite.
    pub fn is_finite(&self) -> bool {
        match *self {
            Motion::Arc {
                start,
                curvature,
                length,
            } => start.is_finite() && curvature.is_finite() && length.is_finite(),
            Motion::Clothoid {
                start,
                curvature,
                sharpness,
                length,
            } => {
                start.is_finite()
                    && curvature.is_finite()
                    && sharpness.is_finite()
                    && length.is_finite()
            }
            Motion::Pivot { pose, delta_yaw } => pose.is_finite() && delta_yaw.is_finite(),
        }
    }

    /// The parameter range `[0, extent]` to walk: arc length (m) or heading change (rad),
    /// capped at one full turn (later turns sweep nothing new).
    pub fn extent(&self) -> f64 {
        match *self {
            Motion::Arc {
                curvature, length, ..
            } => {
                if curvature != 0.0 {
                    length.abs().min(TAU / curvature.abs())
                } else {
                    length.abs()
                }
            }
            // A clothoid's heading is not periodic in its length: walk all of it.
            Motion::Clothoid { length, .. } => length.abs(),
            Motion::Pivot { delta_yaw, .. } => delta_yaw.abs().min(TAU),
        }
    }

    /// Signed curvature (1/m) after `u` travelled (0 for a pivot).
    pub fn curvature_at(&self, u: f64) -> f64 {
        match *self {
            Motion::Arc { curvature, .. } => curvature,
            Motion::Clothoid {
                curvature,
                sharpness,
                ..
            } => curvature + sharpness * u,
            Motion::Pivot { .. } => 0.0,
        }
    }

    /// Largest |curvature| (1/m) along the motion.
    fn max_abs_curvature(&self) -> f64 {
        self.curvature_at(0.0)
            .abs()
            .max(self.curvature_at(self.extent()).abs())
    }

    /// +1 forward, -1 reverse; 0 for a pivot.
    fn direction(&self) -> i8 {
        match *self {
            Motion::Arc { length, .. } | Motion::Clothoid { length, .. } => {
                if length < 0.0 {
                    -1
                } else {
                    1
                }
            }
            Motion::Pivot { .. } => 0,
        }
    }

    /// The pose after `u` of [`Motion::extent`] (m or rad, 0 <= u).
    pub fn pose_at(&self, u: f64) -> Pose2 {
        match *self {
            Motion::Arc {
                start,
                curvature,
                length,
            } => {
                let s = u.copysign(length);
                // Chord form: length s * sinc(k s / 2) along yaw + k s / 2. Stable for any
                // curvature, including 0.
                let half = 0.5 * curvature * s;
                let sinc = if half.abs() < 1e-4 {
                    1.0 - half * half / 6.0
                } else {
                    half.sin() / half
                };
                let (sn, cs) = (start.yaw + half).sin_cos();
                let chord = s * sinc;
                Pose2::new(
                    start.x + chord * cs,
                    start.y + chord * sn,
                    start.yaw + 2.0 * half,
                )
            }
            Motion::Clothoid {
                start,
                curvature,
                sharpness,
                length,
            } => {
                // Per signed distance q the heading is yaw + k q + dir sharpness q² / 2.
                let dir = if length < 0.0 { -1.0 } else { 1.0 };
                start.advance(curvature, dir * sharpness, dir * u)
            }
            Motion::Pivot { pose, delta_yaw } => {
                Pose2::new(pose.x, pose.y, pose.yaw + u.copysign(delta_yaw))
            }
        }
    }

    /// The pose at the end.
    pub fn end(&self) -> Pose2 {
        match *self {
            Motion::Arc { length, .. } | Motion::Clothoid { length, .. } => {
                self.pose_at(length.abs())
            }
            Motion::Pivot { delta_yaw, .. } => self.pose_at(delta_yaw.abs()),
        }
    }
}

impl CollisionChecker {
    /// Fastest footprint point speed per unit of the motion parameter (m/m or m/rad),
    /// including the turn of the body relative to the path as the side slip changes.
    pub(crate) fn point_speed(&self, m: &Motion) -> f64 {
        match *m {
            Motion::Pivot { .. } => self.footprint().circumscribed_radius(),
            Motion::Arc { .. } => self
                .footprint()
                .corner_speed_per_metre(m.max_abs_curvature()),
            Motion::Clothoid { sharpness, .. } => {
                let slip_rate = self.slip().map_or(0.0, |s| s.max_slope() * sharpness.abs());
                self.footprint()
                    .corner_speed_per_metre(m.max_abs_curvature())
                    + slip_rate * self.footprint().circumscribed_radius()
            }
        }
    }

    /// The footprint's pose after `u` along `motion`: the path pose, turned by the side slip
    /// the checker's [`crate::map::SlipCurve`] predicts for the curvature there (none on pivots).
    #[inline]
    pub fn footprint_pose(&self, motion: &Motion, u: f64) -> Pose2 {
        self.footprint_pose_scaled(motion, u, 1.0)
    }

    /// [`CollisionChecker::footprint_pose`] with the side slip scaled by `scale` (0 = the
    /// path heading, 1 = the planned speed's slip).
    #[inline]
    pub fn footprint_pose_scaled(&self, motion: &Motion, u: f64, scale: f64) -> Pose2 {
        let p = motion.pose_at(u);
        match (self.slip(), motion) {
            (Some(slip), Motion::Arc { .. } | Motion::Clothoid { .. }) if scale != 0.0 => {
                let beta = slip.at(motion.curvature_at(u), motion.direction());
                Pose2::new(p.x, p.y, p.yaw + scale * beta)
            }
            _ => p,
        }
    }

    /// The slip scales a swept check must pass: the vehicle drives a curve with its planned
    /// side slip, and starts and stops it with none (slip grows with speed), so a drive with
    /// slip is checked at both; anything else once.
    pub fn slip_scales(&self, motion: &Motion) -> &'static [f64] {
        let Some(slip) = self.slip() else {
            return &[0.0];
        };
        let dir = motion.direction();
        let slips = match *motion {
            Motion::Pivot { .. } => false,
            _ => {
                let ends = [
                    motion.curvature_at(0.0),
                    motion.curvature_at(motion.extent()),
                ];
                ends.iter().any(|&k| slip.at(k, dir).abs() > 1e-6)
            }
        };
        if slips {
            &[1.0, 0.0]
        } else {
            &[0.0]
        }
    }

    /// True when the swept footprint along `motion` is free (see the module docs), at every
    /// slip scale of [`CollisionChecker::slip_scales`]. Non-finite input is never free.
    pub fn motion_free(&self, motion: &Motion) -> bool {
        self.slip_scales(motion)
            .iter()
            .all(|&scale| self.sweep_free(motion, scale))
    }

    /// The swept check at one slip scale.
    fn sweep_free(&self, motion: &Motion, scale: f64) -> bool {
        if !motion.is_finite() {
            return false;
        }
        let ext = motion.extent();
        let speed = self.point_speed(motion);
        let step = (0.5 * self.map().grid().resolution()).min(MAX_SWEEP_STEP);
        let mut u = 0.0;
        loop {
            let pose = self.footprint_pose_scaled(motion, u, scale);
            let c = self.quick_clearance(pose);
            let travel = if c >= step {
                c
            } else {
                if !self.pose_free_with_margin(pose, 0.5 * step) {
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
        self.motion_free(&Motion::Arc {
            start,
            curvature,
            length,
        })
    }

    /// True when turning in place from `pose` by `delta_yaw` (rad) is free.
    pub fn pivot_free(&self, pose: Pose2, delta_yaw: f64) -> bool {
        self.motion_free(&Motion::Pivot { pose, delta_yaw })
    }

    /// The smallest [`CollisionChecker::pose_clearance`] (m) over poses sampled along
    /// `motion` so that no footprint point moves more than half a cell between samples
    /// (the continuous minimum can be up to a quarter cell lower). 0 when any sample
    /// collides or the input is not finite; a positive value proves those samples free.
    pub fn motion_min_clearance(&self, motion: &Motion) -> f64 {
        if !motion.is_finite() {
            return 0.0;
        }
        let ext = motion.extent();
        let step = 0.5 * self.map().grid().resolution() / self.point_speed(motion);
        let n = (ext / step).ceil().max(1.0);
        let mut lowest = f64::INFINITY;
        let mut k = 0.0;
        while k <= n {
            let u = if k == n { ext } else { k * step };
            for &scale in self.slip_scales(motion) {
                let pose = self.footprint_pose_scaled(motion, u, scale);
                if !self.pose_free(pose) {
                    return 0.0;
                }
                lowest = lowest.min(self.pose_clearance(pose));
            }
            k += 1.0;
        }
        lowest
    }
}

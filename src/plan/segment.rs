//! The planner's output geometry: maximal segments of constant command.
//!
//! Conventions match [`crate::plan::analytic::AnalyticPath`]: `length` is travelled arc length
//! (m, positive), `direction` is +1 forward / -1 reverse, and the signed `curvature` (1/m, left
//! positive) is that of the circle traced, whatever the direction, so per metre travelled
//! `x' = dir cos(yaw)`, `y' = dir sin(yaw)`, `yaw' = dir * curvature`. It equals the turning
//! model's `w_z / v_x`. A pivot turns in place: `length` is the heading change (rad, > 0),
//! `direction` its sense (+1 CCW, -1 CW), `curvature` is 0 and not used.

use crate::geometry::{wrap_angle, Pose2};
use crate::map::Motion;
use crate::model::SprocketSpeeds;
use serde::Serialize;

/// What a segment does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SegmentKind {
    /// Straight, curvature 0.
    Line,
    /// Constant non-zero curvature.
    Arc,
    /// Turn in place with counter-rotating tracks.
    Pivot,
    /// Curvature varying linearly with arc length (a clothoid); reserved for smoothing.
    Transition,
}

/// One maximal piece of the path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Segment {
    /// Line, arc or pivot.
    pub kind: SegmentKind,
    /// Pose at the start of the segment.
    pub start: Pose2,
    /// Travelled length (m, > 0); for a pivot the heading change magnitude (rad, > 0).
    pub length: f64,
    /// Signed curvature (1/m); 0 for lines and pivots.
    pub curvature: f64,
    /// +1 forward / -1 reverse; for a pivot +1 CCW / -1 CW.
    pub direction: i8,
    /// Sprocket speeds that drive it with the faster track at the vehicle's limit (rad/s):
    /// the ratio the segment needs. With the fitted and ideal models the ratio is the same at
    /// every speed; with the physics model it is the low-speed ratio (centrifugal slip changes
    /// it slightly at speed, which the profile stage accounts for).
    pub sprockets: SprocketSpeeds,
}

impl Segment {
    /// A driving segment (line when `curvature == 0`, else arc).
    pub fn drive(start: Pose2, length: f64, curvature: f64, direction: i8) -> Self {
        Self {
            kind: if curvature == 0.0 {
                SegmentKind::Line
            } else {
                SegmentKind::Arc
            },
            start,
            length,
            curvature,
            direction,
            sprockets: SprocketSpeeds::default(),
        }
    }

    /// A pivot by signed `delta_yaw` (rad).
    pub fn pivot(start: Pose2, delta_yaw: f64) -> Self {
        Self {
            kind: SegmentKind::Pivot,
            start,
            length: delta_yaw.abs(),
            curvature: 0.0,
            direction: if delta_yaw >= 0.0 { 1 } else { -1 },
            sprockets: SprocketSpeeds::default(),
        }
    }

    /// True for a pivot in place.
    pub fn is_pivot(&self) -> bool {
        self.kind == SegmentKind::Pivot
    }

    /// Distance travelled by the body origin (m): 0 for a pivot.
    pub fn travel(&self) -> f64 {
        if self.is_pivot() {
            0.0
        } else {
            self.length
        }
    }

    /// Signed heading change over the segment (rad).
    pub fn heading_change(&self) -> f64 {
        if self.is_pivot() {
            f64::from(self.direction) * self.length
        } else {
            f64::from(self.direction) * self.curvature * self.length
        }
    }

    /// Pose after `s` along the segment (m, or rad for a pivot), `0 <= s <= length`.
    pub fn pose_at(&self, s: f64) -> Pose2 {
        let p = self.start;
        let dir = f64::from(self.direction);
        if self.is_pivot() {
            return Pose2::new(p.x, p.y, wrap_angle(p.yaw + dir * s));
        }
        advance(p, self.curvature, dir * s)
    }

    /// Pose at the end.
    pub fn end(&self) -> Pose2 {
        self.pose_at(self.length)
    }

    /// The swept motion, for collision checks.
    pub fn motion(&self) -> Motion {
        if self.is_pivot() {
            Motion::Pivot {
                pose: self.start,
                delta_yaw: self.heading_change(),
            }
        } else {
            Motion::Arc {
                start: self.start,
                curvature: self.curvature,
                length: f64::from(self.direction) * self.length,
            }
        }
    }

    /// True when `next` continues this segment with the same command, so the two merge.
    pub fn same_command(&self, next: &Segment) -> bool {
        self.kind == next.kind
            && self.direction == next.direction
            && (self.curvature - next.curvature).abs() <= 1e-9 * (1.0 + self.curvature.abs())
    }
}

/// Drives from `p` along signed `curvature` (1/m) for signed distance `d` (m, negative backs
/// up), exactly; the one integrator is [`Pose2::advance`].
pub fn advance(p: Pose2, curvature: f64, d: f64) -> Pose2 {
    p.advance(curvature, 0.0, d)
}

/// The neutral [`crate::path::Path`] of `segments`: placed from the first segment's start,
/// each shape advanced from the previous end. A `Transition` (not produced yet) keeps its one
/// curvature.
pub fn to_path(segments: &[Segment]) -> Result<crate::path::Path, crate::path::PathError> {
    use crate::path::{Direction, Path, Shape};
    let shapes: Vec<Shape> = segments
        .iter()
        .map(|s| {
            if s.is_pivot() {
                Shape::Pivot {
                    angle: s.heading_change(),
                }
            } else {
                Shape::arc(s.length, s.curvature, Direction::of(f64::from(s.direction)))
            }
        })
        .collect();
    let start = segments.first().map(|s| s.start).unwrap_or_default();
    Path::new(start, &shapes)
}

/// Segments shorter than this (m, or rad for pivots) are round-off, not motion: dropping one
/// moves the rest of the path by at most this much.
pub(crate) const NEGLIGIBLE: f64 = 1e-7;

/// Merges consecutive segments with the same command into maximal segments, dropping
/// negligible ones.
pub(crate) fn merge(segments: &[Segment]) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::with_capacity(segments.len());
    for s in segments {
        if s.length <= NEGLIGIBLE {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.same_command(s) => last.length += s.length,
            _ => out.push(*s),
        }
    }
    out
}

/// Dense poses along `segments`, including both ends and every joint, with the body origin
/// moving at most `max_step` (m) and the heading at most `max_yaw_step` (rad) between poses.
pub fn sample(segments: &[Segment], max_step: f64, max_yaw_step: f64) -> Vec<Pose2> {
    let mut out = Vec::new();
    for (k, s) in segments.iter().enumerate() {
        let step = if s.is_pivot() {
            max_yaw_step
        } else if s.curvature != 0.0 {
            max_step.min(max_yaw_step / s.curvature.abs())
        } else {
            max_step
        };
        let n = (s.length / step).ceil().max(1.0) as usize;
        let first = if k == 0 { 0 } else { 1 };
        for i in first..=n {
            out.push(s.pose_at(s.length * i as f64 / n as f64));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn advance_matches_the_circle() {
        // Quarter circle of radius 2 to the left from the origin facing +x ends at (2, 2).
        let p = advance(Pose2::new(0.0, 0.0, 0.0), 0.5, PI);
        assert!((p.x - 2.0).abs() < 1e-12 && (p.y - 2.0).abs() < 1e-12);
        assert!((p.yaw - PI / 2.0).abs() < 1e-12);
        // Backing up along the same left circle turns the heading clockwise.
        let q = advance(Pose2::new(0.0, 0.0, 0.0), 0.5, -PI);
        assert!((q.x + 2.0).abs() < 1e-12 && (q.y - 2.0).abs() < 1e-12);
        assert!((q.yaw + PI / 2.0).abs() < 1e-12);
        // The near-straight series agrees with the exact formula where both apply.
        let a = advance(Pose2::new(1.0, 2.0, 0.3), 1e-8, 0.5);
        let b = advance(Pose2::new(1.0, 2.0, 0.3), 0.0, 0.5);
        assert!((a.x - b.x).abs() < 1e-8 && (a.y - b.y).abs() < 1e-8);
    }

    #[test]
    fn merging_joins_equal_commands_only() {
        let a = Segment::drive(Pose2::default(), 1.0, 0.0, 1);
        let b = Segment::drive(a.end(), 2.0, 0.0, 1);
        let c = Segment::drive(b.end(), 1.0, 0.5, 1);
        let d = Segment::drive(c.end(), 1.0, 0.5, -1);
        let m = merge(&[a, b, c, d]);
        assert_eq!(m.len(), 3);
        assert_eq!(m[0].length, 3.0);
        assert!((m[0].end().x - 3.0).abs() < 1e-12);
    }

    #[test]
    fn samples_are_dense_and_end_exactly() {
        let segs = [
            Segment::drive(Pose2::default(), 1.0, 0.0, 1),
            Segment::pivot(Pose2::new(1.0, 0.0, 0.0), PI / 2.0),
        ];
        let poses = sample(&segs, 0.1, 0.05);
        for w in poses.windows(2) {
            assert!(w[0].position().distance(w[1].position()) <= 0.1 + 1e-12);
            assert!(crate::geometry::angle_diff(w[1].yaw, w[0].yaw).abs() <= 0.05 + 1e-12);
        }
        let last = poses.last().unwrap();
        assert!((last.yaw - PI / 2.0).abs() < 1e-12 && (last.x - 1.0).abs() < 1e-12);
    }
}

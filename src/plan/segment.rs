//! The planner's output geometry: maximal segments of constant command.
//!
//! Conventions match [`crate::plan::analytic::AnalyticPath`]: `length` is travelled arc length
//! (m, positive), `direction` is +1 forward / -1 reverse, and the signed `curvature` (1/m, left
//! positive) is that of the circle traced, whatever the direction, so per metre travelled
//! `x' = dir cos(yaw)`, `y' = dir sin(yaw)`, `yaw' = dir * curvature`. It equals the turning
//! model's `w_z / v_x`. A transition (clothoid) has curvature varying linearly with travelled
//! length from `curvature` at its start to `curvature_end`; lines and arcs have
//! `curvature_end == curvature`. A pivot turns in place: `length` is the heading change
//! (rad, > 0), `direction` its sense (+1 CCW, -1 CW), both curvatures are 0 and not used.

use crate::geometry::{Direction, Pose2, Shape};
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
    /// Curvature varying linearly with arc length (a clothoid) from `curvature` to
    /// `curvature_end`.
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
    /// Signed curvature (1/m) at the start; 0 for lines and pivots.
    pub curvature: f64,
    /// Signed curvature (1/m) at the end: equal to `curvature` except on transitions.
    pub curvature_end: f64,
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
            curvature_end: curvature,
            direction,
            sprockets: SprocketSpeeds::default(),
        }
    }

    /// A clothoid from signed `curvature` to `curvature_end` (1/m) over `length` (m) in
    /// `direction`; a line or arc when the two are equal.
    pub fn transition(
        start: Pose2,
        length: f64,
        curvature: f64,
        curvature_end: f64,
        direction: i8,
    ) -> Self {
        if curvature == curvature_end {
            return Self::drive(start, length, curvature, direction);
        }
        Self {
            kind: SegmentKind::Transition,
            curvature_end,
            ..Self::drive(start, length, curvature, direction)
        }
    }

    /// A pivot by signed `delta_yaw` (rad).
    pub fn pivot(start: Pose2, delta_yaw: f64) -> Self {
        Self {
            kind: SegmentKind::Pivot,
            start,
            length: delta_yaw.abs(),
            curvature: 0.0,
            curvature_end: 0.0,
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
            f64::from(self.direction) * 0.5 * (self.curvature + self.curvature_end) * self.length
        }
    }

    /// Change of curvature per metre travelled (1/m²): 0 except on transitions.
    pub fn sharpness(&self) -> f64 {
        if self.kind == SegmentKind::Transition {
            (self.curvature_end - self.curvature) / self.length
        } else {
            0.0
        }
    }

    /// Signed curvature (1/m) after `s` travelled (0 for a pivot).
    pub fn curvature_at(&self, s: f64) -> f64 {
        self.curvature + self.sharpness() * s.clamp(0.0, self.length)
    }

    /// Pose after `s` along the segment (m, or rad for a pivot), `0 <= s <= length`, by the
    /// one integrator ([`Shape::pose_at`]).
    pub fn pose_at(&self, s: f64) -> Pose2 {
        self.shape().pose_at(self.start, s)
    }

    /// Pose at the end.
    pub fn end(&self) -> Pose2 {
        self.pose_at(self.length)
    }

    /// What the segment does, in the shared vocabulary: the shape collision checks, the
    /// profile and the dense poses use.
    pub fn shape(&self) -> Shape {
        if self.is_pivot() {
            Shape::Pivot {
                angle: self.heading_change(),
            }
        } else {
            Shape::Drive {
                length: self.length,
                curvature: self.curvature,
                curvature_end: self.curvature_end,
                direction: Direction::of(f64::from(self.direction)),
            }
        }
    }

    /// True when `next` continues this segment with the same command, so the two merge.
    pub fn same_command(&self, next: &Segment) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs());
        self.kind == next.kind
            && self.direction == next.direction
            && close(self.curvature, next.curvature)
            && close(self.curvature_end, next.curvature_end)
            && self.kind != SegmentKind::Transition
    }
}

/// Drives from `p` along signed `curvature` (1/m) for signed distance `d` (m, negative backs
/// up), exactly; the one integrator is [`Pose2::advance`].
pub fn advance(p: Pose2, curvature: f64, d: f64) -> Pose2 {
    p.advance(curvature, 0.0, d)
}

/// The neutral [`crate::path::Path`] of `segments`: placed from the first segment's start,
/// each shape advanced from the previous end.
pub fn to_path(segments: &[Segment]) -> Result<crate::path::Path, crate::path::PathError> {
    let shapes: Vec<Shape> = segments.iter().map(Segment::shape).collect();
    let start = segments.first().map(|s| s.start).unwrap_or_default();
    crate::path::Path::new(start, &shapes)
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
}

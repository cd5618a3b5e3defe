//! The planner's output geometry: maximal segments of constant command.
//!
//! A [`Segment`] is a start pose, one [`Shape`] (see [`crate::geometry::Shape`] for the
//! conventions: the signed curvature is that of the curve traced, whatever the direction, and
//! equals the turning model's `w_z / v_x`) and its sprocket command. Its accessors give the
//! planner's view: `length` (m, or rad for a pivot), `direction` (+1 forward / -1 reverse; for
//! a pivot +1 CCW / -1 CW) and both curvatures (0 for a pivot); [`Segment::kind`] is exact.

use crate::geometry::{Direction, Pose2, Shape};
use crate::model::{Actuation, SprocketSpeeds};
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

/// One maximal piece of the path: a start pose, one [`Shape`] and the sprocket command that
/// drives it. It serialises as `kind`, `start`, `length`, `curvature`, `curvature_end`,
/// `direction` and `sprockets` (the accessors below).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Pose at the start of the segment.
    pub start: Pose2,
    /// What it does.
    pub shape: Shape,
    /// The command that drives it with the faster wheel at the vehicle's limit: for a tracked
    /// vehicle the sprocket ratio the segment needs (the same at every speed with the fitted
    /// and ideal models; with the physics model the low-speed ratio, since centrifugal slip
    /// changes it slightly at speed, which the profile stage accounts for), for a tricycle
    /// its steering angle and top drive-wheel speed.
    pub command: Actuation,
}

impl Serialize for Segment {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut out = serializer.serialize_struct("Segment", 7)?;
        out.serialize_field("kind", &self.kind())?;
        out.serialize_field("start", &self.start)?;
        out.serialize_field("length", &self.length())?;
        out.serialize_field("curvature", &self.curvature())?;
        out.serialize_field("curvature_end", &self.curvature_end())?;
        out.serialize_field("direction", &self.direction())?;
        match self.command {
            Actuation::Tracks(s) => out.serialize_field("sprockets", &s)?,
            Actuation::Steer(s) => out.serialize_field("steering", &s)?,
        }
        out.end()
    }
}

impl Segment {
    /// A segment of `shape` from `start`, its sprocket command not yet assigned.
    pub fn new(start: Pose2, shape: Shape) -> Self {
        Self {
            start,
            shape,
            command: Actuation::default(),
        }
    }

    /// A driving segment of `length` (m) along signed `curvature` (1/m), forward when
    /// `direction >= 0`, else in reverse: a line when `curvature == 0`, else an arc.
    pub fn drive(start: Pose2, length: f64, curvature: f64, direction: i8) -> Self {
        Self::transition(start, length, curvature, curvature, direction)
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
        Self {
            start,
            shape: Shape::Drive {
                length,
                curvature,
                curvature_end,
                direction: Direction::of(f64::from(direction)),
            },
            command: Actuation::default(),
        }
    }

    /// A pivot by signed `delta_yaw` (rad).
    pub fn pivot(start: Pose2, delta_yaw: f64) -> Self {
        Self {
            start,
            shape: Shape::Pivot { angle: delta_yaw },
            command: Actuation::default(),
        }
    }

    /// The sprocket command, for a tracked vehicle's segment (rad/s).
    pub fn sprockets(&self) -> Option<SprocketSpeeds> {
        self.command.sprockets()
    }

    /// Line, arc, transition or pivot: exact, from the shape's curvatures.
    pub fn kind(&self) -> SegmentKind {
        match self.shape {
            Shape::Pivot { .. } => SegmentKind::Pivot,
            Shape::Drive {
                curvature,
                curvature_end,
                ..
            } if curvature == curvature_end => {
                if curvature == 0.0 {
                    SegmentKind::Line
                } else {
                    SegmentKind::Arc
                }
            }
            Shape::Drive { .. } => SegmentKind::Transition,
        }
    }

    /// True for a pivot in place.
    pub fn is_pivot(&self) -> bool {
        matches!(self.shape, Shape::Pivot { .. })
    }

    /// Travelled length (m, > 0); for a pivot the heading change magnitude (rad).
    pub fn length(&self) -> f64 {
        self.shape.extent()
    }

    /// Signed curvature (1/m) at the start; 0 for pivots.
    pub fn curvature(&self) -> f64 {
        match self.shape {
            Shape::Drive { curvature, .. } => curvature,
            Shape::Pivot { .. } => 0.0,
        }
    }

    /// Signed curvature (1/m) at the end: equal to [`Segment::curvature`] except on
    /// transitions; 0 for pivots.
    pub fn curvature_end(&self) -> f64 {
        match self.shape {
            Shape::Drive { curvature_end, .. } => curvature_end,
            Shape::Pivot { .. } => 0.0,
        }
    }

    /// +1 forward / -1 reverse; for a pivot +1 CCW (or no turn) / -1 CW.
    pub fn direction(&self) -> i8 {
        match self.shape {
            Shape::Drive { direction, .. } => direction.sign() as i8,
            Shape::Pivot { angle } => {
                if angle >= 0.0 {
                    1
                } else {
                    -1
                }
            }
        }
    }

    /// Distance travelled by the body origin (m): 0 for a pivot.
    pub fn travel(&self) -> f64 {
        self.shape.travel()
    }

    /// Signed heading change over the segment (rad).
    pub fn heading_change(&self) -> f64 {
        self.shape.heading_change()
    }

    /// Change of curvature per metre travelled (1/m²): 0 except on transitions.
    pub fn sharpness(&self) -> f64 {
        if self.kind() == SegmentKind::Transition {
            (self.curvature_end() - self.curvature()) / self.length()
        } else {
            0.0
        }
    }

    /// Signed curvature (1/m) after `s` travelled (0 for a pivot).
    pub fn curvature_at(&self, s: f64) -> f64 {
        self.shape.curvature_at(s)
    }

    /// Pose after `s` along the segment (m, or rad for a pivot), `0 <= s <= length`, by the
    /// one integrator ([`Shape::pose_at`]).
    pub fn pose_at(&self, s: f64) -> Pose2 {
        self.shape.pose_at(self.start, s)
    }

    /// Pose at the end.
    pub fn end(&self) -> Pose2 {
        self.pose_at(self.length())
    }

    /// The segment with its length (m, or rad for a pivot) changed to `length`.
    pub fn with_length(self, length: f64) -> Self {
        let shape = match self.shape {
            Shape::Drive {
                curvature,
                curvature_end,
                direction,
                ..
            } => Shape::Drive {
                length,
                curvature,
                curvature_end,
                direction,
            },
            Shape::Pivot { angle } => Shape::Pivot {
                angle: length.copysign(angle),
            },
        };
        Self { shape, ..self }
    }

    /// True when `next` continues this segment with the same command, so the two merge.
    pub fn same_command(&self, next: &Segment) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs());
        let kind = self.kind();
        kind == next.kind()
            && self.direction() == next.direction()
            && close(self.curvature(), next.curvature())
            && close(self.curvature_end(), next.curvature_end())
            && kind != SegmentKind::Transition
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
    let shapes: Vec<Shape> = segments.iter().map(|s| s.shape).collect();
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
        if s.length() <= NEGLIGIBLE {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.same_command(s) => {
                *last = last.with_length(last.length() + s.length())
            }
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
        assert_eq!(m[0].length(), 3.0);
        assert!((m[0].end().x - 3.0).abs() < 1e-12);
    }
}

//! The neutral path type: what a plan is, geometrically, without anything of the search.
//!
//! A [`Path`] is a start pose and a list of [`Shape`]s. `plan` produces one
//! (`plan::segment::to_path`), `profile` times one; neither imports the other.
//!
//! Conventions (the planner's): a [`Shape::Drive`] travels `length` metres (> 0) in its
//! [`Direction`]; its signed curvature (1/m, left positive) is that of the curve traced, whatever
//! the direction, and varies linearly with travelled length from `curvature` to
//! `curvature_end` (a clothoid; equal ends are an arc or line). Per metre travelled,
//! `x' = dir cos(yaw)`, `y' = dir sin(yaw)`, `yaw' = dir curvature`, where `yaw` is the body
//! heading and `dir = +1` forward, `-1` reverse. A [`Shape::Pivot`] turns in place by a signed
//! `angle` (rad, CCW positive).

use crate::geometry::{wrap_angle, Pose2};
use serde::Serialize;
use thiserror::Error;

/// Which way the body moves along a drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Body x forward.
    Forward,
    /// Backing up.
    Reverse,
}

impl Direction {
    /// `+1.0` forward, `-1.0` reverse.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Forward => 1.0,
            Direction::Reverse => -1.0,
        }
    }

    /// The direction of a signed speed or distance (`>= 0` is forward).
    pub fn of(value: f64) -> Self {
        if value < 0.0 {
            Direction::Reverse
        } else {
            Direction::Forward
        }
    }
}

/// One piece of a path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Shape {
    /// Drive along a line, arc or clothoid.
    Drive {
        /// Travelled length (m, > 0).
        length: f64,
        /// Signed curvature at the start (1/m).
        curvature: f64,
        /// Signed curvature at the end (1/m); equal to `curvature` for lines and arcs.
        curvature_end: f64,
        /// Forward or reverse.
        direction: Direction,
    },
    /// Turn in place.
    Pivot {
        /// Signed heading change (rad, CCW positive, non-zero).
        angle: f64,
    },
}

impl Shape {
    /// A line (`curvature = 0`) or arc of `length` m.
    pub fn arc(length: f64, curvature: f64, direction: Direction) -> Self {
        Shape::Drive {
            length,
            curvature,
            curvature_end: curvature,
            direction,
        }
    }

    /// Distance travelled by the body origin (m): 0 for a pivot.
    pub fn travel(&self) -> f64 {
        match *self {
            Shape::Drive { length, .. } => length,
            Shape::Pivot { .. } => 0.0,
        }
    }

    /// Signed heading change over the whole shape (rad).
    pub fn heading_change(&self) -> f64 {
        match *self {
            Shape::Drive {
                length,
                curvature,
                curvature_end,
                direction,
            } => direction.sign() * 0.5 * (curvature + curvature_end) * length,
            Shape::Pivot { angle } => angle,
        }
    }

    /// Signed curvature (1/m) after travelling `s` m; 0 for a pivot.
    pub fn curvature_at(&self, s: f64) -> f64 {
        match *self {
            Shape::Drive {
                length,
                curvature,
                curvature_end,
                ..
            } => curvature + (curvature_end - curvature) * (s / length).clamp(0.0, 1.0),
            Shape::Pivot { .. } => 0.0,
        }
    }

    /// The pose after `s` (m travelled, or rad turned for a pivot; `0 <= s <= extent`) from
    /// `start`.
    pub fn pose_at(&self, start: Pose2, s: f64) -> Pose2 {
        match *self {
            Shape::Drive {
                length,
                curvature,
                curvature_end,
                direction,
            } => {
                let dir = direction.sign();
                let sharpness = (curvature_end - curvature) / length;
                // In signed distance q = dir s the curvature grows by dir * sharpness per metre.
                start.advance(curvature, dir * sharpness, dir * s)
            }
            Shape::Pivot { angle } => {
                Pose2::new(start.x, start.y, wrap_angle(start.yaw + angle.signum() * s))
            }
        }
    }

    /// The parameter range: `length` (m) for a drive, `|angle|` (rad) for a pivot.
    pub fn extent(&self) -> f64 {
        match *self {
            Shape::Drive { length, .. } => length,
            Shape::Pivot { angle } => angle.abs(),
        }
    }

    fn validate(&self, index: usize) -> Result<(), PathError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| PathError::Invalid {
            index,
            field,
            value,
            reason,
        };
        match *self {
            Shape::Drive {
                length,
                curvature,
                curvature_end,
                ..
            } => {
                if !(length.is_finite() && length > 0.0) {
                    return Err(bad("length", length, "must be finite and positive (m)"));
                }
                if !curvature.is_finite() {
                    return Err(bad("curvature", curvature, "must be finite (1/m)"));
                }
                if !curvature_end.is_finite() {
                    return Err(bad("curvature_end", curvature_end, "must be finite (1/m)"));
                }
            }
            Shape::Pivot { angle } => {
                if !(angle.is_finite() && angle != 0.0) {
                    return Err(bad("angle", angle, "must be finite and non-zero (rad)"));
                }
            }
        }
        Ok(())
    }
}

/// A shape placed in the world: where it starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathSegment {
    /// Pose at the start of the shape.
    pub start: Pose2,
    /// What the shape does.
    pub shape: Shape,
}

impl PathSegment {
    /// The pose after `s` (m, or rad for a pivot).
    pub fn pose_at(&self, s: f64) -> Pose2 {
        self.shape.pose_at(self.start, s)
    }

    /// The pose at the end.
    pub fn end(&self) -> Pose2 {
        self.pose_at(self.shape.extent())
    }
}

/// Why a path was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PathError {
    /// The start pose has a NaN or infinite component.
    #[error("path start pose must be finite, got ({x}, {y}, {yaw})")]
    NonFiniteStart {
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
        /// yaw (rad).
        yaw: f64,
    },
    /// A shape has an out-of-range field.
    #[error("path shape {index}: `{field}` = {value} {reason}")]
    Invalid {
        /// Index of the shape.
        index: usize,
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What a valid value looks like.
        reason: &'static str,
    },
    /// A path needs at least one shape.
    #[error("a path needs at least one shape")]
    Empty,
}

/// A start pose and the shapes driven from it, in order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Path {
    segments: Vec<PathSegment>,
}

impl Path {
    /// Places `shapes` one after another from `start`; every shape is validated.
    pub fn new(start: Pose2, shapes: &[Shape]) -> Result<Self, PathError> {
        if !start.is_finite() {
            return Err(PathError::NonFiniteStart {
                x: start.x,
                y: start.y,
                yaw: start.yaw,
            });
        }
        if shapes.is_empty() {
            return Err(PathError::Empty);
        }
        let mut segments = Vec::with_capacity(shapes.len());
        let mut pose = start;
        for (index, shape) in shapes.iter().enumerate() {
            shape.validate(index)?;
            let seg = PathSegment {
                start: pose,
                shape: *shape,
            };
            pose = seg.end();
            segments.push(seg);
        }
        Ok(Self { segments })
    }

    /// The placed segments, in order.
    pub fn segments(&self) -> &[PathSegment] {
        &self.segments
    }

    /// The start pose.
    pub fn start(&self) -> Pose2 {
        self.segments[0].start
    }

    /// The end pose.
    pub fn end(&self) -> Pose2 {
        self.segments[self.segments.len() - 1].end()
    }

    /// Total distance travelled by the body origin (m); pivots add nothing.
    pub fn length(&self) -> f64 {
        self.segments.iter().map(|s| s.shape.travel()).sum()
    }

    /// Total heading turned in place (rad, magnitudes).
    pub fn pivot_angle(&self) -> f64 {
        self.segments
            .iter()
            .map(|s| match s.shape {
                Shape::Pivot { angle } => angle.abs(),
                Shape::Drive { .. } => 0.0,
            })
            .sum()
    }

    /// Dense poses including both ends and every joint, with the body origin moving at most
    /// `max_step` (m) and the heading at most `max_yaw_step` (rad) between neighbours. Each
    /// pose comes with the index of its segment and its distance travelled from the path start
    /// (m).
    pub fn sample(&self, max_step: f64, max_yaw_step: f64) -> Vec<PathSample> {
        let mut out = Vec::new();
        let mut travelled = 0.0;
        for (k, seg) in self.segments.iter().enumerate() {
            let extent = seg.shape.extent();
            let step = match seg.shape {
                Shape::Pivot { .. } => max_yaw_step,
                Shape::Drive {
                    curvature,
                    curvature_end,
                    ..
                } => {
                    let kmax = curvature.abs().max(curvature_end.abs());
                    if kmax > 0.0 {
                        max_step.min(max_yaw_step / kmax)
                    } else {
                        max_step
                    }
                }
            };
            let n = (extent / step).ceil().max(1.0) as usize;
            let first = usize::from(k != 0);
            for i in first..=n {
                let s = extent * i as f64 / n as f64;
                out.push(PathSample {
                    pose: seg.pose_at(s),
                    segment: k,
                    travelled: travelled + seg.shape.travel() * i as f64 / n as f64,
                });
            }
            travelled += seg.shape.travel();
        }
        out
    }
}

/// One pose of [`Path::sample`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathSample {
    /// The pose.
    pub pose: Pose2,
    /// Index of the segment it lies on.
    pub segment: usize,
    /// Distance travelled from the path start (m).
    pub travelled: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn reverse_arc_retraces_the_forward_circle() {
        // Forward along a left circle of radius 2, then reverse on the same circle: back home.
        let path = Path::new(
            Pose2::default(),
            &[
                Shape::arc(PI, 0.5, Direction::Forward),
                Shape::arc(PI, 0.5, Direction::Reverse),
            ],
        )
        .unwrap();
        let mid = path.segments()[1].start;
        assert!((mid.x - 2.0).abs() < 1e-12 && (mid.y - 2.0).abs() < 1e-12);
        let end = path.end();
        assert!(end.x.abs() < 1e-12 && end.y.abs() < 1e-12 && end.yaw.abs() < 1e-12);
    }

    #[test]
    fn reversed_clothoid_heading_change_is_the_mean_curvature_times_length() {
        let shape = Shape::Drive {
            length: 1.5,
            curvature: 0.2,
            curvature_end: 1.0,
            direction: Direction::Reverse,
        };
        let end = shape.pose_at(Pose2::default(), 1.5);
        assert!((end.yaw - (-0.6 * 1.5)).abs() < 1e-12);
        assert!((shape.heading_change() + 0.9).abs() < 1e-12);
        // Reversing moves the body backwards: x decreases at first.
        assert!(shape.pose_at(Pose2::default(), 0.1).x < 0.0);
    }

    #[test]
    fn bad_shapes_are_typed_errors() {
        let bad = Path::new(
            Pose2::default(),
            &[Shape::arc(-1.0, 0.0, Direction::Forward)],
        );
        assert!(matches!(
            bad,
            Err(PathError::Invalid {
                field: "length",
                ..
            })
        ));
        let pivot = Path::new(Pose2::default(), &[Shape::Pivot { angle: f64::NAN }]);
        assert!(matches!(
            pivot,
            Err(PathError::Invalid { field: "angle", .. })
        ));
        assert_eq!(Path::new(Pose2::default(), &[]), Err(PathError::Empty));
    }

    #[test]
    fn samples_are_dense_and_count_travel() {
        let path = Path::new(
            Pose2::default(),
            &[
                Shape::arc(1.0, 0.0, Direction::Forward),
                Shape::Pivot { angle: -PI / 2.0 },
                Shape::arc(2.0, 1.0, Direction::Forward),
            ],
        )
        .unwrap();
        let samples = path.sample(0.05, 0.02);
        for w in samples.windows(2) {
            let d = w[0].pose.position().distance(w[1].pose.position());
            assert!(d <= 0.05 + 1e-12);
            assert!(
                crate::geometry::angle_diff(w[1].pose.yaw, w[0].pose.yaw).abs() <= 0.02 + 1e-12
            );
        }
        let last = samples.last().unwrap();
        assert!((last.travelled - 3.0).abs() < 1e-12 && last.segment == 2);
        assert!((path.length() - 3.0).abs() < 1e-12);
        assert!((path.pivot_angle() - PI / 2.0).abs() < 1e-12);
    }
}

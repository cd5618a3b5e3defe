//! The neutral path type: what a plan is, geometrically, without anything of the search.
//!
//! A [`Path`] is a start pose and a list of [`Shape`]s. `plan` produces one
//! (`plan::segment::to_path`), `profile` times one; neither imports the other.
//!
//! The shapes and their conventions are [`crate::geometry::Shape`]'s, re-exported here.

use crate::geometry::Pose2;
pub use crate::geometry::{Direction, Shape};
use serde::Serialize;
use thiserror::Error;

/// How the vehicle moves at one instant, along its path: what a plan may start from and what
/// a timed trajectory reports at any time. At rest (the default) both are zero.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct MotionState {
    /// Signed speed along the path (m/s): positive driving forward, negative in reverse.
    pub speed: f64,
    /// Signed curvature of the path being driven (1/m, left positive).
    pub curvature: f64,
}

impl MotionState {
    /// At rest.
    pub const REST: MotionState = MotionState {
        speed: 0.0,
        curvature: 0.0,
    };

    /// True when the speed is not zero.
    pub fn is_moving(&self) -> bool {
        self.speed != 0.0
    }

    /// The motion the turning model predicts for sprocket speeds `sprockets` (rad/s): the path
    /// speed `|v|` signed by the body's forward speed, and the curvature `w_z / |v|`. Zero
    /// sprocket speeds are rest; a pivot (yaw without travel) is refused, since a plan cannot
    /// start in one.
    pub fn from_sprockets(
        model: &crate::model::TurningModel,
        sprockets: crate::model::SprocketSpeeds,
    ) -> Result<Self, crate::model::ModelError> {
        if sprockets.left == 0.0 && sprockets.right == 0.0 {
            return Ok(Self::REST);
        }
        let m = model.forward(sprockets)?;
        let speed = m
            .forward_speed
            .hypot(m.lateral_speed)
            .copysign(m.forward_speed);
        if speed.abs() < 1e-9 {
            return Err(crate::model::ModelError::NonFinite {
                what: "curvature of a turn in place",
                value: f64::INFINITY,
            });
        }
        Ok(Self {
            speed,
            curvature: m.yaw_rate / speed.abs(),
        })
    }

    /// The direction of travel; `None` at rest.
    pub fn direction(&self) -> Option<Direction> {
        if self.speed > 0.0 {
            Some(Direction::Forward)
        } else if self.speed < 0.0 {
            Some(Direction::Reverse)
        } else {
            None
        }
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

/// Checks one shape's numbers.
fn validate(shape: &Shape, index: usize) -> Result<(), PathError> {
    let bad = |field: &'static str, value: f64, reason: &'static str| PathError::Invalid {
        index,
        field,
        value,
        reason,
    };
    match *shape {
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
            validate(shape, index)?;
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
    /// `max_step` (m) and the heading at most `max_yaw_step` (rad) between neighbours (see
    /// [`sample_segments`]).
    pub fn sample(&self, max_step: f64, max_yaw_step: f64) -> Vec<PathSample> {
        sample_segments(&self.segments, max_step, max_yaw_step)
    }
}

/// Dense poses along placed `segments` (each starting where the previous ends), including
/// both ends and every joint, with the body origin moving at most `max_step` (m) and the
/// heading at most `max_yaw_step` (rad) between neighbours. Each pose comes with its
/// segment's index, its distance travelled from the first segment's start (m), the
/// curvature there and the direction of travel.
pub fn sample_segments(
    segments: &[PathSegment],
    max_step: f64,
    max_yaw_step: f64,
) -> Vec<PathSample> {
    let mut out = Vec::new();
    let mut travelled = 0.0;
    for (k, seg) in segments.iter().enumerate() {
        let extent = seg.shape.extent();
        let (step, direction) = match seg.shape {
            Shape::Pivot { .. } => (max_yaw_step, None),
            Shape::Drive {
                curvature,
                curvature_end,
                direction,
                ..
            } => {
                let kmax = curvature.abs().max(curvature_end.abs());
                let step = if kmax > 0.0 {
                    max_step.min(max_yaw_step / kmax)
                } else {
                    max_step
                };
                (step, Some(direction))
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
                curvature: seg.shape.curvature_at(s),
                direction,
            });
        }
        travelled += seg.shape.travel();
    }
    out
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
    /// Signed curvature of the path there (1/m); 0 on pivots.
    pub curvature: f64,
    /// Direction of travel; `None` while turning in place.
    pub direction: Option<Direction>,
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
        assert_eq!(
            (last.curvature, last.direction),
            (1.0, Some(Direction::Forward))
        );
        for p in samples.iter().filter(|p| p.segment == 1) {
            assert_eq!(
                (p.curvature, p.direction),
                (0.0, None),
                "pivots drive nowhere"
            );
        }
        assert!((path.length() - 3.0).abs() < 1e-12);
        assert!((path.pivot_angle() - PI / 2.0).abs() < 1e-12);
    }
}

//! The motion vocabulary: what one piece of a path does, and the one integrator that places
//! it.
//!
//! A [`Shape::Drive`] travels `length` metres (> 0) in its [`Direction`]; its signed
//! curvature (1/m, left positive) is that of the curve traced, whatever the direction, and
//! varies linearly with travelled length from `curvature` to `curvature_end` (a clothoid; equal
//! ends are an arc or line). Per metre travelled, `x' = dir cos(yaw)`, `y' = dir sin(yaw)`,
//! `yaw' = dir curvature`, where `yaw` is the body heading and `dir = +1` forward, `-1`
//! reverse. A [`Shape::Pivot`] turns in place by a signed `angle` (rad, CCW positive).
//! [`Shape::pose_at`] integrates with [`Pose2::advance`]: closed form for lines and arcs,
//! Gauss-Legendre quadrature for clothoids.
//!
//! The shapes live here, below `map` and `path`, so the path that is collision-checked and
//! the path that is driven are placed by the same code.

use super::{wrap_angle, DriveStart, Pose2, Trig};
use serde::Serialize;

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
        self.pose_from(&DriveStart::new(start), s)
    }

    /// [`Shape::pose_at`] from a start whose heading's sine and cosine are kept.
    pub(crate) fn pose_from(&self, start: &DriveStart, s: f64) -> Pose2 {
        match self.advance_args(s) {
            Ok((curvature, sharpness, q)) => start.advance(curvature, sharpness, q),
            Err(angle) => pivot_pose(start, angle, s),
        }
    }

    /// [`Shape::pose_from`] with the heading's `(sin, cos)` there.
    #[inline]
    pub(crate) fn pose_trig_from(&self, start: &DriveStart, s: f64) -> (Pose2, Trig) {
        match self.advance_args(s) {
            Ok((curvature, sharpness, q)) => start.advance_with_trig(curvature, sharpness, q),
            Err(angle) => {
                let p = pivot_pose(start, angle, s);
                (p, p.yaw.sin_cos())
            }
        }
    }

    /// A drive's [`Pose2::advance`] arguments `s` (m) along it: the start curvature (1/m), the
    /// sharpness (1/m²) and the distance (m), both per signed metre `q = dir s`, along which
    /// the curvature grows by `dir * sharpness`; a pivot's angle (rad) instead.
    #[inline]
    fn advance_args(&self, s: f64) -> Result<(f64, f64, f64), f64> {
        let (length, curvature, curvature_end, direction) = match *self {
            Shape::Drive {
                length,
                curvature,
                curvature_end,
                direction,
            } => (length, curvature, curvature_end, direction),
            Shape::Pivot { angle } => return Err(angle),
        };
        let dir = direction.sign();
        let sharpness = if curvature_end == curvature {
            0.0
        } else {
            (curvature_end - curvature) / length
        };
        Ok((curvature, dir * sharpness, dir * s))
    }

    /// The parameter range: `length` (m) for a drive, `|angle|` (rad) for a pivot.
    pub fn extent(&self) -> f64 {
        match *self {
            Shape::Drive { length, .. } => length,
            Shape::Pivot { angle } => angle.abs(),
        }
    }
}

/// The pose `s` (rad) into a pivot by `angle` (rad) from `start`.
#[inline]
fn pivot_pose(start: &DriveStart, angle: f64, s: f64) -> Pose2 {
    let p = start.pose();
    Pose2::new(p.x, p.y, wrap_angle(p.yaw + angle.signum() * s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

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
    fn a_quarter_circle_ends_where_the_circle_says() {
        // Radius 2 to the left from the origin facing +x: (2, 2) facing +y.
        let p = Shape::arc(PI, 0.5, Direction::Forward).pose_at(Pose2::default(), PI);
        assert!((p.x - 2.0).abs() < 1e-12 && (p.y - 2.0).abs() < 1e-12);
        assert!((p.yaw - PI / 2.0).abs() < 1e-12);
        let q = Shape::Pivot { angle: -1.0 }.pose_at(Pose2::new(1.0, 2.0, 0.5), 1.0);
        assert_eq!((q.x, q.y), (1.0, 2.0));
        assert!((q.yaw + 0.5).abs() < 1e-12);
    }
}

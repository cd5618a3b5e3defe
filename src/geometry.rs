//! Small geometric value types shared by every layer.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A position in the world frame (m).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point2 {
    /// x, metres (world frame: right).
    pub x: f64,
    /// y, metres (world frame: up).
    pub y: f64,
}

impl Point2 {
    /// A point at `(x, y)` metres.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to `other` (m).
    pub fn distance(self, other: Point2) -> f64 {
        // Not `hypot`: glibc's is several times slower and overflow is no concern at map scale.
        let (dx, dy) = (self.x - other.x, self.y - other.y);
        (dx * dx + dy * dy).sqrt()
    }
}

/// A planar pose in the world frame: position (m) and heading `yaw` (rad, CCW from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians, counter-clockwise from the world +x axis.
    pub yaw: f64,
}

impl Pose2 {
    /// A pose at `(x, y)` metres with heading `yaw` radians.
    pub const fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// The position part.
    pub fn position(self) -> Point2 {
        Point2::new(self.x, self.y)
    }

    /// True when every component is finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }

    /// Maps a point given in this pose's body frame (x forward, y left; m) to the world frame.
    pub fn transform_point(self, body_x: f64, body_y: f64) -> Point2 {
        let (s, c) = self.yaw.sin_cos();
        Point2::new(
            self.x + c * body_x - s * body_y,
            self.y + s * body_x + c * body_y,
        )
    }

    /// Expresses the world point `p` in this pose's body frame (x forward, y left; m).
    pub fn to_body(self, p: Point2) -> Point2 {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (p.x - self.x, p.y - self.y);
        Point2::new(c * dx + s * dy, -s * dx + c * dy)
    }
}

/// `v.floor()` without a library call: baseline x86-64 has no rounding instruction, so
/// `f64::floor` is a function call, and the collision checks floor several times per pose.
/// Exact for `|v| < 2^52`; other values (and NaN) come back unchanged or as `v as i64`.
#[inline]
pub fn fast_floor(v: f64) -> f64 {
    if !(v.abs() < 4.5e15) {
        return v.floor();
    }
    let t = v as i64 as f64;
    if t > v {
        t - 1.0
    } else {
        t
    }
}

/// Wraps an angle to `(-pi, pi]` (rad).
pub fn wrap_angle(a: f64) -> f64 {
    let mut w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// Signed smallest rotation from heading `from` to heading `to` (rad, in `(-pi, pi]`).
pub fn angle_diff(to: f64, from: f64) -> f64 {
    wrap_angle(to - from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        for k in -5..=5 {
            let a = 0.3 + 2.0 * PI * k as f64;
            assert!((wrap_angle(a) - 0.3).abs() < 1e-12);
        }
        assert!((wrap_angle(PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
    }

    #[test]
    fn fast_floor_is_floor() {
        for v in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999,
            -2.999,
            1e10 + 0.5,
            -1e10 - 0.5,
            5e15,
            -7e16,
        ] {
            assert_eq!(fast_floor(v), v.floor(), "{v}");
        }
        assert!(fast_floor(f64::NAN).is_nan());
        assert_eq!(fast_floor(f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn body_transform_round_trips() {
        let pose = Pose2::new(1.0, -2.0, 0.7);
        let p = pose.transform_point(0.4, -0.3);
        let back = pose.to_body(p);
        assert!((back.x - 0.4).abs() < 1e-12 && (back.y + 0.3).abs() < 1e-12);
        // Forward of a pose facing +y is +y in the world.
        let up = Pose2::new(0.0, 0.0, PI / 2.0).transform_point(1.0, 0.0);
        assert!(up.x.abs() < 1e-12 && (up.y - 1.0).abs() < 1e-12);
    }
}

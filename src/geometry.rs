//! Small geometric value types shared by every layer.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

mod shape;

pub use shape::{Direction, Shape};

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

    /// Drives from this pose along a clothoid for signed distance `d` (m, negative backs up)
    /// and returns the end pose. Along the signed distance `q` in `[0, d]` the heading obeys
    /// `yaw'(q) = curvature + sharpness q`, `x' = cos(yaw)`, `y' = sin(yaw)`: `curvature` is the
    /// signed curvature at the start (1/m, left positive) and `sharpness` its rate per signed
    /// metre (1/m²). With `sharpness = 0` this is an arc (or line), computed in closed form;
    /// otherwise the Fresnel-type integrals are evaluated by composite 6-point Gauss–Legendre
    /// quadrature on pieces over which the heading changes by at most 0.25 rad (error below
    /// 1e-13 m per metre; tested against the Fresnel series).
    ///
    /// This is the one arc/clothoid integrator of the crate: planner segments and the neutral
    /// path type both call it.
    pub fn advance(self, curvature: f64, sharpness: f64, d: f64) -> Pose2 {
        if sharpness == 0.0 {
            return self.advance_arc(curvature, d);
        }
        // Heading variation bounds the integrand's wiggle: split so each piece turns <= 0.25 rad.
        let turn = (curvature.abs() + 0.5 * sharpness.abs() * d.abs()) * d.abs();
        let pieces = (turn / 0.25).ceil().clamp(1.0, 1e6) as usize;
        let h = d / pieces as f64;
        let (mut x, mut y) = (0.0, 0.0);
        for k in 0..pieces {
            let q0 = h * k as f64;
            for (node, weight) in GAUSS_LEGENDRE_6 {
                let q = q0 + 0.5 * h * (1.0 + node);
                let (s, c) = (self.yaw + curvature * q + 0.5 * sharpness * q * q).sin_cos();
                x += 0.5 * h * weight * c;
                y += 0.5 * h * weight * s;
            }
        }
        Pose2::new(
            self.x + x,
            self.y + y,
            wrap_angle(self.yaw + curvature * d + 0.5 * sharpness * d * d),
        )
    }

    /// Arc of constant signed `curvature` (1/m) for signed distance `d` (m), exactly.
    fn advance_arc(self, curvature: f64, d: f64) -> Pose2 {
        self.advance_arc_trig(self.yaw.sin_cos(), curvature, d).0
    }

    /// [`Pose2::advance_arc`] given `(sin, cos)` of this pose's heading, with the end
    /// heading's `(sin, cos)`.
    #[inline]
    fn advance_arc_trig(self, (s0, c0): Trig, curvature: f64, d: f64) -> (Pose2, Trig) {
        let dyaw = curvature * d;
        if dyaw.abs() < 1e-9 {
            // Second-order series keeps near-straight arcs exact to round-off; the first-order
            // rotation of the trig is exact to 1e-18.
            let x = self.x + d * c0 - 0.5 * d * dyaw * s0;
            let y = self.y + d * s0 + 0.5 * d * dyaw * c0;
            let trig = (s0 + dyaw * c0, c0 - dyaw * s0);
            return (Pose2::new(x, y, wrap_angle(self.yaw + dyaw)), trig);
        }
        let yaw = self.yaw + dyaw;
        let (s1, c1) = yaw.sin_cos();
        let end = Pose2::new(
            self.x + (s1 - s0) / curvature,
            self.y - (c1 - c0) / curvature,
            wrap_angle(yaw),
        );
        (end, (s1, c1))
    }

    /// Expresses the world point `p` in this pose's body frame (x forward, y left; m).
    pub fn to_body(self, p: Point2) -> Point2 {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (p.x - self.x, p.y - self.y);
        Point2::new(c * dx + s * dy, -s * dx + c * dy)
    }
}

/// `(sin, cos)` of a heading, kept beside a pose so that the checks along a motion compute
/// them once per sample.
pub(crate) type Trig = (f64, f64);

/// A pose that many drives start from (the swept checks sample one motion many times, and
/// check several from one state): its heading's sine and cosine are computed once, on first
/// use. [`DriveStart::advance`] gives exactly what [`Pose2::advance`] gives.
#[derive(Debug, Clone)]
pub(crate) struct DriveStart {
    pose: Pose2,
    trig: std::cell::Cell<Option<(f64, f64)>>,
}

impl DriveStart {
    /// Drives from `pose`.
    pub(crate) fn new(pose: Pose2) -> Self {
        Self {
            pose,
            trig: std::cell::Cell::new(None),
        }
    }

    /// The start pose.
    pub(crate) fn pose(&self) -> Pose2 {
        self.pose
    }

    /// [`Pose2::advance`] from this start.
    #[inline]
    pub(crate) fn advance(&self, curvature: f64, sharpness: f64, d: f64) -> Pose2 {
        if sharpness != 0.0 {
            return self.pose.advance(curvature, sharpness, d);
        }
        self.pose.advance_arc_trig(self.trig(), curvature, d).0
    }

    /// [`DriveStart::advance`] with the end heading's `(sin, cos)`, which an arc has at hand
    /// (within round-off of `sin_cos` of the returned, wrapped heading).
    #[inline]
    pub(crate) fn advance_with_trig(
        &self,
        curvature: f64,
        sharpness: f64,
        d: f64,
    ) -> (Pose2, Trig) {
        if sharpness != 0.0 {
            let end = self.pose.advance(curvature, sharpness, d);
            return (end, end.yaw.sin_cos());
        }
        self.pose.advance_arc_trig(self.trig(), curvature, d)
    }

    /// `(sin, cos)` of the start heading, computed on first use.
    #[inline]
    pub(crate) fn trig(&self) -> Trig {
        match self.trig.get() {
            Some(t) => t,
            None => {
                let t = self.pose.yaw.sin_cos();
                self.trig.set(Some(t));
                t
            }
        }
    }
}

/// 6-point Gauss–Legendre nodes on `[-1, 1]` and their weights.
const GAUSS_LEGENDRE_6: [(f64, f64); 6] = [
    (-0.932_469_514_203_152, 0.171_324_492_379_170_4),
    (-0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (-0.238_619_186_083_196_9, 0.467_913_934_572_691),
    (0.238_619_186_083_196_9, 0.467_913_934_572_691),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170_4),
];

/// Largest |x|, |y| of a pose or obstacle point the library accepts (m): far beyond any map,
/// small enough to keep centimetre precision in an f64.
pub const MAX_WORLD_COORDINATE: f64 = 1e7;

/// `v.floor()` without a library call: baseline x86-64 has no rounding instruction, so
/// `f64::floor` is a function call, and the collision checks floor several times per pose.
/// Exact for `|v| < 2^52`; other values (and NaN) come back unchanged or as `v as i64`.
#[inline]
pub fn fast_floor(v: f64) -> f64 {
    if v.is_nan() || v.abs() >= 4.5e15 {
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
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let mut w = positive_angle(a);
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// `a.rem_euclid(2 pi)` (rad, in `[0, 2 pi]`: a tiny negative `a` rounds up to `2 pi`), bit
/// for bit, without the `fmod` call for the angles that need none: `|a| < 2 pi` is `a` or
/// `a + 2 pi`.
#[inline]
pub fn positive_angle(a: f64) -> f64 {
    if a.abs() < 2.0 * PI {
        if a < 0.0 {
            a + 2.0 * PI
        } else {
            a
        }
    } else {
        a.rem_euclid(2.0 * PI)
    }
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
    fn positive_angle_is_rem_euclid_bit_for_bit() {
        let mut angles = vec![
            0.0,
            -0.0,
            -1e-300,
            -1e-17,
            1e-17,
            PI,
            -PI,
            2.0 * PI,
            -2.0 * PI,
            2.0 * PI - 1e-15,
            -2.0 * PI + 1e-15,
            7.0,
            -7.0,
            1e9,
            -1e9,
            f64::INFINITY,
        ];
        angles.extend((0..2000).map(|k| -13.0 + 0.013 * k as f64));
        for a in angles {
            let want = a.rem_euclid(2.0 * PI);
            let got = positive_angle(a);
            assert!(
                got.to_bits() == want.to_bits() || got.is_nan() && want.is_nan(),
                "{a}"
            );
        }
        assert!(positive_angle(f64::NAN).is_nan());
    }

    #[test]
    fn the_trig_an_arc_hands_on_is_that_of_its_end_heading() {
        let start = Pose2::new(1.0, -2.0, 2.9);
        let from = DriveStart::new(start);
        for (curvature, sharpness, d) in [
            (0.0, 0.0, 1.5),
            (1e-12, 0.0, -0.7),
            (0.8, 0.0, 2.0),
            (-1.3, 0.0, -3.0),
            (0.2, 0.5, 1.2),
        ] {
            let (end, (s, c)) = from.advance_with_trig(curvature, sharpness, d);
            assert_eq!(end, start.advance(curvature, sharpness, d));
            let (ws, wc) = end.yaw.sin_cos();
            assert!(
                (s - ws).abs() < 1e-15 && (c - wc).abs() < 1e-15,
                "{curvature} {d}"
            );
        }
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

    /// Normalised Fresnel integrals `C(z) = int_0^z cos(pi t²/2) dt`, `S(z)` likewise, by
    /// their power series (independent of the quadrature under test).
    fn fresnel(z: f64) -> (f64, f64) {
        let (mut c, mut s) = (0.0, 0.0);
        let a = PI / 2.0;
        let mut fact = 1.0; // n!
        for n in 0..60 {
            if n > 0 {
                fact *= n as f64;
            }
            let sign = if n % 4 < 2 { 1.0 } else { -1.0 };
            let term = a.powi(n) * z.powi(2 * n + 1) / (fact * (2 * n + 1) as f64);
            if n % 2 == 0 {
                c += sign * term;
            } else {
                s += sign * term;
            }
        }
        (c, s)
    }

    #[test]
    fn fresnel_series_reproduces_published_values() {
        // Abramowitz & Stegun table 7.7: C(1) = 0.7798934004, S(1) = 0.4382591474.
        let (c, s) = fresnel(1.0);
        assert!((c - 0.779_893_400_4).abs() < 1e-10 && (s - 0.438_259_147_4).abs() < 1e-10);
    }

    #[test]
    fn clothoid_matches_the_fresnel_integrals() {
        // From the origin facing +x with curvature 0 and sharpness sigma:
        // x(L) = sqrt(pi/sigma) C(L sqrt(sigma/pi)), y(L) = sqrt(pi/sigma) S(..).
        for (sigma, len) in [(1.0, 1.0), (2.0, 1.7), (0.5, 3.0), (5.0, 1.2)] {
            let p = Pose2::default().advance(0.0, sigma, len);
            let scale = (PI / sigma).sqrt();
            let (c, s) = fresnel(len / scale);
            assert!((p.x - scale * c).abs() < 1e-12, "x {sigma} {len}");
            assert!((p.y - scale * s).abs() < 1e-12, "y {sigma} {len}");
            assert!((p.yaw - wrap_angle(0.5 * sigma * len * len)).abs() < 1e-12);
        }
    }

    #[test]
    fn clothoid_backwards_retraces_forwards() {
        let start = Pose2::new(1.0, -2.0, 0.4);
        let (k0, sigma, d) = (0.3, 1.1, 1.5);
        let end = start.advance(k0, sigma, d);
        let k_end = k0 + sigma * d;
        let back = end.advance(k_end, sigma, -d);
        assert!((back.x - start.x).abs() < 1e-12 && (back.y - start.y).abs() < 1e-12);
        assert!(angle_diff(back.yaw, start.yaw).abs() < 1e-12);
    }

    #[test]
    fn arc_is_a_circle_and_tiny_sharpness_is_continuous() {
        // Quarter circle of radius 2 to the left from the origin facing +x ends at (2, 2).
        let p = Pose2::default().advance(0.5, 0.0, PI);
        assert!((p.x - 2.0).abs() < 1e-12 && (p.y - 2.0).abs() < 1e-12);
        let q = Pose2::default().advance(0.5, 1e-12, PI);
        assert!((q.x - 2.0).abs() < 1e-10 && (q.y - 2.0).abs() < 1e-10);
    }

    #[test]
    fn a_drive_start_reused_answers_what_each_fresh_start_answers() {
        // The swept checks rely on this being exact, not close: cached trigonometry must not
        // move a sample. Checked bit for bit on arcs, lines, near-lines and clothoids, and
        // against the circle for a quarter turn from a rotated start.
        let start = Pose2::new(3.0, -1.0, 2.2);
        let cached = DriveStart::new(start);
        for (k, sigma) in [
            (0.8, 0.0),
            (-0.3, 0.0),
            (0.0, 0.0),
            (1e-12, 0.0),
            (0.2, 0.7),
        ] {
            for d in [-2.0, -0.01, 0.0, 0.37, 5.0] {
                let (a, b) = (cached.advance(k, sigma, d), start.advance(k, sigma, d));
                assert_eq!(
                    (a.x.to_bits(), a.y.to_bits(), a.yaw.to_bits()),
                    (b.x.to_bits(), b.y.to_bits(), b.yaw.to_bits()),
                    "k {k} sigma {sigma} d {d}"
                );
            }
        }
        // Radius 2 to the left: the centre is 2 m to the start's left, and a quarter turn
        // ends 2 m from it, rotated by 90 degrees.
        let q = cached.advance(0.5, 0.0, PI);
        let (s, c) = start.yaw.sin_cos();
        let centre = Point2::new(start.x - 2.0 * s, start.y + 2.0 * c);
        assert!((q.position().distance(centre) - 2.0).abs() < 1e-12);
        assert!((q.x - (centre.x + 2.0 * c)).abs() < 1e-12);
        assert!((q.y - (centre.y + 2.0 * s)).abs() < 1e-12);
        assert!(angle_diff(q.yaw, start.yaw + PI / 2.0).abs() < 1e-12);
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

//! Segments as NURBS curves in the plane, for trajectory formats such as VDA 5050.
//!
//! - A line is one degree-1 piece between its ends: exact.
//! - An arc is a rational quadratic: each piece of at most 90 degrees of turning has its
//!   ends, the intersection of their tangents as middle control point, and the middle weight
//!   `cos(delta / 2)`, where `delta` is the piece's turning. That is the circle exactly (the
//!   conic through both ends tangent there with that weight is the circle), so only round-off
//!   separates it from the segment.
//! - A clothoid (a transition) has no rational form: it is approximated by cubic pieces
//!   interpolating position and tangent at equally spaced lengths (cubic Hermite pieces as
//!   Bezier segments), doubling the count until every piece stays within [`CLOTHOID_TOLERANCE`]
//!   of the segment, measured against the segment at the same fraction of the piece's length
//!   (an upper bound of the distance to the curve).
//!
//! Pieces meet at knots of full multiplicity, spaced in proportion to length, and the knot
//! vector runs from 0 to 1. The curve traced is the body origin's path in the world frame
//! (m), in the direction of travel whether the segment drives forward or in reverse.

use crate::geometry::{Point2, Pose2};
use crate::plan::{Segment, SegmentKind};
use thiserror::Error;

/// The most a clothoid's cubic approximation departs from the segment (m).
pub const CLOTHOID_TOLERANCE: f64 = 1e-4;
/// The most pieces a clothoid is split into.
pub const MAX_CLOTHOID_PIECES: usize = 1024;
/// Samples per piece at which a clothoid approximation is checked.
const CHECK_SAMPLES: usize = 16;

/// A NURBS curve: degree, knot vector and weighted control points.
#[derive(Debug, Clone, PartialEq)]
pub struct Nurbs {
    /// Polynomial degree (1 for lines, 2 for arcs, 3 for clothoids).
    pub degree: usize,
    /// Non-decreasing knots from 0 to 1; as many as the control points plus `degree + 1`.
    pub knots: Vec<f64>,
    /// Control points (m) with their weights (> 0).
    pub points: Vec<(Point2, f64)>,
}

/// Why a segment has no NURBS form.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NurbsError {
    /// Pivots turn in place and trace no curve.
    #[error("a pivot traces no curve")]
    Pivot,
    /// The segment has a non-finite or non-positive length, or a non-finite pose.
    #[error("segment is not finite or has no length")]
    Degenerate,
    /// The clothoid could not be brought within the tolerance.
    #[error("clothoid approximation stays {error_m} m from the segment after {pieces} pieces")]
    Tolerance {
        /// The largest departure reached (m).
        error_m: f64,
        /// Pieces tried.
        pieces: usize,
    },
}

/// The unit tangent in the direction of travel at `pose` (`dir` +1 forward, -1 reverse).
fn tangent(pose: Pose2, dir: f64) -> Point2 {
    Point2::new(dir * pose.yaw.cos(), dir * pose.yaw.sin())
}

/// Knots for `pieces` equal pieces of `degree`, each end clamped and each joint of full
/// multiplicity `degree`.
fn piece_knots(degree: usize, pieces: usize) -> Vec<f64> {
    let mut knots = vec![0.0; degree + 1];
    for k in 1..pieces {
        knots.extend(std::iter::repeat_n(k as f64 / pieces as f64, degree));
    }
    knots.extend(std::iter::repeat_n(1.0, degree + 1));
    knots
}

/// The segment's curve as a NURBS (see the module notes).
pub fn segment_nurbs(segment: &Segment) -> Result<Nurbs, NurbsError> {
    let length = segment.length();
    if segment.is_pivot() {
        return Err(NurbsError::Pivot);
    }
    if !(length.is_finite() && length > 0.0 && segment.start.is_finite()) {
        return Err(NurbsError::Degenerate);
    }
    match segment.kind() {
        SegmentKind::Line => Ok(Nurbs {
            degree: 1,
            knots: piece_knots(1, 1),
            points: vec![
                (segment.start.position(), 1.0),
                (segment.end().position(), 1.0),
            ],
        }),
        SegmentKind::Arc => Ok(arc(segment)),
        _ => clothoid(segment),
    }
}

/// The arc in pieces of at most 90 degrees, each a rational quadratic.
fn arc(segment: &Segment) -> Nurbs {
    let length = segment.length();
    let dir = f64::from(segment.direction());
    let turning = (segment.curvature() * length).abs();
    let pieces = (turning / std::f64::consts::FRAC_PI_2).ceil().max(1.0) as usize;
    let delta = turning / pieces as f64;
    let radius = 1.0 / segment.curvature().abs();
    let reach = radius * (0.5 * delta).tan();
    let mut points = vec![(segment.start.position(), 1.0)];
    for k in 0..pieces {
        let a = segment.pose_at(length * k as f64 / pieces as f64);
        let b = segment.pose_at(length * (k + 1) as f64 / pieces as f64);
        let t = tangent(a, dir);
        let middle = Point2::new(a.x + reach * t.x, a.y + reach * t.y);
        points.push((middle, (0.5 * delta).cos()));
        points.push((b.position(), 1.0));
    }
    Nurbs {
        degree: 2,
        knots: piece_knots(2, pieces),
        points,
    }
}

/// The cubic Bezier control points interpolating `a` and `b` with their travel tangents,
/// over `h` m of travel.
fn hermite(a: Pose2, b: Pose2, h: f64, dir: f64) -> [Point2; 4] {
    let (ta, tb) = (tangent(a, dir), tangent(b, dir));
    [
        a.position(),
        Point2::new(a.x + ta.x * h / 3.0, a.y + ta.y * h / 3.0),
        Point2::new(b.x - tb.x * h / 3.0, b.y - tb.y * h / 3.0),
        b.position(),
    ]
}

/// A cubic Bezier at `u` in `[0, 1]`.
fn bezier(p: &[Point2; 4], u: f64) -> Point2 {
    let v = 1.0 - u;
    let c = [v * v * v, 3.0 * v * v * u, 3.0 * v * u * u, u * u * u];
    Point2::new(
        c.iter().zip(p).map(|(c, p)| c * p.x).sum(),
        c.iter().zip(p).map(|(c, p)| c * p.y).sum(),
    )
}

/// The clothoid in equal cubic Hermite pieces within [`CLOTHOID_TOLERANCE`].
fn clothoid(segment: &Segment) -> Result<Nurbs, NurbsError> {
    let length = segment.length();
    let dir = f64::from(segment.direction());
    let mut pieces = 1;
    loop {
        let h = length / pieces as f64;
        let mut error: f64 = 0.0;
        let mut points = vec![(segment.start.position(), 1.0)];
        for k in 0..pieces {
            let s0 = h * k as f64;
            let bez = hermite(segment.pose_at(s0), segment.pose_at(s0 + h), h, dir);
            for i in 1..CHECK_SAMPLES {
                let u = i as f64 / CHECK_SAMPLES as f64;
                let on = segment.pose_at(s0 + u * h).position();
                error = error.max(bezier(&bez, u).distance(on));
            }
            points.extend(bez[1..].iter().map(|&p| (p, 1.0)));
        }
        if error <= CLOTHOID_TOLERANCE {
            return Ok(Nurbs {
                degree: 3,
                knots: piece_knots(3, pieces),
                points,
            });
        }
        if pieces >= MAX_CLOTHOID_PIECES || !error.is_finite() {
            return Err(NurbsError::Tolerance {
                error_m: error,
                pieces,
            });
        }
        pieces *= 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knot_vectors_have_points_plus_degree_plus_one_knots() {
        for (degree, pieces) in [(1, 1), (2, 3), (3, 4)] {
            let points = degree * pieces + 1;
            assert_eq!(piece_knots(degree, pieces).len(), points + degree + 1);
        }
    }

    #[test]
    fn a_half_circle_is_two_quarter_pieces_with_weight_cos_45_degrees() {
        let s = Segment::drive(Pose2::default(), std::f64::consts::PI, 1.0, 1);
        let n = segment_nurbs(&s).unwrap();
        assert_eq!((n.degree, n.points.len()), (2, 5));
        let w = std::f64::consts::FRAC_1_SQRT_2;
        assert!((n.points[1].1 - w).abs() < 1e-12 && (n.points[3].1 - w).abs() < 1e-12);
        // The first middle point is the tangents' intersection at (1, 0).
        assert!(n.points[1].0.distance(Point2::new(1.0, 0.0)) < 1e-12);
        assert!(n.points[4].0.distance(Point2::new(0.0, 2.0)) < 1e-12);
        assert_eq!(
            segment_nurbs(&Segment::pivot(Pose2::default(), 1.0)),
            Err(NurbsError::Pivot)
        );
    }
}

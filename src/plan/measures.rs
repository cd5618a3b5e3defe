//! Shape measures of a path, from its segments: turning, bending, curvature sign changes and
//! jumps, and the exact minimum clearance over dense poses.

pub use super::cost::SIGN_DEADBAND;
use super::cost::{bending, Arrival};
use super::segment::Segment;
use crate::geometry::{Point2, Pose2};
use crate::map::CollisionChecker;

/// `integral of |kappa| ds` over the drives plus every pivot's angle (rad).
pub fn total_turning(segments: &[Segment]) -> f64 {
    segments
        .iter()
        .map(|s| {
            if s.is_pivot() {
                return s.length();
            }
            let (a, b) = (s.curvature(), s.curvature_end());
            if a * b >= 0.0 {
                0.5 * (a.abs() + b.abs()) * s.length()
            } else {
                // Crosses zero: two triangles.
                0.5 * (a * a + b * b) / (b - a).abs() * s.length()
            }
        })
        .sum::<f64>()
        + 0.0
}

/// `integral of kappa² ds` over the drives (1/m).
pub fn bending_energy(segments: &[Segment]) -> f64 {
    segments
        .iter()
        .filter(|s| !s.is_pivot())
        .map(|s| bending(s.curvature(), s.curvature_end(), s.length()))
        .sum::<f64>()
        + 0.0
}

/// Sign changes of the drives' curvature along the path, skipping [`SIGN_DEADBAND`].
pub fn sign_changes(segments: &[Segment]) -> usize {
    // The cost model's turn count, with pivots left out (a pivot has no curvature).
    let drives: Vec<Segment> = segments.iter().filter(|s| !s.is_pivot()).copied().collect();
    Arrival::REST.turn_changes(&drives)
}

/// Pivots between the first and the last drive (stops the path's ends do not already make).
pub fn pivots_between_drives(segments: &[Segment]) -> usize {
    let first = segments.iter().position(|s| !s.is_pivot());
    let last = segments.iter().rposition(|s| !s.is_pivot());
    match (first, last) {
        (Some(a), Some(b)) => segments[a..b].iter().filter(|s| s.is_pivot()).count(),
        _ => 0,
    }
}

/// Vertices of a polyline turning less than this (rad) have no turn direction for
/// [`polyline_sign_changes`].
pub const VERTEX_DEADBAND: f64 = 0.01;

/// How often a polyline's turn direction alternates along it (left at one vertex, right at a
/// later one), skipping vertices that turn less than [`VERTEX_DEADBAND`]: the curvature sign
/// changes of a route through its corners, such as the 2D reference.
pub fn polyline_sign_changes(points: &[Point2]) -> usize {
    let mut last = 0.0f64;
    let mut n = 0;
    for w in points.windows(3) {
        let (ax, ay) = (w[1].x - w[0].x, w[1].y - w[0].y);
        let (bx, by) = (w[2].x - w[1].x, w[2].y - w[1].y);
        let turn = (ax * by - ay * bx).atan2(ax * bx + ay * by);
        if turn.abs() < VERTEX_DEADBAND {
            continue;
        }
        if last != 0.0 && turn.signum() != last {
            n += 1;
        }
        last = turn.signum();
    }
    n
}

/// Largest curvature jump (1/m) between consecutive drives in one direction with nothing
/// between them.
pub fn max_curvature_jump(segments: &[Segment]) -> f64 {
    segments
        .windows(2)
        .filter(|w| !w[0].is_pivot() && !w[1].is_pivot() && w[0].direction() == w[1].direction())
        .map(|w| (w[1].curvature() - w[0].curvature_end()).abs())
        .fold(0.0, f64::max)
}

/// The exact smallest footprint clearance (m) over `poses`. The centre's clearance bounds
/// each pose's from both sides (the footprint holds the inscribed disc and lies within the
/// circumscribed one), so poses whose lower bound is above the least upper bound are skipped;
/// cheap disc-cover bounds order the rest, and exact distances are taken until no lower
/// bound is below the best so far.
pub fn min_clearance(checker: &CollisionChecker, poses: &[Pose2]) -> f64 {
    let footprint = checker.footprint();
    let slack = checker.map().clearance().lipschitz_slack();
    let centre: Vec<f64> = poses
        .iter()
        .map(|p| checker.clearance_at(p.position()).0)
        .collect();
    // clearance_at is at most one cell diagonal (within the slack) below the true distance
    // where it reads below the checker's clearance reach; beyond, it bounds nothing above.
    let lowest = centre.iter().fold(f64::INFINITY, |m, &c| m.min(c));
    let upper = if lowest < checker.clearance_reach() {
        lowest + slack - footprint.inscribed_radius()
    } else {
        f64::INFINITY
    };
    let mut bounds: Vec<(f64, Pose2)> = poses
        .iter()
        .zip(&centre)
        .filter(|(_, &c)| c - footprint.circumscribed_radius() < upper)
        .map(|(&p, _)| (checker.quick_clearance(p).0, p))
        .collect();
    bounds.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = f64::INFINITY;
    for (quick, pose) in bounds {
        if quick >= best {
            break;
        }
        if checker.pose_clearance(pose).0 >= best {
            continue;
        }
        best = best.min(checker.exact_clearance(pose, best).0);
    }
    if best.is_finite() {
        best
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measures_of_a_known_path() {
        let a = Segment::drive(Pose2::default(), 1.0, 0.0, 1);
        let b = Segment::transition(a.end(), 2.0, 0.0, 1.0, 1);
        let c = Segment::transition(b.end(), 1.0, 1.0, -1.0, 1);
        let d = Segment::pivot(c.end(), -0.5);
        let segs = [a, b, c, d];
        // |kappa| integrals: 0 + 1 + 0.5 (two triangles of 0.5 x 1), plus the pivot 0.5.
        assert!((total_turning(&segs) - 2.0).abs() < 1e-12);
        // kappa²: 2/3 + 1/3.
        assert!((bending_energy(&segs) - 1.0).abs() < 1e-12);
        assert_eq!(sign_changes(&segs), 1);
        assert_eq!(max_curvature_jump(&segs), 0.0);
        // A zigzag: left, right, left; a collinear vertex has no direction.
        let p = |x: f64, y: f64| Point2::new(x, y);
        let zigzag = [
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(2.0, 1.0),
            p(3.0, 1.0),
            p(4.0, 1.0),
            p(5.0, 2.0),
        ];
        assert_eq!(polyline_sign_changes(&zigzag), 2);
        assert_eq!(polyline_sign_changes(&zigzag[..3]), 0);
        let e = Segment::drive(a.end(), 1.0, 0.5, 1);
        assert!((max_curvature_jump(&[a, e]) - 0.5).abs() < 1e-12);
    }
}

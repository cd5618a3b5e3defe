//! Footprint-to-obstacle distances: an exact one for reporting, a cheap estimate for costs.
//!
//! [`CollisionChecker::exact_clearance`] is the Euclidean distance from the footprint
//! rectangle to the nearest blocked cell square (the outside of the map counts as blocked, and
//! a sensor point blocks its cell). Two disjoint convex polygons are nearest at a vertex of one and an edge of
//! the other, so the distance to one square is the smallest of the rectangle's corners to the
//! square and the square's corners to the rectangle. Only squares that can be nearer than a
//! known upper bound are visited: the clearance lower bound plus its documented slack.
//!
//! [`CollisionChecker::clearance_estimate`] samples the rectangle's boundary at most
//! `ESTIMATE_SPACING` (10 cm) apart and takes the smallest clearance-field value there: within a
//! few centimetres of the exact distance, smooth along a motion, and about thirty lookups.

use super::{CollisionChecker, Estimate, Exact};
use crate::geometry::{fast_floor, Point2, Pose2, Trig};

/// Largest spacing (m) between the boundary samples of [`CollisionChecker::clearance_estimate`].
pub const ESTIMATE_SPACING: f64 = 0.1;

/// Distance (m) from `p` to the axis-aligned box `[x0, x1] x [y0, y1]` (0 inside).
#[inline]
fn point_box(p: Point2, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let dx = (x0 - p.x).max(p.x - x1).max(0.0);
    let dy = (y0 - p.y).max(p.y - y1).max(0.0);
    (dx * dx + dy * dy).sqrt()
}

impl CollisionChecker {
    /// The exact distance (m) from the footprint at `pose` to the nearest obstacle, or `cap`
    /// when that is farther (nothing beyond `cap` is searched); 0 when the pose collides or is
    /// not finite. Costs one visit per cell within the clearance of the footprint, so it is
    /// meant for reports and tests, not for the search.
    pub fn exact_clearance(&self, pose: Pose2, cap: f64) -> Exact {
        Exact(self.exact_metres(pose, cap))
    }

    fn exact_metres(&self, pose: Pose2, cap: f64) -> f64 {
        if !pose.is_finite() || !self.pose_free(pose) {
            return 0.0;
        }
        let grid = self.map().grid();
        let res = grid.resolution();
        // `pose_clearance` is at most half a cell plus a cell diagonal below the truth where
        // its lowest boundary reading is below the checker's clearance reach. Beyond that
        // the map's obstacles alone, which are no nearer than all of them, bound the truth.
        let mut lower = self.pose_clearance(pose).0;
        if lower + res >= self.clearance_reach() {
            lower = self.without_overlay().pose_clearance(pose).0;
        }
        let reach = (lower + 2.0 * res).min(cap.max(0.0));
        let corners = self.footprint().corners(pose);
        let middle = self.footprint().centre(pose);
        let (hl, hw) = (
            self.footprint().half_length(),
            self.footprint().half_width(),
        );
        let mut best = reach;
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for c in &corners {
            xmin = xmin.min(c.x);
            xmax = xmax.max(c.x);
            ymin = ymin.min(c.y);
            ymax = ymax.max(c.y);
        }
        let o = grid.origin();
        let i0 = fast_floor((xmin - reach - o.x) / res) as i64;
        let i1 = fast_floor((xmax + reach - o.x) / res) as i64;
        let j0 = fast_floor((ymin - reach - o.y) / res) as i64;
        let j1 = fast_floor((ymax + reach - o.y) / res) as i64;
        let rows = self.map().blocked_rows();
        let overlay = self.overlay();
        let points_block =
            |j: i64, i0: i64, i1: i64| overlay.is_some_and(|o| o.any_blocked(j, i0, i1));
        let (w, h) = (grid.width() as i64, grid.height() as i64);
        for j in j0..=j1 {
            let inside_row = (0..h).contains(&j);
            if inside_row
                && i0 >= 0
                && i1 < w
                && !rows.any_blocked(j, i0, i1)
                && !points_block(j, i0, i1)
            {
                continue;
            }
            let y0 = o.y + j as f64 * res;
            for i in i0..=i1 {
                if !grid.is_blocked(i, j) && !points_block(j, i, i) {
                    continue;
                }
                let x0 = o.x + i as f64 * res;
                let (x1, y1) = (x0 + res, y0 + res);
                let mut d = corners
                    .iter()
                    .map(|&c| point_box(c, x0, x1, y0, y1))
                    .fold(f64::INFINITY, f64::min);
                for q in [
                    Point2::new(x0, y0),
                    Point2::new(x1, y0),
                    Point2::new(x0, y1),
                    Point2::new(x1, y1),
                ] {
                    let b = middle.to_body(q);
                    d = d.min(point_box(b, -hl, hl, -hw, hw));
                }
                best = best.min(d);
            }
        }
        best
    }

    /// The smallest clearance-field value (m) at points on the footprint's boundary at
    /// `pose`, spaced at most `ESTIMATE_SPACING` (10 cm) apart: an estimate of the footprint's
    /// clearance for costs (neither bound: it may miss an obstacle corner between samples by
    /// a few centimetres, and the field itself reads up to a cell diagonal low). 0 for a
    /// non-finite pose or one whose boundary touches an obstacle cell.
    pub fn clearance_estimate(&self, pose: Pose2) -> Estimate {
        self.clearance_estimate_within(pose, f64::INFINITY)
    }

    /// [`CollisionChecker::clearance_estimate`] capped at `cap` (m): when the cheap lower
    /// bound already reaches `cap`, `cap` comes back without sampling the boundary.
    pub fn clearance_estimate_within(&self, pose: Pose2, cap: f64) -> Estimate {
        self.clearance_estimate_trig_within(pose, pose.yaw.sin_cos(), cap)
    }

    /// [`CollisionChecker::clearance_estimate_within`] given `(sin, cos)` of the pose's
    /// heading.
    pub(crate) fn clearance_estimate_trig_within(
        &self,
        pose: Pose2,
        trig: Trig,
        cap: f64,
    ) -> Estimate {
        if !pose.is_finite() {
            return Estimate(0.0);
        }
        if self.quick_clearance_trig(pose, trig).0 >= cap {
            return Estimate(cap);
        }
        let (lowest, _) = self.boundary_clearance_trig(pose, trig, ESTIMATE_SPACING);
        Estimate(lowest.min(cap))
    }
}

#[cfg(test)]
mod tests {
    use crate::geometry::Pose2;
    use crate::map::{Cell, CollisionChecker, Footprint, MapHandle, MapLimits, OccupancyGrid};

    fn one_block() -> CollisionChecker {
        // 6 m x 6 m at 0.1 m, one blocked cell [3.0, 3.1] x [3.0, 3.1].
        let mut g = OccupancyGrid::filled(
            60,
            60,
            0.1,
            Pose2::default(),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap();
        g.set(30, 30, Cell::Occupied);
        CollisionChecker::new(MapHandle::new(g), Footprint::new(0.8, 0.6).unwrap())
    }

    #[test]
    fn exact_clearance_matches_closed_forms() {
        let c = one_block();
        // Facing +x, front edge at x = 2.7: 0.3 m from the square's left side.
        let d = c.exact_clearance(Pose2::new(2.3, 3.05, 0.0), 10.0).0;
        assert!((d - 0.3).abs() < 1e-12, "{d}");
        // Diagonal: front-left corner at (2.7, 2.8), square corner (3.0, 3.0).
        let d = c.exact_clearance(Pose2::new(2.3, 2.5, 0.0), 10.0).0;
        assert!((d - 0.3f64.hypot(0.2)).abs() < 1e-12, "{d}");
        // Rotated 45 degrees: the square's corner (3, 3) to the rotated front edge.
        let p = Pose2::new(2.0, 2.0, std::f64::consts::FRAC_PI_4);
        let b = p.to_body(crate::geometry::Point2::new(3.0, 3.0));
        let want = b.x - 0.4; // in front of the front edge, within its width
        assert!(b.y.abs() < 0.3);
        assert!((c.exact_clearance(p, 10.0).0 - want).abs() < 1e-12);
        // The cap and the map border: 2.3 m to the left border from x = 0.4 + 2.3.
        assert_eq!(c.exact_clearance(Pose2::new(2.3, 3.05, 0.0), 0.1).0, 0.1);
        let d = c.exact_clearance(Pose2::new(0.9, 5.0, 0.0), 10.0).0;
        assert!((d - 0.5).abs() < 1e-12, "{d}");
    }

    #[test]
    fn the_estimate_is_within_a_cell_and_spacing_of_the_truth() {
        let c = one_block();
        for k in 0..200 {
            let yaw = k as f64 * 0.031;
            let p = Pose2::new(2.2 + 0.004 * k as f64, 2.4 + 0.003 * k as f64, yaw);
            if !c.pose_free(p) {
                continue;
            }
            let exact = c.exact_clearance(p, 10.0).0;
            let est = c.clearance_estimate(p).0;
            // Field slack (a cell diagonal) below, sampling slack (half a spacing, squared
            // in) above.
            assert!(
                est <= exact + 0.06 && est >= exact - 0.15,
                "{p:?} {exact} {est}"
            );
        }
    }

    #[test]
    fn skipping_along_the_boundary_reads_the_same_minimum_as_every_sample() {
        // A cluttered map: the skip must never pass over a sample that reads lower.
        let mut g = OccupancyGrid::filled(
            80,
            80,
            0.05,
            Pose2::default(),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap();
        let mut rng = crate::tools::rng::SplitMix64::new(7);
        let mut next = || rng.uniform(0.0, 1.0);
        for _ in 0..60 {
            g.set(
                (next() * 80.0) as usize,
                (next() * 80.0) as usize,
                Cell::Occupied,
            );
        }
        let c = CollisionChecker::new(MapHandle::new(g), Footprint::new(0.8, 0.6).unwrap());
        for _ in 0..2000 {
            let p = Pose2::new(0.5 + 3.0 * next(), 0.5 + 3.0 * next(), 7.0 * next());
            for spacing in [0.05, 0.1, 0.23] {
                let (got, _) = c.boundary_clearance(p, spacing);
                // Every sample: n pieces per side, corners included.
                let corners = c.footprint().corners(p);
                let mut want = f64::INFINITY;
                for k in 0..4 {
                    let (a, b) = (corners[k], corners[(k + 1) % 4]);
                    let n = (a.distance(b) / spacing - 1e-9).ceil().max(1.0) as usize;
                    for i in 0..n {
                        let f = i as f64 / n as f64;
                        let q = crate::geometry::Point2::new(
                            a.x + f * (b.x - a.x),
                            a.y + f * (b.y - a.y),
                        );
                        want = want.min(c.clearance_at(q).0);
                    }
                }
                assert!(
                    (got - want).abs() < 1e-12,
                    "{p:?} {spacing}: {got} vs {want}"
                );
            }
        }
    }
}

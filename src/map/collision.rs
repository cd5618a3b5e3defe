//! Footprint collision checks at a single pose, against the static map and optional sensor
//! points.
//!
//! A sensor point blocks the map cell that contains it (see [`PointOverlay`]): the points
//! are rasterised once per request, so checks with them cost what checks without them do.
//!
//! Guarantee of [`CollisionChecker::pose_free`]: it returns `false` whenever the closed
//! footprint rectangle shares a point with a blocked cell's closed square (a sensor point's
//! cell included, so with every sensor point), or with the outside of the grid (no false
//! "free"). It returns `true` whenever the rectangle grown by 1e-9 m on every side touches
//! none of them. Only touching within that
//! 1e-9 m band may be reported either way; there is no other conservatism. (The band is
//! absolute: for maps whose coordinates run to millions of metres, float rounding exceeds it.)
//!
//! Most poses are settled in O(1) from the clearance field (the overlay's, near the points):
//! free if the rectangle's centre is farther than its circumscribed radius from every
//! obstacle, in collision if an obstacle cell centre lies inside its inscribed circle. The
//! rest get the exact check: for each cell row the rectangle crosses, the x-extent of the
//! rectangle within that row's slab is computed exactly and the row's blocked-cell bits (and
//! the overlay's) answer whether any cell in it is blocked.

use super::guarantee::LowerBound;
use super::motion::DEFAULT_SWEEP_STEP;
use super::{Footprint, MapHandle, PointObstacles, PointOverlay, SlipCurve};
use crate::geometry::{fast_floor, Point2, Pose2, Trig};
use std::sync::Arc;

/// Ties within this distance (m) count as contact.
pub(crate) const CONTACT_EPS: f64 = 1e-9;

/// How far beyond the footprint's circumscribed radius (m) [`CollisionChecker::with_obstacles`]
/// holds exact clearances around sensor points: room for the default clearance cost's
/// inflation radius (0.6 m) and the swept checks' skips.
pub const POINT_REACH_EXTRA: f64 = 1.0;

/// Checks a footprint against one map (and optionally sensor points). Cheap to clone.
#[derive(Debug, Clone)]
pub struct CollisionChecker {
    map: MapHandle,
    footprint: Footprint,
    /// Sensor points rasterised onto `map`; `None` without points.
    overlay: Option<Arc<PointOverlay>>,
    slip: Option<Arc<SlipCurve>>,
    /// Largest corner travel between exact checks along a swept motion (m).
    sweep_step: f64,
}

impl CollisionChecker {
    /// A checker for `footprint` on `map`. Computes (or reuses) the map's clearance field.
    pub fn new(map: MapHandle, footprint: Footprint) -> Self {
        map.clearance();
        map.blocked_rows();
        Self {
            map,
            footprint,
            overlay: None,
            slip: None,
            sweep_step: DEFAULT_SWEEP_STEP,
        }
    }

    /// The same checker with swept checks taking exact checks at most `step` (m) of corner
    /// travel apart (and at most half a cell): a smaller step rejects fewer motions that pass
    /// close to an obstacle, at the price of more checks. `None` unless `step` is finite and
    /// within 0.1 mm to 0.5 m.
    pub fn with_sweep_step(mut self, step: f64) -> Option<Self> {
        if !(step.is_finite() && (1e-4..=0.5).contains(&step)) {
            return None;
        }
        self.sweep_step = step;
        Some(self)
    }

    /// The largest corner travel between exact checks along a swept motion (m); see
    /// [`CollisionChecker::with_sweep_step`].
    pub fn sweep_step(&self) -> f64 {
        self.sweep_step
    }

    /// The same checker with the footprint turned by `slip` on drives (see
    /// [`CollisionChecker::footprint_pose`]).
    pub fn with_slip(mut self, slip: Arc<SlipCurve>) -> Self {
        self.slip = Some(slip);
        self
    }

    /// The side-slip table drives are checked with, if any.
    pub fn slip(&self) -> Option<&SlipCurve> {
        self.slip.as_deref()
    }

    /// The same checker that also treats the map cells holding `obstacles` as blocked: the
    /// points are rasterised now into a [`PointOverlay`] holding exact clearances within
    /// [`POINT_REACH_EXTRA`] plus the footprint's circumscribed radius of every point (m). The
    /// static map is shared, not copied. Several checkers on one map share one overlay with
    /// [`CollisionChecker::with_overlay`] instead.
    pub fn with_obstacles(self, obstacles: Arc<PointObstacles>) -> Self {
        let reach = self.footprint.circumscribed_radius() + POINT_REACH_EXTRA;
        let overlay = Arc::new(PointOverlay::new(&self.map, obstacles, reach));
        Self {
            overlay: Some(overlay),
            ..self
        }
    }

    /// The same checker with sensor points already rasterised onto this checker's map;
    /// `None` when `overlay` was built on a map of another version.
    pub fn with_overlay(mut self, overlay: Arc<PointOverlay>) -> Option<Self> {
        if overlay.map_version() != self.map.version() {
            return None;
        }
        self.overlay = Some(overlay);
        Some(self)
    }

    /// [`CollisionChecker::with_overlay`] for an overlay the caller built on this checker's
    /// map.
    pub(crate) fn with_own_overlay(mut self, overlay: Arc<PointOverlay>) -> Self {
        debug_assert_eq!(overlay.map_version(), self.map.version());
        self.overlay = Some(overlay);
        self
    }

    /// The same checker without its sensor points.
    pub(crate) fn without_overlay(&self) -> Self {
        Self {
            overlay: None,
            ..self.clone()
        }
    }

    /// The sensor points rasterised onto the map, if any.
    pub fn overlay(&self) -> Option<&Arc<PointOverlay>> {
        self.overlay.as_ref()
    }

    /// [`CollisionChecker::clearance_at`] is within a cell diagonal of the true distance
    /// wherever it reads below this (m): everywhere without sensor points, else the
    /// overlay's reach (beyond it a reading may stay below the truth by more, never above).
    pub fn clearance_reach(&self) -> f64 {
        self.overlay.as_ref().map_or(f64::INFINITY, |o| o.reach())
    }

    /// The map.
    pub fn map(&self) -> &MapHandle {
        &self.map
    }

    /// The footprint.
    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// The sensor points, if any.
    pub fn obstacles(&self) -> Option<&Arc<PointObstacles>> {
        self.overlay.as_ref().map(|o| o.points())
    }

    /// True when `p` lies inside the grid's rectangle.
    pub fn in_bounds(&self, p: Point2) -> bool {
        self.map.grid().contains(p)
    }

    /// A lower bound (m) on the distance from world point `p` to the nearest obstacle
    /// (blocked cell square, a sensor point's cell, or the outside of the map); 0 inside an
    /// obstacle cell, outside the map or for a non-finite point. At most one cell diagonal
    /// below the truth wherever it reads below [`CollisionChecker::clearance_reach`].
    #[inline]
    pub fn clearance_at(&self, p: Point2) -> LowerBound {
        let field = self.map.clearance();
        LowerBound(match &self.overlay {
            None => field.clearance_at(p),
            Some(o) => o.clearance_at(field, p),
        })
    }

    /// True when the footprint at `pose` is collision-free (see the module docs for the exact
    /// guarantee). A non-finite pose is never free.
    #[inline]
    pub fn pose_free(&self, pose: Pose2) -> bool {
        self.pose_free_with_margin(pose, 0.0)
    }

    /// True when the footprint grown by `margin` (m, >= 0) on every side is free, with the
    /// same guarantee as [`CollisionChecker::pose_free`] for the grown rectangle. Non-finite
    /// input is never free; a negative margin counts as 0.
    #[inline]
    pub fn pose_free_with_margin(&self, pose: Pose2, margin: f64) -> bool {
        self.pose_free_with_margin_trig(pose, pose.yaw.sin_cos(), margin)
    }

    /// [`CollisionChecker::pose_free_with_margin`] given `(sin, cos)` of the pose's heading.
    #[inline]
    pub(crate) fn pose_free_with_margin_trig(&self, pose: Pose2, trig: Trig, margin: f64) -> bool {
        if !pose.is_finite() || !margin.is_finite() {
            return false;
        }
        let margin = margin.max(0.0);
        // The exact tests below are about the rectangle's own centre.
        let pose = self.footprint.centre_trig(pose, trig);
        let p = pose.position();
        let field = self.map.clearance();
        let upper = match &self.overlay {
            None => field.centre_distance_upper(p),
            Some(o) => o.centre_distance_upper(field, p),
        };
        let Some(upper) = upper else {
            return false;
        };
        let r_in = self.footprint.centred_inscribed_radius();
        if upper < r_in {
            // A blocked cell centre lies inside the inscribed circle.
            return false;
        }
        let hl = self.footprint.half_length() + margin;
        let hw = self.footprint.half_width() + margin;
        let r_out = hl.hypot(hw) + CONTACT_EPS;
        self.clearance_at(p).0 > r_out || !self.cells_hit(pose, trig, hl, hw)
    }

    /// A lower bound (m) on the distance from the footprint rectangle at `pose` to the
    /// nearest obstacle (blocked cell square, outside of the map, sensor point); 0 when the
    /// pose collides. Computed from [`CollisionChecker::clearance_at`] at points spaced at
    /// most one cell apart along the rectangle's boundary (where a free rectangle's nearest
    /// point always lies), minus half that spacing, so it is below the true distance by at
    /// most half a cell plus one cell diagonal. Costs about one lookup per cell of perimeter.
    pub fn pose_clearance(&self, pose: Pose2) -> LowerBound {
        let quick = self.quick_clearance(pose).0;
        if quick <= 0.0 && !self.pose_free(pose) {
            return LowerBound(0.0);
        }
        let (lowest, spacing) = self.boundary_clearance(pose, self.map.grid().resolution());
        LowerBound(quick.max(lowest - 0.5 * spacing).max(0.0))
    }

    /// The smallest [`CollisionChecker::clearance_at`] (m) over points on the footprint's
    /// boundary at `pose` spaced at most `max_spacing` (m) apart, and the spacing used (m).
    pub(crate) fn boundary_clearance(&self, pose: Pose2, max_spacing: f64) -> (f64, f64) {
        self.boundary_clearance_trig(pose, pose.yaw.sin_cos(), max_spacing)
    }

    /// [`CollisionChecker::boundary_clearance`] given `(sin, cos)` of the pose's heading.
    pub(crate) fn boundary_clearance_trig(
        &self,
        pose: Pose2,
        trig: Trig,
        max_spacing: f64,
    ) -> (f64, f64) {
        let c = self.footprint.corners_trig(pose, trig);
        let slack = self.map.clearance().lipschitz_slack();
        let mut lowest = c
            .iter()
            .fold(f64::INFINITY, |m, &q| m.min(self.clearance_at(q).0));
        let mut spacing: f64 = 0.0;
        // Corners run front-left, rear-left, rear-right, front-right.
        let (long, wide) = (self.footprint.length(), self.footprint.width());
        for (k, len) in [long, wide, long, wide].into_iter().enumerate() {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            // The tolerance keeps 0.8 / 0.1 at 8 pieces, not 9.
            let n = (len / max_spacing - 1e-9).ceil().max(1.0);
            let step = len / n;
            spacing = spacing.max(step);
            let mut t = 1.0;
            while t < n && lowest > 0.0 {
                let f = t / n;
                let q = Point2::new(a.x + f * (b.x - a.x), a.y + f * (b.y - a.y));
                let d = self.clearance_at(q).0;
                lowest = lowest.min(d);
                // Samples closer to q than `d - lowest - slack` cannot read below `lowest`
                // (the field is 1-Lipschitz up to `slack`), so the result is the same as
                // reading every sample.
                t += 1.0 + ((d - lowest - slack) / step).floor().max(0.0);
            }
        }
        (lowest, spacing)
    }

    /// A cheap lower bound (m) on the footprint's clearance, without the exact check: the
    /// best of the centre bound (centre clearance minus the circumscribed radius) and the
    /// disc-cover bound. Positive proves the pose free; <= 0 proves nothing (-inf for a
    /// non-finite pose). Used to skip ahead along motions.
    #[inline]
    pub fn quick_clearance(&self, pose: Pose2) -> LowerBound {
        self.quick_clearance_trig(pose, pose.yaw.sin_cos())
    }

    /// [`CollisionChecker::quick_clearance`] given `(sin, cos)` of the pose's heading.
    #[inline]
    pub(crate) fn quick_clearance_trig(&self, pose: Pose2, (s, c): Trig) -> LowerBound {
        if !pose.is_finite() {
            return LowerBound(f64::NEG_INFINITY);
        }
        // About the body origin: the discs give the tight bound, this one is the cheap one.
        let centre = self.clearance_at(pose.position()).0 - self.footprint.circumscribed_radius();
        let mut cover = f64::INFINITY;
        for d in self.footprint.cover() {
            let p = Point2::new(
                pose.x + c * d.offset_x - s * d.offset_y,
                pose.y + s * d.offset_x + c * d.offset_y,
            );
            cover = cover.min(self.clearance_at(p).0 - d.radius);
        }
        LowerBound(cover.max(centre))
    }

    /// Exact test of the rectangle with half sides `hl` x `hw` (m) centred at `pose` against blocked
    /// cells and sensor point cells (outside of the grid is blocked).
    fn cells_hit(&self, pose: Pose2, (s, co): Trig, hl: f64, hw: f64) -> bool {
        let grid = self.map.grid();
        let rows = self.map.blocked_rows();
        let res = grid.resolution();
        let o = grid.origin();
        let at = |x: f64, y: f64| Point2::new(pose.x + co * x - s * y, pose.y + s * x + co * y);
        let c = [at(hl, hw), at(-hl, hw), at(-hl, -hw), at(hl, -hw)];
        let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
        for q in &c {
            ymin = ymin.min(q.y);
            ymax = ymax.max(q.y);
        }
        // Multiplications by the inverses, not divisions, in the per-row loop.
        let inv_res = 1.0 / res;
        let slabs = Slabs::new(&c);
        let j0 = fast_floor((ymin - CONTACT_EPS - o.y) * inv_res) as i64;
        let j1 = fast_floor((ymax + CONTACT_EPS - o.y) * inv_res) as i64;
        for j in j0..=j1 {
            let y0 = o.y + j as f64 * res - CONTACT_EPS;
            let y1 = o.y + (j + 1) as f64 * res + CONTACT_EPS;
            let Some((xmin, xmax)) = slabs.extent(y0, y1) else {
                continue;
            };
            let i0 = fast_floor((xmin - CONTACT_EPS - o.x) * inv_res) as i64;
            let i1 = fast_floor((xmax + CONTACT_EPS - o.x) * inv_res) as i64;
            if rows.any_blocked(j, i0, i1)
                || self
                    .overlay
                    .as_ref()
                    .is_some_and(|o| o.any_blocked(j, i0, i1))
            {
                return true;
            }
        }
        false
    }
}

/// A convex quadrilateral cut into horizontal slabs: its edges with `1 / dy` kept, so each
/// slab costs multiplications only.
struct Slabs<'a> {
    poly: &'a [Point2; 4],
    /// `1 / (b.y - a.y)` of edge `k` from vertex `k` to `k + 1`; 0 for a horizontal edge.
    inverse_dy: [f64; 4],
}

impl<'a> Slabs<'a> {
    fn new(poly: &'a [Point2; 4]) -> Self {
        let mut inverse_dy = [0.0; 4];
        for (k, inv) in inverse_dy.iter_mut().enumerate() {
            let dy = poly[(k + 1) % 4].y - poly[k].y;
            if dy != 0.0 {
                *inv = 1.0 / dy;
            }
        }
        Self { poly, inverse_dy }
    }

    /// The x-extent of the polygon within the slab `y0 <= y <= y1`, or `None` if they do
    /// not meet. Exact up to round-off: the extremes of a convex polygon clipped to a slab
    /// lie at its vertices inside the slab or where its edges cross the slab's lines.
    #[inline]
    fn extent(&self, y0: f64, y1: f64) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..4 {
            let a = self.poly[k];
            let b = self.poly[(k + 1) % 4];
            if a.y >= y0 && a.y <= y1 {
                lo = lo.min(a.x);
                hi = hi.max(a.x);
            }
            let inv = self.inverse_dy[k];
            if inv != 0.0 {
                for y in [y0, y1] {
                    let t = (y - a.y) * inv;
                    if (0.0..=1.0).contains(&t) {
                        let x = a.x + t * (b.x - a.x);
                        lo = lo.min(x);
                        hi = hi.max(x);
                    }
                }
            }
        }
        (lo <= hi).then_some((lo, hi))
    }
}

//! Independent geometry for the map tests: separating-axis intersection and exact distances
//! between a rectangle and axis-aligned squares, brute-force references, and grids built cell
//! by cell.

use super::SplitMix64;
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{Cell, MapLimits, OccupancyGrid};

/// `pose` moved `ahead` metres along its heading: where an offset footprint's centre is.
pub fn shifted(pose: Pose2, ahead: f64) -> Pose2 {
    Pose2::new(
        pose.x + ahead * pose.yaw.cos(),
        pose.y + ahead * pose.yaw.sin(),
        pose.yaw,
    )
}

pub fn corners(pose: Pose2, length: f64, width: f64) -> [Point2; 4] {
    let (l, w) = (length / 2.0, width / 2.0);
    let (s, c) = pose.yaw.sin_cos();
    [(l, w), (-l, w), (-l, -w), (l, -w)]
        .map(|(bx, by)| Point2::new(pose.x + c * bx - s * by, pose.y + s * bx + c * by))
}

fn project(points: &[Point2], ax: f64, ay: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for p in points {
        let d = p.x * ax + p.y * ay;
        lo = lo.min(d);
        hi = hi.max(d);
    }
    (lo, hi)
}

/// Separating-axis test: do the closed rectangle and the closed square meet?
pub fn rect_meets_square(rect: &[Point2; 4], x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
    let sq = [
        Point2::new(x0, y0),
        Point2::new(x1, y0),
        Point2::new(x1, y1),
        Point2::new(x0, y1),
    ];
    let e1 = (rect[1].x - rect[0].x, rect[1].y - rect[0].y);
    let e2 = (rect[2].x - rect[1].x, rect[2].y - rect[1].y);
    for (ax, ay) in [(1.0, 0.0), (0.0, 1.0), (-e1.1, e1.0), (-e2.1, e2.0)] {
        let (a0, a1) = project(rect, ax, ay);
        let (b0, b1) = project(&sq, ax, ay);
        if a1 < b0 || b1 < a0 {
            return false;
        }
    }
    true
}

fn point_segment(p: Point2, a: Point2, b: Point2) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let t = (((p.x - a.x) * dx + (p.y - a.y) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
    p.distance(Point2::new(a.x + t * dx, a.y + t * dy))
}

/// Exact distance between two disjoint convex polygons (0 if they meet per SAT).
pub fn rect_square_distance(rect: &[Point2; 4], x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    if rect_meets_square(rect, x0, y0, x1, y1) {
        return 0.0;
    }
    let sq = [
        Point2::new(x0, y0),
        Point2::new(x1, y0),
        Point2::new(x1, y1),
        Point2::new(x0, y1),
    ];
    let mut best = f64::INFINITY;
    for k in 0..4 {
        for m in 0..4 {
            best = best.min(point_segment(rect[k], sq[m], sq[(m + 1) % 4]));
            best = best.min(point_segment(sq[k], rect[m], rect[(m + 1) % 4]));
        }
    }
    best
}

/// Brute force: does the footprint touch a blocked cell or leave the grid?
pub fn brute_collides(grid: &OccupancyGrid, pose: Pose2, length: f64, width: f64) -> bool {
    let rect = corners(pose, length, width);
    let o = grid.origin();
    let (ex, ey) = grid.extent();
    if rect
        .iter()
        .any(|c| c.x < o.x || c.y < o.y || c.x > o.x + ex || c.y > o.y + ey)
    {
        return true;
    }
    let r = grid.resolution();
    for j in 0..grid.height() {
        for i in 0..grid.width() {
            if grid.is_blocked(i as i64, j as i64) {
                let (x0, y0) = (o.x + i as f64 * r, o.y + j as f64 * r);
                if rect_meets_square(&rect, x0, y0, x0 + r, y0 + r) {
                    return true;
                }
            }
        }
    }
    false
}

/// Brute force: distance from the footprint to the nearest blocked square or the outside.
pub fn brute_distance(grid: &OccupancyGrid, pose: Pose2, length: f64, width: f64) -> f64 {
    let rect = corners(pose, length, width);
    let o = grid.origin();
    let (ex, ey) = grid.extent();
    let r = grid.resolution();
    // Distance to the outside: the smallest gap from a corner to the grid's edges.
    let mut best = f64::INFINITY;
    for c in &rect {
        best = best
            .min(c.x - o.x)
            .min(c.y - o.y)
            .min(o.x + ex - c.x)
            .min(o.y + ey - c.y);
    }
    for j in 0..grid.height() {
        for i in 0..grid.width() {
            if grid.is_blocked(i as i64, j as i64) {
                let (x0, y0) = (o.x + i as f64 * r, o.y + j as f64 * r);
                best = best.min(rect_square_distance(&rect, x0, y0, x0 + r, y0 + r));
            }
        }
    }
    best.max(0.0)
}

/// A `w` x `h` cell free grid at `res` (m per cell, origin at 0) with the listed cells
/// occupied.
pub fn grid_with(w: usize, h: usize, res: f64, occupied: &[(usize, usize)]) -> OccupancyGrid {
    let mut g = OccupancyGrid::filled(
        w,
        h,
        res,
        Pose2::default(),
        Cell::Free,
        MapLimits::default(),
    )
    .unwrap();
    for &(i, j) in occupied {
        g.set(i, j, Cell::Occupied);
    }
    g
}

/// A random grid with roughly `density` of cells occupied.
pub fn random_grid(
    rng: &mut SplitMix64,
    w: usize,
    h: usize,
    res: f64,
    density: f64,
) -> OccupancyGrid {
    let mut g = grid_with(w, h, res, &[]);
    for j in 0..h {
        for i in 0..w {
            if rng.uniform(0.0, 1.0) < density {
                g.set(i, j, Cell::Occupied);
            }
        }
    }
    g
}

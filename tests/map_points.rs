//! Sensor points rasterised onto the map (`PointOverlay`) against independent facts: a
//! brute-force reference in which every point's cell is an occupied cell of the grid, exact
//! distances to those cells, and plans with and without points that cannot matter.

mod support;

use std::f64::consts::PI;
use std::sync::Arc;
use std::time::Duration;
use support::geometry::*;
use support::plan::{planner, shipped};
use support::SplitMix64;
use trackplan::geometry::{Direction, Point2, Pose2, Shape};
use trackplan::map::{
    CollisionChecker, Footprint, MapHandle, OccupancyGrid, PointObstacles, PointOverlay,
};
use trackplan::plan::PlanRequest;

const L: f64 = 0.8;
const W: f64 = 0.6;
const RES: f64 = 0.05;

fn checker(map: &MapHandle) -> CollisionChecker {
    CollisionChecker::new(map.clone(), Footprint::new(L, W).unwrap())
}

/// A 4 m x 3 m map at 5 cm with a few random static blocks, and `n` random points on it
/// (some of them in blocked cells, some off the map).
fn scene(rng: &mut SplitMix64, n: usize) -> (OccupancyGrid, Vec<Point2>) {
    let grid = random_grid(rng, 80, 60, RES, 0.002);
    let points = (0..n)
        .map(|_| Point2::new(rng.uniform(-0.2, 4.2), rng.uniform(-0.2, 3.2)))
        .collect();
    (grid, points)
}

/// The grid with every point's cell occupied: the reference the overlay must agree with.
fn with_point_cells(grid: &OccupancyGrid, points: &[Point2]) -> OccupancyGrid {
    let mut g = grid.clone();
    for p in points {
        let (i, j) = ((p.x / RES).floor(), (p.y / RES).floor());
        if i >= 0.0 && j >= 0.0 {
            g.set(i as usize, j as usize, trackplan::map::Cell::Occupied);
        }
    }
    g
}

/// Distance (m) from `p` to the nearest blocked square of `grid` or its outside.
fn point_distance(grid: &OccupancyGrid, p: Point2) -> f64 {
    let (ex, ey) = grid.extent();
    let mut best = p.x.min(p.y).min(ex - p.x).min(ey - p.y);
    for j in 0..grid.height() as i64 {
        for i in 0..grid.width() as i64 {
            if grid.is_blocked(i, j) {
                let (x0, y0) = (i as f64 * RES, j as f64 * RES);
                let q = Point2::new(p.x.clamp(x0, x0 + RES), p.y.clamp(y0, y0 + RES));
                best = best.min(p.distance(q));
            }
        }
    }
    best.max(0.0)
}

#[test]
fn with_a_full_reach_every_answer_is_the_answer_on_the_grid_with_the_point_cells() {
    let mut rng = SplitMix64::new(11);
    for _ in 0..6 {
        let (grid, points) = scene(&mut rng, 40);
        let reference = checker(&MapHandle::new(with_point_cells(&grid, &points)));
        let map = MapHandle::new(grid);
        let cloud = Arc::new(PointObstacles::new(&points).unwrap());
        // A reach beyond the map's diagonal: the overlay holds the whole map's distances.
        let overlay = Arc::new(PointOverlay::new(&map, cloud, 10.0));
        let c = checker(&map).with_overlay(overlay).unwrap();
        for _ in 0..300 {
            let pose = Pose2::new(
                rng.uniform(0.0, 4.0),
                rng.uniform(0.0, 3.0),
                rng.uniform(-PI, PI),
            );
            assert_eq!(c.pose_free(pose), reference.pose_free(pose), "{pose:?}");
            let p = pose.position();
            assert!((c.clearance_at(p).0 - reference.clearance_at(p).0).abs() < 1e-6);
            let (a, b) = (c.pose_clearance(pose).0, reference.pose_clearance(pose).0);
            assert!((a - b).abs() < 1e-6, "{pose:?}: {a} vs {b}");
            let shape = Shape::arc(0.6, rng.uniform(-1.0, 1.0), Direction::Forward);
            assert_eq!(
                c.motion_free(pose, &shape),
                reference.motion_free(pose, &shape)
            );
        }
    }
}

#[test]
fn collisions_and_clearances_agree_with_brute_force_at_any_reach() {
    let mut rng = SplitMix64::new(12);
    let mut free = 0;
    for reach in [0.0, 0.3, 1.0] {
        let (grid, points) = scene(&mut rng, 25);
        let blocked = with_point_cells(&grid, &points);
        let map = MapHandle::new(grid);
        let cloud = Arc::new(PointObstacles::new(&points).unwrap());
        let c = checker(&map)
            .with_overlay(Arc::new(PointOverlay::new(&map, cloud, reach)))
            .unwrap();
        let diagonal = RES * 2f64.sqrt();
        for _ in 0..150 {
            let pose = Pose2::new(
                rng.uniform(0.3, 3.7),
                rng.uniform(0.3, 2.7),
                rng.uniform(-PI, PI),
            );
            let collides = brute_collides(&blocked, pose, L, W);
            assert_eq!(c.pose_free(pose), !collides, "{pose:?}");
            let p = pose.position();
            let (got, truth) = (c.clearance_at(p).0, point_distance(&blocked, p));
            assert!(got <= truth + 1e-9, "{p:?}: {got} above {truth}");
            assert!(
                got >= truth - diagonal - 1e-6 || got >= c.clearance_reach(),
                "{p:?}: {got} vs {truth}"
            );
            if collides {
                continue;
            }
            free += 1;
            let exact = brute_distance(&blocked, pose, L, W);
            let lower = c.pose_clearance(pose).0;
            assert!(lower <= exact + 1e-9, "{pose:?}: {lower} above {exact}");
            let e = c.exact_clearance(pose, 10.0).0;
            assert!((e - exact).abs() < 1e-9, "{pose:?}: exact {e} vs {exact}");
        }
    }
    assert!(free > 40, "{free} free poses");
}

#[test]
fn points_off_the_map_or_in_blocked_cells_are_dropped() {
    let mut grid = grid_with(80, 60, RES, &[(10, 10)]);
    grid.set(11, 10, trackplan::map::Cell::Unknown);
    let map = MapHandle::new(grid);
    let points = [
        Point2::new(-0.01, 1.0),
        Point2::new(4.0, 1.0), // the far edge belongs to the outside
        Point2::new(2.0, 3.5),
        Point2::new(1e6, -1e6),
        Point2::new(0.52, 0.51),  // cell (10, 10), occupied
        Point2::new(0.57, 0.51),  // cell (11, 10), unknown (blocked)
        Point2::new(1.02, 1.02),  // cell (20, 20): kept
        Point2::new(1.04, 1.001), // the same cell again
    ];
    let overlay = PointOverlay::new(&map, Arc::new(PointObstacles::new(&points).unwrap()), 1.0);
    assert_eq!(overlay.kept(), 2);
    assert_eq!(overlay.blocked_cells(), 1);
    assert!(overlay.is_blocked(20, 20) && !overlay.is_blocked(10, 10));
    let off = [Point2::new(-5.0, 1.0), Point2::new(0.51, 0.51)];
    let overlay = PointOverlay::new(&map, Arc::new(PointObstacles::new(&off).unwrap()), 1.0);
    assert!(overlay.is_empty());
    assert_eq!(overlay.heap_bytes(), 0);
}

#[test]
fn the_overlay_holds_only_the_neighbourhood_of_clustered_points() {
    let map = shipped("warehouse");
    let points: Vec<Point2> = (0..100_000)
        .map(|k| {
            Point2::new(
                10.0 + 1e-5 * (k % 100) as f64,
                10.0 + 1e-5 * (k / 1000) as f64,
            )
        })
        .collect();
    let reach = 1.5;
    let overlay = PointOverlay::new(&map, Arc::new(PointObstacles::new(&points).unwrap()), reach);
    assert_eq!(overlay.kept(), 100_000);
    assert_eq!(overlay.blocked_cells(), 1);
    // The box of cells within the reach (plus a cell) of the one point cell, 4 bytes each.
    let side = 2 * ((reach / RES).ceil() as usize + 1) + 1;
    assert!(
        overlay.heap_bytes() <= side * side * 4 + 8,
        "{}",
        overlay.heap_bytes()
    );
}

fn readme_request() -> PlanRequest {
    PlanRequest::new(Pose2::new(2.0, 3.0, PI / 2.0), Pose2::new(20.0, 16.0, 0.0))
}

#[test]
fn points_off_the_map_change_nothing_in_a_plan() {
    let map = shipped("warehouse");
    let req = readme_request();
    let without = planner().plan(&map, None, &req).unwrap();
    let far: Vec<Point2> = (0..100_000)
        .map(|i| Point2::new(1000.0 + i as f64 * 1e-3, 1000.0))
        .collect();
    let points = Arc::new(PointObstacles::new(&far).unwrap());
    let with = planner().plan(&map, Some(points), &req).unwrap();
    assert_eq!(with.stats.expansions, without.stats.expansions);
    assert_eq!(with.segments.len(), without.segments.len());
    assert!((with.stats.length - without.stats.length).abs() < 1e-9);
}

#[test]
fn a_hundred_thousand_points_plan_within_the_budget_with_the_same_search() {
    let map = shipped("warehouse");
    let req = readme_request();
    assert_eq!(req.time_budget, Duration::from_secs(1));
    let without = planner().plan(&map, None, &req).unwrap();
    // (10, 10) is free floor away from the route: the points block one cell there.
    let near = vec![Point2::new(10.0, 10.0); 100_000];
    let points = Arc::new(PointObstacles::new(&near).unwrap());
    let began = std::time::Instant::now();
    let with = planner().plan(&map, Some(points), &req).unwrap();
    let wall = began.elapsed();
    assert_eq!(with.stats.expansions, without.stats.expansions);
    assert_eq!(with.stats.min_clearance, without.stats.min_clearance);
    // The budget plus the pipeline's documented slack of about a millisecond, generously.
    assert!(wall < Duration::from_millis(1100), "{wall:?}");
}

#[test]
fn the_heuristic_grid_with_points_keeps_every_free_disc_passable() {
    use trackplan::plan::obstacle_heuristic::PassableGrid;
    let mut rng = SplitMix64::new(13);
    let radius = 0.3;
    let (mut free, mut blocked_cells) = (0, 0);
    for _ in 0..4 {
        let (grid, points) = scene(&mut rng, 60);
        let reference = with_point_cells(&grid, &points);
        let map = MapHandle::new(grid);
        let cloud = Arc::new(PointObstacles::new(&points).unwrap());
        let overlay = Arc::new(PointOverlay::new(&map, cloud, 1.0));
        let base = Arc::new(PassableGrid::new(&map, 0.2, radius));
        let with = base.with_overlay(overlay);
        for _ in 0..400 {
            let p = Point2::new(rng.uniform(0.0, 4.0), rng.uniform(0.0, 3.0));
            let index = with.index_of(p).unwrap();
            // The relaxation: where the disc fits (brute force over every cell), its cell is
            // passable.
            if point_distance(&reference, p) >= radius {
                free += 1;
                assert!(with.is_passable(index), "{p:?}");
            }
            // And the points do close cells the map alone leaves open.
            blocked_cells += usize::from(base.is_passable(index) && !with.is_passable(index));
        }
    }
    assert!(free > 200 && blocked_cells > 20, "{free} {blocked_cells}");
}

//! Single-pose footprint checks against independent geometry (separating axes, exact
//! polygon distances) on hand-made and random maps.

mod support;

use std::f64::consts::PI;
use std::sync::Arc;
use support::geometry::*;
use support::SplitMix64;
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{CollisionChecker, Footprint, MapHandle, PointObstacles};

const L: f64 = 0.8;
const W: f64 = 0.6;

fn checker(grid: trackplan::map::OccupancyGrid) -> CollisionChecker {
    CollisionChecker::new(MapHandle::new(grid), Footprint::new(L, W).unwrap())
}

/// Along the ray from the obstacle square's centre at `bearing`, the distance where the
/// footprint (heading `yaw`) first stops touching the square, by bisection on SAT.
fn touching_distance(sq: (f64, f64, f64, f64), bearing: f64, yaw: f64) -> f64 {
    let (cx, cy) = ((sq.0 + sq.2) / 2.0, (sq.1 + sq.3) / 2.0);
    let meets = |d: f64| {
        let pose = Pose2::new(cx + d * bearing.cos(), cy + d * bearing.sin(), yaw);
        rect_meets_square(&corners(pose, L, W), sq.0, sq.1, sq.2, sq.3)
    };
    let (mut lo, mut hi) = (0.0, 2.0);
    assert!(meets(lo) && !meets(hi));
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if meets(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
fn single_cell_just_touching_collides_and_just_missing_is_free() {
    // One occupied cell [2.0, 2.1]^2 in a 4 m x 4 m map at 0.1 m.
    let c = checker(grid_with(40, 40, 0.1, &[(20, 20)]));
    let sq = (2.0, 2.0, 2.1, 2.1);
    let (cx, cy) = (2.05, 2.05);
    for yaw in [0.0, 0.3, PI / 4.0, 1.2, PI / 2.0, 2.5, -0.7, PI] {
        for bearing in [0.0, 0.5, PI / 2.0, 2.0, PI, -2.2, -PI / 2.0, -0.25] {
            let d = touching_distance(sq, bearing, yaw);
            let at = |dd: f64| Pose2::new(cx + dd * bearing.cos(), cy + dd * bearing.sin(), yaw);
            assert!(
                !c.pose_free(at(d - 1e-6)),
                "touching: yaw {yaw} bearing {bearing}"
            );
            assert!(
                c.pose_free(at(d + 1e-6)),
                "missing: yaw {yaw} bearing {bearing}"
            );
            assert!(
                !c.pose_free(at(0.5 * d)),
                "overlapping: yaw {yaw} bearing {bearing}"
            );
        }
    }
}

#[test]
fn matches_brute_force_on_random_maps() {
    let mut rng = SplitMix64::new(7);
    let mut disagreements = 0;
    for trial in 0..20 {
        let grid = random_grid(&mut rng, 40, 30, 0.1, 0.01 + 0.002 * trial as f64);
        let c = checker(grid.clone());
        for _ in 0..300 {
            let pose = Pose2::new(
                rng.uniform(-0.2, 4.2),
                rng.uniform(-0.2, 3.2),
                rng.uniform(-PI, PI),
            );
            if c.pose_free(pose) == brute_collides(&grid, pose, L, W) {
                disagreements += 1;
            }
        }
    }
    assert_eq!(disagreements, 0);
}

#[test]
fn leaving_the_map_collides() {
    let c = checker(grid_with(40, 40, 0.1, &[]));
    // Centre inside, front corners 1 mm past the left edge (x = 0) when facing -x.
    assert!(!c.pose_free(Pose2::new(0.399, 2.0, PI)));
    assert!(c.pose_free(Pose2::new(0.401, 2.0, PI)));
    assert!(!c.pose_free(Pose2::new(-1.0, 2.0, 0.0)));
    assert!(!c.pose_free(Pose2::new(2.0, 3.75, PI / 2.0)));
    assert!(!c.in_bounds(Point2::new(4.01, 1.0)));
    assert!(c.in_bounds(Point2::new(3.99, 1.0)));
    assert!(!c.in_bounds(Point2::new(f64::NAN, 1.0)));
}

#[test]
fn non_finite_poses_are_never_free() {
    let c = checker(grid_with(40, 40, 0.1, &[]));
    assert!(!c.pose_free(Pose2::new(f64::NAN, 2.0, 0.0)));
    assert!(!c.pose_free(Pose2::new(2.0, 2.0, f64::INFINITY)));
    assert_eq!(c.pose_clearance(Pose2::new(f64::NAN, 2.0, 0.0)).0, 0.0);
    assert_eq!(c.clearance_at(Point2::new(f64::NAN, 1.0)).0, 0.0);
}

#[test]
fn pose_clearance_is_a_tight_lower_bound() {
    let mut rng = SplitMix64::new(11);
    let res = 0.1;
    let slack = 0.5 * res + res * 2f64.sqrt() + 1e-9;
    for _ in 0..10 {
        let grid = random_grid(&mut rng, 40, 30, res, 0.01);
        let c = checker(grid.clone());
        for _ in 0..100 {
            let pose = Pose2::new(
                rng.uniform(0.0, 4.0),
                rng.uniform(0.0, 3.0),
                rng.uniform(-PI, PI),
            );
            let got = c.pose_clearance(pose).0;
            let truth = brute_distance(&grid, pose, L, W);
            let collides = brute_collides(&grid, pose, L, W);
            if collides {
                assert_eq!(got, 0.0);
            } else {
                assert!(got <= truth + 1e-9, "{got} > true {truth} at {pose:?}");
                assert!(
                    got >= truth - slack,
                    "{got} far below true {truth} at {pose:?}"
                );
            }
        }
    }
}

#[test]
fn clearance_at_never_overstates_the_distance_to_a_blocked_square() {
    let mut rng = SplitMix64::new(3);
    let grid = random_grid(&mut rng, 30, 30, 0.1, 0.03);
    let c = checker(grid.clone());
    for _ in 0..2000 {
        let p = Point2::new(rng.uniform(0.0, 3.0), rng.uniform(0.0, 3.0));
        let mut truth = p.x.min(p.y).min(3.0 - p.x).min(3.0 - p.y);
        for j in 0..30 {
            for i in 0..30 {
                if grid.is_blocked(i, j) {
                    let (x0, y0) = (i as f64 * 0.1, j as f64 * 0.1);
                    let dx = (x0 - p.x).max(p.x - x0 - 0.1).max(0.0);
                    let dy = (y0 - p.y).max(p.y - y0 - 0.1).max(0.0);
                    truth = truth.min(dx.hypot(dy));
                }
            }
        }
        let got = c.clearance_at(p).0;
        assert!(got <= truth + 1e-9 && got >= truth - 0.1 * 2f64.sqrt() - 1e-9);
    }
}

#[test]
fn point_obstacles_block_their_cells_without_touching_the_map() {
    let map = MapHandle::new(grid_with(40, 40, 0.1, &[]));
    let base = support::default_checker(&map);
    let pose = Pose2::new(2.0, 2.0, PI / 6.0);
    assert!(base.pose_free(pose));
    // A point 1 mm inside the front-left corner, and one 0.2 m out along the diagonal: its
    // 0.1 m cell stays clear of the footprint (a cell diagonal is 0.141 m).
    let inside = pose.transform_point(0.399, 0.299);
    let outside = pose.transform_point(0.4 + 0.2 * 0.8, 0.3 + 0.2 * 0.6);
    let with_in = base
        .clone()
        .with_obstacles(Arc::new(PointObstacles::new(&[inside]).unwrap()));
    let with_out = base
        .clone()
        .with_obstacles(Arc::new(PointObstacles::new(&[outside]).unwrap()));
    assert!(!with_in.pose_free(pose));
    assert!(with_out.pose_free(pose));
    assert_eq!(with_in.pose_clearance(pose).0, 0.0);
    // The clearance is a lower bound on the distance to the point's cell, at most half a
    // cell plus a cell diagonal below it.
    let cell = |p: Point2| {
        let (x0, y0) = ((p.x / 0.1).floor() * 0.1, (p.y / 0.1).floor() * 0.1);
        (x0, y0, x0 + 0.1, y0 + 0.1)
    };
    let sq = cell(outside);
    let exact = rect_square_distance(&corners(pose, L, W), sq.0, sq.1, sq.2, sq.3);
    let cl = with_out.pose_clearance(pose).0;
    assert!(exact > 0.0 && cl > 0.0, "{exact} {cl}");
    assert!(
        cl <= exact + 1e-9 && cl >= exact - 0.05 - 0.1 * 2f64.sqrt(),
        "{cl} {exact}"
    );
    assert!((with_out.exact_clearance(pose, 10.0).0 - exact).abs() < 1e-9);
    // The static map is untouched and shared.
    assert!(base.pose_free(pose));
    assert!(with_in.map().ptr_eq(&map));
    let far = Point2::new(0.5, 3.5);
    let sq = cell(inside);
    let to_cell = Point2::new(far.x.clamp(sq.0, sq.2), far.y.clamp(sq.1, sq.3)).distance(far);
    let expected = map.clearance().clearance_at(far).min(to_cell);
    let got = with_in.clearance_at(far).0;
    assert!(
        got <= expected + 1e-9 && got >= expected - 0.1 * 2f64.sqrt(),
        "{got} {expected}"
    );
}

#[test]
fn many_points_match_brute_force_on_their_cells() {
    let mut rng = SplitMix64::new(5);
    let pts: Vec<Point2> = (0..30)
        .map(|_| Point2::new(rng.uniform(0.0, 4.0), rng.uniform(0.0, 4.0)))
        .collect();
    let cells: Vec<(usize, usize)> = pts
        .iter()
        .map(|p| ((p.x / 0.1) as usize, (p.y / 0.1) as usize))
        .collect();
    let blocked = grid_with(40, 40, 0.1, &cells);
    let c = checker(grid_with(40, 40, 0.1, &[]))
        .with_obstacles(Arc::new(PointObstacles::new(&pts).unwrap()));
    let mut free = 0;
    for _ in 0..500 {
        let pose = Pose2::new(
            rng.uniform(0.5, 3.5),
            rng.uniform(0.5, 3.5),
            rng.uniform(-PI, PI),
        );
        let want = !brute_collides(&blocked, pose, L, W);
        assert_eq!(c.pose_free(pose), want, "{pose:?}");
        free += usize::from(want);
    }
    assert!(
        free > 50 && free < 450,
        "{free} of 500 free: both answers are exercised"
    );
}

#[test]
fn non_finite_points_are_rejected() {
    let err =
        PointObstacles::new(&[Point2::new(1.0, 1.0), Point2::new(f64::NAN, 0.0)]).unwrap_err();
    assert!(err.to_string().contains("point 1"), "{err}");
    assert!(PointObstacles::new(&[Point2::new(1e300, 0.0)]).is_err());
    assert!(PointObstacles::new(&[]).unwrap().is_empty());
}

#[test]
fn unknown_cells_block_unless_the_grid_says_otherwise() {
    let mut g = grid_with(40, 40, 0.1, &[]);
    g.set(20, 20, trackplan::map::Cell::Unknown);
    let pose = Pose2::new(2.05, 2.05, 0.0);
    assert!(!checker(g.clone()).pose_free(pose));
    assert!(checker(g.with_unknown_is_free(true)).pose_free(pose));
}

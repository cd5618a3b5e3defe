//! Swept checks: thin walls that end poses alone would miss, and brute-force dense sweeps.

mod support;

use std::f64::consts::PI;
use std::sync::Arc;
use support::geometry::*;
use support::SplitMix64;
use trackplan::geometry::{angle_diff, Direction, Point2, Pose2, Shape};
use trackplan::map::{CollisionChecker, Footprint, MapHandle, OccupancyGrid, PointObstacles};

const L: f64 = 0.8;
const W: f64 = 0.6;

fn checker(grid: OccupancyGrid) -> CollisionChecker {
    CollisionChecker::new(MapHandle::new(grid), Footprint::new(L, W).unwrap())
}

/// A 5 m x 2 m map at 0.05 m with a one-cell-thick wall at x in [2.5, 2.55], full height.
fn wall_map() -> OccupancyGrid {
    let cells: Vec<(usize, usize)> = (0..40).map(|j| (50, j)).collect();
    grid_with(100, 40, 0.05, &cells)
}

/// A drive of signed `length` (m, negative backs up) along `curvature` (1/m).
fn arc(curvature: f64, length: f64) -> Shape {
    Shape::arc(length.abs(), curvature, Direction::of(length))
}

#[test]
fn straight_motion_through_a_thin_wall_collides_though_both_ends_are_free() {
    let c = checker(wall_map());
    let (a, b) = (Pose2::new(1.0, 1.0, 0.0), Pose2::new(4.0, 1.0, 0.0));
    assert!(c.pose_free(a) && c.pose_free(b));
    assert!(!c.arc_free(a, 0.0, 3.0));
    assert!(!c.arc_free(b, 0.0, -3.0), "reverse");
    // Stopping 2 cm short of the wall is free; 1 cm into it is not. 1 cm short is within
    // the documented quarter-cell (1.25 cm) sweep margin: rejected though the end pose is free.
    assert!(c.arc_free(a, 0.0, 1.08));
    assert!(!c.arc_free(a, 0.0, 1.11));
    assert!(c.pose_free(Pose2::new(2.09, 1.0, 0.0)) && !c.arc_free(a, 0.0, 1.09));
    // Without the wall the same motion is free.
    assert!(checker(grid_with(100, 40, 0.05, &[])).arc_free(a, 0.0, 3.0));
}

#[test]
fn arc_through_a_thin_wall_collides_though_both_ends_are_free() {
    // Half circle of radius 1.5 m from (1, 3) heading +x to (1, 6) heading -x; its apex is
    // (2.5, 4.5). A one-cell horizontal wall at y in [4.5, 4.55], x in [2.0, 3.2].
    let cells: Vec<(usize, usize)> = (40..64).map(|i| (i, 90)).collect();
    let c = checker(grid_with(120, 140, 0.05, &cells));
    let start = Pose2::new(1.0, 3.0, 0.0);
    let m = arc(1.0 / 1.5, PI * 1.5);
    let end = m.pose_at(start, m.extent());
    assert!((end.x - 1.0).abs() < 1e-9 && (end.y - 6.0).abs() < 1e-9);
    assert!(c.pose_free(start) && c.pose_free(end));
    assert!(!c.motion_free(start, &m));
    assert!(checker(grid_with(120, 140, 0.05, &[])).motion_free(start, &m));
}

#[test]
fn pivot_past_an_obstacle_collides_though_both_headings_are_free() {
    // Obstacle square [3.00, 3.02] x [3.46, 3.48], 0.46-0.48 m from the centre (3, 3): outside
    // the footprint at yaw 0 and yaw pi/2, inside it near yaw 55 degrees where a corner passes.
    let c = checker(grid_with(300, 300, 0.02, &[(150, 173)]));
    let pose = Pose2::new(3.0, 3.0, 0.0);
    let end = Pose2::new(3.0, 3.0, PI / 2.0);
    assert!(c.pose_free(pose) && c.pose_free(end));
    let mid = Pose2::new(3.0, 3.0, 55f64.to_radians());
    assert!(brute_collides(c.map().grid(), mid, L, W) && !c.pose_free(mid));
    assert!(!c.pivot_free(pose, PI / 2.0));
    assert!(!c.pivot_free(end, -PI / 2.0));
    assert!(c.pivot_free(pose, 0.5));
    // Many full turns sweep nothing new and terminate.
    assert!(!c.pivot_free(pose, 1e9));
}

#[test]
fn point_obstacles_are_included_in_swept_checks() {
    let open = checker(grid_with(100, 40, 0.05, &[]));
    let pts = Arc::new(PointObstacles::new(&[Point2::new(2.5, 1.25)]).unwrap());
    let c = open.clone().with_obstacles(pts);
    let a = Pose2::new(1.0, 1.0, 0.0);
    assert!(open.arc_free(a, 0.0, 3.0));
    assert!(!c.arc_free(a, 0.0, 3.0));
    // A pivot at (2.5, 1.0): the point 0.25 m to the left is inside the inscribed circle.
    assert!(!c.pivot_free(Pose2::new(2.5, 1.0, 0.0), 0.1));
}

#[test]
fn swept_checks_never_say_free_when_a_dense_sweep_collides() {
    let mut rng = SplitMix64::new(99);
    let mut free_count = 0;
    for _ in 0..15 {
        let grid = random_grid(&mut rng, 80, 80, 0.05, 0.004);
        let c = checker(grid.clone());
        for _ in 0..40 {
            let start = Pose2::new(
                rng.uniform(0.6, 3.4),
                rng.uniform(0.6, 3.4),
                rng.uniform(-PI, PI),
            );
            let m = if rng.uniform(0.0, 1.0) < 0.3 {
                Shape::Pivot {
                    angle: rng.uniform(-3.0, 3.0),
                }
            } else {
                arc(rng.uniform(-2.0, 2.0), rng.uniform(-1.5, 1.5))
            };
            let fast = c.motion_free(start, &m);
            // Dense brute force: corners move at most 2 mm between samples.
            let n = 2000;
            let dense_hit = (0..=n).any(|k| {
                let u = m.extent() * k as f64 / n as f64;
                brute_collides(&grid, m.pose_at(start, u), L, W)
            });
            if fast {
                free_count += 1;
                assert!(
                    !dense_hit,
                    "{m:?} reported free but a dense sample collides"
                );
            }
        }
    }
    assert!(
        free_count > 50,
        "too few free motions ({free_count}) to mean anything"
    );
}

#[test]
fn min_clearance_along_a_motion_matches_the_geometry() {
    // 5 m x 2 m empty map; centre line y = 1: sides 0.7 m from the edges; from x = 1 to 4
    // the rear starts and the front ends 0.6 m from the left / right edges.
    let c = checker(grid_with(100, 40, 0.05, &[]));
    let start = Pose2::new(1.0, 1.0, 0.0);
    let m = arc(0.0, 3.0);
    let got = c.motion_min_clearance(start, &m).0;
    assert!(
        got <= 0.6 + 1e-9 && got >= 0.6 - 0.025 - 0.05 * 2f64.sqrt() - 1e-5,
        "{got}"
    );
    let blocked = checker(wall_map());
    assert_eq!(blocked.motion_min_clearance(start, &m).0, 0.0);
}

#[test]
fn non_finite_or_runaway_motions_are_not_free() {
    let c = checker(grid_with(100, 40, 0.05, &[]));
    let a = Pose2::new(1.0, 1.0, 0.0);
    assert!(!c.arc_free(a, f64::NAN, 1.0));
    assert!(!c.arc_free(a, 0.0, f64::INFINITY));
    assert!(!c.arc_free(a, 0.0, 1e12), "leaves the map");
    assert!(!c.pivot_free(a, f64::NAN));
    assert_eq!(
        c.motion_min_clearance(a, &Shape::Pivot { angle: f64::NAN })
            .0,
        0.0
    );
}

#[test]
fn arc_poses_lie_on_the_turning_circle() {
    let start = Pose2::new(1.0, -2.0, 0.7);
    for k in [-2.0, -0.5, 1e-12, 0.3, 1.5] {
        // Centre of the turning circle: radius 1/k to the left of the heading.
        let (cx, cy) = (start.x - start.yaw.sin() / k, start.y + start.yaw.cos() / k);
        for s in [-3.0, -0.4, 0.0, 0.25, 2.0] {
            let p = arc(k, s).pose_at(start, s.abs());
            let yaw = start.yaw + k * s;
            if k.abs() > 1e-6 {
                let r = ((p.x - cx).powi(2) + (p.y - cy).powi(2)).sqrt();
                assert!((r - 1.0 / k.abs()).abs() < 1e-9, "k {k} s {s}: r {r}");
                // The heading is tangent: the centre lies to the left of it at distance 1/k.
                assert!(
                    (p.x - yaw.sin() / k - cx).abs() < 1e-9
                        && (p.y + yaw.cos() / k - cy).abs() < 1e-9
                );
            } else {
                assert!((p.x - (start.x + s * start.yaw.cos())).abs() < 1e-9);
                assert!((p.y - (start.y + s * start.yaw.sin())).abs() < 1e-9);
            }
            assert!(angle_diff(p.yaw, yaw).abs() < 1e-12);
        }
    }
}

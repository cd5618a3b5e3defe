//! A footprint whose centre is off the body origin: single-pose checks against brute force
//! on the shifted rectangle, swept checks against dense sampling, and the radii and speeds
//! about the origin against their closed forms.

mod support;

use std::f64::consts::{PI, TAU};
use support::geometry::*;
use support::SplitMix64;
use trackplan::geometry::{Point2, Pose2, Shape};
use trackplan::map::{CollisionChecker, Footprint, FootprintError, MapHandle};

const L: f64 = 0.8;
const W: f64 = 0.6;
const OFFSET: f64 = 0.25;

fn offset_footprint(offset: f64) -> Footprint {
    Footprint::new(L, W).unwrap().with_offset(offset).unwrap()
}

#[test]
fn single_pose_checks_are_those_of_the_shifted_rectangle() {
    let mut rng = SplitMix64::new(41);
    let mut checked = (0, 0);
    for trial in 0..12 {
        let grid = random_grid(&mut rng, 60, 50, 0.1, 0.002 + 0.001 * trial as f64);
        let offset = if trial % 2 == 0 { OFFSET } else { -0.4 };
        let c = CollisionChecker::new(MapHandle::new(grid.clone()), offset_footprint(offset));
        for _ in 0..200 {
            let pose = Pose2::new(
                rng.uniform(0.2, 5.8),
                rng.uniform(0.2, 4.8),
                rng.uniform(-PI, PI),
            );
            let centre = shifted(pose, offset);
            let hit = brute_collides(&grid, centre, L, W);
            assert_eq!(c.pose_free(pose), !hit, "{pose:?} offset {offset}");
            if hit {
                checked.1 += 1;
                continue;
            }
            checked.0 += 1;
            let truth = brute_distance(&grid, centre, L, W);
            let exact = c.exact_clearance(pose, 10.0).0;
            assert!((exact - truth).abs() < 1e-9, "{exact} vs {truth}");
            let lower = c.pose_clearance(pose).0;
            let quick = c.quick_clearance(pose).0;
            assert!(lower <= truth + 1e-9 && quick <= truth + 1e-9);
            // pose_clearance: at most half a cell plus a cell diagonal below the truth.
            assert!(
                lower >= truth - 0.05 - 0.1 * 2f64.sqrt() - 1e-9,
                "{lower} vs {truth}"
            );
        }
    }
    assert!(checked.0 > 300 && checked.1 > 300, "{checked:?}");
}

/// Every pose along `shape` from `start`, `step` (m or rad) apart, brute-force free.
fn densely_free(
    grid: &trackplan::map::OccupancyGrid,
    start: Pose2,
    shape: &Shape,
    offset: f64,
) -> bool {
    let n = (shape.extent() / 0.002).ceil().max(1.0) as usize;
    (0..=n).all(|k| {
        let pose = shape.pose_at(start, shape.extent() * k as f64 / n as f64);
        !brute_collides(grid, shifted(pose, offset), L, W)
    })
}

#[test]
fn accepted_sweeps_are_free_at_every_dense_pose() {
    let mut rng = SplitMix64::new(8);
    let mut accepted = 0;
    for trial in 0..6 {
        let grid = random_grid(&mut rng, 50, 50, 0.1, 0.004 + 0.002 * trial as f64);
        let c = CollisionChecker::new(MapHandle::new(grid.clone()), offset_footprint(OFFSET));
        for _ in 0..60 {
            let start = Pose2::new(
                rng.uniform(1.0, 4.0),
                rng.uniform(1.0, 4.0),
                rng.uniform(-PI, PI),
            );
            let shape = if rng.uniform(0.0, 1.0) < 0.4 {
                Shape::Pivot {
                    angle: rng.uniform(-PI, PI),
                }
            } else {
                Shape::arc(
                    rng.uniform(0.1, 1.5),
                    rng.uniform(-2.0, 2.0),
                    trackplan::geometry::Direction::Forward,
                )
            };
            if c.motion_free(start, &shape) {
                accepted += 1;
                assert!(
                    densely_free(&grid, start, &shape, OFFSET),
                    "{start:?} {shape:?}"
                );
            }
        }
    }
    assert!(accepted > 60, "{accepted}");
}

#[test]
fn a_pivot_sweeps_the_circle_about_the_body_origin() {
    // One blocked cell 0.58 m from the origin: outside the centred footprint's circle
    // (radius 0.5 m) and inside the offset one's (hypot(0.65, 0.3) = 0.716 m).
    let grid = grid_with(60, 60, 0.1, &[(35, 30)]);
    let origin = Pose2::new(2.92, 3.05, 0.0);
    let centred = CollisionChecker::new(MapHandle::new(grid.clone()), offset_footprint(0.0));
    let offset = CollisionChecker::new(MapHandle::new(grid.clone()), offset_footprint(OFFSET));
    let full_turn = Shape::Pivot { angle: TAU };
    assert!(centred.motion_free(origin, &full_turn));
    // Facing away, the offset rectangle is free; turning it sweeps the cell.
    let away = Pose2::new(origin.x, origin.y, PI);
    assert!(offset.pose_free(away));
    assert!(!offset.motion_free(away, &full_turn));
    assert!(!densely_free(&grid, away, &full_turn, OFFSET));
    // The radii about the origin are the closed forms.
    let f = offset_footprint(OFFSET);
    assert!((f.circumscribed_radius() - (0.4f64 + OFFSET).hypot(0.3)).abs() < 1e-15);
    assert!((f.inscribed_radius() - 0.15).abs() < 1e-15);
    assert_eq!(offset_footprint(0.0).circumscribed_radius(), 0.5);
}

#[test]
fn corner_speed_and_cover_hold_about_the_origin() {
    let mut rng = SplitMix64::new(3);
    for offset in [0.0, OFFSET, -0.3, 0.4] {
        let f = offset_footprint(offset);
        // Speed of a body point (x, y) per metre along curvature k: |(1 - k y, k x)|.
        for k in [0.0, 0.5, -1.3, 2.2, 10.0] {
            let corners = [(offset + 0.4, 0.3), (offset - 0.4, 0.3)];
            let fastest = corners
                .iter()
                .flat_map(|&(x, y)| [(x, y), (x, -y)])
                .map(|(x, y): (f64, f64)| (1.0 - k * y).hypot(k * x))
                .fold(0.0, f64::max);
            assert!((f.corner_speed_per_metre(k) - fastest).abs() < 1e-12);
        }
        // The cover discs hold every point of the rectangle; distance_to is the brute
        // rectangle-to-point distance.
        let pose = Pose2::new(1.0, -2.0, 0.7);
        for _ in 0..2000 {
            let (bx, by) = (offset + rng.uniform(-0.4, 0.4), rng.uniform(-0.3, 0.3));
            let covered = f
                .cover()
                .iter()
                .any(|d| (bx - d.offset_x).hypot(by - d.offset_y) <= d.radius + 1e-12);
            assert!(covered, "({bx}, {by})");
            let p = Point2::new(rng.uniform(-1.0, 3.0), rng.uniform(-4.0, 0.0));
            let rect = corners(shifted(pose, offset), L, W);
            let want = rect_square_distance(&rect, p.x, p.y, p.x, p.y);
            assert!((f.distance_to(pose, p) - want).abs() < 1e-9);
            assert_eq!(f.contains(pose, p, 0.0), want == 0.0);
        }
    }
}

#[test]
fn offsets_off_the_rectangle_are_refused() {
    for offset in [0.4000001, -0.41, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Footprint::new(L, W).unwrap().with_offset(offset),
            Err(FootprintError::InvalidOffset { .. })
        ));
    }
    // Growing keeps the offset.
    let grown = offset_footprint(OFFSET).grown(0.1).unwrap();
    assert_eq!((grown.length(), grown.offset()), (1.0, OFFSET));
}

//! Tight starts, tight goals and narrow doors: a generated family of maps whose answers are
//! known to be feasible (a hand-made pivot/straight route, checked pose by pose with the exact
//! single-pose test), each of which the planner must solve with a path that passes the
//! independent checker; and honest failures (which proof a `no_valid_path` has, the closest
//! approach of a timeout).

mod support;

use std::f64::consts::{FRAC_PI_2, PI};
use support::default_checker;
use support::plan::{assert_valid, block, open_map, open_map_at, path_free, planner};
use trackplan::geometry::{angle_diff, Pose2};
use trackplan::map::{Cell, MapHandle};
use trackplan::plan::{NoPathReason, PlanError, PlanMode, PlanRequest, Segment};

/// A straight of signed length `d` (m) from `p`.
fn straight(p: Pose2, d: f64) -> Segment {
    Segment::drive(p, d.abs(), 0.0, if d >= 0.0 { 1 } else { -1 })
}

/// A hand-made route: a straight of signed length `lead` (m), then for each point a pivot to
/// face it and a straight to it, then a pivot to `yaw`.
fn route(start: Pose2, lead: f64, points: &[(f64, f64)], yaw: f64) -> Vec<Segment> {
    let mut segs = Vec::new();
    let mut p = start;
    if lead != 0.0 {
        segs.push(straight(p, lead));
        p = segs.last().unwrap().end();
    }
    for &(x, y) in points {
        let bearing = (y - p.y).atan2(x - p.x);
        let turn = angle_diff(bearing, p.yaw);
        if turn.abs() > 1e-12 {
            segs.push(Segment::pivot(p, turn));
            p = segs.last().unwrap().end();
        }
        segs.push(straight(p, (x - p.x).hypot(y - p.y)));
        p = segs.last().unwrap().end();
    }
    let turn = angle_diff(yaw, p.yaw);
    if turn.abs() > 1e-12 {
        segs.push(Segment::pivot(p, turn));
    }
    segs
}

/// True when the map's own swept check (1.25 cm margin on 5 cm maps) rejects every tracked
/// lattice primitive from `pose`: the lattice alone cannot leave it.
fn lattice_is_stuck(map: &MapHandle, pose: Pose2) -> bool {
    let checker = default_checker(map);
    planner()
        .primitives(PlanMode::Tracked)
        .primitives
        .iter()
        .all(|p| {
            let seg = if p.is_pivot() {
                Segment::pivot(pose, p.pivot)
            } else {
                Segment::drive(pose, p.length, p.curvature, p.direction)
            };
            !checker.motion_free(seg.start, &seg.shape)
        })
}

/// Plans `start` -> `goal`, checks the path independently, returns the plan's length.
fn solve(map: &MapHandle, start: Pose2, goal: Pose2, what: &str) {
    let req = PlanRequest::new(start, goal);
    let plan = planner()
        .plan(map, None, &req)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_valid(map, &req, &plan);
}

/// A corner pocket on a 5 cm map: walls left of x = 1 m (for y < 2.5 m) and below
/// y = 1 m (for x < 2.5 m).
fn corner() -> MapHandle {
    let mut g = open_map(8.0, 6.0);
    block(&mut g, 0.0, 0.0, 1.0, 2.5);
    block(&mut g, 0.0, 0.0, 2.5, 1.0);
    MapHandle::new(g)
}

/// Poses in the corner, 5 mm from both walls, one per heading, with the signed straight that
/// slides them along a wall past its end.
fn corner_starts() -> [(Pose2, f64); 4] {
    [
        // Rear to the left wall, right side to the bottom one: forward along the bottom.
        (Pose2::new(1.405, 1.305, 0.0), 1.6),
        // Facing the left wall, left side to the bottom: back out along the bottom.
        (Pose2::new(1.405, 1.305, PI), -1.6),
        // Rear to the bottom wall, left side to the left one: forward up the left wall.
        (Pose2::new(1.305, 1.405, FRAC_PI_2), 1.6),
        // Facing the bottom wall: back up along the left one.
        (Pose2::new(1.305, 1.405, -FRAC_PI_2), -1.6),
    ]
}

#[test]
fn starts_5_mm_from_two_walls_leave_the_corner() {
    let map = corner();
    let goal = Pose2::new(6.0, 4.0, 0.0);
    for (start, lead) in corner_starts() {
        let known = route(start, lead, &[(goal.x, goal.y)], goal.yaw);
        assert!(path_free(&map, &known), "the known answer from {start:?}");
        assert!(lattice_is_stuck(&map, start), "{start:?} is not tight");
        solve(&map, start, goal, &format!("from {start:?}"));
    }
}

#[test]
fn goals_5_mm_from_two_walls_are_reached() {
    // The same routes driven backwards reach the corner poses (same swept poses).
    let map = corner();
    let start = Pose2::new(6.0, 4.0, 0.0);
    for (goal, lead) in corner_starts() {
        assert!(path_free(
            &map,
            &route(goal, lead, &[(start.x, start.y)], 0.0)
        ));
        solve(&map, start, goal, &format!("to {goal:?}"));
    }
}

#[test]
fn diagonal_starts_a_hair_from_a_wall_back_away() {
    // The MovingAI geometry at 1 m per cell, upsampled to 0.1 m: a start at a cell centre
    // beside a wall with the scenario's diagonal heading is 0.04 to 4.6 mm from the wall
    // (den312d's four pairs from (10.5, 70.5)).
    let mut g = open_map_at(6.0, 6.0, 0.1);
    for j in 20..50 {
        for i in 30..40 {
            g.set(i, j, Cell::Occupied);
        }
    }
    let map = MapHandle::new(g);
    let goal = Pose2::new(1.2, 0.8, 0.0);
    for yaw in [
        -0.655_695_626_241_536_2,
        -0.718_829_999_621_624_5,
        -0.507_098_504_392_337,
    ] {
        let start = Pose2::new(2.5, 2.5, yaw);
        let reach = 0.4 * yaw.cos() + 0.3 * yaw.sin().abs();
        assert!(reach > 0.495 && reach < 0.5, "{reach}");
        assert!(path_free(
            &map,
            &route(start, -0.3, &[(goal.x, goal.y)], 0.0)
        ));
        assert!(lattice_is_stuck(&map, start));
        solve(&map, start, goal, &format!("heading {yaw}"));
    }
}

#[test]
fn headings_across_a_corridor_pivot_with_a_centimetre_to_spare() {
    // A 1.05 m corridor; the body across it, 1 cm off centre: the pivot to run along it
    // clears one wall by 1 cm, inside the map's 1.25 cm swept-check margin.
    let mut g = open_map(8.0, 6.0);
    block(&mut g, 0.0, 0.0, 8.0, 2.0);
    block(&mut g, 0.0, 3.05, 8.0, 6.0);
    let map = MapHandle::new(g);
    let goal = Pose2::new(5.5, 2.51, 0.0);
    for yaw in [FRAC_PI_2, 2.2, -1.2] {
        let start = Pose2::new(1.5, 2.51, yaw);
        assert!(path_free(
            &map,
            &route(start, 0.0, &[(goal.x, goal.y)], 0.0)
        ));
        solve(&map, start, goal, &format!("heading {yaw}"));
    }
}

#[test]
fn doors_from_62_cm_to_1_m_are_passed() {
    // A 0.2 m wall at x = 4 m with one door; the 0.6 m wide body has 1 cm a side in the
    // narrowest. Starts head-on, offset and turned, and across the approach.
    for width in [0.62, 0.70, 0.80, 0.90, 1.00] {
        let mut g = open_map_at(8.0, 6.0, 0.02);
        block(&mut g, 4.0, 0.0, 4.2, 2.70);
        block(&mut g, 4.0, 2.70 + width, 4.2, 6.0);
        let map = MapHandle::new(g);
        let c = 2.70 + 0.5 * width;
        let goal = Pose2::new(6.5, c, 0.0);
        for start in [
            Pose2::new(2.0, c, 0.0),
            Pose2::new(2.0, c + 0.4, 0.5),
            Pose2::new(2.0, c - 0.8, FRAC_PI_2),
        ] {
            let known = route(start, 0.0, &[(3.0, c), (goal.x, goal.y)], 0.0);
            assert!(path_free(&map, &known), "door {width}: known answer");
            solve(&map, start, goal, &format!("door {width} from {start:?}"));
        }
    }
}

#[test]
fn no_valid_path_from_the_2d_relaxation_says_so() {
    let mut g = open_map(10.0, 10.0);
    // A sealed room around (7, 7).
    block(&mut g, 5.0, 5.0, 9.0, 5.2);
    block(&mut g, 5.0, 8.8, 9.0, 9.0);
    block(&mut g, 5.0, 5.0, 5.2, 9.0);
    block(&mut g, 8.8, 5.0, 9.0, 9.0);
    let map = MapHandle::new(g);
    let req = PlanRequest::new(Pose2::new(2.0, 2.0, 0.0), Pose2::new(7.0, 7.0, 0.0));
    match planner().plan(&map, None, &req) {
        Err(e @ PlanError::NoValidPath { .. }) => {
            assert!(matches!(
                e,
                PlanError::NoValidPath {
                    expansions: 0,
                    reason: NoPathReason::Unreachable2D
                }
            ));
            assert!(e.to_string().contains("2D relaxation"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn no_valid_path_from_an_exhausted_search_says_so() {
    // A 0.65 m corridor with a right-angle bend: the 0.6 m inscribed disc rounds the corner
    // (so the relaxation cannot tell) but the 0.8 m x 0.6 m body cannot: at the bend it would
    // need a 1 m square to turn (its 0.5 m circumscribed radius), and the corridor is 0.65 m.
    let mut g = open_map(12.0, 10.0);
    block(&mut g, 0.0, 0.0, 12.0, 10.0);
    for j in 34..=46 {
        for i in 30..=206 {
            g.set(i, j, Cell::Free);
        }
    }
    for j in 34..=170 {
        for i in 194..=206 {
            g.set(i, j, Cell::Free);
        }
    }
    let map = MapHandle::new(g);
    let req = PlanRequest::new(
        Pose2::new(3.0, 2.025, 0.0),
        Pose2::new(10.025, 7.0, FRAC_PI_2),
    );
    match planner().plan(&map, None, &req) {
        Err(e @ PlanError::NoValidPath { .. }) => {
            let PlanError::NoValidPath { reason, .. } = e else {
                unreachable!()
            };
            assert_eq!(reason, NoPathReason::SearchExhausted);
            assert!(e.to_string().contains("finest resolution"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_budget_stop_is_a_timeout_with_the_closest_approach() {
    // A long wall forces a detour; 30 expansions are not enough.
    let mut g = open_map(20.0, 20.0);
    block(&mut g, 5.0, 0.0, 5.5, 15.0);
    let map = MapHandle::new(g);
    let mut req = PlanRequest::new(Pose2::new(2.0, 2.0, 0.0), Pose2::new(18.0, 2.0, 0.0));
    req.max_expansions = 30;
    match planner().plan(&map, None, &req) {
        Err(e @ PlanError::Timeout { .. }) => {
            let PlanError::Timeout { closest, .. } = e else {
                unreachable!()
            };
            let a = closest.expect("the search expanded something");
            // A pose the search reached: free, and its distance is what it says.
            assert!(default_checker(&map).pose_free(a.pose));
            let d = a.pose.position().distance(req.goal.position());
            assert!((d - a.distance).abs() < 1e-12);
            assert!(e.to_string().contains("closest approach"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

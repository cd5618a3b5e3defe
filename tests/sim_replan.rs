//! Replanning in the closed loop: an obstacle appears on the README route at different
//! distances ahead of the robot; the robot replans from the state it will be in, goes around
//! or stops short, and never meets the obstacle or the map.

mod support;

use std::f64::consts::FRAC_PI_2;
use support::default_checker;
use support::plan::{planner, profiler, shipped};
use trackplan::geometry::{Point2, Pose2};
use trackplan::model::{ModelKind, Vehicle};
use trackplan::pipeline::{plan_and_time, replan};
use trackplan::plan::PlanRequest;
use trackplan::profile::Trajectory;
use trackplan::sim::{
    outline_points, simulate_replanning, AppearingDisc, ReplanConfig, ReplanQuery, ReplanReport,
    SimConfig, SimReport,
};

/// The README route with `discs` appearing, replanned at 5 Hz. The latency each replan is
/// made for (at least 0.2 s) and the budget (5 s) are generous, so the outcome does not depend
/// on how loaded the test machine is: a late plan is only asked again with a longer latency.
fn run(discs: &[AppearingDisc]) -> (SimReport, ReplanReport) {
    let map = shipped("warehouse");
    let mut request =
        PlanRequest::new(Pose2::new(2.0, 3.0, FRAC_PI_2), Pose2::new(20.0, 16.0, 0.0));
    request.time_budget = std::time::Duration::from_secs(5);
    let profiler = profiler(ModelKind::Fitted);
    let first = plan_and_time(planner(), &map, None, &request, Some(&profiler))
        .unwrap()
        .timed
        .unwrap()
        .trajectory;
    let mut replanner = |q: &ReplanQuery| -> Result<Trajectory, String> {
        let points = outline_points(q.discs);
        replan(
            planner(),
            &map,
            &profiler,
            &request,
            (q.pose, q.motion),
            &points,
        )
        .map_err(|e| e.to_string())?
        .ok_or_else(|| "at the goal".to_string())
    };
    let config = ReplanConfig {
        rate_hz: 5.0,
        discs: discs.to_vec(),
        min_latency: 0.2,
        goal: (Point2::new(20.0, 16.0), 0.15),
    };
    let checker = default_checker(&map);
    simulate_replanning(
        first,
        &Vehicle::default(),
        Some(&checker),
        &SimConfig::default(),
        &config,
        &mut replanner,
    )
    .unwrap()
}

fn disc(at: f64, x: f64, y: f64, radius: f64) -> AppearingDisc {
    AppearingDisc {
        at,
        centre: Point2::new(x, y),
        radius,
    }
}

#[test]
fn the_robot_goes_around_an_obstacle_that_appears_in_the_aisle_without_slowing_down_much() {
    // A 0.4 m disc in the middle of the first aisle (y 3.1 to 4.9 m; the route runs along
    // y = 3.9 m), appearing while the robot is about 5 m before it.
    let (sim, re) = run(&[disc(4.0, 10.0, 3.8, 0.2)]);
    assert!(re.spliced >= 1, "{re:?}");
    assert!(re.reached_goal && re.clear_of_obstacles, "{re:?}");
    assert_eq!(sim.collision_free, Some(true));
    let slowest = re.min_speed_after_obstacle_mps.unwrap();
    assert!(slowest >= 0.2, "{slowest} m/s");
    // The splice is continuous: the tracking error stays what it is without replanning.
    assert!(sim.max_cross_track_m < 0.05, "{}", sim.max_cross_track_m);
}

#[test]
fn obstacles_nearer_and_nearer_are_avoided_or_stopped_short_of() {
    // The disc appears when the robot's front is 5, 3, 2 and 1.3 m from it: farther ones are
    // passed at speed, the nearest inside the distance a turn around it needs.
    for at in [4.5, 6.8, 7.9, 8.7] {
        let (sim, re) = run(&[disc(at, 10.0, 3.8, 0.2)]);
        assert!(re.clear_of_obstacles, "appearing at {at} s: {re:?}");
        assert_eq!(sim.collision_free, Some(true), "appearing at {at} s");
        assert!(re.reached_goal, "appearing at {at} s: {re:?}");
    }
}

#[test]
fn an_aisle_blocked_close_ahead_makes_the_robot_stop_short_and_go_another_way() {
    // A 1.6 m disc fills the aisle 1.5 m ahead of the robot's front: it cannot pass, and at
    // 0.9 m/s no turn clears it, so it brakes along its stopping path, then plans again from
    // rest around the racks.
    let (sim, re) = run(&[disc(8.2, 10.0, 4.0, 0.8)]);
    assert!(re.clear_of_obstacles, "{re:?}");
    assert_eq!(sim.collision_free, Some(true));
    assert!(re.min_speed_after_obstacle_mps.unwrap() < 0.05, "{re:?}");
    assert!(re.reached_goal, "{re:?}");
}

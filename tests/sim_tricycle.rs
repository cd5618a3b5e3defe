//! The tricycle in closed loop: its plant against closed forms (the drive loop's steady
//! speed, a pivot that keeps the rear-axle midpoint in place, the kinematics of eqs. 1-2),
//! and the paper's demonstration, a straight line and a curve followed with small error,
//! plus the README route and a route that reverses and pivots.

mod support;

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;
use support::plan::shipped;
use trackplan::geometry::{angle_diff, Pose2};
use trackplan::map::{CollisionChecker, MapHandle};
use trackplan::model::{ModelKind, SteerCommand, Tricycle, VehicleProfile};
use trackplan::pipeline::plan_and_time;
use trackplan::plan::{PlanRequest, Planner, PlannerConfig};
use trackplan::profile::{ProfileConfig, Profiler};
use trackplan::sim::{simulate_tricycle, steer_command, SimConfig, SimReport, TricyclePlant};

fn tricycle() -> Tricycle {
    Tricycle::paper_example()
}

#[test]
fn the_drive_loop_settles_on_the_commanded_wheel_speed() {
    let t = tricycle();
    let mut plant = TricyclePlant::new(&t, Pose2::default(), 0.0);
    let command = SteerCommand {
        steering_angle: 0.0,
        drive_speed: 20.0,
    };
    for _ in 0..300 {
        plant.step(command, 0.01);
    }
    let s = plant.state;
    let w_s = s.wheel_speed / t.wheel_radius;
    assert!((w_s - 20.0).abs() < 0.01, "{s:?}");
    // Straight ahead: no yaw, the midpoint on the x axis, and no friction so no current left.
    assert!(s.pose.yaw.abs() < 1e-12 && s.pose.y.abs() < 1e-12);
    assert!(s.current.abs() < 0.05, "{s:?}");
    // The current never passed the drive's limit on the way.
    assert!(s.current.abs() <= t.motor.max_current);
}

#[test]
fn a_pivot_turns_about_the_rear_axle_midpoint_at_v_s_over_d() {
    let t = tricycle();
    let mut plant = TricyclePlant::new(&t, Pose2::new(3.0, 4.0, 0.5), FRAC_PI_2);
    let command = SteerCommand {
        steering_angle: FRAC_PI_2,
        drive_speed: 5.0,
    };
    let mut last_yaw = 0.5;
    for k in 0..400 {
        plant.step(command, 0.01);
        let s = plant.state;
        assert!((s.pose.x - 3.0).abs() < 1e-12 && (s.pose.y - 4.0).abs() < 1e-12);
        if k > 300 {
            // w = V_s sin(gamma) / d.
            let rate = angle_diff(s.pose.yaw, last_yaw) / 0.01;
            let expect = s.wheel_speed / t.wheel_base;
            assert!(
                (rate - expect).abs() < 1e-3 * expect.abs().max(1.0),
                "{rate} {expect}"
            );
        }
        last_yaw = plant.state.pose.yaw;
    }
}

#[test]
fn the_command_inverse_is_the_kinematics_and_keeps_the_limits() {
    let t = tricycle();
    // Eqs. 1-2 backwards: (v, w) from the command gives the command back.
    for (v, w) in [(0.8, 0.4), (0.5, -1.2), (-0.6, 0.3), (1.0, 0.0)] {
        let (c, clamped) = steer_command(&t, v, w, 0.0);
        assert!(!clamped);
        let v_s = c.drive_speed * t.wheel_radius;
        assert!((v_s * c.steering_angle.cos() - v).abs() < 1e-12);
        assert!((v_s * c.steering_angle.sin() / t.wheel_base - w).abs() < 1e-12);
    }
    // A turn in place: the wheel across the body.
    let (c, _) = steer_command(&t, 0.0, 0.5, FRAC_PI_2);
    assert_eq!(c.steering_angle, FRAC_PI_2);
    assert!((c.drive_speed * t.wheel_radius - 0.5 * t.wheel_base).abs() < 1e-12);
    // A pivot's small along-track correction, of either sign, keeps the wheel across the
    // body and the yaw rate commanded: atan's branch flips with the sign of v, and mixing the
    // two branches would swing the wheel toward straight ahead.
    for v in [-0.04, -0.01, 0.01, 0.04] {
        let w = 0.5;
        let (c, _) = steer_command(&t, v, w, FRAC_PI_2);
        assert!(c.steering_angle > 1.4, "v = {v}: {c:?}");
        let v_s = c.drive_speed * t.wheel_radius;
        let yaw_rate = v_s * c.steering_angle.sin() / t.wheel_base;
        assert!((yaw_rate - w).abs() < 0.01 * w, "v = {v}: {yaw_rate} rad/s");
    }
    // Beyond the drive limit: clamped and flagged.
    let (c, clamped) = steer_command(&t, 100.0, 0.0, 0.0);
    assert!(clamped && c.drive_speed == t.max_drive_speed);
    let limited = Tricycle {
        max_steering_angle: 0.5,
        ..tricycle()
    };
    let (c, clamped) = steer_command(&limited, 0.1, 2.0, 0.0);
    assert!(clamped && c.steering_angle == 0.5);
}

/// Plans and times `start -> goal` for the shipped tricycle on `map`, then runs it in
/// closed loop with `config`.
fn closed_loop(map: &MapHandle, start: Pose2, goal: Pose2, config: &SimConfig) -> SimReport {
    let t = tricycle();
    let planner = Planner::for_profile(
        &VehicleProfile::Tricycle(t.clone()),
        ModelKind::Fitted,
        PlannerConfig::default(),
    )
    .unwrap();
    let profiler = Profiler::for_profile(
        Arc::new(planner.model().clone()),
        planner.vehicle(),
        ProfileConfig::default(),
    )
    .unwrap();
    let mut request = PlanRequest::new(start, goal);
    request.time_budget = std::time::Duration::from_secs(20);
    let timed = plan_and_time(&planner, map, None, &request, Some(&profiler))
        .unwrap()
        .timed
        .unwrap();
    let checker = CollisionChecker::new(map.clone(), planner.footprint().clone());
    simulate_tricycle(&timed.trajectory, &t, Some(&checker), config).unwrap()
}

#[test]
fn the_papers_straight_line_and_curve_are_followed_with_small_error() {
    let map = shipped("warehouse");
    let nominal = SimConfig::default();
    // A straight 10 m run along the bottom aisle.
    let line = closed_loop(
        &map,
        Pose2::new(5.0, 4.0, 0.0),
        Pose2::new(15.0, 4.0, 0.0),
        &nominal,
    );
    assert!(line.max_cross_track_m < 0.01, "{line:?}");
    assert!(line.final_position_error_m < 0.02, "{line:?}");
    // A curve: from the bottom aisle up the middle one.
    let curve = closed_loop(
        &map,
        Pose2::new(10.0, 4.0, 0.0),
        Pose2::new(14.9, 9.0, FRAC_PI_2),
        &nominal,
    );
    assert!(curve.max_cross_track_m < 0.05, "{curve:?}");
    assert!(curve.final_position_error_m < 0.03, "{curve:?}");
    assert_eq!(curve.collision_free, Some(true));
}

#[test]
fn the_readme_route_is_followed_within_five_centimetres_without_collision() {
    let map = shipped("warehouse");
    let r = closed_loop(
        &map,
        Pose2::new(2.0, 3.0, FRAC_PI_2),
        Pose2::new(20.0, 16.0, 0.0),
        &SimConfig::default(),
    );
    assert!(r.max_cross_track_m <= 0.05, "{r:?}");
    assert_eq!(r.collision_free, Some(true), "{r:?}");
    assert!(r.final_position_error_m < 0.03, "{r:?}");
    assert!(r.final_heading_error_rad < 0.05, "{r:?}");
}

#[test]
fn a_route_that_reverses_and_pivots_is_followed_within_a_centimetre() {
    // Out of the start corner backwards, 13 m of it in reverse, with four pivots.
    let map = shipped("warehouse");
    let r = closed_loop(
        &map,
        Pose2::new(2.0, 3.0, FRAC_PI_2),
        Pose2::new(15.0, 10.0, 0.0),
        &SimConfig::default(),
    );
    assert!(r.max_cross_track_m <= 0.01, "{r:?}");
    assert_eq!(r.collision_free, Some(true), "{r:?}");
    assert!(r.final_position_error_m < 0.01, "{r:?}");
    assert!(r.final_heading_error_rad < 0.01, "{r:?}");
}

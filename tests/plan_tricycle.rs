//! The front-steer tricycle through the same planner, profiler and files as a tracked
//! vehicle: its profile and every field's validation, plans that respect the steering
//! geometry, and timed profiles that respect the drive and steering limits, checked against
//! the kinematics' closed forms (second paper, eqs. 1-2) rather than the code's own output.

mod support;

use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;
use support::plan::shipped;
use trackplan::geometry::Pose2;
use trackplan::model::{
    Actuation, ModelKind, Tricycle, Vehicle, VehicleError, VehicleKind, VehicleProfile,
    MOTOR_RANGES, TRICYCLE_RANGES, TRICYCLE_TOML,
};
use trackplan::pipeline::plan_and_time;
use trackplan::plan::{PlanRequest, Planner, PlannerConfig};
use trackplan::profile::{ActuatorProfile, ProfileConfig, Profiler};

fn shipped_tricycle() -> Tricycle {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tricycle.toml");
    match VehicleProfile::from_file(path).unwrap() {
        VehicleProfile::Tricycle(t) => t,
        other => panic!("the shipped tricycle loaded as {:?}", other.kind()),
    }
}

fn planner_for(t: &Tricycle) -> Planner {
    Planner::for_profile(
        &VehicleProfile::Tricycle(t.clone()),
        ModelKind::Fitted,
        PlannerConfig::default(),
    )
    .unwrap()
}

#[test]
fn the_shipped_profile_is_the_papers_robot() {
    let t = shipped_tricycle();
    assert_eq!(t, Tricycle::paper_example());
    assert_eq!(t.kind, VehicleKind::Tricycle);
    // The paper's values: wheel base 730 mm, 1250 x 535 mm, 19.6 kg, a 6 in wheel, 5.56 m/s.
    assert_eq!(t.wheel_base, 0.73);
    assert_eq!((t.footprint_length, t.footprint_width), (1.25, 0.535));
    assert_eq!(t.mass, 19.6);
    assert!((t.wheel_radius - 0.5 * 6.0 * 0.0254).abs() < 1e-12);
    assert!((t.max_speed() - 5.56).abs() < 0.01);
    // The rear axle and the front wheel lie inside the footprint.
    let (rear, front) = t.footprint_extent();
    assert!(rear < 0.0 && front > t.wheel_base);
    let again = Tricycle::from_toml_str(&t.to_toml_string()).unwrap();
    assert_eq!(again, t);
    assert!(TRICYCLE_TOML.contains("kind = \"tricycle\""));
}

#[test]
fn a_tricycle_is_not_a_tracked_vehicle_and_unknown_kinds_are_named() {
    let err = Vehicle::from_toml_str(TRICYCLE_TOML).unwrap_err();
    assert!(matches!(err, VehicleError::NotTracked { .. }), "{err}");
    let tracked = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tracked.toml"),
    )
    .unwrap();
    let with_kind = format!("kind = \"tracked\"\n{tracked}");
    let profile = VehicleProfile::from_toml_str(&with_kind).unwrap();
    assert_eq!(profile.kind(), VehicleKind::Tracked);
    assert_eq!(
        VehicleProfile::from_toml_str(&tracked).unwrap(),
        profile,
        "no kind is tracked"
    );
    let err = VehicleProfile::from_toml_str(&format!("kind = \"hovercraft\"\n{tracked}"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("hovercraft") && err.contains("tricycle"),
        "{err}"
    );
    let missing = TRICYCLE_TOML.replace("wheel_base = 0.73", "");
    let err = VehicleProfile::from_toml_str(&missing).unwrap_err();
    assert!(
        matches!(
            err,
            VehicleError::MissingKey {
                key: "wheel_base",
                ..
            }
        ),
        "{err}"
    );
}

/// Replaces the value of `key` (a top-level key, or `motor.<key>` in the `[motor]` table).
fn with_value(key: &str, value: &str) -> String {
    let (table, key) = key.split_once('.').unwrap_or(("", key));
    let mut in_motor = false;
    let mut found = false;
    let lines: Vec<String> = TRICYCLE_TOML
        .lines()
        .map(|line| {
            if line.starts_with('[') {
                in_motor = line == "[motor]";
            }
            let here = (table == "motor") == in_motor;
            if here && line.split('=').next().map(str::trim) == Some(key) {
                found = true;
                format!("{key} = {value}")
            } else {
                line.to_string()
            }
        })
        .collect();
    assert!(found, "no key {key}");
    lines.join("\n")
}

#[test]
fn every_field_out_of_range_is_refused_by_name() {
    let keys = TRICYCLE_RANGES
        .iter()
        .map(|r| (r.field, r.min, r.max))
        .chain(MOTOR_RANGES.iter().map(|r| (r.field, r.min, r.max)));
    for (field, min, max) in keys {
        for bad in [min - (1.0 + min.abs()), max + (1.0 + max.abs()), f64::NAN] {
            let text = if bad.is_nan() {
                with_value(field, "nan")
            } else {
                with_value(field, &format!("{bad:e}"))
            };
            let err = VehicleProfile::from_toml_str(&text).unwrap_err();
            match &err {
                VehicleError::Invalid { field: f, .. } => assert_eq!(*f, field, "{err}"),
                other => panic!("{field} = {bad}: {other}"),
            }
        }
    }
}

#[test]
fn cross_field_rules_are_refused_by_name() {
    for (key, value, named) in [
        ("footprint_offset", "0.9", "footprint_offset"),
        ("footprint_offset", "-0.1", "footprint_offset"),
        ("rear_track", "0.6", "rear_track"),
        ("max_drive_speed", "5000.0", "max_drive_speed"),
    ] {
        let err = VehicleProfile::from_toml_str(&with_value(key, value)).unwrap_err();
        match &err {
            VehicleError::Invalid { field, .. } => assert_eq!(*field, named, "{err}"),
            other => panic!("{key} = {value}: {other}"),
        }
    }
}

/// Pairs on the shipped warehouse, the README route first.
const PAIRS: [([f64; 3], [f64; 3]); 4] = [
    ([2.0, 3.0, FRAC_PI_2], [20.0, 16.0, 0.0]),
    ([15.0, 8.0, FRAC_PI_2], [5.0, 10.0, PI]),
    ([14.8, 10.0, FRAC_PI_2], [14.8, 6.0, -FRAC_PI_2]),
    ([20.0, 16.0, 0.0], [10.0, 16.0, 0.0]),
];

fn request(start: [f64; 3], goal: [f64; 3]) -> PlanRequest {
    let mut r = PlanRequest::new(
        Pose2::new(start[0], start[1], start[2]),
        Pose2::new(goal[0], goal[1], goal[2]),
    );
    r.time_budget = std::time::Duration::from_secs(20);
    r
}

/// The tightest arc a tricycle plans: `tan(gamma) / d`, 60 degrees when it can pivot.
fn arc_limit(t: &Tricycle) -> f64 {
    let gamma = if t.max_steering_angle >= FRAC_PI_2 - 1e-9 {
        60f64.to_radians()
    } else {
        t.max_steering_angle
    };
    gamma.tan() / t.wheel_base
}

fn check_plans(t: &Tricycle) -> usize {
    let map = shipped("warehouse");
    let planner = planner_for(t);
    assert_eq!(planner.model().kind(), ModelKind::Kinematic);
    let limit = arc_limit(t);
    assert!((planner.min_radius() - 1.0 / limit).abs() < 1e-12);
    let mut pivots = 0;
    for (start, goal) in PAIRS {
        let plan = planner.plan(&map, None, &request(start, goal)).unwrap();
        for s in &plan.segments {
            let Actuation::Steer(c) = s.command else {
                panic!("a tricycle's segment carries {:?}", s.command);
            };
            if s.is_pivot() {
                pivots += 1;
                assert_eq!(c.steering_angle, FRAC_PI_2);
                assert!((c.drive_speed.abs() - t.max_drive_speed).abs() < 1e-9);
                continue;
            }
            for k in [s.curvature(), s.curvature_end()] {
                assert!(
                    k.abs() <= limit * (1.0 + 1e-9),
                    "curvature {k} beyond {limit}"
                );
            }
            // The command is the inverse kinematics of the segment's start curvature:
            // gamma = atan(d kappa), and the wheel at its limit.
            let gamma = (t.wheel_base * s.curvature()).atan();
            assert!((c.steering_angle - gamma).abs() < 1e-9);
            assert!(c.steering_angle.abs() <= t.max_steering_angle + 1e-12);
            assert!((c.drive_speed.abs() - t.max_drive_speed).abs() < 1e-9);
            assert_eq!(c.drive_speed.signum(), f64::from(s.direction()));
        }
    }
    pivots
}

#[test]
fn plans_keep_the_steering_geometry() {
    check_plans(&shipped_tricycle());
}

#[test]
fn a_tricycle_that_cannot_steer_to_a_right_angle_never_pivots() {
    let t = Tricycle {
        max_steering_angle: 50f64.to_radians(),
        ..shipped_tricycle()
    };
    assert_eq!(check_plans(&t), 0);
}

fn timed(t: &Tricycle, start: [f64; 3], goal: [f64; 3]) -> trackplan::pipeline::Timed {
    let map = shipped("warehouse");
    let planner = planner_for(t);
    let profiler = Profiler::for_profile(
        Arc::new(planner.model().clone()),
        planner.vehicle(),
        ProfileConfig::default(),
    )
    .unwrap();
    plan_and_time(&planner, &map, None, &request(start, goal), Some(&profiler))
        .unwrap()
        .timed
        .unwrap()
}

#[test]
fn profiles_keep_the_drive_and_steering_limits_and_the_kinematics() {
    let t = shipped_tricycle();
    for (start, goal) in PAIRS {
        let timed = timed(&t, start, goal);
        let ActuatorProfile::Steering(p) = &timed.profile else {
            panic!("a tricycle's profile is its steering profile");
        };
        // Stops are where the robot stands inside the path: between pivots and drive runs
        // (counted here from the segments), not again where the wheel turns at rest.
        let segments = timed.trajectory.path().segments();
        let mut pieces = 0;
        let mut last: Option<(bool, i8)> = None;
        for s in segments {
            let (pivot, dir) = match s.shape {
                trackplan::path::Shape::Pivot { .. } => (true, 0),
                trackplan::path::Shape::Drive { direction, .. } => (false, direction.sign() as i8),
            };
            if pivot || last != Some((false, dir)) {
                pieces += 1;
            }
            last = Some((pivot, dir));
        }
        assert_eq!(timed.trajectory.stops(), pieces - 1);
        assert_eq!(p.samples.len(), timed.reference.len());
        assert!(p.duration > 0.0 && p.energy > 0.0);
        let tol = 1e-6;
        for (s, r) in p.samples.iter().zip(&timed.reference) {
            assert_eq!(s.t, r.t);
            assert!(
                s.steering_rate.abs() <= t.max_steering_rate * (1.0 + tol),
                "{s:?}"
            );
            assert!(
                s.drive_speed.abs() <= t.max_drive_speed * (1.0 + tol),
                "{s:?}"
            );
            assert!(
                s.steering_angle.abs() <= t.max_steering_angle + tol,
                "{s:?}"
            );
            // Eqs. 1-2: V = r w_s cos(gamma), w = r w_s sin(gamma) / d.
            let v_s = t.wheel_radius * s.drive_speed;
            let (sin, cos) = s.steering_angle.sin_cos();
            assert!((v_s * cos - r.v).abs() < 1e-6, "{s:?} {r:?}");
            assert!((v_s * sin / t.wheel_base - r.w).abs() < 1e-6, "{s:?} {r:?}");
        }
        // Between samples the wheel turns no faster than the rate limit (no jumps, also at
        // rest where it turns before a pivot or a drive) and the drive wheel accelerates
        // within its limit.
        for w in p.samples.windows(2) {
            let dt = w[1].t - w[0].t;
            let turn = (w[1].steering_angle - w[0].steering_angle).abs();
            assert!(
                turn <= t.max_steering_rate * dt * (1.0 + 1e-6) + 1e-9,
                "{w:?}"
            );
            let accel = (w[1].drive_speed - w[0].drive_speed).abs() / dt;
            assert!(
                accel <= t.max_drive_accel * 1.02,
                "drive accel {accel} at {w:?}"
            );
        }
    }
}

#[test]
fn a_straight_run_takes_the_closed_form_time() {
    // A straight 10 m run from rest to rest: the drive wheel's acceleration limit less the
    // 10 % reserve gives a = 0.9 r A, top speed 0.9 r W; with 10 m too short to reach top
    // speed (v² / a > 10 m) the run is a triangle, T = 2 sqrt(L / a).
    let t = shipped_tricycle();
    let timed = timed(&t, [5.0, 4.0, 0.0], [15.0, 4.0, 0.0]);
    let a = 0.9 * t.wheel_radius * t.max_drive_accel;
    let top = 0.9 * t.max_speed();
    assert!(top * top / a > 10.0);
    let expect = 2.0 * (10.0 / a).sqrt();
    let got = timed.profile.duration();
    assert!(
        (got - expect).abs() < 0.01 * expect,
        "{got} s against {expect} s"
    );
    let steer = timed.profile.steering().unwrap();
    assert!(steer.samples.iter().all(|s| s.steering_angle.abs() < 1e-9));
}

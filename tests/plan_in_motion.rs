//! Plans from a moving start: the plan continues the motion, the profile starts at the
//! start's speed and keeps every sprocket limit sample by sample, a replan from a point of a
//! trajectory splices into it, and an obstacle inside the stopping distance is refused with
//! a stopping path.

mod support;

use std::f64::consts::{FRAC_PI_2, PI};
use support::data;
use support::plan::{assert_valid, block, open_map, planner, profiler};
use trackplan::geometry::{angle_diff, Pose2};
use trackplan::map::MapHandle;
use trackplan::model::{ModelKind, Vehicle};
use trackplan::path::MotionState;
use trackplan::pipeline::{plan_and_time, time_segments, PipelineError, Timed};
use trackplan::plan::{PlanError, PlanRequest};
use trackplan::profile::{ProfileConfig, Stop};
use trackplan::sim::{simulate, SimConfig};

/// The profile's limits after its reserve (rad/s, rad/s²).
fn limits() -> (f64, f64) {
    let v = Vehicle::default();
    let keep = 1.0 - ProfileConfig::default().reserve;
    (keep * v.max_sprocket_speed, keep * v.max_sprocket_accel)
}

/// The time law's own sprocket speeds at `t` (rad/s): the turning model's inverse of the
/// path speed and curvature, without the side slip's rate the feed-forward adds.
fn time_law_sprockets(timed: &Timed, t: f64) -> (f64, f64) {
    let r = timed.trajectory.reference(t);
    let speed = r.v / r.side_slip.cos();
    if speed == 0.0 {
        return (0.0, 0.0);
    }
    let s = timed
        .trajectory
        .model()
        .inverse(r.curvature, speed)
        .unwrap();
    (s.left, s.right)
}

/// Largest change per second between consecutive `(t, left, right)` samples (rad/s²).
fn steepest(samples: &[(f64, f64, f64)]) -> f64 {
    samples
        .windows(2)
        .filter(|w| w[1].0 - w[0].0 > 1e-6)
        .map(|w| (w[1].1 - w[0].1).abs().max((w[1].2 - w[0].2).abs()) / (w[1].0 - w[0].0))
        .fold(0.0, f64::max)
}

/// Checks the emitted samples by finite differences: the time law's sprocket speeds change
/// between consecutive samples within the acceleration limit less the reserve and stay
/// within the speed limit less the reserve (or the start's own, while it brakes); the
/// emitted feed-forward, which adds the side slip's rate, within the vehicle's own limits;
/// and at every instant at rest (start and end of a plan from rest, cusps, pivots) exactly
/// zero commands. Returns the largest feed-forward acceleration seen (rad/s²).
fn check_samples(timed: &Timed, start: MotionState, what: &str) -> f64 {
    let (speed_limit, accel_limit) = limits();
    let vehicle = Vehicle::default();
    let samples = &timed.profile.sprockets().unwrap().samples;
    let law: Vec<(f64, f64, f64)> = samples
        .iter()
        .map(|s| {
            let (l, r) = time_law_sprockets(timed, s.t);
            (s.t, l, r)
        })
        .collect();
    let emitted: Vec<(f64, f64, f64)> = samples.iter().map(|s| (s.t, s.wl, s.wr)).collect();
    let accel = steepest(&law);
    // The constraints hold at the grid points; between two, where averaging windows meet a
    // clothoid, the followed curvature is quadratic rather than linear in `s` and the
    // acceleration may pass the limit by up to about one per cent.
    assert!(
        accel <= accel_limit * 1.01,
        "{what}: time law {accel} rad/s²"
    );
    let start_speed = law[0].1.abs().max(law[0].2.abs());
    for &(t, l, r) in &law {
        let speed = l.abs().max(r.abs());
        assert!(
            speed <= speed_limit.max(start_speed) * (1.0 + 1e-4),
            "{what}: time law {speed} rad/s at t = {t}"
        );
    }
    // The feed-forward adds the side slip's rate; runs where that passes a limit are timed
    // again within lower limits, so the emitted commands keep them too.
    let feed_forward = steepest(&emitted);
    assert!(
        feed_forward <= accel_limit * (1.0 + 1e-6),
        "{what}: feed-forward {feed_forward} rad/s²"
    );
    let fastest = emitted
        .iter()
        .map(|s| s.1.abs().max(s.2.abs()))
        .fold(0.0, f64::max);
    assert!(
        fastest <= speed_limit.max(start_speed) * (1.0 + 1e-6),
        "{what}: {fastest} rad/s"
    );
    assert!(
        fastest <= vehicle.max_sprocket_speed,
        "{what}: {fastest} rad/s"
    );
    let last = samples[samples.len() - 1];
    assert_eq!((last.wl, last.wr), (0.0, 0.0), "{what}: the end is at rest");
    if !start.is_moving() {
        let first = samples[0];
        assert_eq!(
            (first.wl, first.wr),
            (0.0, 0.0),
            "{what}: the start is at rest"
        );
    }
    for r in &timed.reference {
        if r.v == 0.0 && r.w == 0.0 && r.direction.is_some() {
            let s = timed.trajectory.sprockets_of(r).unwrap();
            assert_eq!(
                (s.left, s.right),
                (0.0, 0.0),
                "{what}: at rest at t = {}",
                r.t
            );
        }
    }
    feed_forward
}

/// Checks that `timed` begins in `start` at `pose`: the reference pose is the start pose,
/// its speed the start's, and the first sample's sprocket speeds the turning model's inverse
/// of the start state.
fn check_beginning(timed: &Timed, pose: Pose2, start: MotionState, what: &str) {
    let r = timed.reference[0];
    assert!(r.pose.position().distance(pose.position()) < 1e-9, "{what}");
    assert!(
        angle_diff(r.pose.yaw - r.side_slip, pose.yaw).abs() < 1e-9,
        "{what}"
    );
    assert!(
        (r.v / r.side_slip.cos() - start.speed).abs() < 1e-3,
        "{what}: v {}",
        r.v
    );
    assert!((r.curvature - start.curvature).abs() < 1e-9, "{what}");
    // The time law's sprockets are the model's inverse of the start state; the emitted ones
    // add the body's side slip (heading and rate) the vehicle already has.
    let model = timed.trajectory.model();
    let expect = model.inverse(start.curvature, start.speed).unwrap();
    let (l, r) = time_law_sprockets(timed, 0.0);
    assert!(
        (l - expect.left).abs() < 1e-3 && (r - expect.right).abs() < 1e-3,
        "{what}: ({l}, {r}) vs {expect:?}"
    );
    let s = timed.profile.sprockets().unwrap().samples[0];
    let slip = (s.wl - expect.left).abs().max((s.wr - expect.right).abs());
    assert!(
        slip < 0.5,
        "{what}: the feed-forward starts {slip} rad/s off"
    );
}

/// Plans and times `request` on `map` with the fitted model.
fn plan(map: &MapHandle, request: &PlanRequest) -> Result<Timed, PipelineError> {
    let profiler = profiler(ModelKind::Fitted);
    let timed = plan_and_time(planner(), map, None, request, Some(&profiler))?;
    let plan = timed.plan;
    let t = timed.timed.expect("a plan that moves is timed");
    assert_valid(map, request, &plan);
    Ok(t)
}

/// Start states across the vehicle's range: forward and reverse, straight and turning.
fn states() -> Vec<MotionState> {
    let mut out = Vec::new();
    for speed in [0.25, 0.6, -0.4] {
        for curvature in [0.0, 0.8, -1.6] {
            out.push(MotionState { speed, curvature });
        }
    }
    out
}

#[test]
fn a_moving_start_continues_its_motion_and_keeps_the_limits_on_the_shipped_maps() {
    let map = support::plan::shipped("warehouse");
    let starts = [
        (Pose2::new(6.0, 10.0, 0.0), Pose2::new(20.0, 16.0, 0.0)),
        (Pose2::new(15.0, 10.0, PI), Pose2::new(2.0, 3.0, -FRAC_PI_2)),
    ];
    let (mut planned, mut refused) = (0, 0);
    for (start, goal) in starts {
        for state in states() {
            let mut request = PlanRequest::new(start, goal);
            request.start_state = state;
            let what = format!("{start:?} {state:?}");
            match plan(&map, &request) {
                Ok(timed) => {
                    check_beginning(&timed, start, state, &what);
                    check_samples(&timed, state, &what);
                    planned += 1;
                }
                Err(PipelineError::Plan(PlanError::CannotStop {
                    stopping_distance,
                    free_distance,
                    ..
                })) => {
                    // Only where the aisle is shorter than the way to stop.
                    assert!(free_distance < stopping_distance, "{what}");
                    refused += 1;
                }
                Err(e) => panic!("{what}: {e}"),
            }
        }
    }
    assert_eq!(planned + refused, 18);
    assert!(planned >= 15, "{planned} of 18 planned");
}

#[test]
fn the_first_segment_starts_at_the_start_curvature_in_the_direction_of_motion() {
    let map = MapHandle::new(open_map(20.0, 20.0));
    for state in states() {
        let start = Pose2::new(10.0, 10.0, 0.7);
        let mut request = PlanRequest::new(start, Pose2::new(3.0, 16.0, 2.0));
        request.start_state = state;
        let profiler = profiler(ModelKind::Fitted);
        let timed = plan_and_time(planner(), &map, None, &request, Some(&profiler)).unwrap();
        let first = timed.plan.segments[0];
        assert_eq!(first.start, start);
        assert_eq!(first.curvature(), state.curvature, "{state:?}");
        assert_eq!(
            f64::from(first.direction()),
            state.speed.signum(),
            "{state:?}"
        );
        // No pivot or cusp before the vehicle has had the room to stop: the straight
        // braking distance at the profile's whole acceleration, v² / (2 A r).
        let v = Vehicle::default();
        let (_, accel) = limits();
        let braking = state.speed * state.speed / (2.0 * accel * v.sprocket_radius);
        let mut travelled = 0.0;
        for s in &timed.plan.segments {
            if s.is_pivot() || s.direction() != first.direction() {
                assert!(travelled >= braking, "{state:?}: {travelled} < {braking}");
                break;
            }
            travelled += s.length();
        }
    }
}

#[test]
fn a_replan_from_a_point_of_a_trajectory_splices_into_it() {
    let map = support::plan::shipped("warehouse");
    let request = PlanRequest::new(Pose2::new(2.0, 3.0, FRAC_PI_2), Pose2::new(20.0, 16.0, 0.0));
    let old = plan(&map, &request).unwrap();
    let duration = old.trajectory.duration();
    let mut spliced = 0;
    for k in 1..12 {
        let t = duration * k as f64 / 12.0;
        let at = old.trajectory.state_at(t);
        if !at.motion.is_moving() {
            continue;
        }
        let mut again = request.clone();
        again.start = at.pose;
        again.start_state = at.motion;
        let what = format!("t = {t}");
        let new = match plan(&map, &again) {
            Ok(new) => new,
            Err(PipelineError::Plan(PlanError::CannotStop { .. })) => continue,
            Err(e) => panic!("{what}: {e}"),
        };
        check_beginning(&new, at.pose, at.motion, &what);
        check_samples(&new, at.motion, &what);
        // Continuous with the old trajectory: pose, heading, speed and curvature at once,
        // sprocket speeds up to the old reference's side-slip rate term.
        let (a, b) = (old.trajectory.reference(t), new.trajectory.reference(0.0));
        assert!(
            a.pose.position().distance(b.pose.position()) < 1e-9,
            "{what}"
        );
        assert!(angle_diff(a.pose.yaw - a.side_slip, b.pose.yaw - b.side_slip).abs() < 1e-9);
        assert!((a.v / a.side_slip.cos() - b.v).abs() < 1e-3, "{what}");
        assert!((a.curvature - b.curvature).abs() < 1e-9, "{what}");
        let (sa, sb) = (
            old.trajectory.sprockets(t).unwrap(),
            new.trajectory.sprockets(0.0).unwrap(),
        );
        let jump = (sa.left - sb.left).abs().max((sa.right - sb.right).abs());
        assert!(jump < 0.5, "{what}: sprockets jump by {jump} rad/s");
        spliced += 1;
    }
    assert!(spliced >= 8, "{spliced}");
}

#[test]
fn an_obstacle_inside_the_stopping_distance_is_refused_with_a_stopping_path() {
    // A wall across the way 1 m ahead of the footprint's front; the vehicle at (5, 10)
    // heading +x. At 0.3 m/s it stops in about 0.3 m; at 0.9 m/s it needs over a metre,
    // and no turn it can still make at that speed clears the wall.
    let mut g = open_map(20.0, 20.0);
    block(&mut g, 6.4, 0.0, 6.8, 20.0);
    let map = MapHandle::new(g);
    let start = Pose2::new(5.0, 10.0, 0.0);
    let goal = Pose2::new(2.0, 10.0, 0.0);
    let mut request = PlanRequest::new(start, goal);
    request.start_state = MotionState {
        speed: 0.3,
        curvature: 0.0,
    };
    let slow = plan(&map, &request).expect("a slow robot stops and turns back");
    check_samples(&slow, request.start_state, "slow");
    request.start_state.speed = 0.9;
    let profiler = profiler(ModelKind::Fitted);
    match plan_and_time(planner(), &map, None, &request, Some(&profiler)) {
        Err(PipelineError::Plan(PlanError::CannotStop {
            speed,
            stopping_distance,
            free_distance,
            stopping,
        })) => {
            assert_eq!(speed, 0.9);
            assert!(free_distance < stopping_distance);
            // The front is 1 m from the wall: the best way on stays free about that far.
            assert!((0.8..1.2).contains(&free_distance), "{free_distance}");
            assert_eq!(stopping[0].start, start);
            // The stopping path times from the start state: it brakes to rest.
            let timed = time_segments(
                &profiler,
                &stopping,
                request.start_state,
                None,
                &Stop::default(),
            )
            .expect("the stopping path can be timed");
            check_beginning(&timed, start, request.start_state, "stopping");
            check_samples(&timed, request.start_state, "stopping");
        }
        other => panic!("expected CannotStop, got {:?}", other.map(|t| t.plan.stats)),
    }
    // Asked for, the stopping path is the answer: it brakes at once and ends at rest.
    request.stop_when_blocked = true;
    let planned = plan_and_time(planner(), &map, None, &request, Some(&profiler))
        .expect("the stopping path is the answer");
    let (plan, timed) = (&planned.plan, planned.timed.as_ref().expect("timed"));
    assert!(plan.stats.stopping && !plan.stats.reused);
    assert_eq!(plan.segments[0].start, start);
    assert_eq!(plan.poses[0], start);
    check_beginning(timed, start, request.start_state, "stopping answer");
    check_samples(timed, request.start_state, "stopping answer");
    // Its segments are what the trajectory drives.
    let driven = timed.trajectory.state_at(timed.trajectory.duration());
    assert!(
        (driven.travelled - plan.stats.length).abs() < 1e-6,
        "{driven:?}"
    );
    assert_eq!(driven.motion.speed, 0.0);
    // Braking at once: the speed never rises. No track decelerates faster than its sprocket
    // limit allows (to the time law's one per cent between grid points), so the stop takes
    // at least the straight-line braking distance.
    let speeds: Vec<f64> = timed.reference.iter().map(|r| r.v).collect();
    assert!(speeds.windows(2).all(|w| w[1] <= w[0] + 1e-9), "{speeds:?}");
    let (_, accel) = limits();
    let braking = 0.9_f64.powi(2) / (2.0 * accel * Vehicle::default().sprocket_radius);
    assert!(
        plan.stats.length >= braking / 1.01 && plan.stats.length < 2.0 * braking + 0.5,
        "{} m to stop, {braking} m braking straight",
        plan.stats.length
    );
    // Untimed, it is the planner's stopping path.
    let untimed = plan_and_time(planner(), &map, None, &request, None).expect("untimed");
    assert!(untimed.plan.stats.stopping && untimed.timed.is_none());
    assert!(untimed.plan.stats.length >= plan.stats.length - 1e-3);
    // A vehicle that can stop is planned as ever, the flag notwithstanding.
    request.start_state.speed = 0.3;
    let slow = plan_and_time(planner(), &map, None, &request, Some(&profiler)).unwrap();
    assert!(!slow.plan.stats.stopping);
}

#[test]
fn start_states_the_vehicle_cannot_be_in_are_refused() {
    let map = MapHandle::new(open_map(20.0, 20.0));
    let start = Pose2::new(10.0, 10.0, 0.0);
    let goal = Pose2::new(15.0, 12.0, 0.0);
    let kmax = planner().model().max_curvature();
    for (speed, curvature, mode) in [
        (f64::NAN, 0.0, "tracked"),
        (0.5, f64::INFINITY, "tracked"),
        (-0.5, 0.0, "forward"),
        (0.5, 1.5 * kmax, "tracked"),
        (5.0, 0.0, "tracked"),
    ] {
        let mut request = PlanRequest::new(start, goal).with_mode(mode.parse().unwrap());
        request.start_state = MotionState { speed, curvature };
        match planner().plan(&map, None, &request) {
            Err(PlanError::InvalidRequest(e)) => {
                assert_eq!(e.field().as_deref(), Some("start_state"), "{e}")
            }
            other => panic!("{speed} {curvature} {mode}: {:?}", other.map(|p| p.stats)),
        }
    }
}

#[test]
fn profiles_keep_the_sprocket_limits_sample_by_sample_on_the_nav2_maps() {
    let Some(sets) = data::nav2_all() else {
        return;
    };
    let profiler = profiler(ModelKind::Fitted);
    let mut worst: f64 = 0.0;
    for set in sets {
        for (i, &(start, goal)) in set.pairs.iter().take(12).enumerate() {
            for state in [
                MotionState::REST,
                MotionState {
                    speed: 0.5,
                    curvature: 0.0,
                },
            ] {
                let mut request = PlanRequest::new(start, goal);
                request.start_state = state;
                let what = format!("{}% pair {i} {state:?}", set.density);
                match plan_and_time(planner(), &set.map, None, &request, Some(&profiler)) {
                    Ok(t) => {
                        let timed = t.timed.expect("timed");
                        if state.is_moving() {
                            check_beginning(&timed, start, state, &what);
                        }
                        worst = worst.max(check_samples(&timed, state, &what));
                    }
                    Err(PipelineError::Plan(PlanError::CannotStop { .. })) => {}
                    Err(e) => panic!("{what}: {e}"),
                }
            }
        }
    }
    println!("largest feed-forward sprocket acceleration over the samples: {worst:.3} rad/s²");
}

#[test]
fn a_robot_already_moving_tracks_a_plan_from_its_state_closely() {
    // The simulated robot starts at the plan's start speed, its sprockets at the profile's
    // first command: no jump for the controller to absorb.
    let map = support::plan::shipped("warehouse");
    let mut request = PlanRequest::new(Pose2::new(6.0, 10.0, 0.0), Pose2::new(20.0, 16.0, 0.0));
    request.start_state = MotionState {
        speed: 0.6,
        curvature: 0.4,
    };
    let timed = plan(&map, &request).unwrap();
    let checker = support::default_checker(&map);
    let report = simulate(
        &timed.trajectory,
        &Vehicle::default(),
        Some(&checker),
        &SimConfig::default(),
    )
    .unwrap();
    assert!(report.max_cross_track_m < 0.02, "{report:?}");
    assert!(report.final_position_error_m < 0.02, "{report:?}");
    assert_eq!(report.collision_free, Some(true));
}

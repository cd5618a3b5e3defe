//! The safety monitor in the closed loop: silent on the planned vehicle, slowing when a
//! perturbed robot's error grows, and stopping and replanning past its limit, within a
//! bounded run.

mod support;

use std::cell::Cell;
use support::default_checker;
use support::plan::{planner, profiler, shipped};
use trackplan::control::{Gains, Variant};
use trackplan::geometry::Pose2;
use trackplan::map::MapHandle;
use trackplan::model::{ModelKind, Vehicle};
use trackplan::path::MotionState;
use trackplan::pipeline::plan_and_time;
use trackplan::plan::PlanRequest;
use trackplan::profile::Trajectory;
use trackplan::sim::{
    simulate, simulate_monitored, MonitorConfig, Perturbations, RestReplanner, SimConfig, SimError,
};

#[allow(clippy::approx_constant)] // the README's request, verbatim
fn readme_request() -> PlanRequest {
    let mut request = PlanRequest::new(Pose2::new(2.0, 3.0, 1.5708), Pose2::new(20.0, 16.0, 0.0));
    request.time_budget = std::time::Duration::from_secs(20);
    request
}

fn plan_from(map: &MapHandle, request: &PlanRequest) -> Result<Trajectory, String> {
    let profiler = profiler(ModelKind::Fitted);
    plan_and_time(planner(), map, None, request, Some(&profiler))
        .map_err(|e| e.to_string())?
        .timed
        .map(|t| t.trajectory)
        .ok_or_else(|| "at the goal".to_string())
}

fn perturbed(spec: &str, seed: u64) -> SimConfig {
    SimConfig {
        perturbations: spec.parse::<Perturbations>().unwrap(),
        seed,
        ..SimConfig::default()
    }
}

#[test]
fn on_the_planned_vehicle_the_monitor_never_acts_and_changes_nothing() {
    let map = shipped("warehouse");
    let trajectory = plan_from(&map, &readme_request()).unwrap();
    let checker = default_checker(&map);
    let vehicle = Vehicle::default();
    let config = SimConfig::default();
    let plain = simulate(&trajectory, &vehicle, Some(&checker), &config).unwrap();
    let mut never =
        |_: Pose2| -> Result<Option<Trajectory>, String> { panic!("no stop, no replan") };
    let (watched, events) = simulate_monitored(
        &trajectory,
        &vehicle,
        &checker,
        &config,
        &MonitorConfig::default(),
        &mut never,
    )
    .unwrap();
    assert_eq!((events.slowdowns, events.stops, events.replans), (0, 0, 0));
    assert!(!events.rejoined);
    assert_eq!(events.slowed_fraction, 0.0);
    // The same run, to rounding: the monitored clock adds its steps up, and the final hold
    // counts from when the reference ends.
    assert!((watched.max_cross_track_m - plain.max_cross_track_m).abs() < 1e-9);
    let (a, b) = (watched.final_position_error_m, plain.final_position_error_m);
    assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    assert_eq!(watched.collision_free, Some(true));
}

#[test]
fn a_growing_error_slows_the_reference_and_past_the_limit_stops_and_replans() {
    let map = shipped("warehouse");
    let request = readme_request();
    let trajectory = plan_from(&map, &request).unwrap();
    let checker = default_checker(&map);
    let vehicle = Vehicle::default();
    // A centre of mass 0.1 m forward: the error grows in the turns and the reference slows
    // there, for part of the run, without a stop.
    let config = perturbed("com=0.1", 0);
    let mut never = |_: Pose2| -> Result<Option<Trajectory>, String> { Err("no replan".into()) };
    let (_, events) = simulate_monitored(
        &trajectory,
        &vehicle,
        &checker,
        &config,
        &MonitorConfig::default(),
        &mut never,
    )
    .unwrap();
    assert!(events.slowdowns > 0 && events.stops == 0, "{events:?}");
    assert!(
        events.slowed_fraction > 0.0 && events.slowed_fraction < 0.5,
        "{events:?}"
    );
    // With limits this strict the same robot must stop; each stop is replanned from where
    // it came to rest, which is where the replanner is asked to start.
    let strict = MonitorConfig {
        slow_share: 0.05,
        stop_share: 0.1,
        min_room: 0.0,
        ..MonitorConfig::default()
    };
    let asked = Cell::new(0);
    let mut replan = |pose: Pose2| {
        asked.set(asked.get() + 1);
        let mut again = request.clone();
        again.start = pose;
        again.start_state = MotionState::REST;
        plan_from(&map, &again).map(Some)
    };
    let (report, events) = simulate_monitored(
        &trajectory,
        &vehicle,
        &checker,
        &config,
        &strict,
        &mut replan,
    )
    .unwrap();
    assert!(events.stops > 0, "{events:?}");
    assert_eq!(
        asked.get(),
        events.stops.min(strict.max_replans),
        "{events:?}"
    );
    // Limits this strict stop the robot again after every replan, until the replan limit
    // parks it: one stop more than replans, and no replan asked past the limit.
    assert_eq!(events.replans, strict.max_replans, "{events:?}");
    assert_eq!(events.stops, strict.max_replans + 1, "{events:?}");
    assert_eq!(events.gave_up.as_deref(), Some("5 replans made"));
    assert!(
        report.simulated_s < trajectory.duration() / strict.min_scale,
        "{report:?}"
    );
}

#[test]
fn a_robot_that_cannot_be_replanned_parks_and_the_run_ends() {
    let map = shipped("warehouse");
    let trajectory = plan_from(&map, &readme_request()).unwrap();
    let checker = default_checker(&map);
    let strict = MonitorConfig {
        slow_share: 0.01,
        stop_share: 0.02,
        min_room: 0.0,
        ..MonitorConfig::default()
    };
    let run = |replanner: &mut RestReplanner| {
        simulate_monitored(
            &trajectory,
            &Vehicle::default(),
            &checker,
            &perturbed("start=0.2/10", 0),
            &strict,
            replanner,
        )
        .unwrap()
    };
    let (report, events) = run(&mut |_| Err("no way on".into()));
    assert_eq!(events.stops, 1, "{events:?}");
    assert_eq!(events.gave_up.as_deref(), Some("no way on"));
    // A stop the replanner finds at the goal is an arrival: parked, not given up.
    let (_, events) = run(&mut |_| Ok(None));
    assert_eq!((events.stops, events.replans), (1, 0), "{events:?}");
    assert_eq!(events.gave_up, None);
    // Stopped within a few seconds of the start, then held for the settle time: far short
    // of the trajectory's own duration.
    assert!(report.simulated_s < 10.0, "{report:?}");
    // Settings that cannot work are refused by name.
    let with = |edit: fn(&mut MonitorConfig)| {
        let mut config = MonitorConfig::default();
        edit(&mut config);
        config
    };
    for (bad, field) in [
        (with(|c| c.slow_share = 0.9), "slow_share"),
        (with(|c| c.min_scale = 0.0), "min_scale"),
        (with(|c| c.stop_decel = f64::NAN), "stop_decel"),
        (with(|c| c.min_room = 2.0), "min_room"),
        (
            with(|c| c.rejoin_displacement = f64::NAN),
            "rejoin_displacement",
        ),
        (with(|c| c.rejoin_displacement = 0.0), "rejoin_displacement"),
        (with(|c| c.lag_window = -0.1), "lag_window"),
        (with(|c| c.lag_window = f64::INFINITY), "lag_window"),
    ] {
        match bad.validate() {
            Err(SimError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}

/// A robot that starts 0.2 m and 10 degrees off the plan's start is replanned from where it is
/// before it moves, and then holds the new path as the nominal loop does; left to the
/// controller, the same offset is still there after 3 s. Off by less than the limit (pose
/// noise), nothing is replanned.
#[test]
fn a_displaced_start_is_replanned_from_the_measured_pose_before_the_robot_moves() {
    let map = shipped("warehouse");
    let request = readme_request();
    let trajectory = plan_from(&map, &request).unwrap();
    let checker = default_checker(&map);
    let vehicle = Vehicle::default();
    let config = perturbed("start=0.2/10", 0);
    let asked = Cell::new(None);
    let mut replanner = |from: Pose2| {
        asked.set(Some(from));
        let mut again = request.clone();
        again.start = from;
        plan_from(&map, &again).map(Some)
    };
    let monitor = MonitorConfig::default();
    let (rejoined, events) = simulate_monitored(
        &trajectory,
        &vehicle,
        &checker,
        &config,
        &monitor,
        &mut replanner,
    )
    .unwrap();
    let plain = simulate(&trajectory, &vehicle, Some(&checker), &config).unwrap();
    assert!(events.rejoined, "{events:?}");
    assert_eq!((events.stops, events.replans), (0, 0), "{events:?}");
    // The replan started where the perturbation put the robot.
    let from = asked.get().expect("replanned");
    let want = config
        .perturbations
        .start_pose(trajectory.reference(0.0).pose);
    assert!(from.position().distance(want.position()) < 1e-9);
    eprintln!(
        "after 3 s: re-joined {:.4} m, left to the controller {:.4} m",
        rejoined.max_cross_track_after_3s_m, plain.max_cross_track_after_3s_m
    );
    assert!(rejoined.max_cross_track_m <= 0.03, "{rejoined:?}");
    assert!(plain.max_cross_track_after_3s_m >= 3.0 * rejoined.max_cross_track_after_3s_m);
    assert_eq!(rejoined.collision_free, Some(true));

    // Within the limit: noise alone never triggers it.
    let noisy = perturbed("noise=0.01", 3);
    let mut never = |_: Pose2| -> Result<Option<Trajectory>, String> { panic!("no re-join") };
    let (_, events) = simulate_monitored(
        &trajectory,
        &vehicle,
        &checker,
        &noisy,
        &monitor,
        &mut never,
    )
    .unwrap();
    assert!(!events.rejoined);
}

/// The adaptive controller runs the centre of a robot with its centre of mass 0.1 m forward
/// about 0.12 m behind the reference (it tracks the ICR ahead of it). On the path, that lag
/// leaves the footprint where the plan has room for it: with the lag window the monitor
/// lets the robot drive; measuring from the current reference alone, it slows it more and
/// for longer.
#[test]
fn lagging_on_the_path_is_not_leaving_it() {
    let map = shipped("warehouse");
    let trajectory = plan_from(&map, &readme_request()).unwrap();
    let checker = default_checker(&map);
    // A fast estimate, so that the lag is there from the first turn on.
    let config = SimConfig {
        variant: Variant::ADAPTIVE,
        gains: Gains {
            k_adapt: 4.0,
            ..Gains::default()
        },
        ..perturbed("com=0.1", 0)
    };
    let run = |monitor: &MonitorConfig| {
        let mut never =
            |_: Pose2| -> Result<Option<Trajectory>, String> { Err("no replan".into()) };
        simulate_monitored(
            &trajectory,
            &Vehicle::default(),
            &checker,
            &config,
            monitor,
            &mut never,
        )
        .unwrap()
    };
    let (report, lagged) = run(&MonitorConfig::default());
    let (_, strict) = run(&MonitorConfig {
        lag_window: 0.0,
        ..MonitorConfig::default()
    });
    eprintln!("lag window: {lagged:?}\nnone: {strict:?}");
    assert_eq!(lagged.stops, 0, "{lagged:?}");
    assert!(
        lagged.slowed_fraction < 0.5 * strict.slowed_fraction,
        "{lagged:?} vs {strict:?}"
    );
    assert_eq!(report.collision_free, Some(true));
}

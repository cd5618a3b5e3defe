//! Every way a plan request can fail gets its own typed error, input by input.

mod plan_common;

use plan_common::{block, open_map, planner};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;
use trackplan::geometry::Pose2;
use trackplan::map::MapHandle;
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::{PlanError, PlanRequest, Planner, PlannerConfig, PlannerError};

fn map() -> MapHandle {
    let mut g = open_map(20.0, 20.0);
    block(&mut g, 9.0, 9.0, 11.0, 11.0);
    // A sealed room: walls around [14, 18] x [14, 18].
    block(&mut g, 14.0, 14.0, 18.0, 14.2);
    block(&mut g, 14.0, 17.8, 18.0, 18.0);
    block(&mut g, 14.0, 14.0, 14.2, 18.0);
    block(&mut g, 17.8, 14.0, 18.0, 18.0);
    MapHandle::new(g)
}

fn plan(req: &PlanRequest) -> Result<(), PlanError> {
    planner().plan(&map(), None, req).map(|_| ())
}

fn ok_request() -> PlanRequest {
    PlanRequest::new(Pose2::new(2.0, 2.0, 0.0), Pose2::new(6.0, 3.0, 0.5))
}

#[test]
fn the_baseline_request_plans() {
    plan(&ok_request()).unwrap();
}

#[test]
fn ends_outside_the_map() {
    let mut r = ok_request();
    r.start = Pose2::new(-1.0, 2.0, 0.0);
    assert!(matches!(plan(&r), Err(PlanError::StartOutsideMap { .. })));
    let mut r = ok_request();
    r.goal = Pose2::new(2.0, 25.0, 0.0);
    assert!(matches!(plan(&r), Err(PlanError::GoalOutsideMap { .. })));
}

#[test]
fn ends_in_collision() {
    let mut r = ok_request();
    r.start = Pose2::new(10.0, 10.0, 0.0);
    assert!(matches!(plan(&r), Err(PlanError::StartOccupied { .. })));
    let mut r = ok_request();
    // The footprint's front edge (0.4 m ahead) reaches the block 0.35 m from the centre.
    r.goal = Pose2::new(8.65, 10.0, 0.0);
    assert!(matches!(plan(&r), Err(PlanError::GoalOccupied { .. })));
    // Touching the map edge is a collision too.
    let mut r = ok_request();
    r.start = Pose2::new(0.2, 2.0, 0.0);
    assert!(matches!(plan(&r), Err(PlanError::StartOccupied { .. })));
}

#[test]
fn an_unreachable_goal_is_no_valid_path() {
    let mut r = ok_request();
    r.goal = Pose2::new(16.0, 16.0, 0.0);
    // The 2D relaxation already proves it: no search is needed.
    assert!(matches!(plan(&r), Err(PlanError::NoValidPath { .. })));
    // Also when only the real footprint is stuck: a 0.65 m corridor with a right-angle bend
    // lets the 0.6 m inscribed disc round the corner (so the relaxation cannot tell), but
    // not the 0.8 m x 0.6 m rectangle, which can neither pivot nor arc there.
    let mut g = open_map(12.0, 10.0);
    block(&mut g, 0.0, 0.0, 12.0, 10.0);
    // In whole cells of 0.05 m: 13 cells = 0.65 m wide.
    for j in 34..=46 {
        for i in 30..=206 {
            g.set(i, j, trackplan::map::Cell::Free);
        }
    }
    for j in 34..=170 {
        for i in 194..=206 {
            g.set(i, j, trackplan::map::Cell::Free);
        }
    }
    let bend = MapHandle::new(g);
    let r = PlanRequest::new(
        Pose2::new(3.0, 2.025, 0.0),
        Pose2::new(10.025, 7.0, std::f64::consts::FRAC_PI_2),
    );
    match planner().plan(&bend, None, &r) {
        Err(PlanError::NoValidPath { expansions, .. }) => assert!(expansions > 10),
        other => panic!("{other:?}"),
    }
}

#[test]
fn budgets_give_timeout_and_a_flag_gives_cancelled() {
    let mut r = ok_request();
    r.goal = Pose2::new(18.5, 18.5, 0.0);
    r.max_expansions = 1;
    // Blocked shots force expansions: with a budget of one, the search cannot finish.
    let mut g = open_map(20.0, 20.0);
    block(&mut g, 5.0, 0.0, 5.5, 15.0);
    let walled = MapHandle::new(g);
    assert!(matches!(
        planner().plan(&walled, None, &r),
        Err(PlanError::Timeout { .. })
    ));
    let mut r2 = r.clone();
    r2.max_expansions = usize::MAX;
    r2.time_budget = Duration::from_nanos(1);
    assert!(matches!(
        planner().plan(&walled, None, &r2),
        Err(PlanError::Timeout { .. })
    ));
    let mut r3 = r.clone();
    r3.max_expansions = usize::MAX;
    r3.cancel = Some(Arc::new(AtomicBool::new(true)));
    assert!(matches!(
        planner().plan(&walled, None, &r3),
        Err(PlanError::Cancelled { .. })
    ));
}

#[test]
fn malformed_requests_are_invalid() {
    let nan = f64::NAN;
    let mut cases: Vec<PlanRequest> = Vec::new();
    for bad in [
        Pose2::new(nan, 2.0, 0.0),
        Pose2::new(2.0, f64::INFINITY, 0.0),
        Pose2::new(2.0, 2.0, nan),
    ] {
        let mut r = ok_request();
        r.start = bad;
        cases.push(r);
        let mut r = ok_request();
        r.goal = bad;
        cases.push(r);
    }
    for t in [0.0, -0.1, nan, f64::INFINITY] {
        let mut r = ok_request();
        r.tolerance.position = t;
        cases.push(r);
        let mut r = ok_request();
        r.tolerance.yaw = Some(t);
        cases.push(r);
    }
    let mut r = ok_request();
    r.time_budget = Duration::ZERO;
    cases.push(r);
    let mut r = ok_request();
    r.max_expansions = 0;
    cases.push(r);
    for (field, value) in [
        ("reverse", 0.5),
        ("cusp", -1.0),
        ("pivot", nan),
        ("range", 0.0),
        ("decay", -1.0),
        ("bending", f64::INFINITY),
        ("weight", -0.5),
    ] {
        let mut r = ok_request();
        match field {
            "reverse" => r.costs.reverse_multiplier = value,
            "cusp" => r.costs.cusp_penalty = value,
            "pivot" => r.costs.pivot_per_radian = value,
            "decay" => r.costs.clearance_decay = value,
            "bending" => r.costs.bending_weight = value,
            "weight" => r.costs.clearance_weight = value,
            _ => r.costs.inflation_radius = value,
        }
        cases.push(r);
    }
    for r in &cases {
        match plan(r) {
            Err(PlanError::InvalidRequest(msg)) => assert!(!msg.is_empty()),
            other => panic!("{r:?} gave {other:?}"),
        }
    }
}

#[test]
fn yaws_are_wrapped_not_rejected() {
    let mut r = ok_request();
    r.start.yaw += 4.0 * std::f64::consts::PI;
    r.goal.yaw -= 2.0 * std::f64::consts::PI;
    plan(&r).unwrap();
}

#[test]
fn bad_planner_configs_are_rejected() {
    let v = Vehicle::default();
    for c in [
        PlannerConfig {
            cell: 0.0,
            ..PlannerConfig::default()
        },
        PlannerConfig {
            cell: f64::NAN,
            ..PlannerConfig::default()
        },
        PlannerConfig {
            yaw_bins: 4,
            ..PlannerConfig::default()
        },
        PlannerConfig {
            heuristic_weight: 0.5,
            ..PlannerConfig::default()
        },
        PlannerConfig {
            cell: 1e9,
            ..PlannerConfig::default()
        },
        PlannerConfig {
            turn_levels: 0,
            ..PlannerConfig::default()
        },
        PlannerConfig {
            pivot_bins: [0, 6],
            ..PlannerConfig::default()
        },
        PlannerConfig {
            analytic_near: f64::NAN,
            ..PlannerConfig::default()
        },
        PlannerConfig {
            analytic_interval: 0,
            ..PlannerConfig::default()
        },
    ] {
        assert!(matches!(
            Planner::new(&v, ModelKind::Fitted, c),
            Err(PlannerError::Config(_))
        ));
    }
}

#[test]
fn error_codes_are_stable_names() {
    let codes = [
        PlanError::InvalidRequest(String::new()).code(),
        PlanError::StartOutsideMap { x: 0.0, y: 0.0 }.code(),
        PlanError::GoalOutsideMap { x: 0.0, y: 0.0 }.code(),
        PlanError::StartOccupied {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        }
        .code(),
        PlanError::GoalOccupied {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        }
        .code(),
        PlanError::NoValidPath {
            expansions: 0,
            reason: trackplan::plan::NoPathReason::Unreachable2D,
        }
        .code(),
        PlanError::Timeout {
            elapsed_ms: 0.0,
            expansions: 0,
            closest: None,
        }
        .code(),
        PlanError::Cancelled { expansions: 0 }.code(),
        PlanError::Internal(trackplan::plan::InternalError::Model(
            trackplan::model::ModelError::UnknownKind("x".into()),
        ))
        .code(),
    ];
    assert_eq!(
        codes,
        [
            "invalid_request",
            "start_outside_map",
            "goal_outside_map",
            "start_occupied",
            "goal_occupied",
            "no_valid_path",
            "timeout",
            "cancelled",
            "internal"
        ]
    );
}

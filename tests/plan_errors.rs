//! Every way a plan request can fail gets its own typed error, input by input.

mod support;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};
use support::plan::{block, open_map, planner};
use trackplan::geometry::Pose2;
use trackplan::map::MapHandle;
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::{PlanError, PlanRequest, Planner, PlannerConfig, PlannerError, RequestError};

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
fn a_tiny_budget_on_a_big_map_stops_promptly() {
    // 250 m x 250 m at 5 cm (25 million cells) with a wall across it, open only at the far
    // end: before the first expansion the 2D field must settle most of the map to know the
    // start's distance (the goal is 20 m away, the path about 480 m). The budget covers that
    // set-up. The bounds are generous for noisy machines: unchecked, the set-up alone takes
    // about 100 ms here.
    let mut g = open_map(250.0, 250.0);
    block(&mut g, 120.0, 0.0, 121.0, 245.0);
    let map = MapHandle::new(g);
    planner().prepare(&map);
    for (k, budget_ms) in [1u64, 5].into_iter().enumerate() {
        // A new goal cell each time, so no cached field helps.
        let goal = Pose2::new(130.0, 5.0 + k as f64, 0.0);
        let mut r = PlanRequest::new(Pose2::new(110.0, 5.0, 0.0), goal);
        r.time_budget = Duration::from_millis(budget_ms);
        let clock = Instant::now();
        let result = planner().plan(&map, None, &r);
        let wall = clock.elapsed().as_secs_f64() * 1e3;
        match result {
            Err(PlanError::Timeout { elapsed_ms, .. }) => {
                // The search leaves up to half of a tiny budget to post-processing.
                assert!(elapsed_ms >= 0.5 * budget_ms as f64, "{elapsed_ms} ms");
                assert!(elapsed_ms < budget_ms as f64 + 25.0, "{elapsed_ms} ms");
            }
            other => panic!("{other:?}"),
        }
        assert!(wall < budget_ms as f64 + 50.0, "{wall} ms");
    }
}

#[test]
fn an_unprepared_map_counts_its_distance_transform_against_the_budget() {
    // The same 25 million cells, not prepared: the distance transform and the row bits take
    // about 150 ms here, checked every 64 rows.
    let mut g = open_map(250.0, 250.0);
    block(&mut g, 120.0, 0.0, 121.0, 245.0);
    let map = MapHandle::new(g);
    let bare = map.heap_bytes();
    let mut r = PlanRequest::new(Pose2::new(110.0, 5.0, 0.0), Pose2::new(115.0, 5.0, 0.0));
    r.time_budget = Duration::from_millis(5);
    let planner = planner(); // its tables are built on first use
    let clock = Instant::now();
    match planner.plan(&map, None, &r) {
        Err(PlanError::Timeout { expansions: 0, .. }) => {}
        other => panic!("{other:?}"),
    }
    let wall = clock.elapsed().as_secs_f64() * 1e3;
    assert!(wall < 5.0 + 50.0, "{wall} ms");
    // Nothing half-done is kept; with time enough the plan succeeds and the fields stay.
    assert_eq!(map.heap_bytes(), bare);
    r.time_budget = Duration::from_secs(10);
    planner.plan(&map, None, &r).unwrap();
    assert!(map.heap_bytes() >= bare + 4 * 25_000_000);
}

/// The request error of `r`, checked to be what `plan` returns and to read like a good
/// compiler message: the field, the value and what is allowed.
fn refused(r: &PlanRequest, field: &str, value: &str, allowed: &str) -> RequestError {
    let e = match plan(r) {
        Err(PlanError::InvalidRequest(e)) => e,
        other => panic!("{r:?} gave {other:?}"),
    };
    // Debug, not ==: NaN values are not equal to themselves.
    assert_eq!(
        format!("{:?}", r.validate()),
        format!("{:?}", Err::<(), _>(e))
    );
    let msg = PlanError::InvalidRequest(e).to_string();
    for part in [field, value, allowed] {
        assert!(msg.contains(part), "`{msg}` does not say `{part}`");
    }
    assert!(msg.starts_with("invalid request: "), "{msg}");
    e
}

#[test]
fn non_finite_ends_are_invalid() {
    let nan = f64::NAN;
    for (bad, value) in [
        (Pose2::new(nan, 2.0, 0.0), "NaN"),
        (Pose2::new(2.0, f64::INFINITY, 0.0), "inf"),
        (Pose2::new(2.0, 2.0, nan), "NaN"),
    ] {
        let mut r = ok_request();
        r.start = bad;
        let e = refused(&r, "start", value, "must all be finite");
        assert!(matches!(e, RequestError::NonFiniteStart { .. }), "{e:?}");
        assert_eq!(e.field().as_deref(), Some("start"));
        let mut r = ok_request();
        r.goal = bad;
        let e = refused(&r, "goal", value, "must all be finite");
        assert!(matches!(e, RequestError::NonFiniteGoal { .. }), "{e:?}");
        assert_eq!(e.field().as_deref(), Some("goal"));
    }
}

#[test]
fn non_positive_tolerances_are_invalid() {
    for (t, shown) in [
        (0.0, "= 0 "),
        (-0.1, "-0.1"),
        (f64::NAN, "NaN"),
        (f64::INFINITY, "inf"),
    ] {
        let mut r = ok_request();
        r.tolerance.position = t;
        let e = refused(
            &r,
            "tolerance.position",
            shown,
            "must be finite, > 0 and at most 100 m",
        );
        assert!(matches!(e, RequestError::PositionTolerance { .. }), "{e:?}");
        let mut r = ok_request();
        r.tolerance.yaw = Some(t);
        let e = refused(&r, "tolerance.yaw", shown, "must be finite and > 0 rad");
        assert!(matches!(e, RequestError::YawTolerance { .. }), "{e:?}");
    }
}

#[test]
fn out_of_range_costs_are_invalid_and_named() {
    type Set = fn(&mut PlanRequest, f64);
    let cases: [(&str, f64, &str, &str, Set); 10] = [
        ("reverse_multiplier", 0.5, "0.5", ">= 1", |r, v| {
            r.costs.reverse_multiplier = v
        }),
        ("cusp_penalty", -1.0, "-1", ">= 0", |r, v| {
            r.costs.cusp_penalty = v
        }),
        ("pivot_per_radian", f64::NAN, "NaN", ">= 0", |r, v| {
            r.costs.pivot_per_radian = v
        }),
        ("clearance_weight", f64::INFINITY, "inf", ">= 0", |r, v| {
            r.costs.clearance_weight = v
        }),
        ("inflation_radius", 0.0, "= 0 ", "> 0", |r, v| {
            r.costs.inflation_radius = v
        }),
        ("inflation_radius", -2.0, "-2", "> 0", |r, v| {
            r.costs.inflation_radius = v
        }),
        ("clearance_decay", -1.0, "-1", ">= 0", |r, v| {
            r.costs.clearance_decay = v
        }),
        ("bending_weight", f64::NAN, "NaN", ">= 0", |r, v| {
            r.costs.bending_weight = v
        }),
        ("turn_change_penalty", -0.5, "-0.5", ">= 0", |r, v| {
            r.costs.turn_change_penalty = v
        }),
        (
            "turn_change_penalty",
            f64::INFINITY,
            "inf",
            ">= 0",
            |r, v| r.costs.turn_change_penalty = v,
        ),
    ];
    for (name, value, shown, allowed, set) in cases {
        let mut r = ok_request();
        set(&mut r, value);
        let e = refused(&r, &format!("costs.{name}"), shown, allowed);
        match e {
            RequestError::Cost { field, .. } => assert_eq!(field, name),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            format!("{:?}", r.costs.validate()),
            format!("{:?}", Err::<(), _>(e))
        );
    }
}

#[test]
fn bad_margins_and_budgets_are_invalid() {
    for (m, shown) in [(-0.1, "-0.1"), (f64::NAN, "NaN"), (20.0, "20")] {
        let mut r = ok_request();
        r.safety_margin = m;
        let e = refused(&r, "safety_margin", shown, "0 to 10 m");
        assert!(matches!(e, RequestError::SafetyMargin { .. }), "{e:?}");
    }
    let mut r = ok_request();
    r.time_budget = Duration::ZERO;
    let e = refused(&r, "time_budget", "0 s", "must be positive");
    assert_eq!(e, RequestError::ZeroTimeBudget);
    let mut r = ok_request();
    r.max_expansions = 0;
    let e = refused(&r, "max_expansions", "0", "at least 1");
    assert_eq!(e, RequestError::ZeroExpansions);
}

#[test]
fn a_map_too_large_for_the_lattice_is_invalid() {
    // 2^21 cells of 0.2 m: 419 430.4 m, so a 1000 m map at a 0.0004 m lattice... is refused by
    // the config; a 500 km extent is simply checked against the default cell.
    let config = PlannerConfig::default();
    config.check_map_extent(400_000.0, 1.0).unwrap();
    let e = config.check_map_extent(1.0, 500_000.0).unwrap_err();
    match e {
        RequestError::MapTooLarge {
            width,
            height,
            cell,
            max_side,
        } => {
            assert_eq!((width, height, cell), (1.0, 500_000.0, 0.2));
            assert!((max_side - 419_430.4).abs() < 1e-6);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(e.field(), None);
    let msg = e.to_string();
    for part in ["500000 m", "0.2 m", "2097152 cells", "419430.4"] {
        assert!(msg.contains(part), "`{msg}` does not say `{part}`");
    }
}

#[test]
fn the_first_bad_field_is_named_and_a_good_request_validates() {
    ok_request().validate().unwrap();
    let mut r = ok_request();
    r.tolerance.position = -1.0;
    r.costs.cusp_penalty = -1.0;
    assert!(matches!(
        r.validate(),
        Err(RequestError::PositionTolerance { value }) if value == -1.0
    ));
}

#[test]
fn yaws_are_wrapped_not_rejected() {
    let mut r = ok_request();
    r.start.yaw += 4.0 * std::f64::consts::PI;
    r.goal.yaw -= 2.0 * std::f64::consts::PI;
    plan(&r).unwrap();
}

#[test]
fn bad_planner_configs_are_rejected_by_field() {
    let v = Vehicle::default();
    let d = PlannerConfig::default;
    let cases: Vec<(PlannerConfig, &str, &str, &str)> = vec![
        (
            PlannerConfig { cell: 0.0, ..d() },
            "cell",
            "= 0 ",
            "0.01 to 10 m",
        ),
        (
            PlannerConfig {
                cell: f64::NAN,
                ..d()
            },
            "cell",
            "NaN",
            "0.01 to 10 m",
        ),
        (
            PlannerConfig { cell: 1e9, ..d() },
            "cell",
            "1000000000",
            "0.01 to 10 m",
        ),
        (
            PlannerConfig { yaw_bins: 4, ..d() },
            "yaw_bins",
            "= 4 ",
            "8 to 720",
        ),
        (
            PlannerConfig {
                yaw_bins: 1000,
                ..d()
            },
            "yaw_bins",
            "1000",
            "8 to 720",
        ),
        (
            PlannerConfig {
                heuristic_weight: 0.5,
                ..d()
            },
            "heuristic_weight",
            "0.5",
            "1 to 10",
        ),
        (
            PlannerConfig {
                turn_levels: 0,
                ..d()
            },
            "turn_levels",
            "= 0 ",
            "1 to 8",
        ),
        (
            PlannerConfig {
                turn_levels: 9,
                ..d()
            },
            "turn_levels",
            "= 9 ",
            "1 to 8",
        ),
        (
            PlannerConfig {
                pivot_bins: [0, 6],
                ..d()
            },
            "pivot_bins",
            "[0, 6]",
            "1 to yaw_bins / 2 = 36",
        ),
        (
            PlannerConfig { yaw_bins: 8, ..d() },
            "pivot_bins",
            "[2, 6]",
            "1 to yaw_bins / 2 = 4",
        ),
        (
            PlannerConfig {
                analytic_near: f64::NAN,
                ..d()
            },
            "analytic_near",
            "NaN",
            "> 0",
        ),
        (
            PlannerConfig {
                analytic_near: -3.0,
                ..d()
            },
            "analytic_near",
            "-3",
            "> 0",
        ),
        (
            PlannerConfig {
                analytic_interval: 0,
                ..d()
            },
            "analytic_interval",
            "= 0 ",
            "at least 1",
        ),
    ];
    for (c, field, shown, allowed) in cases {
        let e = match Planner::new(&v, ModelKind::Fitted, c) {
            Err(PlannerError::Config(e)) => e,
            other => panic!("{c:?} gave {other:?}"),
        };
        assert_eq!(
            format!("{:?}", c.validate()),
            format!("{:?}", Err::<(), _>(e.clone()))
        );
        assert_eq!(e.field(), Some(field));
        let msg = PlannerError::Config(e).to_string();
        assert!(msg.starts_with("invalid planner config: "), "{msg}");
        for part in [&format!("`{field}`"), shown, allowed] {
            assert!(msg.contains(part), "`{msg}` does not say `{part}`");
        }
    }
    PlannerConfig::default().validate().unwrap();
}

#[test]
fn error_codes_are_stable_names() {
    let codes = [
        PlanError::InvalidRequest(RequestError::ZeroExpansions).code(),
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
        PlanError::CannotStop {
            speed: 1.0,
            stopping_distance: 1.0,
            free_distance: 0.5,
            stopping: Vec::new(),
        }
        .code(),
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
            "cannot_stop",
            "internal"
        ]
    );
    // The published list is exactly the codes the variants give.
    assert_eq!(codes, trackplan::PlanError::CODES);
}

/// Poses beyond the documented bounds (`trackplan::plan::limits`) are refused by the library
/// itself, naming the end, so every front end refuses the same values.
#[test]
fn poses_beyond_the_limits_are_invalid() {
    use trackplan::plan::limits::{MAX_POSE_COORDINATE, MAX_POSITION_TOLERANCE, MAX_YAW};
    let far = MAX_POSE_COORDINATE * 1.5;
    for (start, field) in [(true, "start"), (false, "goal")] {
        for (x, yaw) in [(far, 0.0), (1.0, MAX_YAW * 2.0)] {
            let mut r = ok_request();
            let p = Pose2::new(x, 1.0, yaw);
            if start {
                r.start = p;
            } else {
                r.goal = p;
            }
            match r.validate() {
                Err(e @ RequestError::PoseOutOfRange { .. }) => {
                    assert_eq!(e.field().as_deref(), Some(field))
                }
                other => panic!("{field} {x} {yaw}: {other:?}"),
            }
        }
    }
    let mut r = ok_request();
    r.tolerance.position = MAX_POSITION_TOLERANCE * 2.0;
    assert!(matches!(
        r.validate(),
        Err(RequestError::PositionTolerance { .. })
    ));
    r.tolerance.position = MAX_POSITION_TOLERANCE;
    assert!(r.validate().is_ok());
}

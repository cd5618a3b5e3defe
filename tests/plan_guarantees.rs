//! The planner's guarantees, checked independently of its own swept checks.

mod support;

use std::f64::consts::PI;
use support::geometry::shifted;
use support::plan::{
    assert_valid, block, for_each_dense_pose, new_planner, open_map, path_curvature, planner,
    shipped,
};
use support::{checker_for, data, default_checker};
use trackplan::geometry::Pose2;
use trackplan::map::{CollisionChecker, MapHandle, PointObstacles};
use trackplan::model::{ModelKind, TurningModel, Vehicle};
use trackplan::plan::{PlanError, PlanMode, PlanRequest, Planner, PlannerConfig, SegmentKind};

#[test]
fn a_straight_goal_ahead_in_free_space_is_exactly_one_line() {
    let map = MapHandle::new(open_map(20.0, 20.0));
    for mode in PlanMode::ALL {
        let req = PlanRequest::new(Pose2::new(3.0, 10.0, 0.0), Pose2::new(15.0, 10.0, 0.0))
            .with_mode(mode);
        let plan = planner().plan(&map, None, &req).unwrap();
        assert_eq!(plan.segments.len(), 1, "{mode}: {:?}", plan.segments);
        let s = plan.segments[0];
        assert_eq!(s.kind(), SegmentKind::Line);
        assert!((s.length() - 12.0).abs() < 1e-9);
        assert_eq!(s.direction(), 1);
        assert_eq!(s.sprockets().unwrap().left, s.sprockets().unwrap().right);
        assert_valid(&map, &req, &plan);
    }
}

#[test]
fn a_goal_behind_is_a_pivot_and_a_line_for_tracks_and_a_reverse_line_otherwise() {
    let map = MapHandle::new(open_map(20.0, 20.0));
    let req = PlanRequest::new(Pose2::new(12.0, 10.0, 0.0), Pose2::new(5.0, 10.0, PI));
    let plan = planner().plan(&map, None, &req).unwrap();
    // Pivot half a turn (0.4 m/rad * pi = 1.26 m) beats backing up 7 m at 1.5x (3.5 m extra).
    let kinds: Vec<SegmentKind> = plan.segments.iter().map(|s| s.kind()).collect();
    assert_eq!(
        kinds,
        [SegmentKind::Pivot, SegmentKind::Line],
        "{:?}",
        plan.segments
    );
    assert!((plan.stats.pivot_angle - PI).abs() < 1e-9);
    assert!((plan.stats.length - 7.0).abs() < 1e-9);
    assert_valid(&map, &req, &plan);

    // With reversing as cheap as driving, backing straight up is optimal (with the default
    // 1.5x multiplier a turn-around-and-drive manoeuvre is cheaper).
    let mut backwards = PlanRequest::new(Pose2::new(12.0, 10.0, 0.0), Pose2::new(5.0, 10.0, 0.0))
        .with_mode(PlanMode::Reverse);
    backwards.costs.reverse_multiplier = 1.0;
    let plan = planner().plan(&map, None, &backwards).unwrap();
    assert_eq!(plan.segments.len(), 1);
    assert_eq!(plan.segments[0].direction(), -1);
    assert!((plan.stats.reverse_length - 7.0).abs() < 1e-9);
}

#[test]
fn arcs_use_the_fitted_turning_model_not_the_ideal_drive() {
    let v = Vehicle::default();
    let fitted = TurningModel::build(ModelKind::Fitted, &v).unwrap();
    let ideal = TurningModel::build(ModelKind::Ideal, &v).unwrap();
    // The tightest real arc is about 1.8x the ideal radius d/2 (c1 = 1.62).
    assert!(fitted.max_curvature() < 0.6 * ideal.max_curvature());
    let set = planner().primitives(PlanMode::Tracked);
    for p in set.primitives.iter().filter(|p| !p.is_pivot()) {
        assert!(p.curvature.abs() <= fitted.max_curvature() * (1.0 + 1e-9));
        // Each primitive's sprocket command, pushed through the model, drives its arc.
        let m = fitted.forward(p.sprockets().unwrap()).unwrap();
        assert!((m.curvature() - p.curvature).abs() < 1e-9 * (1.0 + p.curvature.abs()));
        assert!((p.sprockets().unwrap().max_abs() - v.max_sprocket_speed).abs() < 1e-9);
    }
    assert!(set.step > std::f64::consts::SQRT_2 * planner().config().cell);
    // A U-turn in forward mode needs a circle at least the fitted minimum radius wide.
    let map = MapHandle::new(open_map(20.0, 20.0));
    let req = PlanRequest::new(Pose2::new(8.0, 8.0, 0.0), Pose2::new(8.0, 10.0, PI))
        .with_mode(PlanMode::Forward);
    let plan = planner().plan(&map, None, &req).unwrap();
    for s in plan
        .segments
        .iter()
        .filter(|s| s.kind() == SegmentKind::Arc)
    {
        let m = fitted.forward(s.sprockets().unwrap()).unwrap();
        assert!((m.curvature() - s.curvature()).abs() < 1e-6, "{s:?}");
    }
    assert_valid(&map, &req, &plan);
}

#[test]
fn the_pose_curvature_probe_measures_circles_and_ignores_pivots_and_cusps() {
    // Points 5 cm apart on a circle of radius 0.5 m (and a straight lead-in) bend at 2 1/m.
    let r = 0.5;
    let mut poses: Vec<Pose2> = (0..20)
        .map(|k| Pose2::new(-1.0 + 0.05 * k as f64, -r, 0.0))
        .collect();
    poses.extend((0..=30).map(|k| {
        let t = 0.1 * k as f64;
        Pose2::new(r * t.sin(), -r * t.cos(), t)
    }));
    assert!((path_curvature(&poses) - 2.0).abs() < 1e-9);
    // Drive east, pivot a quarter turn in place, drive north: no bend is measured.
    let mut corner: Vec<Pose2> = (0..=10)
        .map(|k| Pose2::new(0.05 * k as f64, 0.0, 0.0))
        .collect();
    corner.extend((0..=9).map(|k| Pose2::new(0.5, 0.0, 0.1 * PI / 2.0 * k as f64 / 0.9)));
    corner.extend((1..=10).map(|k| Pose2::new(0.5, 0.05 * k as f64, PI / 2.0)));
    assert_eq!(path_curvature(&corner), 0.0);
    // Drive east then back up along a slight curve: the cusp is not a bend, the curve is.
    let mut cusp: Vec<Pose2> = (0..=10)
        .map(|k| Pose2::new(0.05 * k as f64, 0.0, 0.0))
        .collect();
    cusp.extend((1..=10).map(|k| {
        let t = 0.05 * k as f64;
        Pose2::new(
            0.5 + 10.0 * (-t / 10.0).sin(),
            10.0 * (1.0 - (t / 10.0).cos()),
            0.0,
        )
    }));
    assert!(
        (path_curvature(&cusp) - 0.1).abs() < 1e-6,
        "{}",
        path_curvature(&cusp)
    );
}

#[test]
fn every_turning_model_plans() {
    let map = shipped("warehouse");
    let req = PlanRequest::new(Pose2::new(2.0, 3.0, PI / 2.0), Pose2::new(20.0, 16.0, 0.0));
    for kind in ModelKind::ALL {
        // Warmed up: the lazily built curve tables count against the 1 s budget, and a busy
        // machine must not time this out.
        let p = new_planner(kind);
        let plan = p.plan(&map, None, &req).unwrap();
        let bent = path_curvature(&plan.poses);
        let cap = p.model().max_curvature();
        assert!(bent <= cap * (1.0 + 1e-6), "{kind}: {bent} > {cap} 1/m");
        // The probe sees the turns: this route needs tight ones somewhere (the smoother
        // widens the tightest arcs, so not necessarily the model's tightest).
        assert!(bent > 0.25 * cap, "{kind}: {bent} 1/m");
    }
}

#[test]
fn primitive_radii_match_the_closed_form_and_the_physics() {
    // Independent of the model code: R_y = c1 (d/2)(1 + q)/(1 - q) + c2 for the slow/fast
    // ratio q of the primitive's own sprocket command (eq. 21 with eq. 19), and the MWD
    // solver at that command agrees within the fit's 1.1 % error.
    let v = Vehicle::default();
    let fit = trackplan::model::fit(&v, &trackplan::model::FitGrid::default())
        .unwrap()
        .coefficients;
    let solver = trackplan::model::MwdSolver::new(&v);
    for p in planner().primitives(PlanMode::Tracked).primitives.iter() {
        if p.is_pivot() || p.curvature == 0.0 {
            continue;
        }
        let s = p.sprockets().unwrap();
        let (slow, fast) = if s.left.abs() < s.right.abs() {
            (s.left, s.right)
        } else {
            (s.right, s.left)
        };
        let q = slow / fast;
        let radius = fit.c1 * 0.5 * v.gauge * (1.0 + q) / (1.0 - q) + fit.c2;
        assert!(
            (1.0 / p.curvature.abs() - radius).abs() < 1e-9 * radius,
            "{p:?}"
        );
        let (truth, _) = solver.solve_motion(s).unwrap();
        let rel = (truth.icr_y().abs() - radius).abs() / radius;
        assert!(
            rel < 0.012,
            "primitive radius {radius} vs physics {}",
            truth.icr_y()
        );
        // Left turns when the right track is faster, forward or reverse.
        assert_eq!(p.curvature > 0.0, s.right.abs() > s.left.abs());
    }
}

#[test]
fn segment_commands_match_their_geometry() {
    let map = shipped("warehouse");
    let req = PlanRequest::new(Pose2::new(2.0, 3.0, PI / 2.0), Pose2::new(20.0, 16.0, 0.0));
    let plan = planner().plan(&map, None, &req).unwrap();
    assert_valid(&map, &req, &plan);
    let model = planner().model();
    for s in &plan.segments {
        match s.kind() {
            SegmentKind::Pivot => {
                assert_eq!(s.sprockets().unwrap().left, -s.sprockets().unwrap().right)
            }
            SegmentKind::Line => {
                assert_eq!(s.sprockets().unwrap().left, s.sprockets().unwrap().right)
            }
            _ => {
                let m = model.forward(s.sprockets().unwrap()).unwrap();
                assert!((m.curvature() - s.curvature()).abs() < 1e-6);
                assert_eq!(m.forward_speed.signum(), f64::from(s.direction()));
            }
        }
    }
}

#[test]
fn forward_mode_never_reverses_or_pivots_and_reverse_mode_never_pivots() {
    let map = shipped("yard");
    let (start, goal) = (
        Pose2::new(3.0, 15.0, 0.0),
        Pose2::new(26.0, 20.0, -PI / 2.0),
    );
    for mode in [PlanMode::Forward, PlanMode::Reverse] {
        let req = PlanRequest::new(start, goal).with_mode(mode);
        let plan = planner().plan(&map, None, &req).unwrap();
        assert_valid(&map, &req, &plan);
        assert!(plan.segments.iter().all(|s| !s.is_pivot()));
        if mode == PlanMode::Forward {
            assert!(plan.segments.iter().all(|s| s.direction() == 1));
            assert_eq!(plan.stats.cusps, 0);
        }
    }
}

#[test]
fn a_dead_end_corridor_needs_the_tracked_mode() {
    // A 1.1 m wide, 8 m long dead-end corridor: too narrow for any forward U-turn (the
    // fitted minimum radius is 0.45 m and the footprint 0.8 m long) but wide enough to pivot
    // (the 0.5 m circumscribed radius fits).
    let mut g = open_map(12.0, 6.0);
    block(&mut g, 0.0, 0.0, 12.0, 2.45);
    block(&mut g, 0.0, 3.55, 12.0, 6.0);
    block(&mut g, 0.0, 0.0, 0.5, 6.0);
    let map = MapHandle::new(g);
    let start = Pose2::new(8.0, 3.0, 0.0);
    let goal = Pose2::new(3.0, 3.0, PI);
    let tracked = PlanRequest::new(start, goal);
    let plan = planner().plan(&map, None, &tracked).unwrap();
    assert_valid(&map, &tracked, &plan);
    assert!(plan.stats.pivot_angle > 2.0, "{:?}", plan.segments);
    let forward = tracked.clone().with_mode(PlanMode::Forward);
    assert!(matches!(
        planner().plan(&map, None, &forward),
        Err(PlanError::NoValidPath { .. })
    ));
}

#[test]
fn an_offset_footprint_turns_about_the_body_origin() {
    // A 1.3 m wide dead-end corridor and a 1.0 m x 0.6 m footprint: centred, its pivot
    // circle (radius 0.583 m) fits; 0.15 m ahead of the origin (0.716 m) it does not, so the
    // offset robot must turn back some other way.
    let mut g = open_map(12.0, 6.0);
    block(&mut g, 0.0, 0.0, 12.0, 2.35);
    block(&mut g, 0.0, 3.65, 12.0, 6.0);
    block(&mut g, 0.0, 0.0, 0.5, 6.0);
    let corridor = MapHandle::new(g);
    let warehouse = shipped("warehouse");
    let vehicle = |offset: f64| Vehicle {
        footprint_length: 1.0,
        footprint_offset: offset,
        ..Vehicle::default()
    };
    let centred = checker_for(&corridor, &vehicle(0.0));
    // Free when the rectangle is moved 0.15 m ahead along the heading (checked with a
    // centred footprint there: independent of the offset code).
    let free_ahead = |checker: &CollisionChecker, p: Pose2| checker.pose_free(shifted(p, 0.15));
    let plan = |offset: f64, map: &MapHandle, request: &PlanRequest| {
        let v = vehicle(offset);
        v.validate().unwrap();
        Planner::new(&v, ModelKind::Fitted, PlannerConfig::default())
            .unwrap()
            .plan(map, None, request)
            .unwrap()
    };
    let turn_back = PlanRequest::new(Pose2::new(8.0, 3.0, 0.0), Pose2::new(3.0, 3.0, PI));
    let route = PlanRequest::new(Pose2::new(2.0, 3.0, PI / 2.0), Pose2::new(20.0, 16.0, 0.0));
    // The centred robot's turn would hit the wall with the rectangle moved ahead.
    let mut hits = 0;
    for_each_dense_pose(&plan(0.0, &corridor, &turn_back), |p| {
        hits += usize::from(!free_ahead(&centred, p))
    });
    assert!(hits > 0);
    for (map, request) in [(&corridor, &turn_back), (&warehouse, &route)] {
        let checker = checker_for(map, &vehicle(0.0));
        let mut poses = 0;
        for_each_dense_pose(&plan(0.15, map, request), |p| {
            assert!(free_ahead(&checker, p), "collision at {p:?}");
            poses += 1;
        });
        assert!(poses > 500, "{poses}");
    }
}

#[test]
fn the_narrow_corridor_map_is_drivable() {
    let map = shipped("corridor");
    let req = PlanRequest::new(Pose2::new(2.5, 2.5, 0.0), Pose2::new(17.5, 9.5, 0.0));
    let plan = planner().plan(&map, None, &req).unwrap();
    assert_valid(&map, &req, &plan);
    // The corridor's centreline is 3.5 + 4.5 + 3.5 + 3 + 3.5 + 1 = 19 m plus the rooms.
    assert!(plan.stats.length > 18.0 && plan.stats.length < 22.0);
}

#[test]
fn same_request_same_answer() {
    let map = shipped("yard");
    let req = PlanRequest::new(Pose2::new(2.0, 2.0, 0.0), Pose2::new(27.0, 27.0, 3.0));
    let a = planner().plan(&map, None, &req).unwrap();
    let b = planner().plan(&map, None, &req).unwrap();
    assert_eq!(a.segments, b.segments);
    assert_eq!(a.poses, b.poses);
    assert_eq!(a.stats.expansions, b.stats.expansions);
    assert_valid(&map, &req, &a);
}

#[test]
fn any_heading_goals_end_at_the_position() {
    let map = shipped("yard");
    let mut req = PlanRequest::new(Pose2::new(3.0, 3.0, 0.0), Pose2::new(15.0, 26.0, 0.0));
    req.tolerance.yaw = None;
    let plan = planner().plan(&map, None, &req).unwrap();
    assert_valid(&map, &req, &plan);
}

#[test]
fn sensor_points_are_avoided() {
    let map = MapHandle::new(open_map(20.0, 20.0));
    let req = PlanRequest::new(Pose2::new(3.0, 10.0, 0.0), Pose2::new(15.0, 10.0, 0.0));
    // A wall of points across the straight line, open at the top.
    let points: Vec<_> = (0..120)
        .map(|k| trackplan::geometry::Point2::new(9.0, 4.0 + 0.1 * k as f64))
        .collect();
    let obstacles = std::sync::Arc::new(PointObstacles::new(&points).unwrap());
    let plan = planner().plan(&map, Some(obstacles.clone()), &req).unwrap();
    assert!(plan.segments.len() > 1);
    assert!(
        plan.poses.iter().any(|p| p.y > 15.5),
        "goes round the top of the wall"
    );
    let checker = default_checker(&map).with_obstacles(obstacles);
    for s in &plan.segments {
        assert!(checker.motion_free(s.start, &s.shape));
    }
    // The static map itself is unchanged: without the points the straight line is back.
    assert_eq!(planner().plan(&map, None, &req).unwrap().segments.len(), 1);
}

#[test]
fn nav2_benchmark_pairs_give_valid_paths() {
    let Some(nav2) = data::nav2(20) else {
        return;
    };
    for &(start, goal) in nav2.pairs.iter().take(12) {
        let req = PlanRequest::new(start, goal);
        let plan = planner().plan(&nav2.map, None, &req).unwrap();
        assert_valid(&nav2.map, &req, &plan);
    }
}

#[test]
fn one_planner_serves_threads_in_parallel_with_the_same_answers() {
    let map = shipped("yard");
    let reqs: Vec<PlanRequest> = [(3.0, 3.0), (27.0, 3.0), (3.0, 27.0), (15.0, 5.0)]
        .iter()
        .map(|&(x, y)| PlanRequest::new(Pose2::new(x, y, 0.0), Pose2::new(26.0, 26.0, 1.0)))
        .collect();
    let serial: Vec<_> = reqs
        .iter()
        .map(|r| planner().plan(&map, None, r).unwrap())
        .collect();
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = reqs
            .iter()
            .map(|r| {
                let map = map.clone();
                scope.spawn(move || planner().plan(&map, None, r).unwrap())
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (a, b) in serial.iter().zip(&parallel) {
        assert_eq!(a.segments, b.segments);
    }
    for (r, p) in reqs.iter().zip(&serial) {
        assert_valid(&map, r, p);
    }
}

#[test]
fn a_safety_margin_is_kept_along_the_whole_path() {
    let map = shipped("yard");
    let checker = default_checker(&map);
    for (start, goal) in [
        (Pose2::new(3.0, 15.0, 0.0), Pose2::new(27.0, 15.0, 0.0)),
        (Pose2::new(2.0, 2.0, 0.0), Pose2::new(27.0, 27.0, 3.0)),
    ] {
        let plain = planner()
            .plan(&map, None, &PlanRequest::new(start, goal))
            .unwrap();
        let mut req = PlanRequest::new(start, goal);
        req.safety_margin = 0.25;
        let plan = planner().plan(&map, None, &req).unwrap();
        assert_valid(&map, &req, &plan);
        let m = plan.stats.safety_margin;
        // Reduced where an end has less room (minus the sweeps' own 5 cm), never raised.
        assert!(m > 0.1 && m <= 0.25, "margin used {m}");
        for_each_dense_pose(&plan, |p| {
            assert!(
                checker.pose_free_with_margin(p, m - 1e-9),
                "closer than {m} at {p:?}"
            )
        });
        assert!(plan.stats.min_clearance > plain.stats.min_clearance);
    }
    let mut bad = PlanRequest::new(Pose2::new(3.0, 15.0, 0.0), Pose2::new(27.0, 15.0, 0.0));
    for v in [-0.1, f64::NAN, 20.0] {
        bad.safety_margin = v;
        assert!(matches!(
            planner().plan(&map, None, &bad),
            Err(trackplan::plan::PlanError::InvalidRequest(
                trackplan::plan::RequestError::SafetyMargin { .. }
            ))
        ));
    }
}

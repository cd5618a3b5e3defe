//! Replanning toward the same goal from a state on the plan being followed: the rest of the
//! previous plan is kept when it still serves (same geometry, no search), and planned afresh
//! when the robot is off it, the goal moved, or an obstacle now blocks it.

mod support;

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;
use support::plan::{assert_valid, planner, profiler};
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{MapHandle, PointObstacles};
use trackplan::model::ModelKind;
use trackplan::path::MotionState;
use trackplan::pipeline::{plan_and_time, Timed};
use trackplan::plan::{PlanError, PlanRequest, PlanResult, RequestError, Segment, StageOutcome};

/// Plans and times `request` on `map`.
fn plan(map: &MapHandle, request: &PlanRequest, points: &[Point2]) -> (PlanResult, Timed) {
    let obstacles = (!points.is_empty()).then(|| Arc::new(PointObstacles::new(points).unwrap()));
    let t = plan_and_time(
        planner(),
        map,
        obstacles,
        request,
        Some(&profiler(ModelKind::Fitted)),
    )
    .unwrap();
    assert_valid(map, request, &t.plan);
    (t.plan, t.timed.expect("a plan that moves"))
}

/// The replan of `request` from the state of `old` at `t`, with `old`'s segments as the
/// previous plan.
fn replan_at(request: &PlanRequest, old: &(PlanResult, Timed), t: f64) -> (PlanRequest, f64) {
    let at = old.1.trajectory.state_at(t);
    let mut again = request.clone();
    again.start = at.pose;
    again.start_state = at.motion;
    again.previous = Some(old.0.segments.clone().into());
    (again, at.travelled)
}

/// The pose `d` (m) along the drives of `segments` (pivots are passed by).
fn pose_along(segments: &[Segment], mut d: f64) -> Pose2 {
    for s in segments {
        let l = s.travel();
        if d <= l || std::ptr::eq(s, segments.last().unwrap()) {
            return if s.is_pivot() {
                s.end()
            } else {
                s.pose_at(d.min(l))
            };
        }
        d -= l;
    }
    segments.last().map_or(Pose2::default(), Segment::end)
}

fn requests() -> Vec<PlanRequest> {
    vec![
        PlanRequest::new(Pose2::new(2.0, 3.0, FRAC_PI_2), Pose2::new(20.0, 16.0, 0.0)),
        PlanRequest::new(
            Pose2::new(15.0, 10.0, std::f64::consts::PI),
            Pose2::new(2.0, 3.0, -FRAC_PI_2),
        ),
        PlanRequest::new(Pose2::new(6.0, 10.0, 0.0), Pose2::new(20.0, 16.0, 0.0)),
    ]
}

#[test]
fn a_replan_on_the_previous_plan_keeps_its_rest_without_a_search() {
    let map = support::plan::shipped("warehouse");
    let mut kept = 0;
    for request in requests() {
        let old = plan(&map, &request, &[]);
        let duration = old.1.trajectory.duration();
        for k in 1..8 {
            let t = duration * k as f64 / 8.0;
            let (again, travelled) = replan_at(&request, &old, t);
            let what = format!("{:?} at t = {t}", request.start);
            let (new, timed) = plan(&map, &again, &[]);
            if !new.stats.reused {
                // Only a start the vehicle cannot brake from before a pivot or cusp may
                // be planned afresh.
                assert!(again.start_state.is_moving(), "{what}");
                continue;
            }
            kept += 1;
            assert_eq!(new.stats.expansions, 0, "{what}");
            assert_eq!(
                new.stats.stages.search.outcome,
                StageOutcome::Skipped,
                "{what}"
            );
            assert_eq!(new.stats.stages.reuse.outcome, StageOutcome::Done, "{what}");
            // The same geometry: every 10 cm of the rest lies on the old plan.
            let length: f64 = new.segments.iter().map(Segment::travel).sum();
            let mut d = 0.0;
            while d <= length {
                let (a, b) = (
                    pose_along(&new.segments, d),
                    pose_along(&old.0.segments, travelled + d),
                );
                assert!(
                    a.position().distance(b.position()) < 1e-6,
                    "{what}: {d} m in"
                );
                d += 0.1;
            }
            // And the timing continues the motion: the start speed, curvature and pose.
            let r = timed.trajectory.reference(0.0);
            assert!(
                r.pose.position().distance(again.start.position()) < 1e-9,
                "{what}"
            );
            assert!(
                (r.v / r.side_slip.cos() - again.start_state.speed).abs() < 1e-3,
                "{what}"
            );
            assert!(
                (r.curvature - again.start_state.curvature).abs() < 1e-9,
                "{what}"
            );
        }
    }
    assert!(kept >= 15, "only {kept} replans kept the previous plan");
}

#[test]
fn off_the_plan_another_goal_or_a_new_obstacle_plans_afresh() {
    let map = support::plan::shipped("warehouse");
    let request = requests().remove(0);
    let old = plan(&map, &request, &[]);
    let (again, travelled) = replan_at(&request, &old, 0.3 * old.1.trajectory.duration());
    assert!(again.start_state.is_moving());
    assert!(plan(&map, &again, &[]).0.stats.reused);
    // A curvature read from sampled references, 5e-4 1/m off: still kept, timed from it.
    let mut sampled = again.clone();
    sampled.start_state.curvature += 5e-4;
    let (p, timed) = plan(&map, &sampled, &[]);
    assert!(p.stats.reused);
    let r = timed.trajectory.reference(0.0);
    assert!((r.curvature - sampled.start_state.curvature).abs() < 1e-9);
    // 5e-3 1/m off is another motion: a fresh plan (with its lead-in).
    sampled.start_state.curvature += 4.5e-3;
    assert!(!plan(&map, &sampled, &[]).0.stats.reused);
    // 5 cm to the side of the plan, at rest: a fresh plan.
    let mut off = again.clone();
    let (s, c) = again.start.yaw.sin_cos();
    off.start = Pose2::new(
        again.start.x - 0.05 * s,
        again.start.y + 0.05 * c,
        again.start.yaw,
    );
    off.start_state = MotionState::REST;
    let (p, _) = plan(&map, &off, &[]);
    assert!(!p.stats.reused && p.stats.expansions > 0);
    // The goal a metre away: a fresh plan.
    let mut elsewhere = again.clone();
    elsewhere.goal = Pose2::new(request.goal.x - 1.0, request.goal.y, request.goal.yaw);
    let (p, _) = plan(&map, &elsewhere, &[]);
    assert!(!p.stats.reused);
    // A disc of points on the rest, 3 m ahead: a fresh plan that goes around it.
    let ahead = pose_along(&old.0.segments, travelled + 3.0);
    let disc: Vec<Point2> = (0..24)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 24.0;
            Point2::new(ahead.x + 0.15 * a.cos(), ahead.y + 0.15 * a.sin())
        })
        .collect();
    let (p, _) = plan(&map, &again, &disc);
    assert!(!p.stats.reused, "{:?}", p.stats);
    // Moving exactly at the end of the first segment (the cut is nothing): the rest starts
    // on the next segment, on the start's curvature, and is timed from the start state.
    let first = old.0.segments[0].travel();
    let (mut lo, mut hi) = (0.0, old.1.trajectory.duration());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if old.1.trajectory.state_at(mid).travelled < first {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (at_joint, _) = replan_at(&request, &old, hi);
    assert!(at_joint.start_state.is_moving());
    let (p, timed) = plan(&map, &at_joint, &[]);
    let r = timed.trajectory.reference(0.0);
    assert!(
        (r.curvature - at_joint.start_state.curvature).abs() < 1e-9,
        "{:?}",
        p.stats
    );
}

#[test]
fn a_previous_plan_that_is_not_one_is_refused_naming_it() {
    let map = support::plan::shipped("warehouse");
    let request = requests().remove(0);
    let old = plan(&map, &request, &[]).0.segments;
    let refused = |segments: Vec<Segment>| {
        let mut r = request.clone();
        r.previous = Some(segments.into());
        match planner().plan(&map, None, &r) {
            Err(PlanError::InvalidRequest(e @ RequestError::Previous { .. })) => {
                assert_eq!(e.field().as_deref(), Some("previous"));
                e.to_string()
            }
            other => panic!("{:?}", other.map(|p| p.stats)),
        }
    };
    let mut nan = old.clone();
    nan[1].start.x = f64::NAN;
    assert!(refused(nan).contains("segment 1"));
    let mut gap = old.clone();
    gap[2].start.x += 0.5;
    assert!(refused(gap)
        .contains("segment 2 is refused: it must start where the segment before it ends"));
    let mut zero = old.clone();
    zero[0] = zero[0].with_length(-1.0);
    assert!(refused(zero).contains("segment 0"));
}

#[test]
fn the_largest_previous_plan_is_checked_within_the_budget() {
    let map = support::plan::shipped("warehouse");
    // 10,000 pieces of 1.5 mm along the first aisle (15 m), the goal at its end.
    let start = Pose2::new(2.0, 3.0, FRAC_PI_2);
    let mut previous = Vec::with_capacity(trackplan::plan::MAX_PREVIOUS_SEGMENTS);
    let mut at = start;
    for i in 0..trackplan::plan::MAX_PREVIOUS_SEGMENTS {
        let s = Segment::transition(at, 0.0015, 0.0, if i % 2 == 0 { 1e-3 } else { 0.0 }, 1);
        at = s.end();
        previous.push(s);
    }
    for budget_ms in [1, 5, 20] {
        let mut request = PlanRequest::new(start, at);
        request.previous = Some(previous.clone().into());
        request.time_budget = std::time::Duration::from_millis(budget_ms);
        let began = std::time::Instant::now();
        let answer = planner().plan(&map, None, &request);
        let took = began.elapsed().as_secs_f64() * 1e3;
        // Within the budget plus the answer's own reserve (dense poses and measures).
        assert!(
            took < budget_ms as f64 + 30.0,
            "{budget_ms} ms budget: {took} ms"
        );
        match answer {
            Ok(p) => assert_valid(&map, &request, &p),
            Err(PlanError::Timeout { .. }) => {}
            Err(e) => panic!("{e}"),
        }
    }
}

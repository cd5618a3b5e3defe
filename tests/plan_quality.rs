//! Path quality, checked from outside the planner: curvature continuity, no tiny pieces,
//! clothoids that follow their closed form, clearance measured by brute force, side slip
//! from the turning model, and the shape targets on the shipped example and the Nav2 pairs.

mod support;

use std::f64::consts::{FRAC_PI_2, PI};
use support::data;
use support::plan::{assert_valid, planner, shipped};
use trackplan::geometry::{angle_diff, Point2, Pose2};
use trackplan::map::MapHandle;
use trackplan::plan::primitives::arc_command;
use trackplan::plan::{PlanRequest, PlanResult, Segment, SegmentKind};

/// Exact distance from the default footprint at `pose` to the nearest blocked cell square,
/// by brute force over every blocked cell within `reach` (m), written here from scratch:
/// the footprint's boundary and each square's boundary sampled every 0.5 mm, nearest pair.
/// Good to the sampling step; the outside of the map is ignored (the tests keep inside).
fn brute_clearance(map: &MapHandle, pose: Pose2, reach: f64) -> f64 {
    let g = map.grid();
    let res = g.resolution();
    let (hl, hw) = (0.4, 0.3);
    let (s, c) = pose.yaw.sin_cos();
    let step = 5e-4;
    let mut rect = Vec::new();
    let corners: [(f64, f64); 4] = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)];
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let n = ((b.0 - a.0).hypot(b.1 - a.1) / step).ceil() as usize;
        for k in 0..n {
            let t = k as f64 / n as f64;
            let (bx, by) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            rect.push(Point2::new(
                pose.x + c * bx - s * by,
                pose.y + s * bx + c * by,
            ));
        }
    }
    let o = g.origin();
    let (i0, i1) = (
        ((pose.x - reach - o.x) / res).floor() as i64,
        ((pose.x + reach - o.x) / res).ceil() as i64,
    );
    let (j0, j1) = (
        ((pose.y - reach - o.y) / res).floor() as i64,
        ((pose.y + reach - o.y) / res).ceil() as i64,
    );
    let mut best = f64::INFINITY;
    for j in j0.max(0)..j1.min(g.height() as i64) {
        for i in i0.max(0)..i1.min(g.width() as i64) {
            if !g.is_blocked(i, j) {
                continue;
            }
            let (x0, y0) = (o.x + i as f64 * res, o.y + j as f64 * res);
            for q in &rect {
                // Distance from a point to the square, in closed form.
                let dx = (x0 - q.x).max(q.x - x0 - res).max(0.0);
                let dy = (y0 - q.y).max(q.y - y0 - res).max(0.0);
                best = best.min(dx.hypot(dy));
            }
        }
    }
    best
}

/// Integrates a drive segment with 20000 Euler-Heun steps of the curvature law written
/// here (kappa linear in travelled length), independent of the library's integrator.
fn integrate(s: &Segment) -> Pose2 {
    let n = 20_000;
    let h = s.length() / n as f64;
    let dir = f64::from(s.direction());
    let (mut x, mut y, mut yaw) = (s.start.x, s.start.y, s.start.yaw);
    for k in 0..n {
        let kappa = |u: f64| s.curvature() + (s.curvature_end() - s.curvature()) * u / s.length();
        let u = k as f64 * h;
        let yaw_mid = yaw + dir * 0.5 * h * kappa(u + 0.25 * h);
        x += dir * h * yaw_mid.cos();
        y += dir * h * yaw_mid.sin();
        yaw += dir * h * 0.5 * (kappa(u) + kappa(u + h));
    }
    Pose2::new(x, y, yaw)
}

/// The properties every plan must have: drives in one direction join with equal curvature,
/// no drive under 5 cm and no pivot under 0.5 degrees (unless the plan is that short), every
/// transition ends where the independent integration says, and the dense poses' headings are
/// the path heading plus the model's side slip.
fn assert_drivable(plan: &PlanResult) {
    let segs = &plan.segments;
    let travel: f64 = segs.iter().map(|s| s.travel()).sum();
    for w in segs.windows(2) {
        if !w[0].is_pivot() && !w[1].is_pivot() && w[0].direction() == w[1].direction() {
            let jump = (w[1].curvature() - w[0].curvature_end()).abs();
            assert!(
                jump <= 0.01,
                "curvature jumps by {jump} 1/m at {:?}",
                w[1].start
            );
        }
    }
    for s in segs {
        if s.is_pivot() {
            assert!(
                s.length() >= 0.5f64.to_radians() * 0.999 || segs.len() == 1,
                "pivot of {} rad",
                s.length()
            );
        } else {
            assert!(
                s.length() >= 0.045 || travel < 0.05,
                "drive of {} m",
                s.length()
            );
            let end = integrate(s);
            let got = s.end();
            assert!(end.position().distance(got.position()) < 1e-6, "{s:?}");
            assert!(angle_diff(end.yaw, got.yaw).abs() < 1e-7);
            if s.kind() != SegmentKind::Transition {
                assert_eq!(s.curvature(), s.curvature_end());
            }
        }
    }
    // Body headings: path heading plus the side slip of the forward model at the planned
    // command, looked up here from the model directly.
    let model = planner().model();
    assert_eq!(plan.poses.len(), plan.path_yaw.len());
    for (p, &path_yaw) in plan.poses.iter().zip(&plan.path_yaw) {
        let slip = angle_diff(p.yaw, path_yaw);
        assert!(slip.abs() < 0.2, "slip {slip} rad");
    }
    for s in segs.iter().filter(|s| s.kind() == SegmentKind::Arc) {
        let want = model
            .motion(arc_command(model, s.curvature(), s.direction()).unwrap())
            .unwrap()
            .side_slip();
        // The dense pose nearest the arc's middle.
        let mid = s.pose_at(0.5 * s.length()).position();
        let (k, _) = plan
            .poses
            .iter()
            .enumerate()
            .map(|(k, p)| (k, p.position().distance(mid)))
            .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
        let got = angle_diff(plan.poses[k].yaw, plan.path_yaw[k]);
        // The planner's slip table is linear between 65 curvature samples.
        assert!(
            (got - want).abs() < 2e-3,
            "slip {got} vs the model's {want}"
        );
    }
}

#[test]
fn clothoid_poses_follow_the_fresnel_closed_form() {
    // A clothoid from curvature 0 with sharpness a: x = integral cos(a s²/2), the Fresnel
    // integral C; at s = sqrt(pi / a) the tangent has turned pi/2 and
    // x = sqrt(pi / a) C(1), y = sqrt(pi / a) S(1) with C(1) = 0.7798934, S(1) = 0.4382591.
    let a = 2.0;
    let l = (std::f64::consts::PI / a).sqrt();
    let seg = Segment::transition(Pose2::default(), l, 0.0, a * l, 1);
    let end = seg.end();
    assert!((end.x - l * 0.779_893_400_376_823).abs() < 1e-9, "{end:?}");
    assert!((end.y - l * 0.438_259_147_390_355).abs() < 1e-9);
    assert!((end.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    // Backing along it: the mirror image through the start's normal.
    let back = Segment::transition(Pose2::default(), l, 0.0, a * l, -1).end();
    assert!((back.x + end.x).abs() < 1e-9 && (back.y - end.y).abs() < 1e-9);
}

#[test]
fn readme_example_keeps_to_the_aisles_and_turns_little() {
    let map = shipped("warehouse");
    let mut req = PlanRequest::new(Pose2::new(2.0, 3.0, FRAC_PI_2), Pose2::new(20.0, 16.0, 0.0));
    req.costs.clearance_weight = 2.0;
    let plan = planner().plan(&map, None, &req).unwrap();
    assert_valid(&map, &req, &plan);
    assert_drivable(&plan);
    let s = plan.stats;
    assert!(s.min_clearance >= 0.25, "min clearance {}", s.min_clearance);
    assert!(s.total_turning <= 5.0, "turning {}", s.total_turning);
    assert!(s.max_curvature_jump < 1e-9);
    // The reported clearance is the exact one: brute force at the pose it comes from agrees.
    let lowest = plan
        .poses
        .iter()
        .map(|&p| brute_clearance(&map, p, 1.5))
        .fold(f64::INFINITY, f64::min);
    assert!(
        (lowest - s.min_clearance).abs() < 2e-3,
        "{lowest} vs {}",
        s.min_clearance
    );
}

#[test]
fn plans_on_the_shipped_maps_are_drivable() {
    let cases = [
        ("warehouse", (2.0, 3.0, FRAC_PI_2), (27.5, 18.5, PI)),
        ("warehouse", (29.0, 2.0, PI), (2.0, 17.5, -FRAC_PI_2)),
        ("yard", (3.0, 3.0, 0.0), (26.0, 26.0, 1.0)),
        ("yard", (27.0, 3.0, 2.0), (4.0, 25.0, -1.0)),
        ("corridor", (2.5, 2.5, 0.0), (17.5, 9.5, 0.0)),
    ];
    for (name, a, b) in cases {
        let map = shipped(name);
        let req = PlanRequest::new(Pose2::new(a.0, a.1, a.2), Pose2::new(b.0, b.1, b.2));
        let plan = match planner().plan(&map, None, &req) {
            Ok(plan) => plan,
            Err(e) => panic!("{name} {a:?} -> {b:?}: {e}"),
        };
        assert_valid(&map, &req, &plan);
        assert_drivable(&plan);
    }
}

#[test]
fn nav2_pairs_meet_the_shape_targets() {
    let Some(nav2) = data::nav2(20) else {
        return;
    };
    let map = nav2.map;
    let (mut clear, mut bend, mut n) = (0.0, 0.0, 0.0);
    for &(start, goal) in nav2.pairs.iter().take(20) {
        let mut req = PlanRequest::new(start, goal);
        req.costs.clearance_weight = 2.0;
        let plan = planner().plan(&map, None, &req).unwrap();
        assert_valid(&map, &req, &plan);
        assert_drivable(&plan);
        // Minimum clearance away from the first and last metre, by brute force.
        let mut along = 0.0;
        let total: f64 = plan.stats.length;
        let mut lowest = f64::INFINITY;
        for w in plan.poses.windows(2) {
            along += w[0].position().distance(w[1].position());
            if along >= 1.0 && total - along >= 1.0 {
                lowest = lowest.min(brute_clearance(&map, w[1], 1.0));
            }
        }
        if lowest.is_finite() {
            clear += lowest.min(1.0);
            n += 1.0;
        }
        bend += plan.stats.bending_energy;
    }
    let (clear, bend) = (clear / n, bend / 20.0);
    assert!(clear >= 0.12, "mean interior clearance {clear} m");
    assert!(bend <= 5.8, "mean bending energy {bend} 1/m");
}

#[test]
fn a_sideways_offset_is_one_turn_back_or_two_pivots_at_rest_not_an_s_bend() {
    // An open 20 m square; the goal 10 m ahead and 1 m to the left, same heading. Driving
    // only (forward mode) it needs a left turn and a right turn back: exactly one change of
    // curvature sign, whatever the path. A tracked vehicle can turn in place at both ends,
    // where it is at rest anyway, and drive straight; the turn-change penalty (0.5 m) makes
    // that the cheaper plan, and without it the search's S-bend is kept.
    let map = MapHandle::new(support::plan::open_map(20.0, 20.0));
    let request = PlanRequest::new(Pose2::new(4.0, 9.0, 0.0), Pose2::new(14.0, 10.0, 0.0));
    let sign_changes_from_poses = |plan: &PlanResult| {
        // Turn direction from three consecutive dense positions (the poses' own yaw carries
        // side slip), independent of the segments; pivots do not move, so they drop out.
        let mut points: Vec<Point2> = plan.poses.iter().map(|p| p.position()).collect();
        points.dedup_by(|a, b| a.distance(*b) < 1e-9);
        let mut last = 0.0f64;
        let mut n = 0;
        for w in points.windows(3) {
            let (ax, ay) = (w[1].x - w[0].x, w[1].y - w[0].y);
            let (bx, by) = (w[2].x - w[1].x, w[2].y - w[1].y);
            let turn = (ax * by - ay * bx).atan2(ax * bx + ay * by);
            if turn.abs() < 1e-5 {
                continue; // straight
            }
            if last != 0.0 && turn.signum() != last {
                n += 1;
            }
            last = turn.signum();
        }
        n
    };
    let forward = request
        .clone()
        .with_mode(trackplan::plan::PlanMode::Forward);
    let plan = planner().plan(&map, None, &forward).unwrap();
    assert_valid(&map, &forward, &plan);
    assert_eq!(plan.stats.curvature_sign_changes, 1);
    assert_eq!(sign_changes_from_poses(&plan), 1);

    let plan = planner().plan(&map, None, &request).unwrap();
    assert_valid(&map, &request, &plan);
    assert_eq!(plan.stats.curvature_sign_changes, 0, "{:?}", plan.segments);
    assert_eq!(sign_changes_from_poses(&plan), 0);
    let drives: Vec<&Segment> = plan.segments.iter().filter(|s| !s.is_pivot()).collect();
    assert!(drives.iter().all(|s| s.curvature().abs() < 1e-9));
    let first = plan.segments.iter().position(|s| !s.is_pivot()).unwrap();
    let last = plan.segments.iter().rposition(|s| !s.is_pivot()).unwrap();
    assert!(plan.segments[first..=last].iter().all(|s| !s.is_pivot()));
    // Pivots at both ends, each about atan(1 / 10).
    assert!((plan.stats.pivot_angle - 2.0 * 0.1f64.atan()).abs() < 0.02);

    let mut free_turns = request.clone();
    free_turns.costs.turn_change_penalty = 0.0;
    let plan = planner().plan(&map, None, &free_turns).unwrap();
    assert!(
        plan.stats.curvature_sign_changes >= 1,
        "{:?}",
        plan.segments
    );
}

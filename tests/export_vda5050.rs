//! VDA 5050 orders: valid against the standard's schema, and their NURBS trajectories, read
//! back by an evaluator written here from the NURBS definition, trace the plan's own dense
//! poses within a millimetre.

mod support;

use std::f64::consts::PI;
use support::plan::{open_map, planner, profiler, shipped};
use trackplan::export::{to_vda5050_order, Order, OrderOptions};
use trackplan::geometry::{angle_diff, Point2, Pose2};
use trackplan::map::MapHandle;
use trackplan::model::{ModelKind, Vehicle};
use trackplan::path::sample_segments;
use trackplan::plan::segment::to_path;
use trackplan::plan::{PlanMode, PlanRequest, PlanResult, PlanStats, Segment, SegmentKind};

/// The README example's start yaw as typed (`1.5708`, not exactly pi/2).
#[allow(clippy::approx_constant)]
const TYPED_NORTH: f64 = 1.5708;
/// How far the trajectories may stray from the plan (m).
const TOLERANCE: f64 = 1e-3;

fn options() -> OrderOptions {
    OrderOptions {
        order_id: "test".into(),
        map_id: "warehouse".into(),
        ..OrderOptions::default()
    }
}

/// Plans that between them have every kind, both directions and pivots.
fn plans() -> Vec<PlanResult> {
    let warehouse = shipped("warehouse");
    let p = planner();
    p.prepare(&warehouse);
    let readme = PlanRequest::new(
        Pose2::new(2.0, 3.0, TYPED_NORTH),
        Pose2::new(20.0, 16.0, 0.0),
    );
    let open = MapHandle::new(open_map(20.0, 20.0));
    p.prepare(&open);
    // A sideways offset at rest: pivots at both ends around a line.
    let offset = PlanRequest::new(Pose2::new(4.0, 9.0, 0.0), Pose2::new(14.0, 10.0, 0.0));
    let mut back = PlanRequest::new(Pose2::new(12.0, 10.0, 0.0), Pose2::new(5.0, 12.0, 0.0))
        .with_mode(PlanMode::Reverse);
    back.costs.reverse_multiplier = 1.0;
    vec![
        p.plan(&warehouse, None, &readme).unwrap(),
        p.plan(&open, None, &offset).unwrap(),
        p.plan(&open, None, &back).unwrap(),
        hand_made(),
    ]
}

/// Segments chained end to start: a reverse clothoid and arc over more than 270 degrees, a
/// pivot, a forward clothoid through zero curvature, a line and a final pivot.
fn hand_made() -> PlanResult {
    let mut pose = Pose2::new(10.0, 10.0, 0.3);
    let mut segments = Vec::new();
    let mut add = |make: &dyn Fn(Pose2) -> Segment| {
        let s = make(pose);
        pose = s.end();
        segments.push(s);
    };
    add(&|p| Segment::transition(p, 1.2, 0.0, 0.8, -1));
    add(&|p| Segment::drive(p, 6.0, 0.8, -1));
    add(&|p| Segment::pivot(p, -2.0));
    add(&|p| Segment::transition(p, 1.5, -0.9, 0.7, 1));
    add(&|p| Segment::drive(p, 2.0, 0.0, 1));
    add(&|p| Segment::pivot(p, 1.0));
    let poses = sample_segments(to_path(&segments).unwrap().segments(), 0.05, 0.05)
        .iter()
        .map(|s| s.pose)
        .collect();
    PlanResult {
        segments,
        poses,
        path_yaw: Vec::new(),
        stats: PlanStats::default(),
    }
}

fn assert_schema_valid(validator: &jsonschema::Validator, order: &Order) {
    let value = serde_json::to_value(order).unwrap();
    let errors: Vec<String> = validator
        .iter_errors(&value)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    assert!(errors.is_empty(), "{errors:#?}");
}

#[test]
fn orders_are_valid_vda5050_2_1_orders() {
    let Some(validator) = support::data::vda5050_validator() else {
        return;
    };
    let speed = profiler(ModelKind::Fitted);
    for plan in plans() {
        let trajectory = speed.trajectory(&to_path(&plan.segments).unwrap()).unwrap();
        let order = to_vda5050_order(&plan, &options(), Some(&trajectory)).unwrap();
        assert_schema_valid(&validator, &order);
        assert_eq!(order.version, "2.1.0");
    }
    // Already at the goal: one node, no edges, still an order.
    let mut idle = hand_made();
    idle.segments.clear();
    let order = to_vda5050_order(&idle, &options(), None).unwrap();
    assert_eq!((order.nodes.len(), order.edges.len()), (1, 0));
    assert_schema_valid(&validator, &order);
}

/// The NURBS point at `u`, by the Cox-de Boor recursion of the B-spline basis and the
/// weighted (rational) sum.
fn nurbs_point(degree: usize, knots: &[f64], points: &[(f64, f64, f64)], u: f64) -> Point2 {
    fn basis(i: usize, p: usize, u: f64, k: &[f64]) -> f64 {
        if p == 0 {
            let last = k[k.len() - 1];
            // Half-open spans, except that the last non-empty span holds u = 1.
            let inside = k[i] <= u && u < k[i + 1];
            let at_end = u == last && k[i] < k[i + 1] && k[i + 1] == last;
            return f64::from(u8::from(inside || at_end));
        }
        let term = |num: f64, den: f64| if den == 0.0 { 0.0 } else { num / den };
        term(u - k[i], k[i + p] - k[i]) * basis(i, p - 1, u, k)
            + term(k[i + p + 1] - u, k[i + p + 1] - k[i + 1]) * basis(i + 1, p - 1, u, k)
    }
    let (mut x, mut y, mut w) = (0.0, 0.0, 0.0);
    for (i, &(px, py, pw)) in points.iter().enumerate() {
        let n = basis(i, degree, u, knots) * pw;
        x += n * px;
        y += n * py;
        w += n;
    }
    Point2::new(x / w, y / w)
}

fn distance_to_polyline(p: Point2, line: &[Point2]) -> f64 {
    line.windows(2)
        .map(|w| {
            let (dx, dy) = (w[1].x - w[0].x, w[1].y - w[0].y);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((p.x - w[0].x) * dx + (p.y - w[0].y) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            p.distance(Point2::new(w[0].x + t * dx, w[0].y + t * dy))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Each edge's curve sampled finely by the evaluator above.
fn edge_curves(order: &Order) -> Vec<Vec<Point2>> {
    order
        .edges
        .iter()
        .map(|e| {
            let t = &e.trajectory;
            assert_eq!(t.knot_vector.len(), t.control_points.len() + t.degree + 1);
            let points: Vec<(f64, f64, f64)> = t
                .control_points
                .iter()
                .map(|c| (c.x, c.y, c.weight))
                .collect();
            let n = ((e.length / 5e-4).ceil() as usize).max(16);
            (0..=n)
                .map(|i| nurbs_point(t.degree, &t.knot_vector, &points, i as f64 / n as f64))
                .collect()
        })
        .collect()
}

#[test]
fn trajectories_trace_the_plans_dense_poses_within_a_millimetre() {
    for plan in plans() {
        let order = to_vda5050_order(&plan, &options(), None).unwrap();
        let drives: Vec<&Segment> = plan.segments.iter().filter(|s| !s.is_pivot()).collect();
        assert_eq!(order.edges.len(), drives.len());
        let curves = edge_curves(&order);
        let path = to_path(&plan.segments).unwrap();
        // The path's dense poses at 1 cm, each on its own segment's edge.
        let mut next = 0;
        let edge_of: Vec<Option<usize>> = plan
            .segments
            .iter()
            .map(|s| {
                (!s.is_pivot()).then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect();
        for sample in sample_segments(path.segments(), 0.01, 0.01) {
            let Some(e) = edge_of[sample.segment] else {
                continue;
            };
            let d = distance_to_polyline(sample.pose.position(), &curves[e]);
            assert!(d <= TOLERANCE, "edge {e}: dense pose {d} m off the NURBS");
        }
        // And back: every curve point near its segment, sampled at 2 mm.
        for (e, s) in drives.iter().enumerate() {
            let n = (s.length() / 2e-3).ceil() as usize;
            let on: Vec<Point2> = (0..=n)
                .map(|i| s.pose_at(s.length() * i as f64 / n as f64).position())
                .collect();
            for p in &curves[e] {
                assert!(
                    distance_to_polyline(*p, &on) <= TOLERANCE,
                    "edge {e} strays"
                );
            }
            let (first, last) = (curves[e][0], curves[e][curves[e].len() - 1]);
            assert!(first.distance(s.start.position()) < 1e-9);
            assert!(last.distance(s.end().position()) < 1e-9);
        }
    }
}

#[test]
fn arcs_are_exact_circles_and_edges_match_the_segments() {
    let plan = hand_made();
    let order = to_vda5050_order(&plan, &options(), None).unwrap();
    let curves = edge_curves(&order);
    let drives: Vec<&Segment> = plan.segments.iter().filter(|s| !s.is_pivot()).collect();
    for ((s, e), curve) in drives.iter().zip(&order.edges).zip(&curves) {
        assert!((e.length - s.length()).abs() < 1e-12);
        let reverse = s.direction() < 0;
        assert_eq!(e.orientation, if reverse { PI } else { 0.0 });
        assert!(!e.rotation_allowed);
        if s.kind() == SegmentKind::Arc {
            // The circle's centre is one radius to the left of the start (curvature > 0).
            let r = 1.0 / s.curvature();
            let c = Point2::new(
                s.start.x - r * s.start.yaw.sin(),
                s.start.y + r * s.start.yaw.cos(),
            );
            for p in curve {
                assert!((p.distance(c) - r.abs()).abs() < 1e-9, "off the circle");
            }
            // 6 m at 0.8 1/m turns 4.8 rad: four pieces of at most 90 degrees.
            assert_eq!(e.trajectory.degree, 2);
            assert_eq!(e.trajectory.control_points.len(), 2 * 4 + 1);
        }
    }
    // The pivot after the arc is a node facing the next edge's heading, and so is the end.
    let turn = &order.nodes[2];
    assert!(turn.node_description.as_deref().unwrap().contains("rotate"));
    assert!(angle_diff(turn.node_position.theta, plan.segments[3].start.yaw).abs() < 1e-12);
    let end = &order.nodes[order.nodes.len() - 1];
    let final_yaw = plan.segments.last().unwrap().end().yaw;
    assert!(angle_diff(end.node_position.theta, final_yaw).abs() < 1e-12);
    for n in &order.nodes {
        assert!(n.node_position.theta.abs() <= PI);
    }
}

#[test]
fn edge_speeds_are_the_timed_plans_and_within_the_vehicle_limit() {
    let plan = &plans()[0];
    let trajectory = profiler(ModelKind::Fitted)
        .trajectory(&to_path(&plan.segments).unwrap())
        .unwrap();
    let order = to_vda5050_order(plan, &options(), Some(&trajectory)).unwrap();
    let limit = Vehicle::default().max_track_speed();
    let speeds: Vec<f64> = order.edges.iter().map(|e| e.max_speed.unwrap()).collect();
    assert!(
        speeds.iter().all(|&v| v > 0.0 && v <= limit + 1e-9),
        "{speeds:?}"
    );
    // The fastest edge reaches the trajectory's own peak speed, sampled independently.
    let peak = trajectory
        .sample(1e-3)
        .iter()
        .map(|r| r.v.abs())
        .fold(0.0, f64::max);
    let fastest = speeds.iter().copied().fold(0.0, f64::max);
    assert!((fastest - peak).abs() < 1e-3, "{fastest} vs {peak}");
    let bad = OrderOptions {
        allowed_deviation_xy: -1.0,
        ..options()
    };
    assert!(to_vda5050_order(plan, &bad, None).is_err());
}

#[test]
fn plan_exports_a_tricycles_order_timed_with_its_own_limits() {
    let dir = support::scratch("vda-tricycle");
    let file = dir.join("order.json");
    let map = support::cli::shipped("warehouse.yaml");
    let vehicle = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/tricycle.toml");
    let mut args = support::cli::example_plan(&map).to_vec();
    args.extend(["--vehicle", vehicle, "--vda5050", file.to_str().unwrap()]);
    // Without --profile the export times the plan itself, for the tricycle.
    let (code, _, err) = support::cli::run(&args);
    assert_eq!(code, 0, "{err}");
    let order: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    if let Some(validator) = support::data::vda5050_validator() {
        let errors: Vec<String> = validator
            .iter_errors(&order)
            .map(|e| e.to_string())
            .collect();
        assert!(errors.is_empty(), "{errors:#?}");
    }
    // The fastest edge is the timed plan's peak speed, as `plan --profile` reports it.
    args.truncate(args.len() - 2);
    args.extend(["--profile", "--json"]);
    let (code, out, err) = support::cli::run(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let peak = v["reference"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["v"].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    let fastest = order["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["maxSpeed"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(
        peak > 0.0 && (fastest - peak).abs() < 0.01 * peak,
        "{fastest} vs {peak}"
    );
}

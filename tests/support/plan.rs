//! The planner tests' and benches' helpers: the planner and profiler factories, maps, and an
//! independent path checker.

use std::sync::OnceLock;
use trackplan::geometry::{angle_diff, Point2, Pose2};
use trackplan::map::{load_map, Cell, LoadOptions, MapHandle, OccupancyGrid};
use trackplan::model::{ModelKind, TurningModel, Vehicle};
use trackplan::plan::{PlanRequest, PlanResult, Planner, PlannerConfig, Segment};
use trackplan::profile::{ProfileConfig, Profiler};

/// A new planner for the default vehicle with `kind` and the default config, warmed up (its
/// lazily built tables would otherwise count against the first plan's budget).
pub fn new_planner(kind: ModelKind) -> Planner {
    let p = Planner::new(&Vehicle::default(), kind, PlannerConfig::default()).unwrap();
    p.warm_up();
    p
}

/// One fitted-model planner for the whole test binary (its tables take a fraction of a
/// second).
pub fn planner() -> &'static Planner {
    static P: OnceLock<Planner> = OnceLock::new();
    P.get_or_init(|| new_planner(ModelKind::Fitted))
}

/// A profiler for the default vehicle with `kind` and the default config.
pub fn profiler(kind: ModelKind) -> Profiler {
    let v = Vehicle::default();
    let model = std::sync::Arc::new(TurningModel::build(kind, &v).unwrap());
    Profiler::new(model, &v, ProfileConfig::default()).unwrap()
}

/// An all-free map of `w` x `h` metres at 0.05 m.
pub fn open_map(w: f64, h: f64) -> OccupancyGrid {
    open_map_at(w, h, 0.05)
}

/// Marks the axis-aligned box `[x0, x1] x [y0, y1]` (m) occupied.
pub fn block(g: &mut OccupancyGrid, x0: f64, y0: f64, x1: f64, y1: f64) {
    let r = g.resolution();
    // Nudged so edges on cell boundaries (3.55 / 0.05 = 70.99999...) land where written.
    let lo = |v: f64| (v / r + 1e-9).floor() as usize;
    let hi = |v: f64| (v / r - 1e-9).ceil() as usize;
    for j in lo(y0)..hi(y1) {
        for i in lo(x0)..hi(x1) {
            g.set(i, j, Cell::Occupied);
        }
    }
}

/// The shipped map `maps/<name>.yaml`.
pub fn shipped(name: &str) -> MapHandle {
    let path = super::shipped_path(&format!("{name}.yaml"));
    MapHandle::new(load_map(path, &LoadOptions::default()).unwrap())
}

/// Checks a plan against facts independent of the planner's own swept checks: every pose
/// at 5 mm / 0.5 degree spacing along every segment is free by the exact single-pose test,
/// segments join up, the start is exact, the end is within tolerance, the dense poses bend no
/// tighter than the model's curvature limit (measured from the poses, see [`path_curvature`])
/// and are no more than one cell apart.
pub fn assert_valid(map: &MapHandle, request: &PlanRequest, plan: &PlanResult) {
    let checker = super::default_checker(map);
    let max_curvature = planner().model().max_curvature();
    let first = plan.segments.first().expect("a plan has segments");
    assert!(first.start.position().distance(request.start.position()) < 1e-9);
    assert!(angle_diff(first.start.yaw, request.start.yaw).abs() < 1e-9);
    for w in plan.segments.windows(2) {
        let (a, b) = (w[0].end(), w[1].start);
        assert!(
            a.position().distance(b.position()) < 1e-6,
            "gap between segments"
        );
        assert!(
            angle_diff(a.yaw, b.yaw).abs() < 1e-6,
            "heading jump between segments"
        );
    }
    for s in &plan.segments {
        assert!(s.length() > 0.0);
    }
    let bent = path_curvature(&plan.poses);
    assert!(
        bent <= max_curvature * (1.0 + 1e-6),
        "the dense poses bend at curvature {bent} 1/m, beyond the model's {max_curvature} 1/m"
    );
    for_each_dense_pose(plan, |p| {
        assert!(checker.pose_free(p), "collision at {p:?}")
    });
    let end = plan.segments.last().unwrap().end();
    let tol = request.tolerance;
    assert!(end.position().distance(request.goal.position()) <= tol.position + 1e-9);
    if let Some(y) = tol.yaw {
        assert!(angle_diff(end.yaw, request.goal.yaw).abs() <= y + 1e-9);
    }
    let res = map.grid().resolution();
    for w in plan.poses.windows(2) {
        assert!(w[0].position().distance(w[1].position()) <= res + 1e-9);
    }
    let last = plan.poses.last().unwrap();
    assert!(last.position().distance(end.position()) < 1e-9);
}

/// Calls `f` on poses along every segment of `plan`, 5 mm (or 0.5 degree) apart.
pub fn for_each_dense_pose(plan: &PlanResult, f: impl FnMut(Pose2)) {
    for_each_segment_pose(&plan.segments, f);
}

/// Calls `f` on poses along every one of `segments`, 5 mm (or 0.5 degree) apart.
pub fn for_each_segment_pose(segments: &[Segment], mut f: impl FnMut(Pose2)) {
    for s in segments {
        let step = if s.is_pivot() {
            0.5f64.to_radians()
        } else {
            0.005
        };
        let n = (s.length() / step).ceil() as usize + 1;
        for k in 0..=n {
            f(s.pose_at(s.length() * k as f64 / n as f64));
        }
    }
}

/// Curvature (1/m) of the circle through three points: `4 * area / (|ab| |bc| |ca|)`, from
/// positions alone. 0 for collinear points.
pub fn circle_curvature(a: Point2, b: Point2, c: Point2) -> f64 {
    let cross = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    let sides = a.distance(b) * b.distance(c) * c.distance(a);
    2.0 * cross.abs() / sides
}

/// The largest curvature (1/m) of the path through `poses`, measured by fitting a circle
/// through every three consecutive positions; only the positions are used, not headings and
/// not the segments. The path is cut where the robot stands still (a pivot: two poses at one
/// position) and where it reverses (a cusp: consecutive displacements pointing apart), since
/// neither is a bend of the driven curve.
pub fn path_curvature(poses: &[Pose2]) -> f64 {
    let mut worst: f64 = 0.0;
    let mut run: Vec<Point2> = Vec::new();
    let mut flush = |run: &mut Vec<Point2>| {
        for w in run.windows(3) {
            worst = worst.max(circle_curvature(w[0], w[1], w[2]));
        }
        run.clear();
    };
    for p in poses {
        let q = p.position();
        if let Some(&last) = run.last() {
            if last.distance(q) < 1e-9 {
                flush(&mut run);
            } else if run.len() >= 2 {
                let prev = run[run.len() - 2];
                let dot = (last.x - prev.x) * (q.x - last.x) + (last.y - prev.y) * (q.y - last.y);
                if dot <= 0.0 {
                    flush(&mut run);
                    run.push(last);
                }
            }
        }
        run.push(q);
    }
    flush(&mut run);
    worst
}

/// An all-free map of `w` x `h` metres at `res` metres per cell.
pub fn open_map_at(w: f64, h: f64, res: f64) -> OccupancyGrid {
    super::geometry::grid_with(
        (w / res).round() as usize,
        (h / res).round() as usize,
        res,
        &[],
    )
}

/// True when every pose along `segments` at 5 mm / 0.5 degree spacing is free for the
/// default footprint by the exact single-pose test, and the segments join up: an
/// independent witness that a hand-made path is feasible.
pub fn path_free(map: &MapHandle, segments: &[Segment]) -> bool {
    let checker = super::default_checker(map);
    let joined = segments.windows(2).all(|w| {
        let (a, b) = (w[0].end(), w[1].start);
        a.position().distance(b.position()) < 1e-9 && angle_diff(a.yaw, b.yaw).abs() < 1e-9
    });
    let mut free = true;
    for_each_segment_pose(segments, |p| free &= checker.pose_free(p));
    joined && free
}

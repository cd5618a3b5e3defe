//! Speed of the planner and its inner pieces. `cargo bench --bench plan`.
//! The Nav2 benches skip with a note when the benchmark data is absent (they fail under
//! `TRACKPLAN_REQUIRE_DATA=1`, as the tests do).

#[path = "../tests/support/mod.rs"]
mod support;

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::sync::Arc;
use support::plan::new_planner;
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::PointObstacles;
use trackplan::model::ModelKind;
use trackplan::pipeline::plan_and_time;
use trackplan::plan::obstacle_heuristic::{LazyDistance, PassableGrid};
use trackplan::plan::shots::candidates;
use trackplan::plan::{Costs, PlanMode, PlanRequest};
use trackplan::profile::Trajectory;

fn shipped(c: &mut Criterion) {
    let planner = new_planner(ModelKind::Fitted);
    let map = support::plan::shipped("warehouse");
    let req = PlanRequest::new(
        Pose2::new(2.0, 3.0, std::f64::consts::FRAC_PI_2),
        Pose2::new(20.0, 16.0, 0.0),
    );
    planner.plan(&map, None, &req).unwrap();
    c.bench_function("plan_warehouse_tracked", |b| {
        b.iter(|| planner.plan(&map, None, black_box(&req)).unwrap())
    });
    let costs = Costs::default();
    c.bench_function("shot_candidates_tracked", |b| {
        b.iter(|| {
            candidates(
                black_box(Pose2::new(1.0, 2.0, 0.3)),
                Pose2::new(6.0, 4.0, -2.0),
                planner.min_radius(),
                PlanMode::Tracked,
                &costs,
                false,
            )
        })
    });
}

/// The README request with sensor points: none, then 1000 and 100,000 points all at (10, 10)
/// (free floor off the route: one blocked cell) or all off the map at (1000 + 0.001 k, 1000).
/// Each iteration validates the points and plans, as a request carrying them does.
fn with_points(c: &mut Criterion) {
    let planner = new_planner(ModelKind::Fitted);
    let map = support::plan::shipped("warehouse");
    let req = PlanRequest::new(
        Pose2::new(2.0, 3.0, std::f64::consts::FRAC_PI_2),
        Pose2::new(20.0, 16.0, 0.0),
    );
    planner.plan(&map, None, &req).unwrap();
    let mut group = c.benchmark_group("plan_warehouse_points");
    group.sample_size(20);
    group.bench_function("none", |b| {
        b.iter(|| planner.plan(&map, None, black_box(&req)).unwrap())
    });
    for n in [1000, 100_000] {
        let inside = vec![Point2::new(10.0, 10.0); n];
        let outside: Vec<Point2> = (0..n)
            .map(|k| Point2::new(1000.0 + 1e-3 * k as f64, 1000.0))
            .collect();
        for (name, cloud) in [("inside", inside), ("outside", outside)] {
            group.bench_function(format!("{n}_{name}"), |b| {
                b.iter(|| {
                    let points = Arc::new(PointObstacles::new(black_box(&cloud)).unwrap());
                    planner.plan(&map, Some(points), &req).unwrap()
                })
            });
        }
    }
    group.finish();
}

fn nav2(c: &mut Criterion) {
    let Some(nav2) = support::data::nav2(20) else {
        return;
    };
    let map = nav2.map;
    map.clearance();
    // Tiles (32 x 32 cells of 0.2 m: 6.4 m) are pooled on first use: touch one cell of each
    // to pool the whole grid.
    c.bench_function("passable_grid_nav2_2000x2000_every_tile", |b| {
        b.iter(|| {
            let grid = PassableGrid::new(black_box(&map), 0.2, 0.3);
            for ty in 0..16 {
                for tx in 0..16 {
                    let p = Point2::new(0.1 + 6.4 * tx as f64, 0.1 + 6.4 * ty as f64);
                    black_box(grid.index_of(p).map(|i| grid.is_passable(i)));
                }
            }
            grid
        })
    });
    let grid = Arc::new(PassableGrid::new(&map, 0.2, 0.3));
    let (goal, corner) = (Point2::new(50.0, 50.0), Point2::new(99.0, 99.0));
    c.bench_function("distance_field_nav2_full_settle", |b| {
        b.iter(|| {
            let mut d = LazyDistance::new(grid.clone(), goal).unwrap();
            // Not aimed: a plain Dijkstra, and a far corner settles about the whole map.
            d.distance(corner)
        })
    });
    c.bench_function("distance_field_nav2_aimed_at_a_corner", |b| {
        b.iter(|| {
            let mut d = LazyDistance::new(grid.clone(), goal).unwrap();
            d.begin(&map, corner, None);
            d.distance(corner)
        })
    });
    let planner = new_planner(ModelKind::Fitted);
    let reqs: Vec<PlanRequest> = nav2
        .pairs
        .iter()
        .take(10)
        .map(|&(start, goal)| PlanRequest::new(start, goal))
        .collect();
    let mut group = c.benchmark_group("plan_nav2_20");
    group.sample_size(10);
    group.bench_function("first_10_pairs_tracked", |b| {
        b.iter(|| {
            for r in &reqs {
                black_box(planner.plan(&map, None, r).ok());
            }
        })
    });
    group.finish();
}

/// Replanning while driving: on the first 10 Nav2 `100by100_20` pairs, a plan from the state
/// 1 m along each pair's timed plan (its pose, planned speed and curvature) to the same goal,
/// against the cold plan from the pair's start (every cached goal field dropped first, as for
/// a goal the planner has not seen).
fn replans(c: &mut Criterion) {
    let Some(nav2) = support::data::nav2(20) else {
        return;
    };
    let map = nav2.map;
    let planner = new_planner(ModelKind::Fitted);
    planner.prepare(&map);
    let profiler = support::plan::profiler(ModelKind::Fitted);
    let mut cold = Vec::new();
    let mut again = Vec::new();
    let mut reusing = Vec::new();
    for &(start, goal) in nav2.pairs.iter().take(10) {
        let request = PlanRequest::new(start, goal);
        let Ok(t) = plan_and_time(&planner, &map, None, &request, Some(&profiler)) else {
            continue;
        };
        let Some(timed) = t.timed else {
            continue;
        };
        let at = time_at_travel(&timed.trajectory, 1.0);
        let state = timed.trajectory.state_at(at);
        let mut replan = request.clone();
        replan.start = state.pose;
        replan.start_state = state.motion;
        let mut continuing = replan.clone();
        continuing.previous = Some(t.plan.segments.clone().into());
        cold.push(request);
        again.push(replan);
        reusing.push(continuing);
    }
    let mut group = c.benchmark_group("replan_nav2_20");
    group.sample_size(10);
    group.bench_function("cold_first_10_pairs", |b| {
        b.iter(|| {
            for r in &cold {
                planner.forget_goal_fields();
                black_box(planner.plan(&map, None, r).ok());
            }
        })
    });
    group.bench_function("replan_1m_along_first_10_pairs", |b| {
        b.iter(|| {
            for r in &again {
                black_box(planner.plan(&map, None, r).ok());
            }
        })
    });
    // The same replans given the plan being followed: its rest is kept when it serves.
    let kept = reusing
        .iter()
        .filter(|r| planner.plan(&map, None, r).is_ok_and(|p| p.stats.reused))
        .count();
    eprintln!(
        "replan_nav2_20: {kept} of {} replans keep the previous plan",
        reusing.len()
    );
    group.bench_function("replan_1m_along_previous_first_10_pairs", |b| {
        b.iter(|| {
            for r in &reusing {
                black_box(planner.plan(&map, None, r).ok());
            }
        })
    });
    group.finish();
}

/// The time (s) at which `trajectory` has travelled `distance` (m), by bisection.
fn time_at_travel(trajectory: &Trajectory, distance: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, trajectory.duration());
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if trajectory.state_at(mid).travelled < distance {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

criterion_group!(benches, shipped, with_points, nav2, replans);
criterion_main!(benches);

//! Speed of the planner and its inner pieces. `cargo bench --bench plan`.
//! The Nav2 benches skip with a note when `../shared/bench-maps` is absent.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{load_map, LoadOptions, MapHandle};
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::obstacle_heuristic::{LazyDistance, PassableGrid};
use trackplan::plan::shots::candidates;
use trackplan::plan::{Costs, PlanMode, PlanRequest, Planner, PlannerConfig};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn planner() -> Planner {
    let p = Planner::new(
        &Vehicle::default(),
        ModelKind::Fitted,
        PlannerConfig::default(),
    )
    .unwrap();
    p.warm_up();
    p
}

fn shipped(c: &mut Criterion) {
    let planner = planner();
    let map = MapHandle::new(
        load_map(root().join("maps/warehouse.yaml"), &LoadOptions::default()).unwrap(),
    );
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

fn nav2(c: &mut Criterion) {
    let dir = root().join("../shared/bench-maps/nav2");
    if !dir.is_dir() {
        eprintln!(
            "note: {} is absent; skipping the Nav2 benches",
            dir.display()
        );
        return;
    }
    let map =
        MapHandle::new(load_map(dir.join("100by100_20.yaml"), &LoadOptions::default()).unwrap());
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
    let planner = planner();
    let text = std::fs::read_to_string(dir.join("pairs_20.json")).unwrap();
    let pairs: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    let pose = |v: &serde_json::Value| {
        Pose2::new(
            v[0].as_f64().unwrap(),
            v[1].as_f64().unwrap(),
            v[2].as_f64().unwrap(),
        )
    };
    let reqs: Vec<PlanRequest> = pairs
        .iter()
        .take(10)
        .map(|p| PlanRequest::new(pose(&p["start"]), pose(&p["goal"])))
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

criterion_group!(benches, shipped, nav2);
criterion_main!(benches);

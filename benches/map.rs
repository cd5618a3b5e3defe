//! Map benchmarks: distance transform, single-pose checks (open space and near obstacles),
//! swept checks and sensor point clouds (validation, rasterising) on the Nav2 2000 x 2000 benchmark map, and loading and
//! preparing a generated 10000 x 10000 map (500 m x 500 m at 5 cm; `large_map_*`, which also
//! prints the map's bytes per cell). Without the benchmark data the Nav2 group skips with a
//! note (it fails under `TRACKPLAN_REQUIRE_DATA=1`, as the tests do).

#[path = "../tests/support/mod.rs"]
mod support;

use criterion::{criterion_group, criterion_main, Criterion};
use std::f64::consts::PI;
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use support::{default_checker, scratch, write, SplitMix64};
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{
    load_map, ClearanceField, LoadOptions, MapHandle, OccupancyGrid, PointObstacles, PointOverlay,
};

/// Up to 1024 poses whose centre clearance (m) lies in `[lo, hi)`, with varied headings.
fn poses_with_clearance(map: &MapHandle, lo: f64, hi: f64) -> Vec<Pose2> {
    let g = map.grid();
    let f = map.clearance();
    let mut rng = SplitMix64::new(7);
    let mut out = Vec::new();
    let mut tries = 0;
    while out.len() < 1024 && tries < 10_000_000 {
        tries += 1;
        let i = (rng.next_u64() % g.width() as u64) as usize;
        let j = (rng.next_u64() % g.height() as u64) as usize;
        let d = f.distance(i, j).unwrap();
        if d >= lo && d < hi {
            let c = g.cell_centre(i as i64, j as i64);
            out.push(Pose2::new(c.x + 0.01, c.y - 0.02, rng.uniform(-PI, PI)));
        }
    }
    assert!(!out.is_empty(), "no poses with clearance in [{lo}, {hi})");
    out
}

fn benches(c: &mut Criterion) {
    let Some(nav2) = support::data::nav2(20) else {
        return;
    };
    let grid = nav2.map.grid().clone();
    c.bench_function("edt_2000x2000", |b| {
        b.iter(|| ClearanceField::compute(black_box(&grid)))
    });

    let map = MapHandle::new(grid);
    let checker = default_checker(&map);
    let open = poses_with_clearance(&map, 1.0, f64::INFINITY);
    let near = poses_with_clearance(&map, 0.3, 0.6);
    let mut k = 0;
    c.bench_function("pose_free_open", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            checker.pose_free(black_box(open[k % open.len()]))
        })
    });
    c.bench_function("pose_free_near_obstacles", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            checker.pose_free(black_box(near[k % near.len()]))
        })
    });
    c.bench_function("arc_free_2m_near_obstacles", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            checker.arc_free(black_box(near[k % near.len()]), 0.5, 2.0)
        })
    });
    c.bench_function("pivot_free_quarter_turn_near_obstacles", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            checker.pivot_free(black_box(near[k % near.len()]), 1.57)
        })
    });

    let mut rng = SplitMix64::new(3);
    let cloud: Vec<Point2> = (0..100_000)
        .map(|_| Point2::new(rng.uniform(0.0, 100.0), rng.uniform(0.0, 100.0)))
        .collect();
    c.bench_function("point_cloud_validate_100k", |b| {
        b.iter(|| PointObstacles::new(black_box(&cloud)).unwrap())
    });
    // The worst case: points spread over the whole map rasterise onto all of it.
    let spread = Arc::new(PointObstacles::new(&cloud).unwrap());
    c.bench_function("point_overlay_100k_spread_over_the_map", |b| {
        b.iter(|| PointOverlay::new(&map, black_box(spread.clone()), 1.5))
    });
    // The usual case: a sensor's points around the robot, here within 5 m of (50, 50).
    let local: Vec<Point2> = (0..100_000)
        .map(|_| Point2::new(rng.uniform(45.0, 55.0), rng.uniform(45.0, 55.0)))
        .collect();
    let local = Arc::new(PointObstacles::new(&local).unwrap());
    c.bench_function("point_overlay_100k_within_5m", |b| {
        b.iter(|| PointOverlay::new(&map, black_box(local.clone()), 1.5))
    });
    let obstacles = Arc::new(PointObstacles::new(&cloud[..2000]).unwrap());
    let with_points = checker.clone().with_obstacles(obstacles);
    c.bench_function("pose_free_open_with_2k_points", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            with_points.pose_free(black_box(open[k % open.len()]))
        })
    });
}

/// Writes a 10000 x 10000 P5 map (free, with a 0.5 m wall every 25 m in x and y leaving
/// 2 m doors, so the distance transform has work to do) and its YAML to a scratch folder.
fn large_map_files() -> PathBuf {
    let dir = scratch("bench-large-map");
    let n = 10_000;
    let mut pgm = format!("P5\n{n} {n}\n255\n").into_bytes();
    pgm.reserve(n * n);
    for row in 0..n {
        for col in 0..n {
            let wall = |k: usize| k % 500 < 10;
            let door = |k: usize| k % 500 > 240 && k % 500 < 280;
            let blocked = (wall(col) && !door(row)) || (wall(row) && !door(col));
            pgm.push(if blocked { 0 } else { 254 });
        }
    }
    write(&dir, "large.pgm", pgm);
    write(
        &dir,
        "large.yaml",
        "image: large.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
}

/// The map and both derived fields, as a planner's collision checks need them.
fn prepare(grid: OccupancyGrid) -> MapHandle {
    let map = MapHandle::new(grid);
    map.clearance();
    map.blocked_rows();
    map
}

fn large_map(c: &mut Criterion) {
    let yaml = large_map_files();
    let options = LoadOptions::default();
    let map = prepare(load_map(&yaml, &options).unwrap());
    let cells = map.grid().cells().len() as f64;
    eprintln!(
        "note: 10000 x 10000 map: grid {:.3} + clearance {:.3} + blocked rows {:.3} = {:.3} bytes per cell",
        map.grid().heap_bytes() as f64 / cells,
        map.clearance().heap_bytes() as f64 / cells,
        map.blocked_rows().heap_bytes() as f64 / cells,
        map.heap_bytes() as f64 / cells,
    );
    let grid = map.grid().clone();
    drop(map);
    c.bench_function("large_map_load_10000x10000", |b| {
        b.iter(|| load_map(black_box(&yaml), &options).unwrap())
    });
    c.bench_function("large_map_prepare_10000x10000", |b| {
        b.iter_batched(|| grid.clone(), prepare, criterion::BatchSize::PerIteration)
    });
    c.bench_function("large_map_load_and_prepare_10000x10000", |b| {
        b.iter(|| prepare(load_map(black_box(&yaml), &options).unwrap()))
    });
    let _ = std::fs::remove_dir_all(yaml.parent().unwrap());
}

criterion_group! {
    name = map_benches;
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_group! {
    name = large_map_benches;
    config = Criterion::default().sample_size(10);
    targets = large_map
}
criterion_main!(map_benches, large_map_benches);

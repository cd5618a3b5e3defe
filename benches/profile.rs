//! Speed of the profile, controller and simulation, and the quality of the time law on the
//! Nav2 maps. `cargo bench --bench profile` (`-- nav2` for the Nav2 ratio alone). The Nav2
//! group skips with a note when the benchmark data is absent (it fails under
//! `TRACKPLAN_REQUIRE_DATA=1`, as the tests do).

#[path = "../tests/support/mod.rs"]
mod support;

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::sync::OnceLock;
use support::plan::{new_planner, profiler};
use trackplan::control::{Controller, Gains, Variant};
use trackplan::geometry::Pose2;
use trackplan::map::{Cell, MapHandle, OccupancyGrid, SpeedMask, SpeedUnit};
use trackplan::model::{ModelKind, Vehicle};
use trackplan::path::{Direction, MotionState, Path, Shape};
use trackplan::plan::segment::to_path;
use trackplan::plan::{PlanMode, PlanRequest};
use trackplan::profile::{SpeedZones, Stop};
use trackplan::sim::{simulate, SimConfig};

/// 50 m: eight times a 4.5 m line and a 1.75 m arc of radius 1 m, alternating sides.
fn path_50m() -> Path {
    let mut shapes = Vec::new();
    for k in 0..8 {
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        shapes.push(Shape::arc(4.5, 0.0, Direction::Forward));
        shapes.push(Shape::arc(1.75, side, Direction::Forward));
    }
    Path::new(Pose2::default(), &shapes).unwrap()
}

/// A free map under [`path_50m`] (x from -5 to 55 m, y from -10 to 10 m, 5 cm cells) with
/// two 0.3 m/s zones across it, x from 10 to 20 m and from 30 to 40 m.
fn path_50m_map() -> MapHandle {
    let (w, h, r) = (1200, 400, 0.05);
    let grid = OccupancyGrid::new(
        w,
        h,
        r,
        Pose2::new(-5.0, -10.0, 0.0),
        vec![Cell::Free; w * h],
    )
    .unwrap();
    let values = (0..w * h)
        .map(|k| {
            let x = -5.0 + ((k % w) as f64 + 0.5) * r;
            if (10.0..20.0).contains(&x) || (30.0..40.0).contains(&x) {
                30
            } else {
                0
            }
        })
        .collect();
    let mask = SpeedMask::new(SpeedUnit::MetresPerSecond, 0.0, 0.01, values).unwrap();
    MapHandle::new(grid.with_speed_mask(mask).unwrap())
}

/// The speed zones of `map` for the default vehicle (top speed `top`, m/s).
fn zones_over(map: &MapHandle, top: f64) -> SpeedZones {
    let planner = support::plan::planner();
    SpeedZones::new(map, planner.footprint(), Some(planner.slip().clone()), top).unwrap()
}

fn speed(c: &mut Criterion) {
    let p = profiler(ModelKind::Fitted);
    let path = path_50m();
    c.bench_function("profile_50m_path", |b| {
        b.iter(|| p.trajectory(black_box(&path)).unwrap())
    });
    let zones = zones_over(&path_50m_map(), p.top_speed());
    c.bench_function("profile_50m_path_zoned", |b| {
        b.iter(|| {
            p.trajectory_in(
                black_box(&path),
                MotionState::REST,
                Some(&zones),
                &Stop::default(),
            )
            .unwrap()
        })
    });
    let traj = p.trajectory(&path).unwrap();
    c.bench_function("reference_at_t", |b| {
        let mut t = 0.0;
        b.iter(|| {
            t = (t + 0.0137) % traj.duration();
            traj.reference(black_box(t))
        })
    });
    let mut ctl = Controller::new(
        p.model().clone(),
        Gains::default(),
        Variant::FULL,
        Vehicle::default().max_sprocket_speed,
    )
    .unwrap();
    let r = traj.reference(10.0);
    let pose = Pose2::new(r.pose.x + 0.03, r.pose.y - 0.02, r.pose.yaw + 0.05);
    c.bench_function("controller_step", |b| {
        b.iter(|| ctl.step(black_box(&r), black_box(pose), 0.01).unwrap())
    });
    // 60 s of simulated time at 100 Hz: the trajectory, then the final reference held.
    let config = SimConfig {
        settle: (60.0 - traj.duration()).max(0.0),
        ..SimConfig::default()
    };
    let v = Vehicle::default();
    let mut group = c.benchmark_group("simulate");
    group.sample_size(20);
    group.bench_function("closed_loop_60s_100hz", |b| {
        b.iter(|| simulate(black_box(&traj), &v, None, &config).unwrap())
    });
    group.finish();
}

/// The forward-mode paths of every pair of the Nav2 `sets`, planned once.
fn nav2_paths(sets: &[support::data::Nav2]) -> Vec<(u32, Path)> {
    let planner = new_planner(ModelKind::Fitted);
    let mut out = Vec::new();
    for set in sets {
        for &(start, goal) in &set.pairs {
            let req = PlanRequest::new(start, goal).with_mode(PlanMode::Forward);
            if let Ok(plan) = planner.plan(&set.map, None, &req) {
                out.push((set.density, to_path(&plan.segments).unwrap()));
            }
        }
    }
    out
}

/// Profiles every Nav2 forward-mode path; first prints the mean of
/// duration / (length / top speed) per map (a property of the time law, not a timing).
fn nav2(c: &mut Criterion) {
    let Some(sets) = support::data::nav2_all() else {
        return;
    };
    // Planned on first use, so a filter that leaves this group out does not plan them.
    let cache: OnceLock<Vec<(u32, Path)>> = OnceLock::new();
    let p = profiler(ModelKind::Fitted);
    let v = Vehicle::default();
    let top = v.sprocket_radius * v.max_sprocket_speed;
    let mut group = c.benchmark_group("nav2_forward");
    group.sample_size(10);
    group.bench_function("profile_every_path", |b| {
        let paths = cache.get_or_init(|| {
            let paths = nav2_paths(&sets);
            for density in support::data::NAV2_DENSITIES {
                let ratios: Vec<f64> = paths
                    .iter()
                    .filter(|(d, _)| *d == density)
                    .map(|(_, path)| p.trajectory(path).unwrap().duration() / (path.length() / top))
                    .collect();
                let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
                let max = ratios.iter().cloned().fold(0.0, f64::max);
                println!(
                    "nav2 {density} % forward: {} paths, duration / (length / {top} m/s): mean {mean:.3}, max {max:.3}",
                    ratios.len()
                );
            }
            paths
        });
        b.iter(|| {
            for (_, path) in paths {
                black_box(p.trajectory(path).unwrap());
            }
        })
    });
    group.finish();
}

criterion_group!(benches, speed, nav2);
criterion_main!(benches);

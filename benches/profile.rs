//! Speed of the profile, controller and simulation, and the quality of the time law on the
//! Nav2 maps. `cargo bench --bench profile` (`-- nav2` for the Nav2 ratio alone). The Nav2
//! group skips with a note when `../shared/bench-maps` is absent.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};
use trackplan::control::{Controller, Gains, Variant};
use trackplan::geometry::Pose2;
use trackplan::map::{load_map, LoadOptions, MapHandle};
use trackplan::model::{ModelKind, TurningModel, Vehicle};
use trackplan::path::{Direction, Path, Shape};
use trackplan::plan::segment::to_path;
use trackplan::plan::{PlanMode, PlanRequest, Planner, PlannerConfig};
use trackplan::profile::{ProfileConfig, Profiler};
use trackplan::sim::{simulate, SimConfig};

fn profiler() -> Profiler {
    let v = Vehicle::default();
    let model = Arc::new(TurningModel::build(ModelKind::Fitted, &v).unwrap());
    Profiler::new(model, &v, ProfileConfig::default()).unwrap()
}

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

fn speed(c: &mut Criterion) {
    let p = profiler();
    let path = path_50m();
    c.bench_function("profile_50m_path", |b| {
        b.iter(|| p.trajectory(black_box(&path)).unwrap())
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

/// The Nav2 forward-mode paths (all pairs of the three maps), planned once.
fn nav2_paths() -> Option<Vec<(usize, Path)>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/bench-maps/nav2");
    if !dir.is_dir() {
        eprintln!(
            "note: {} is absent; skipping the Nav2 profiles",
            dir.display()
        );
        return None;
    }
    let v = Vehicle::default();
    let planner = Planner::new(&v, ModelKind::Fitted, PlannerConfig::default()).unwrap();
    planner.warm_up();
    let mut out = Vec::new();
    for density in [10, 15, 20] {
        let map = MapHandle::new(
            load_map(
                dir.join(format!("100by100_{density}.yaml")),
                &LoadOptions::default(),
            )
            .unwrap(),
        );
        let text = std::fs::read_to_string(dir.join(format!("pairs_{density}.json"))).unwrap();
        let pairs: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
        let pose = |v: &serde_json::Value| {
            Pose2::new(
                v[0].as_f64().unwrap(),
                v[1].as_f64().unwrap(),
                v[2].as_f64().unwrap(),
            )
        };
        for pair in &pairs {
            let req = PlanRequest::new(pose(&pair["start"]), pose(&pair["goal"]))
                .with_mode(PlanMode::Forward);
            if let Ok(plan) = planner.plan(&map, None, &req) {
                out.push((density, to_path(&plan.segments).unwrap()));
            }
        }
    }
    Some(out)
}

/// Profiles every Nav2 forward-mode path; first prints the mean of
/// duration / (length / top speed) per map (a property of the time law, not a timing).
fn nav2(c: &mut Criterion) {
    let cache: OnceLock<Option<Vec<(usize, Path)>>> = OnceLock::new();
    let p = profiler();
    let v = Vehicle::default();
    let top = v.sprocket_radius * v.max_sprocket_speed;
    let mut group = c.benchmark_group("nav2_forward");
    group.sample_size(10);
    group.bench_function("profile_every_path", |b| {
        let Some(paths) = cache
            .get_or_init(|| {
                let paths = nav2_paths()?;
                for density in [10, 15, 20] {
                    let ratios: Vec<f64> = paths
                        .iter()
                        .filter(|(d, _)| *d == density)
                        .map(|(_, path)| {
                            p.trajectory(path).unwrap().duration() / (path.length() / top)
                        })
                        .collect();
                    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
                    let max = ratios.iter().cloned().fold(0.0, f64::max);
                    println!(
                        "nav2 {density} % forward: {} paths, duration / (length / {top} m/s): mean {mean:.3}, max {max:.3}",
                        ratios.len()
                    );
                }
                Some(paths)
            })
            .as_ref()
        else {
            return;
        };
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

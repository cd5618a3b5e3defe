//! Speed of the turning-model pieces the planner and profiler call.
//! `cargo bench --bench model`; medians go in the README.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use trackplan::model::{fit, FitGrid, ModelKind, MwdSolver, SprocketSpeeds, TurningModel, Vehicle};

fn physics(c: &mut Criterion) {
    let v = Vehicle::default();
    let solver = MwdSolver::new(&v);
    c.bench_function("physics_solve_k8_5_10", |b| {
        b.iter(|| solver.solve_motion(black_box(SprocketSpeeds::new(5.0, 10.0))))
    });
    // A sweep over the paper's domain: the mean cost per solve across easy and hard points.
    let points = FitGrid::default().points().unwrap();
    c.bench_function("physics_solve_k8_grid_mean_x190", |b| {
        b.iter(|| {
            for s in &points {
                black_box(solver.solve_motion(*s).unwrap());
            }
        })
    });
    c.bench_function("fit_table1_190_points", |b| {
        b.iter(|| fit(black_box(&v), &FitGrid::default()).unwrap())
    });
}

fn models(c: &mut Criterion) {
    let v = Vehicle::default();
    let fitted = TurningModel::build(ModelKind::Fitted, &v).unwrap();
    let table = TurningModel::build(ModelKind::Physics, &v).unwrap();
    c.bench_function("fitted_forward", |b| {
        b.iter(|| fitted.forward(black_box(SprocketSpeeds::new(5.0, 10.0))))
    });
    c.bench_function("fitted_inverse", |b| {
        b.iter(|| fitted.inverse(black_box(0.8), black_box(0.4)))
    });
    c.bench_function("physics_table_forward", |b| {
        b.iter(|| table.forward(black_box(SprocketSpeeds::new(5.0, 10.0))))
    });
    c.bench_function("physics_table_inverse", |b| {
        b.iter(|| table.inverse(black_box(0.8), black_box(0.4)))
    });
    c.bench_function("physics_table_build", |b| {
        b.iter(|| TurningModel::build(ModelKind::Physics, black_box(&v)).unwrap())
    });
}

criterion_group!(benches, physics, models);
criterion_main!(benches);

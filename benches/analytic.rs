//! Criterion benches for the analytic curves: one Dubins shortest, one Reeds–Shepp shortest,
//! one table lookup and the default table build.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use trackplan::geometry::Pose2;
use trackplan::plan::analytic::{
    dubins_shortest, reeds_shepp_all, reeds_shepp_shortest, CurveDistanceTable, CurveKind,
    TableConfig,
};

fn poses() -> (Pose2, Pose2) {
    (Pose2::new(0.3, -1.2, 0.4), Pose2::new(4.1, 2.7, -2.2))
}

fn shortest_paths(c: &mut Criterion) {
    let (a, b) = poses();
    c.bench_function("dubins_shortest", |bench| {
        bench.iter(|| dubins_shortest(black_box(a), black_box(b), black_box(1.0)))
    });
    c.bench_function("reeds_shepp_shortest", |bench| {
        bench.iter(|| reeds_shepp_shortest(black_box(a), black_box(b), black_box(1.0)))
    });
    c.bench_function("reeds_shepp_all", |bench| {
        bench.iter(|| reeds_shepp_all(black_box(a), black_box(b), black_box(1.0)))
    });
}

fn table(c: &mut Criterion) {
    let (a, b) = poses();
    let table = CurveDistanceTable::build(CurveKind::ReedsShepp, TableConfig::new(1.0)).unwrap();
    c.bench_function("table_lookup_reeds_shepp", |bench| {
        bench.iter(|| table.lookup(black_box(a), black_box(b)))
    });
    let mut group = c.benchmark_group("table_build");
    group.sample_size(10);
    for kind in [CurveKind::ReedsShepp, CurveKind::Dubins] {
        group.bench_function(format!("{kind:?}_r1_8m_0.2m_72"), |bench| {
            bench.iter(|| CurveDistanceTable::build(kind, TableConfig::new(black_box(1.0))))
        });
    }
    group.finish();
}

criterion_group!(benches, shortest_paths, table);
criterion_main!(benches);

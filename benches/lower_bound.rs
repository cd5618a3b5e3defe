//! The any-angle disc reference length on the Nav2 2000 x 2000 benchmark maps: a few single
//! pairs per density, and every pair in turn (time per pair, averaged over the 100 pairs).
//! Skips with a note when the benchmark data is absent (fails under
//! `TRACKPLAN_REQUIRE_DATA=1`, as the tests do).

#[path = "../tests/support/mod.rs"]
mod support;

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;
use trackplan::geometry::Point2;
use trackplan::map::Footprint;
use trackplan::model::Vehicle;
use trackplan::tools::lower_bound::any_angle_length;

const BUDGET: usize = 10_000_000;

fn nav2(c: &mut Criterion) {
    let Some(sets) = support::data::nav2_all() else {
        return;
    };
    let radius = Footprint::from_vehicle(&Vehicle::default())
        .unwrap()
        .inscribed_radius();
    for set in sets {
        let (density, map) = (set.density, set.map);
        map.clearance(); // computed once per map, not part of the query
        let pairs: Vec<(Point2, Point2)> = set
            .pairs
            .iter()
            .map(|(s, g)| (s.position(), g.position()))
            .collect();
        let mut group = c.benchmark_group(format!("lower_bound/nav2_{density}"));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(3));
        for (k, &(s, g)) in pairs.iter().take(3).enumerate() {
            group.bench_function(format!("pair_{k}"), |b| {
                b.iter(|| any_angle_length(black_box(&map), radius, s, g, BUDGET))
            });
        }
        let mut next = 0usize;
        group.bench_function("every_pair_in_turn", |b| {
            b.iter(|| {
                let (s, g) = pairs[next % pairs.len()];
                next += 1;
                any_angle_length(black_box(&map), radius, s, g, BUDGET)
            })
        });
        group.finish();
    }
}

criterion_group!(benches, nav2);
criterion_main!(benches);

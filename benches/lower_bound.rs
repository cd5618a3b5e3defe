//! The any-angle disc reference length on the Nav2 2000 x 2000 benchmark maps: a few single
//! pairs per density, and every pair in turn (time per pair, averaged over the 100 pairs).
//! Skips when `../shared/bench-maps` is absent.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;
use trackplan::geometry::Point2;
use trackplan::map::{load_map, LoadOptions, MapHandle};
use trackplan::model::Vehicle;
use trackplan::tools::lower_bound::any_angle_length;

const BUDGET: usize = 10_000_000;

fn pairs(path: &Path) -> Vec<(Point2, Point2)> {
    let text = std::fs::read_to_string(path).expect("pairs file reads");
    let v: Vec<serde_json::Value> = serde_json::from_str(&text).expect("pairs file parses");
    let p = |x: &serde_json::Value| Point2::new(x[0].as_f64().unwrap(), x[1].as_f64().unwrap());
    v.iter().map(|e| (p(&e["start"]), p(&e["goal"]))).collect()
}

fn nav2(c: &mut Criterion) {
    let dir = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/bench-maps/nav2"
    ));
    if !dir.exists() {
        eprintln!(
            "note: {} absent; skipping the lower-bound benches",
            dir.display()
        );
        return;
    }
    let radius = Vehicle::default().inscribed_radius();
    for density in ["10", "15", "20"] {
        let map = MapHandle::new(
            load_map(
                dir.join(format!("100by100_{density}.yaml")),
                &LoadOptions::default(),
            )
            .expect("nav2 map loads"),
        );
        map.clearance(); // computed once per map, not part of the query
        let pairs = pairs(&dir.join(format!("pairs_{density}.json")));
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

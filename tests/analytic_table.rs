//! The distance table against direct computation at random poses.

mod support;

use std::f64::consts::{PI, TAU};
use support::SplitMix64;
use trackplan::geometry::Pose2;
use trackplan::plan::analytic::{
    dubins_shortest, reeds_shepp_shortest, CurveDistanceTable, CurveKind, TableConfig,
};

/// Largest (overestimate, underestimate) of lookups vs the public shortest-path functions.
fn errors(kind: CurveKind, radius: f64, samples: usize) -> (f64, f64) {
    let table = CurveDistanceTable::build(kind, TableConfig::new(radius)).unwrap();
    let mut rng = SplitMix64::new(11);
    let (mut over, mut under) = (0.0f64, 0.0f64);
    for _ in 0..samples {
        let goal = Pose2::new(
            rng.uniform(0.0, 4.0),
            rng.uniform(0.0, 4.0),
            rng.uniform(-PI, PI),
        );
        let from = Pose2::new(
            goal.x + rng.uniform(-9.0, 9.0),
            goal.y + rng.uniform(-9.0, 9.0),
            rng.uniform(0.0, TAU),
        );
        let exact = match kind {
            CurveKind::Dubins => dubins_shortest(from, goal, radius).unwrap().length(),
            CurveKind::ReedsShepp => reeds_shepp_shortest(from, goal, radius).unwrap().length(),
        };
        let lookup = table.lookup(from, goal);
        assert!(lookup >= from.position().distance(goal.position()) - 1e-9);
        over = over.max(lookup - exact);
        under = under.max(exact - lookup);
    }
    (over, under)
}

#[test]
fn table_lookups_stay_within_the_documented_bounds() {
    for kind in [CurveKind::Dubins, CurveKind::ReedsShepp] {
        for radius in [0.8, 1.0, 1.5] {
            let cfg = TableConfig::new(radius);
            let (over, under) = errors(kind, radius, 20_000);
            let mut under_bound = 2.0 * (cfg.cell + radius * TAU / cfg.heading_bins as f64);
            if kind == CurveKind::Dubins {
                // The Dubins length jumps by up to a full loop where the best word changes.
                under_bound += TAU * radius;
            }
            eprintln!("{kind:?} r={radius}: over {over:.4} m, under {under:.4} m (bound {under_bound:.3})");
            assert!(
                over <= CurveDistanceTable::OVERESTIMATE_BOUND * radius,
                "{kind:?} over {over}"
            );
            assert!(under <= under_bound, "{kind:?} under {under}");
        }
    }
}

#[test]
fn lookups_outside_the_extent_are_exact() {
    let table = CurveDistanceTable::build(CurveKind::ReedsShepp, TableConfig::new(1.0)).unwrap();
    let goal = Pose2::new(0.0, 0.0, 0.0);
    let from = Pose2::new(30.0, -4.0, 1.0);
    let exact = reeds_shepp_shortest(from, goal, 1.0).unwrap().length();
    assert!((table.lookup(from, goal) - exact).abs() < 1e-9);
}

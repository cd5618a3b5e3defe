//! MovingAI pairs whose starts or goals are 0.02-6 mm from a wall (1 m per cell, upsampled
//! x10, headings from start toward goal as `bench --scen` sets them), each solved by an
//! independent Reeds–Shepp sampling planner. Each must be solved, with a path that passes the
//! independent dense pose check. Skipped with a note when
//! `../shared/bench-maps` is absent (fails then under `TRACKPLAN_REQUIRE_DATA=1`).

mod support;

use std::time::Duration;
use support::plan::{assert_valid, new_planner};
use trackplan::geometry::Pose2;
use trackplan::map::MapHandle;
use trackplan::model::ModelKind;
use trackplan::plan::PlanRequest;

/// A MovingAI map at 1 m per cell, upsampled x10 (as in the README's runs).
fn movingai(name: &str) -> Option<MapHandle> {
    support::data::movingai_map(name, 1.0, 10)
}

/// A start and a goal cell centre (m).
type Pair = ((f64, f64), (f64, f64));

/// Plans every pair on `map` with a fresh planner (its goal-field cache is dropped after)
/// and a generous budget: this checks answers, not speed.
fn solves_all(map: &MapHandle, pairs: &[Pair]) {
    let planner = new_planner(ModelKind::Fitted);
    for &((sx, sy), (gx, gy)) in pairs {
        let yaw = (gy - sy).atan2(gx - sx);
        let mut req = PlanRequest::new(Pose2::new(sx, sy, yaw), Pose2::new(gx, gy, yaw));
        req.time_budget = Duration::from_secs(20);
        let plan = planner
            .plan(map, None, &req)
            .unwrap_or_else(|e| panic!("({sx}, {sy}) -> ({gx}, {gy}): {e}"));
        assert_valid(map, &req, &plan);
    }
}

#[test]
fn den312d_tight_starts_are_solved() {
    let Some(map) = movingai("den312d") else {
        return;
    };
    solves_all(
        &map,
        &[
            ((10.5, 21.5), (12.5, 23.5)),
            ((10.5, 70.5), (6.5, 68.5)),
            ((10.5, 70.5), (23.5, 60.5)),
            ((10.5, 70.5), (26.5, 56.5)),
            ((10.5, 70.5), (37.5, 55.5)),
            // Timed out before: the start is 5 mm from a wall.
            ((10.5, 61.5), (2.5, 71.5)),
        ],
    );
}

#[test]
fn room_16_tight_starts_are_solved() {
    let Some(map) = movingai("16room_000") else {
        return;
    };
    solves_all(
        &map,
        &[
            // The five the issue names.
            ((142.5, 78.5), (145.5, 71.5)),
            ((31.5, 166.5), (19.5, 178.5)),
            ((81.5, 196.5), (94.5, 188.5)),
            ((113.5, 222.5), (125.5, 204.5)),
            ((124.5, 256.5), (131.5, 264.5)),
            // The other former `no_valid_path` answers of the first 100 scenarios.
            ((431.5, 208.5), (437.5, 214.5)),
            ((255.5, 9.5), (278.5, 19.5)),
            ((139.5, 350.5), (149.5, 326.5)),
            ((33.5, 242.5), (58.5, 264.5)),
        ],
    );
}

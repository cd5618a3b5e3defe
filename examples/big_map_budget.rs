//! How much of a plan's time budget the set-up before the first expansion takes on a big map:
//! an empty 10000 x 10000 map at 0.05 m (500 m x 500 m), a 396 m diagonal plan with the
//! default 1 s budget, then the same with a tiny budget, a safety margin (a new heuristic grid)
//! and sensor points (a private goal field); last, the map with a wall across it, open only at
//! the far end, where the 2D field must settle most of the map before the first expansion.
//!
//! `cargo run --release --example big_map_budget`

use std::sync::Arc;
use std::time::{Duration, Instant};
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{Cell, MapHandle, MapLimits, OccupancyGrid, PointObstacles};
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::{PlanRequest, Planner, PlannerConfig, StageOutcome};

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Plans and prints the outcome under `label`: wall time against the budget, expansions and
/// length, or the error.
fn report(
    planner: &Planner,
    map: &MapHandle,
    label: &str,
    request: &PlanRequest,
    points: Option<Arc<PointObstacles>>,
) {
    let t = Instant::now();
    let result = planner.plan(map, points, request);
    let wall = ms(t.elapsed());
    let budget = ms(request.time_budget);
    match result {
        Ok(r) => {
            let stages: Vec<String> = r
                .stats
                .stages
                .named()
                .iter()
                .filter(|(_, s)| s.outcome != StageOutcome::Skipped)
                .map(|(name, s)| {
                    format!(
                        "{name} {:.1}{}",
                        s.ms,
                        if s.outcome == StageOutcome::Stopped {
                            " (stopped)"
                        } else {
                            ""
                        }
                    )
                })
                .collect();
            println!(
                "{label}: ok in {wall:.1} ms wall (budget {budget:.0} ms), {} expansions, {:.1} m; {}",
                r.stats.expansions,
                r.stats.length,
                stages.join(", ")
            )
        }
        Err(e) => println!(
            "{label}: {} after {wall:.2} ms wall (budget {budget:.0} ms): {e}",
            e.code()
        ),
    }
}

/// 500 m x 500 m of free space at 5 cm.
fn empty_map() -> Result<OccupancyGrid, trackplan::map::MapError> {
    OccupancyGrid::filled(
        10_000,
        10_000,
        0.05,
        Pose2::default(),
        Cell::Free,
        MapLimits::default(),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let t = Instant::now();
    let grid = empty_map()?;
    let map = MapHandle::new(grid);
    println!("map built in {:.0} ms", ms(t.elapsed()));
    let planner = Planner::new(
        &Vehicle::default(),
        ModelKind::Fitted,
        PlannerConfig::default(),
    )?;
    planner.warm_up();
    let t = Instant::now();
    planner.prepare(&map);
    println!("prepared in {:.0} ms", ms(t.elapsed()));

    let start = Pose2::new(5.0, 5.0, 0.0);
    let goal = Pose2::new(285.0, 285.0, 0.0);
    let run =
        |label: &str, request: &PlanRequest, points| report(&planner, &map, label, request, points);
    let request = PlanRequest::new(start, goal);
    run("first plan, default budget", &request, None);
    run("same plan again (cached field)", &request, None);
    let mut other = PlanRequest::new(Pose2::new(10.0, 480.0, 0.0), Pose2::new(480.0, 20.0, 0.0));
    run("another goal, default budget", &other, None);
    for budget_ms in [1, 5, 10, 15, 20] {
        let mut tiny = PlanRequest::new(Pose2::new(20.0, 10.0, 0.0), Pose2::new(470.0, 490.0, 1.0));
        tiny.time_budget = Duration::from_millis(budget_ms);
        run(&format!("new goal, {budget_ms} ms budget"), &tiny, None);
    }
    other.safety_margin = 0.1;
    run("another goal with a 0.1 m margin (new grid)", &other, None);
    let points = Arc::new(PointObstacles::new(&[
        Point2::new(150.0, 150.0),
        Point2::new(151.0, 149.0),
    ])?);
    run(
        "first goal with sensor points (private field)",
        &request,
        Some(points),
    );

    drop(map);
    let mut grid = empty_map()?;
    for j in 0..9_800 {
        for i in 5_000..5_020 {
            grid.set(i, j, Cell::Occupied);
        }
    }
    let walled = MapHandle::new(grid);
    // Not prepared yet: the first plan pays for the distance transform inside its budget.
    for budget_ms in [100, 1000] {
        let mut near = PlanRequest::new(Pose2::new(240.0, 10.0, 0.0), Pose2::new(245.0, 12.0, 0.0));
        near.time_budget = Duration::from_millis(budget_ms);
        let label = format!("unprepared walled map, {budget_ms} ms budget");
        report(&planner, &walled, &label, &near, None);
    }
    planner.prepare(&walled);
    for budget_ms in [1, 10, 100, 1000] {
        let goal = Pose2::new(260.0, 10.0 + budget_ms as f64 / 100.0, 0.0);
        let mut across = PlanRequest::new(Pose2::new(240.0, 10.0, 0.0), goal);
        across.time_budget = Duration::from_millis(budget_ms);
        let label = format!("walled map, {budget_ms} ms budget");
        report(&planner, &walled, &label, &across, None);
    }
    Ok(())
}

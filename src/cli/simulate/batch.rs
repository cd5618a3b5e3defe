//! `trackplan simulate --pairs F.json` (or `--scen F.scen`): every route planned, timed and
//! driven in closed loop with the same options, a row each and a summary, as `bench` does
//! for planning. Routes run on every core; each one's result depends only on its route and
//! seed, so the rows do not depend on how many ran at once.

use super::{monitor_json, report_json, rest_replanner, Drive, SimulateArgs};
use crate::cli::routes::{check_start_state, finite, mean};
use crate::cli::{emit_json, outln, progress, CliError};
use serde_json::json;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use trackplan::geometry::Pose2;
use trackplan::map::{CollisionChecker, MapHandle};
use trackplan::pipeline::{plan_and_time, PipelineError};
use trackplan::plan::{PlanRequest, Planner};
use trackplan::profile::{ProfileConfig, Profiler};
use trackplan::sim::{MonitorReport, SimReport};

/// One route's outcome.
struct Row {
    start: Pose2,
    goal: Pose2,
    seed: u64,
    /// `ok`; a planner error's code; `at_goal` (nothing to drive); `timing_failed`;
    /// `simulation_failed`.
    status: String,
    /// What went wrong, when something did.
    message: Option<String>,
    /// The closed loop's figures, path length (m) and planned duration (s) when it ran.
    run: Option<(SimReport, f64, f64)>,
    /// What the safety monitor did, when it ran.
    monitor: Option<MonitorReport>,
}

/// The figures the summary gives the mean and maximum of: JSON key, and its value in a report.
type Figure = (&'static str, fn(&SimReport) -> f64);

const FIGURES: [Figure; 8] = [
    ("max_cross_track_m", |r| r.max_cross_track_m),
    ("rms_cross_track_m", |r| r.rms_cross_track_m),
    ("max_cross_track_after_3s_m", |r| {
        r.max_cross_track_after_3s_m
    }),
    ("max_heading_error_rad", |r| r.max_heading_error_rad),
    ("final_position_error_m", |r| r.final_position_error_m),
    ("final_heading_error_rad", |r| r.final_heading_error_rad),
    ("saturated_fraction", |r| r.saturated_fraction),
    ("physics_failures", |r| r.physics_failures as f64),
];

/// What every route shares.
struct Shared {
    planner: Planner,
    map: MapHandle,
    profiler: Profiler,
    drive: Drive,
    checker: CollisionChecker,
}

impl Shared {
    /// Plans, times and simulates `request`, with noise seed `seed`.
    fn drive(&self, request: &PlanRequest, seed: u64) -> Row {
        let mut row = Row {
            start: request.start,
            goal: request.goal,
            seed,
            status: "ok".into(),
            message: None,
            run: None,
            monitor: None,
        };
        let mut failed = |status: &str, message: String| {
            row.status = status.into();
            row.message = Some(message);
        };
        match plan_and_time(
            &self.planner,
            &self.map,
            None,
            request,
            Some(&self.profiler),
        ) {
            Err(PipelineError::Plan(e)) => failed(e.code(), e.to_string()),
            Err(e) => failed("timing_failed", e.to_string()),
            Ok(planned) => match planned.timed {
                None => failed("at_goal", "the start is within the goal tolerance".into()),
                Some(timed) => {
                    let trajectory = &timed.trajectory;
                    let mut replan =
                        rest_replanner(&self.planner, &self.map, &self.profiler, request);
                    match self.drive.run(trajectory, &self.checker, seed, &mut replan) {
                        Ok((report, monitor)) => {
                            let figures =
                                (report, trajectory.duration(), planned.plan.stats.length);
                            row.run = Some(figures);
                            row.monitor = monitor;
                        }
                        Err(e) => failed("simulation_failed", e.to_string()),
                    }
                }
            },
        }
        row
    }
}

/// Runs `trackplan simulate` over the routes of `--pairs` or `--scen`.
pub(super) fn run(args: &SimulateArgs) -> Result<(), CliError> {
    let setup = &args.setup;
    let motion = args.start_state.motion();
    let planner = setup.planner()?;
    check_start_state(setup, &planner, motion)?;
    let source = setup.source();
    let base = source.load_base()?;
    // Scenario cells refer to the file's own grid, before any upsampling.
    let routes = args.routes.load(&base)?;
    let map = source.finish(&base)?;
    progress::during("preparing the map", || planner.prepare(&map));
    let profiler = Profiler::for_profile(
        Arc::new(planner.model().clone()),
        planner.vehicle(),
        ProfileConfig::default(),
    )?;
    let drive = Drive::new(args, planner.vehicle())?;
    let checker = drive.checker(&map)?;
    let mut requests = Vec::with_capacity(routes.len());
    for &(start, goal) in &routes {
        let mut request = setup.request(start, goal, false)?;
        request.start_state = motion;
        requests.push(request);
    }
    let shared = Shared {
        planner,
        map,
        profiler,
        drive,
        checker,
    };
    let rows = drive_all(&shared, &requests, args.seed);
    if args.json {
        emit_json(&batch_json(&rows))
    } else {
        print_batch(&rows)
    }
}

/// Every request driven, on as many threads as there are cores; row `i` is request `i`'s,
/// with seed `seed + i`.
fn drive_all(shared: &Shared, requests: &[PlanRequest], seed: u64) -> Vec<Row> {
    let bar = progress::bar(requests.len() as u64, "routes");
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, Row)>> = Mutex::new(Vec::with_capacity(requests.len()));
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(requests.len());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(request) = requests.get(i) else {
                    break;
                };
                let row = shared.drive(request, seed.wrapping_add(i as u64));
                done.lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push((i, row));
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    let mut rows = done.into_inner().unwrap_or_else(|e| e.into_inner());
    rows.sort_by_key(|(i, _)| *i);
    rows.into_iter().map(|(_, row)| row).collect()
}

/// The routes that ran, with their reports.
fn reports(rows: &[Row]) -> Vec<&SimReport> {
    rows.iter()
        .filter_map(|r| r.run.as_ref().map(|x| &x.0))
        .collect()
}

/// Routes whose robot touched the map.
fn collisions(rows: &[Row]) -> usize {
    reports(rows)
        .iter()
        .filter(|r| r.collision_free == Some(false))
        .count()
}

/// The documented JSON form of a batch.
fn batch_json(rows: &[Row]) -> serde_json::Value {
    let ran = reports(rows);
    let mut summary = serde_json::Map::new();
    for (key, read) in FIGURES {
        let values: Vec<f64> = ran.iter().map(|r| read(r)).collect();
        let max = values.iter().copied().fold(f64::NAN, f64::max);
        summary.insert(
            key.into(),
            json!({"mean": finite(mean(values.iter().copied())), "max": finite(max)}),
        );
    }
    let row_json = |i: usize, r: &Row| {
        let mut value = match &r.run {
            Some((report, duration, length)) => report_json(report, *duration, *length),
            None => json!({"status": r.status, "message": r.message}),
        };
        if let Some(m) = &r.monitor {
            value["monitor"] = monitor_json(m);
        }
        value["index"] = json!(i);
        value["seed"] = json!(r.seed);
        value["start"] = json!([r.start.x, r.start.y, r.start.yaw]);
        value["goal"] = json!([r.goal.x, r.goal.y, r.goal.yaw]);
        value
    };
    let mut value = json!({
        "status": "ok",
        "routes": rows.len(),
        "simulated": ran.len(),
        "collisions": collisions(rows),
        "summary": summary,
        "rows": rows.iter().enumerate().map(|(i, r)| row_json(i, r)).collect::<Vec<_>>(),
    });
    if let Some(m) = monitor_totals(rows) {
        value["monitor"] = json!({
            "slowdowns": m.slowdowns, "stops": m.stops, "replans": m.replans,
            "rejoins": m.rejoins,
            "routes_stopped": m.routes_stopped, "routes_given_up": m.routes_given_up,
        });
    }
    value
}

/// The monitor's events over all routes.
struct MonitorTotals {
    slowdowns: usize,
    stops: usize,
    replans: usize,
    /// Routes replanned from the robot's pose before they started.
    rejoins: usize,
    /// Routes with at least one stop.
    routes_stopped: usize,
    /// Routes whose robot stayed stopped.
    routes_given_up: usize,
}

/// [`MonitorTotals`] when the monitor ran.
fn monitor_totals(rows: &[Row]) -> Option<MonitorTotals> {
    let ran: Vec<&MonitorReport> = rows.iter().filter_map(|r| r.monitor.as_ref()).collect();
    (!ran.is_empty()).then(|| MonitorTotals {
        slowdowns: ran.iter().map(|m| m.slowdowns).sum(),
        stops: ran.iter().map(|m| m.stops).sum(),
        replans: ran.iter().map(|m| m.replans).sum(),
        rejoins: ran.iter().filter(|m| m.rejoined).count(),
        routes_stopped: ran.iter().filter(|m| m.stops > 0).count(),
        routes_given_up: ran.iter().filter(|m| m.gave_up.is_some()).count(),
    })
}

fn print_batch(rows: &[Row]) -> Result<(), CliError> {
    outln!(
        "{:>4}  {:<30} {:<30} {:>8} {:>8} {:>9} {:>9} {:>9} {:>8} {:>6}  status",
        "#",
        "start",
        "goal",
        "length m",
        "time s",
        "max ct m",
        "after 3 s",
        "final m",
        "final rad",
        "sat %"
    )?;
    let pose = |p: Pose2| format!("{:.2},{:.2},{:.3}", p.x, p.y, p.yaw);
    for (i, r) in rows.iter().enumerate() {
        match &r.run {
            Some((s, duration, length)) => outln!(
                "{i:>4}  {:<30} {:<30} {length:>8.2} {duration:>8.2} {:>9.4} {:>9.4} {:>9.4} {:>8.4} {:>6.1}  {}",
                pose(r.start),
                pose(r.goal),
                s.max_cross_track_m,
                s.max_cross_track_after_3s_m,
                s.final_position_error_m,
                s.final_heading_error_rad,
                100.0 * s.saturated_fraction,
                if s.collision_free == Some(false) { "collision" } else { "ok" }
            )?,
            None => outln!(
                "{i:>4}  {:<30} {:<30} {:>8} {:>8} {:>9} {:>9} {:>9} {:>8} {:>6}  {}",
                pose(r.start),
                pose(r.goal),
                "-",
                "-",
                "-",
                "-",
                "-",
                "-",
                "-",
                r.status
            )?,
        }
    }
    let ran = reports(rows);
    outln!(
        "{} routes: {} simulated, {} collided, {} not simulated",
        rows.len(),
        ran.len(),
        collisions(rows),
        rows.len() - ran.len()
    )?;
    for (key, read) in FIGURES {
        let values: Vec<f64> = ran.iter().map(|r| read(r)).collect();
        let max = values.iter().copied().fold(f64::NAN, f64::max);
        outln!(
            "  {key:<28} mean {:>10.4}  max {:>10.4}",
            mean(values.iter().copied()),
            max
        )?;
    }
    if let Some(m) = monitor_totals(rows) {
        outln!(
            "monitor: {} re-joins at the start, {} slowdowns, {} stops on {} routes, {} replans, {} routes left stopped",
            m.rejoins,
            m.slowdowns,
            m.stops,
            m.routes_stopped,
            m.replans,
            m.routes_given_up
        )?;
    }
    Ok(())
}

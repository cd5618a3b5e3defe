//! `trackplan bench`: many plans in one process, with a summary and per-pair rows.

use super::plan::PlanSetup;
use super::{print_json, CliError};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Deserialize;
use serde_json::json;
use std::path::PathBuf;
use trackplan::geometry::Pose2;
use trackplan::map::{movingai, MapHandle, OccupancyGrid};
use trackplan::plan::lower_bound::any_angle_length;
use trackplan::plan::Planner;

/// Arguments of `trackplan bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Map, vehicle, mode and search settings.
    #[command(flatten)]
    pub setup: PlanSetup,
    /// Start/goal pairs: a JSON array of `{"start": [x, y, yaw], "goal": [x, y, yaw]}`.
    #[arg(long, conflicts_with = "scen")]
    pub pairs: Option<PathBuf>,
    /// MovingAI scenario file; headings are taken from the start toward the goal.
    #[arg(long)]
    pub scen: Option<PathBuf>,
    /// Use at most this many pairs (the first ones).
    #[arg(long)]
    pub count: Option<usize>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Deserialize)]
struct Pair {
    start: [f64; 3],
    goal: [f64; 3],
}

/// Per-pair result.
struct Row {
    start: Pose2,
    goal: Pose2,
    status: &'static str,
    planning_ms: f64,
    length: Option<f64>,
    lower_bound: Option<f64>,
    cusps: usize,
}

fn load_pairs(args: &BenchArgs, grid: &OccupancyGrid) -> Result<Vec<(Pose2, Pose2)>, CliError> {
    let mut pairs: Vec<(Pose2, Pose2)> = if let Some(path) = &args.pairs {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let raw: Vec<Pair> = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a pairs file: {e}", path.display()))?;
        raw.into_iter()
            .map(|p| {
                (
                    Pose2::new(p.start[0], p.start[1], p.start[2]),
                    Pose2::new(p.goal[0], p.goal[1], p.goal[2]),
                )
            })
            .collect()
    } else if let Some(path) = &args.scen {
        let scen = movingai::load_scen(path)?;
        let mut out = Vec::with_capacity(scen.len());
        for s in &scen {
            let a = s.start_world(grid)?;
            let b = s.goal_world(grid)?;
            let yaw = (b.y - a.y).atan2(b.x - a.x);
            out.push((Pose2::new(a.x, a.y, yaw), Pose2::new(b.x, b.y, yaw)));
        }
        out
    } else {
        return Err("give --pairs FILE.json or --scen FILE.scen".into());
    };
    if let Some(n) = args.count {
        pairs.truncate(n);
    }
    if pairs.is_empty() {
        return Err("no pairs to run".into());
    }
    if pairs.iter().any(|(a, b)| !a.is_finite() || !b.is_finite()) {
        return Err("pairs must be finite numbers".into());
    }
    Ok(pairs)
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[k]
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// Runs `trackplan bench`.
pub fn run(args: BenchArgs) -> Result<(), CliError> {
    let setup = &args.setup;
    setup.request(Pose2::default(), Pose2::default())?;
    let source = setup.source();
    let base = source.load_base()?;
    // Scenario cells refer to the file's own grid, before any upsampling.
    let pairs = load_pairs(&args, &base)?;
    let map = source.finish(&base)?;
    // Per-vehicle tables and per-map fields are start-up work, not per-plan work.
    let planner = setup.planner()?;
    planner.prepare(&map);

    let bar = ProgressBar::new(pairs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} plans, {elapsed} elapsed")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut rows = Vec::with_capacity(pairs.len());
    for &(start, goal) in &pairs {
        let request = setup.request(start, goal)?;
        let result = planner.plan(&map, None, &request);
        let lower_bound = lower_bound(&map, &planner, start, goal);
        rows.push(match result {
            Ok(r) => Row {
                start,
                goal,
                status: "ok",
                planning_ms: r.stats.planning_ms,
                length: Some(r.stats.length),
                lower_bound,
                cusps: r.stats.cusps,
            },
            Err(e) => Row {
                start,
                goal,
                status: e.code(),
                planning_ms: f64::NAN,
                length: None,
                lower_bound,
                cusps: 0,
            },
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    report(&args, &rows);
    Ok(())
}

/// The 2D reference length: the any-angle shortest path of the inscribed disc, over cells
/// where the disc may fit (threshold lowered by half a cell diagonal so every truly feasible
/// position counts as free).
fn lower_bound(map: &MapHandle, planner: &Planner, start: Pose2, goal: Pose2) -> Option<f64> {
    let half_diagonal = 0.5 * std::f64::consts::SQRT_2 * map.grid().resolution();
    let radius = (planner.footprint().inscribed_radius() - half_diagonal).max(0.0);
    any_angle_length(map, radius, start.position(), goal.position(), 20_000_000)
}

fn report(args: &BenchArgs, rows: &[Row]) {
    let ok: Vec<&Row> = rows.iter().filter(|r| r.status == "ok").collect();
    let mut times: Vec<f64> = ok.iter().map(|r| r.planning_ms).collect();
    times.sort_by(f64::total_cmp);
    let summary = json!({
        "map": args.setup.map.display().to_string(),
        "mode": args.setup.mode,
        "model": args.setup.model,
        "pairs": rows.len(),
        "success_rate": ok.len() as f64 / rows.len() as f64,
        "time_ms_mean": mean(times.iter().copied()),
        "time_ms_median": percentile(&times, 0.5),
        "time_ms_p95": percentile(&times, 0.95),
        "time_ms_max": times.last().copied().unwrap_or(f64::NAN),
        "length_mean": mean(ok.iter().filter_map(|r| r.length)),
        "lower_bound_mean": mean(ok.iter().filter_map(|r| r.lower_bound)),
        "length_ratio_mean": mean(ok.iter().filter_map(|r| Some(r.length? / r.lower_bound?))),
        "cusps_mean": mean(ok.iter().map(|r| r.cusps as f64)),
    });
    if args.json {
        let rows: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({
                    "start": [r.start.x, r.start.y, r.start.yaw],
                    "goal": [r.goal.x, r.goal.y, r.goal.yaw],
                    "status": r.status,
                    "planning_ms": finite(r.planning_ms),
                    "length": r.length,
                    "lower_bound": r.lower_bound,
                    "cusps": r.cusps,
                })
            })
            .collect();
        print_json(&json!({"summary": summary, "rows": rows}));
        return;
    }
    for (i, r) in rows.iter().enumerate() {
        println!(
            "{i:4} {:<16} {:>8} ms  length {:>8}  lower bound {:>8}  cusps {}",
            r.status,
            if r.planning_ms.is_finite() {
                format!("{:.2}", r.planning_ms)
            } else {
                "-".into()
            },
            r.length.map_or("-".into(), |l| format!("{l:.2}")),
            r.lower_bound.map_or("-".into(), |l| format!("{l:.2}")),
            r.cusps
        );
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&summary).unwrap_or_default()
    );
}

fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

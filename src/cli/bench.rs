//! `trackplan bench`: many plans in one process, with a summary and per-pair rows.

mod artifacts;

use super::plan::{PlanSetup, StartStateArgs};
use super::progress;
use super::routes::{check_start_state, finite, mean, percentile, RouteArgs};
use super::{emit_json, outln, value, CliError};
use clap::{ArgGroup, Args};
use serde_json::json;
use std::path::PathBuf;
use trackplan::geometry::Pose2;
use trackplan::map::{CollisionChecker, MapHandle};
use trackplan::plan::measures::polyline_sign_changes;
use trackplan::plan::{measures, PlanResult, Planner};
use trackplan::tools::lower_bound::any_angle_route;

/// Arguments of `trackplan bench`.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("input").required(true).args(["pairs", "scen"])))]
pub struct BenchArgs {
    /// Map, vehicle, mode and search settings.
    #[command(flatten)]
    pub setup: PlanSetup,
    /// Every pair's start state (at rest by default): each plan continues this motion from
    /// its start pose, which fails with `cannot_stop` where an obstacle is closer than the
    /// stopping distance.
    #[command(flatten)]
    pub start_state: StartStateArgs,
    /// The routes: `--pairs`, `--scen`, `--count`.
    #[command(flatten)]
    pub routes: RouteArgs,
    /// Skip the 2D reference length (most of the bench's time); no length ratios then.
    #[arg(long)]
    pub no_reference: bool,
    /// Exit with status 1 when fewer than this fraction of the plans succeed (0 to 1).
    #[arg(long, value_name = "R", allow_hyphen_values = true, value_parser = value::fraction)]
    pub min_success: Option<f64>,
    /// Also write one CSV row per pair to FILE.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Draw each failed pair, the 5 slowest plans and a histogram of planning times into
    /// DIR (SVG; created if missing).
    #[arg(long, value_name = "DIR")]
    pub svg_dir: Option<PathBuf>,
    /// Also write the runs in OMPL's benchmark log format to FILE (for
    /// `ompl_benchmark_statistics` and Planner Arena).
    #[arg(long, value_name = "FILE")]
    pub ompl_log: Option<PathBuf>,
}

/// Per-pair result.
struct Row {
    start: Pose2,
    goal: Pose2,
    status: &'static str,
    planning_ms: f64,
    length: Option<f64>,
    lower_bound: Option<f64>,
    /// Turn-direction alternations of the 2D reference route.
    reference_sign_changes: Option<usize>,
    cusps: usize,
    shape: Option<ShapeRow>,
    /// Search expansions, and each stage's time (ms) by name, of a plan that succeeded.
    work: Option<(usize, [(&'static str, f64); 7])>,
}

/// Shape measures of one plan.
#[derive(Debug, Clone, Copy)]
struct ShapeRow {
    /// Exact footprint clearance over the whole path (m).
    min_clearance: f64,
    /// The same away from the first and last metre (m; the whole path when shorter).
    interior_clearance: f64,
    total_turning: f64,
    /// Heading change pivoted in place (rad): a stop each time.
    pivot_angle: f64,
    /// Pivots between the first and the last drive: stops the ends do not already make.
    inner_pivots: usize,
    bending_energy: f64,
    sign_changes: usize,
    segments: usize,
    max_curvature_jump: f64,
}

impl ShapeRow {
    fn of(r: &PlanResult, checker: &CollisionChecker) -> Self {
        let s = r.stats;
        // Arc length along the dense poses, to leave out the first and last metre.
        let mut along = Vec::with_capacity(r.poses.len());
        let mut acc = 0.0;
        for (k, p) in r.poses.iter().enumerate() {
            if k > 0 {
                acc += p.position().distance(r.poses[k - 1].position());
            }
            along.push(acc);
        }
        let interior: Vec<Pose2> = r
            .poses
            .iter()
            .zip(&along)
            .filter(|(_, &a)| a >= 1.0 && acc - a >= 1.0)
            .map(|(p, _)| *p)
            .collect();
        let interior_clearance = if interior.is_empty() {
            s.min_clearance
        } else {
            measures::min_clearance(checker, &interior)
        };
        Self {
            min_clearance: s.min_clearance,
            interior_clearance,
            total_turning: s.total_turning,
            pivot_angle: s.pivot_angle,
            inner_pivots: measures::pivots_between_drives(&r.segments),
            bending_energy: s.bending_energy,
            sign_changes: s.curvature_sign_changes,
            segments: s.segments,
            max_curvature_jump: s.max_curvature_jump,
        }
    }
}

/// Runs `trackplan bench`.
pub fn run(args: BenchArgs) -> Result<(), CliError> {
    let setup = &args.setup;
    // Per-vehicle tables and per-map fields are start-up work, not per-plan work.
    let planner = setup.planner()?;
    check_start_state(setup, &planner, args.start_state.motion())?;
    let source = setup.source();
    let base = source.load_base()?;
    // Scenario cells refer to the file's own grid, before any upsampling.
    let pairs = args.routes.load(&base)?;
    let map = source.finish(&base)?;
    progress::during("preparing the map", || planner.prepare(&map));
    let checker = CollisionChecker::new(map.clone(), planner.footprint().clone());

    let bar = progress::bar(pairs.len() as u64, "plans");
    let mut rows = Vec::with_capacity(pairs.len());
    let started = artifacts::Started::now();
    let mut record = artifacts::Record::new(args.svg_dir.is_some());
    for &(start, goal) in &pairs {
        let mut request = setup.request(start, goal, false)?;
        request.start_state = args.start_state.motion();
        let called = std::time::Instant::now();
        let result = planner.plan(&map, None, &request);
        record.push(&result, called.elapsed());
        let reference = if args.no_reference {
            None
        } else {
            reference(&map, &planner, start, goal)
        };
        let lower_bound = reference.map(|r| r.0);
        let reference_sign_changes = reference.map(|r| r.1);
        rows.push(match result {
            Ok(r) => Row {
                start,
                goal,
                status: "ok",
                planning_ms: r.stats.planning_ms,
                length: Some(r.stats.length),
                lower_bound,
                reference_sign_changes,
                cusps: r.stats.cusps,
                shape: Some(ShapeRow::of(&r, &checker)),
                work: Some((
                    r.stats.expansions,
                    r.stats.stages.named().map(|(name, s)| (name, s.ms)),
                )),
            },
            Err(e) => Row {
                start,
                goal,
                status: e.code(),
                planning_ms: f64::NAN,
                length: None,
                lower_bound,
                reference_sign_changes,
                cusps: 0,
                shape: None,
                work: None,
            },
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some(file) = &args.csv {
        write_csv(file, &rows)?;
    }
    artifacts::write(&args, &map, &planner, &rows, &record, started)?;
    let success = rows.iter().filter(|r| r.status == "ok").count() as f64 / rows.len() as f64;
    report(&args, planner.model().kind().name(), &rows)?;
    match args.min_success {
        Some(min) if success < min => Err(BelowMinSuccess { success, min }.into()),
        _ => Ok(()),
    }
}

/// `--min-success` was not met; `main` exits 1 (the run itself was valid).
#[derive(Debug)]
pub struct BelowMinSuccess {
    /// Fraction of plans that succeeded.
    pub success: f64,
    /// The fraction asked for.
    pub min: f64,
}

impl std::fmt::Display for BelowMinSuccess {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "success rate {:.1} % is below --min-success {:.1} %",
            100.0 * self.success,
            100.0 * self.min
        )
    }
}

impl std::error::Error for BelowMinSuccess {}

/// A pair's length over its 2D reference, when both exist and the reference is not zero
/// (a start == goal pair has no ratio).
fn ratio(r: &Row) -> Option<f64> {
    let (l, b) = (r.length?, r.lower_bound?);
    (b > 1e-9).then(|| l / b)
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(String::new, |v| v.to_string())
}

fn write_csv(file: &std::path::Path, rows: &[Row]) -> Result<(), CliError> {
    let mut text = String::from(
        "start_x,start_y,start_yaw,goal_x,goal_y,goal_yaw,status,planning_ms,length,reference,ratio,cusps,\
         min_clearance,interior_clearance,total_turning,pivot_angle,inner_pivots,bending_energy,curvature_sign_changes,segments\n",
    );
    for r in rows {
        let shape = r.shape.map_or_else(
            || ",,,,,,,".to_string(),
            |h| {
                format!(
                    "{},{},{},{},{},{},{},{}",
                    h.min_clearance,
                    h.interior_clearance,
                    h.total_turning,
                    h.pivot_angle,
                    h.inner_pivots,
                    h.bending_energy,
                    h.sign_changes,
                    h.segments
                )
            },
        );
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.start.x,
            r.start.y,
            r.start.yaw,
            r.goal.x,
            r.goal.y,
            r.goal.yaw,
            r.status,
            opt(r.planning_ms.is_finite().then_some(r.planning_ms)),
            opt(r.length),
            opt(r.lower_bound),
            opt(ratio(r)),
            r.cusps,
            shape
        ));
    }
    std::fs::write(file, text).map_err(|e| format!("cannot write {}: {e}", file.display()).into())
}

/// The 2D reference: the any-angle shortest path of the inscribed disc, over cells where the
/// disc may fit (threshold lowered by half a cell diagonal so every truly feasible position
/// counts as free); its length (m) and how often its taut route's turn direction alternates.
fn reference(
    map: &MapHandle,
    planner: &Planner,
    start: Pose2,
    goal: Pose2,
) -> Option<(f64, usize)> {
    let half_diagonal = 0.5 * std::f64::consts::SQRT_2 * map.grid().resolution();
    let radius = (planner.footprint().inscribed_radius() - half_diagonal).max(0.0);
    let route = any_angle_route(map, radius, start.position(), goal.position(), 20_000_000)?;
    Some((route.length, polyline_sign_changes(&route.taut)))
}

/// The summary of `rows`, planned with the turning model named `model`.
fn report(args: &BenchArgs, model: &str, rows: &[Row]) -> Result<(), CliError> {
    let ok: Vec<&Row> = rows.iter().filter(|r| r.status == "ok").collect();
    let shapes: Vec<ShapeRow> = ok.iter().filter_map(|r| r.shape).collect();
    let mut times: Vec<f64> = ok.iter().map(|r| r.planning_ms).collect();
    times.sort_by(f64::total_cmp);
    let work: Vec<_> = ok.iter().filter_map(|r| r.work).collect();
    // Where a plan's time goes: each stage's mean over the plans that succeeded (ms).
    let stage_means: Vec<(&str, f64)> = (0..7)
        .filter_map(|k| Some((work.first()?.1[k].0, mean(work.iter().map(|w| w.1[k].1)))))
        .collect();
    let stages: serde_json::Map<String, serde_json::Value> = stage_means
        .iter()
        .map(|&(name, ms)| (name.to_string(), finite(ms)))
        .collect();
    let summary = json!({
        "map": args.setup.map.display().to_string(),
        "mode": args.setup.mode,
        "model": model,
        "pairs": rows.len(),
        "success_rate": ok.len() as f64 / rows.len() as f64,
        "time_ms_mean": finite(mean(times.iter().copied())),
        "time_ms_median": finite(percentile(&times, 0.5)),
        "time_ms_p95": finite(percentile(&times, 0.95)),
        "time_ms_max": finite(times.last().copied().unwrap_or(f64::NAN)),
        "length_mean": finite(mean(ok.iter().filter_map(|r| r.length))),
        "lower_bound_mean": finite(mean(ok.iter().filter_map(|r| r.lower_bound))),
        "length_ratio_mean": finite(mean(ok.iter().filter_map(|r| ratio(r)))),
        "cusps_mean": finite(mean(ok.iter().map(|r| r.cusps as f64))),
        "min_clearance_mean": finite(mean(shapes.iter().map(|h| h.min_clearance))),
        "interior_clearance_mean": finite(mean(shapes.iter().map(|h| h.interior_clearance))),
        "total_turning_mean": finite(mean(shapes.iter().map(|h| h.total_turning))),
        "pivot_angle_mean": finite(mean(shapes.iter().map(|h| h.pivot_angle))),
        "inner_pivots_mean": finite(mean(shapes.iter().map(|h| h.inner_pivots as f64))),
        "bending_energy_mean": finite(mean(shapes.iter().map(|h| h.bending_energy))),
        "curvature_sign_changes_mean": finite(mean(shapes.iter().map(|h| h.sign_changes as f64))),
        "reference_sign_changes_mean": finite(mean(
            ok.iter().filter_map(|r| r.reference_sign_changes.map(|n| n as f64))
        )),
        "segments_mean": finite(mean(shapes.iter().map(|h| h.segments as f64))),
        "max_curvature_jump": finite(shapes.iter().map(|h| h.max_curvature_jump).fold(0.0, f64::max)),
        "expansions_mean": finite(mean(work.iter().map(|w| w.0 as f64))),
        "stage_ms_mean": stages,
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
                    "min_clearance": r.shape.map(|h| h.min_clearance),
                    "interior_clearance": r.shape.map(|h| h.interior_clearance),
                    "total_turning": r.shape.map(|h| h.total_turning),
                    "pivot_angle": r.shape.map(|h| h.pivot_angle),
                    "inner_pivots": r.shape.map(|h| h.inner_pivots),
                    "bending_energy": r.shape.map(|h| h.bending_energy),
                    "curvature_sign_changes": r.shape.map(|h| h.sign_changes),
                    "reference_sign_changes": r.reference_sign_changes,
                    "segments": r.shape.map(|h| h.segments),
                    "max_curvature_jump": r.shape.map(|h| h.max_curvature_jump),
                    "expansions": r.work.map(|w| w.0),
                    "stage_ms": r.work.map(|w| {
                        w.1.iter()
                            .map(|&(name, ms)| (name.to_string(), json!(ms)))
                            .collect::<serde_json::Map<_, _>>()
                    }),
                })
            })
            .collect();
        return emit_json(&json!({"summary": summary, "rows": rows}));
    }
    let cell = |x: Option<f64>, digits: usize| x.map_or("-".into(), |v| format!("{v:.digits$}"));
    outln!(
        "{:>4}  {:<16} {:>9} {:>9} {:>9} {:>6} {:>5} {:>7} {:>7} {:>7} {:>5} {:>5}",
        "pair",
        "status",
        "time ms",
        "length m",
        "ref m",
        "ratio",
        "cusps",
        "clear m",
        "turn",
        "bend",
        "signs",
        "segs"
    )?;
    for (i, r) in rows.iter().enumerate() {
        let h = r.shape;
        outln!(
            "{i:>4}  {:<16} {:>9} {:>9} {:>9} {:>6} {:>5} {:>7} {:>7} {:>7} {:>5} {:>5}",
            r.status,
            cell(r.planning_ms.is_finite().then_some(r.planning_ms), 2),
            cell(r.length, 2),
            cell(r.lower_bound, 2),
            cell(ratio(r), 3),
            r.cusps,
            cell(h.map(|h| h.interior_clearance), 3),
            cell(h.map(|h| h.total_turning), 2),
            cell(h.map(|h| h.bending_energy), 2),
            h.map_or("-".into(), |h| h.sign_changes.to_string()),
            h.map_or("-".into(), |h| h.segments.to_string())
        )?;
    }
    let num = |key: &str, digits: usize| cell(summary[key].as_f64(), digits);
    outln!(
        "{} pairs, {:.1} % succeeded; time ms mean {}, median {}, p95 {}, max {}; \
         length m mean {}, 2D reference m mean {}, ratio mean {}; cusps mean {}; \
         clearance m mean {} (away from the ends {}); turning rad mean {} (pivoted {}, pivots between drives {}); \
         bending 1/m mean {}; \
         curvature sign changes mean {} (2D reference route {}); segments mean {}; \
         largest curvature jump {} 1/m",
        rows.len(),
        100.0 * ok.len() as f64 / rows.len() as f64,
        num("time_ms_mean", 2),
        num("time_ms_median", 2),
        num("time_ms_p95", 2),
        num("time_ms_max", 2),
        num("length_mean", 2),
        num("lower_bound_mean", 2),
        num("length_ratio_mean", 3),
        num("cusps_mean", 2),
        num("min_clearance_mean", 3),
        num("interior_clearance_mean", 3),
        num("total_turning_mean", 2),
        num("pivot_angle_mean", 2),
        num("inner_pivots_mean", 2),
        num("bending_energy_mean", 2),
        num("curvature_sign_changes_mean", 2),
        num("reference_sign_changes_mean", 2),
        num("segments_mean", 1),
        num("max_curvature_jump", 4)
    )?;
    let stages: Vec<String> = stage_means
        .iter()
        .map(|&(name, ms)| format!("{name} {ms:.2}"))
        .collect();
    outln!(
        "stage ms mean (plans that succeeded): {}; expansions mean {}",
        stages.join(", "),
        num("expansions_mean", 0)
    )
}

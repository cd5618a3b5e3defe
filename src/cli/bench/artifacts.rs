//! What `bench --svg-dir` and `bench --ompl-log` write: pictures of the failed and the
//! slowest cases with a histogram of planning times, and OMPL's benchmark log.

use super::{BenchArgs, Row};
use crate::cli::{pictures, CliError};
use std::path::Path;
use std::time::{Duration, Instant, SystemTime};
use trackplan::map::MapHandle;
use trackplan::plan::{PlanError, PlanResult, Planner};
use trackplan::tools::ompl_log::{EnumType, ExperimentLog, PlannerLog, PropertyType, Value};
use trackplan::viz::histogram_svg;

/// How many of the slowest plans get a picture.
pub(super) const SLOWEST: usize = 5;

/// The values of the log's `status` enum: success, then the planner's error codes.
fn statuses() -> impl Iterator<Item = &'static str> {
    std::iter::once("ok").chain(trackplan::PlanError::CODES)
}

/// When the bench started, for the log's date and total time.
pub(super) struct Started {
    at: SystemTime,
    clock: Instant,
}

impl Started {
    /// Now.
    pub(super) fn now() -> Self {
        Self {
            at: SystemTime::now(),
            clock: Instant::now(),
        }
    }
}

/// What the plans leave beyond their rows: each call's wall time, and the slowest plans
/// when pictures are wanted (only those, so a long bench does not keep every plan).
pub(super) struct Record {
    wall_s: Vec<f64>,
    slowest: Vec<(usize, PlanResult)>,
    pictures: bool,
}

impl Record {
    /// An empty record; `pictures` keeps the slowest plans.
    pub(super) fn new(pictures: bool) -> Self {
        Self {
            wall_s: Vec::new(),
            slowest: Vec::new(),
            pictures,
        }
    }

    /// Records the next pair's `result`, whose call took `wall`.
    pub(super) fn push(&mut self, result: &Result<PlanResult, PlanError>, wall: Duration) {
        let index = self.wall_s.len();
        self.wall_s.push(wall.as_secs_f64());
        let Some(plan) = result.as_ref().ok().filter(|_| self.pictures) else {
            return;
        };
        let ms = plan.stats.planning_ms;
        let at = self
            .slowest
            .partition_point(|(_, p)| p.stats.planning_ms >= ms);
        if at < SLOWEST {
            self.slowest.insert(at, (index, plan.clone()));
            self.slowest.truncate(SLOWEST);
        }
    }
}

/// Writes whatever `args` asks for.
pub(super) fn write(
    args: &BenchArgs,
    map: &MapHandle,
    planner: &Planner,
    rows: &[Row],
    record: &Record,
    started: Started,
) -> Result<(), CliError> {
    if let Some(dir) = &args.svg_dir {
        write_pictures(dir, map, planner, rows, record)?;
    }
    if let Some(file) = &args.ompl_log {
        let log = ompl_log(args, rows, record, &started);
        let text = log.to_log_string()?;
        std::fs::write(file, text).map_err(|e| format!("cannot write {}: {e}", file.display()))?;
    }
    Ok(())
}

fn write_pictures(
    dir: &Path,
    map: &MapHandle,
    planner: &Planner,
    rows: &[Row],
    record: &Record,
) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let footprint = planner.footprint();
    for (i, r) in rows.iter().enumerate().filter(|(_, r)| r.status != "ok") {
        let title = format!("pair {i}: {}", r.status);
        let picture = pictures::failure_picture(map, footprint, (r.start, r.goal), title);
        pictures::write(
            &dir.join(format!("failed_pair_{i}.svg")),
            &picture.to_svg()?,
        )?;
    }
    for (rank, (i, plan)) in record.slowest.iter().enumerate() {
        let ends = (rows[*i].start, rows[*i].goal);
        let mut picture = pictures::plan_picture(map, footprint, None, ends, plan);
        picture.title = pictures::plan_title(&format!("pair {i}: "), plan);
        let name = format!("slowest_{}_pair_{i}.svg", rank + 1);
        pictures::write(&dir.join(name), &picture.to_svg()?)?;
    }
    let times: Vec<f64> = rows
        .iter()
        .map(|r| r.planning_ms)
        .filter(|t| t.is_finite())
        .collect();
    if !times.is_empty() {
        let title = format!("planning time of {} successful plans", times.len());
        let svg = histogram_svg(&title, "planning time (ms)", &times)?;
        pictures::write(&dir.join("planning_times.svg"), &svg)?;
    }
    Ok(())
}

/// The machine's name as one token, or `unknown`.
fn host() -> String {
    let name = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_default();
    let token: String = name.split_whitespace().collect::<Vec<_>>().join("_");
    if token.is_empty() {
        "unknown".into()
    } else {
        token
    }
}

/// One token from free text: whitespace runs become `_`.
fn token(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join("_")
}

fn ompl_log(args: &BenchArgs, rows: &[Row], record: &Record, started: &Started) -> ExperimentLog {
    let s = &args.setup;
    let map = s
        .map
        .file_stem()
        .map_or("map".into(), |m| m.to_string_lossy().into_owned());
    let setup = format!(
        "map {}\nmode {}\nmodel {}\nvehicle {}\ntime budget {} ms per plan\npairs {}",
        s.map.display(),
        s.mode,
        s.model,
        s.vehicle
            .as_ref()
            .map_or("default".into(), |v| v.display().to_string()),
        s.time_budget_ms,
        rows.len()
    );
    let common = [
        ("heuristic_weight REAL", s.heuristic_weight.to_string()),
        ("lattice_cell REAL", s.lattice_cell.to_string()),
        ("yaw_bins INTEGER", s.yaw_bins.to_string()),
        ("turn_levels INTEGER", s.turn_levels.to_string()),
        ("safety_margin REAL", s.safety_margin.to_string()),
        ("clearance_weight REAL", s.clearance_weight.to_string()),
    ];
    ExperimentLog {
        library: ("trackplan".into(), env!("CARGO_PKG_VERSION").into()),
        name: token(&format!("trackplan_bench_{map}")),
        host: host(),
        date: trackplan::export::utc_timestamp(started.at),
        setup,
        seed: 0,
        time_limit_s: s.time_budget_ms as f64 / 1000.0,
        memory_limit_mb: 0.0,
        run_count: rows.len(),
        total_time_s: started.clock.elapsed().as_secs_f64(),
        enums: vec![EnumType {
            name: "status".into(),
            values: statuses().map(str::to_string).collect(),
        }],
        planners: vec![PlannerLog {
            name: token(&format!("trackplan_{}_{}", s.model, s.mode)),
            common: common
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect(),
            properties: RUN_PROPERTIES
                .iter()
                .map(|&(name, kind)| (name.into(), kind))
                .collect(),
            runs: rows
                .iter()
                .zip(&record.wall_s)
                .map(|(r, &wall)| run_values(r, wall))
                .collect(),
        }],
    }
}

/// The run properties, in the order of [`run_values`].
const RUN_PROPERTIES: [(&str, PropertyType); 10] = [
    ("time", PropertyType::Real),
    ("solved", PropertyType::Boolean),
    ("status", PropertyType::Enum),
    ("solution length", PropertyType::Real),
    ("solution smoothness", PropertyType::Real),
    ("solution clearance", PropertyType::Real),
    ("solution segments", PropertyType::Integer),
    ("cusps", PropertyType::Integer),
    ("pivot angle", PropertyType::Real),
    ("reference length", PropertyType::Real),
];

/// One run: time (s; the planner's own for a plan, the call's wall time for a failure),
/// whether and how it ended, and the plan's measures (length m, bending energy 1/m as
/// smoothness, exact footprint clearance m, segments, cusps, pivoted rad, 2D reference m).
fn run_values(r: &Row, wall_s: f64) -> Vec<Value> {
    let real = |x: Option<f64>| x.map_or(Value::Missing, Value::Real);
    let solved = r.status == "ok";
    let time = if solved {
        r.planning_ms / 1000.0
    } else {
        wall_s
    };
    let status = statuses().position(|s| s == r.status);
    let h = r.shape;
    vec![
        Value::Real(time),
        Value::Bool(solved),
        status.map_or(Value::Missing, |i| Value::Int(i as i64)),
        real(r.length),
        real(h.map(|h| h.bending_energy)),
        real(h.map(|h| h.min_clearance)),
        h.map_or(Value::Missing, |h| Value::Int(h.segments as i64)),
        if solved {
            Value::Int(r.cusps as i64)
        } else {
            Value::Missing
        },
        real(h.map(|h| h.pivot_angle)),
        real(r.lower_bound),
    ]
}

//! `trackplan plan`: one plan on a map file.

use super::map::{parse_pose, MapSource};
use super::{print_json, CliError};
use crate::model::{ModelKind, Vehicle};
use crate::plan::{PlanMode, PlanRequest, PlanResult, Planner, PlannerConfig};
use clap::Args;
use serde_json::{json, Value};
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `trackplan plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Map file (`.yaml` ROS, `.pgm`, `.map` MovingAI).
    #[arg(long = "map")]
    pub map: PathBuf,
    /// Resolution (m/cell) for formats that carry none.
    #[arg(long)]
    pub resolution: Option<f64>,
    /// Split every map cell into K x K cells (for coarse grids such as MovingAI maps).
    #[arg(long, default_value_t = 1)]
    pub upsample: usize,
    /// Start pose `x,y,yaw` (m, m, rad).
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal pose `x,y,yaw` (m, m, rad); yaw `any` accepts any heading.
    #[arg(long, allow_hyphen_values = true)]
    pub goal: String,
    /// Allowed motions: tracked (forward, reverse, pivots), forward, or reverse.
    #[arg(long, default_value = "tracked")]
    pub mode: String,
    /// Turning model for the primitives: fitted, physics or ideal.
    #[arg(long, default_value = "fitted")]
    pub model: String,
    /// Vehicle profile (TOML); default: the paper's Table 1.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Wall-clock budget (ms).
    #[arg(long, default_value_t = 1000)]
    pub time_budget_ms: u64,
    /// Search tunables.
    #[command(flatten)]
    pub tuning: super::plan::Tuning,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Search tunables shared by `plan` and `bench` (defaults: [`PlannerConfig::default`]).
#[derive(Debug, Args)]
pub struct Tuning {
    /// Heuristic weight (>= 1; larger is faster and less optimal).
    #[arg(long)]
    pub heuristic_weight: Option<f64>,
    /// Search lattice cell (m).
    #[arg(long)]
    pub lattice_cell: Option<f64>,
    /// Heading bins of the search lattice.
    #[arg(long)]
    pub yaw_bins: Option<usize>,
    /// Curvature levels per side for the driving primitives.
    #[arg(long)]
    pub turn_levels: Option<usize>,
}

impl Tuning {
    /// The default config with the given overrides.
    pub fn config(&self) -> PlannerConfig {
        let mut c = PlannerConfig::default();
        if let Some(w) = self.heuristic_weight {
            c.heuristic_weight = w;
        }
        if let Some(cell) = self.lattice_cell {
            c.cell = cell;
        }
        if let Some(b) = self.yaw_bins {
            c.yaw_bins = b;
        }
        if let Some(t) = self.turn_levels {
            c.turn_levels = t;
        }
        c
    }
}

/// Parses `x,y,yaw`, where the goal's yaw may be `any`.
pub(crate) fn parse_goal(s: &str) -> Result<(crate::geometry::Pose2, bool), String> {
    match s.rsplit_once(',') {
        Some((xy, yaw)) if yaw.trim() == "any" => parse_pose(&format!("{xy},0")).map(|p| (p, true)),
        _ => parse_pose(s).map(|p| (p, false)),
    }
}

/// Runs `trackplan plan`.
pub fn run(args: PlanArgs) -> Result<(), CliError> {
    let start = parse_pose(&args.start)?;
    let (goal, yaw_free) = parse_goal(&args.goal)?;
    let mode: PlanMode = args.mode.parse()?;
    let kind: ModelKind = args.model.parse()?;
    if args.time_budget_ms == 0 {
        return Err("--time-budget-ms must be positive".into());
    }
    let vehicle = Vehicle::load_or_default(args.vehicle.as_deref())?;
    let map = MapSource {
        file: args.map.clone(),
        resolution: args.resolution,
        upsample: args.upsample,
    }
    .load()?;
    let planner = Planner::new(&vehicle, kind, args.tuning.config())?;
    // Per-vehicle tables are start-up work; keep them out of the reported planning time.
    planner.warm_up();
    let mut request = PlanRequest::new(start, goal).with_mode(mode);
    request.time_budget = Duration::from_millis(args.time_budget_ms);
    if yaw_free {
        request.tolerance.yaw = None;
    }
    let result = planner.plan(&map, None, &request);
    match (&result, args.json) {
        (Ok(r), true) => print_json(&result_json(r)),
        (Ok(r), false) => print_text(r),
        (Err(e), true) => {
            print_json(&json!({"status": e.code(), "message": e.to_string()}));
        }
        (Err(_), false) => {}
    }
    result.map(|_| ()).map_err(Into::into)
}

/// The documented JSON form of a plan.
pub fn result_json(r: &PlanResult) -> Value {
    let s = r.stats;
    json!({
        "status": "ok",
        "segments": r.segments.iter().map(|g| json!({
            "kind": g.kind, "x": g.start.x, "y": g.start.y, "yaw": g.start.yaw,
            "length": g.length, "curvature": g.curvature, "direction": g.direction,
            "sprockets": [g.sprockets.left, g.sprockets.right],
        })).collect::<Vec<_>>(),
        "poses": r.poses.iter().map(|p| [p.x, p.y, p.yaw]).collect::<Vec<_>>(),
        "stats": {
            "planning_ms": s.planning_ms, "expansions": s.expansions, "length": s.length,
            "reverse_length": s.reverse_length, "cusps": s.cusps, "pivot_angle": s.pivot_angle,
            "min_clearance": s.min_clearance, "cost": s.cost,
        },
    })
}

fn print_text(r: &PlanResult) {
    let s = r.stats;
    println!(
        "plan: {:.2} m ({:.2} m reverse), {} cusps, {:.2} rad pivoted, min clearance {:.3} m, {} expansions, {:.1} ms",
        s.length, s.reverse_length, s.cusps, s.pivot_angle, s.min_clearance, s.expansions, s.planning_ms
    );
    for g in &r.segments {
        println!(
            "  {:<6} from ({:8.3}, {:8.3}, {:7.3})  length {:7.3}{}  curvature {:+.4}  dir {:+}  sprockets ({:+.2}, {:+.2}) rad/s",
            format!("{:?}", g.kind).to_lowercase(),
            g.start.x,
            g.start.y,
            g.start.yaw,
            g.length,
            if g.is_pivot() { " rad" } else { " m  " },
            g.curvature,
            g.direction,
            g.sprockets.left,
            g.sprockets.right
        );
    }
}

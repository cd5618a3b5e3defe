//! `trackplan plan`: one plan on a map file.

use super::map::{parse_pose, MapSource};
use super::{emit_json, outln, pictures, short, value, CliError};
use clap::Args;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::PointObstacles;
use trackplan::model::{Actuation, ModelKind, VehicleProfile};
use trackplan::path::MotionState;
use trackplan::pipeline::{plan_and_time, PipelineError};
use trackplan::plan::{
    limits, Costs, GoalTolerance, PlanError, PlanMode, PlanRequest, PlanResult, Planner,
    PlannerConfig, SegmentKind,
};

/// What `plan`, `bench` and `simulate` share: the map, the vehicle and model, the mode, the
/// budget, the goal tolerance and the search tunables.
#[derive(Debug, Args)]
pub struct PlanSetup {
    /// Map file (`.yaml` ROS, `.pgm`/`.png`/`.bmp`, `.map` MovingAI).
    #[arg(long = "map")]
    pub map: PathBuf,
    /// Resolution (m/cell) for formats that carry none [default: 0.05 for `.pgm`/`.png`/`.bmp`, 0.1 for
    /// `.map`; refused for `.yaml`, which states its own].
    #[arg(long, value_name = "M", allow_hyphen_values = true, value_parser = value::positive)]
    pub resolution: Option<f64>,
    /// Split every map cell into K x K cells (for coarse grids such as MovingAI maps).
    #[arg(long, value_name = "K", default_value_t = 1, allow_hyphen_values = true,
          value_parser = value::int_within(1, 1000))]
    pub upsample: usize,
    /// Treat the map's unknown cells as free (default: blocked).
    #[arg(long)]
    pub allow_unknown: bool,
    /// Keepout mask (map_server YAML + image of the map's geometry, Nav2 keepout filter):
    /// its occupied cells are kept out of, its in-between values add cost.
    #[arg(long, value_name = "MASK.yaml")]
    pub keepout: Option<PathBuf>,
    /// Speed mask (map_server YAML + image of the map's geometry, Nav2 speed filter with
    /// `filter_type` 1 or 2): profiles keep the limit wherever the footprint touches a cell.
    #[arg(long, value_name = "MASK.yaml")]
    pub speed_mask: Option<PathBuf>,
    /// Allowed motions: tracked (forward, reverse, pivots), forward, or reverse.
    #[arg(long, default_value = "tracked")]
    pub mode: String,
    /// Turning model for the primitives: fitted, physics or ideal.
    #[arg(long, default_value = "fitted")]
    pub model: String,
    /// Vehicle profile (TOML) [default: the paper's Table 1].
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Wall-clock budget per plan (ms).
    #[arg(long, value_name = "MS", default_value_t = 1000, allow_hyphen_values = true,
          value_parser = value::positive_int)]
    pub time_budget_ms: u64,
    /// Clearance to keep from obstacles (m); reduced to what the start and goal have.
    #[arg(long, value_name = "M", default_value_t = 0.0, allow_hyphen_values = true,
          value_parser = value::non_negative)]
    pub safety_margin: f64,
    /// How close the end must come to the goal: `POS` (m) or `POS,YAW` (m, rad); a goal yaw
    /// of `any` overrides YAW.
    #[arg(long, value_name = "POS[,YAW]", default_value = "0.1,0.1",
          allow_hyphen_values = true, value_parser = parse_tolerance)]
    pub goal_tolerance: GoalTolerance,
    /// Heuristic weight (1 = plain A*; larger is faster and less optimal).
    #[arg(long, value_name = "W", default_value_t = PlannerConfig::default().heuristic_weight,
          allow_hyphen_values = true, value_parser = value::within(1.0, 10.0))]
    pub heuristic_weight: f64,
    /// Search lattice cell (m).
    #[arg(long, value_name = "M", default_value_t = PlannerConfig::default().cell,
          allow_hyphen_values = true, value_parser = value::within(0.01, 10.0))]
    pub lattice_cell: f64,
    /// Heading bins of the search lattice (the pivot primitives need at least 12).
    #[arg(long, value_name = "N", default_value_t = PlannerConfig::default().yaw_bins,
          allow_hyphen_values = true, value_parser = value::int_within(12, 720))]
    pub yaw_bins: usize,
    /// Curvature levels per side for the driving primitives.
    #[arg(long, value_name = "N", default_value_t = PlannerConfig::default().turn_levels,
          allow_hyphen_values = true, value_parser = value::int_within(1, 8))]
    pub turn_levels: usize,
    /// Extra cost per metre driven touching an obstacle, falling off to 0 at the inflation
    /// radius (0 turns the clearance cost off).
    #[arg(long, value_name = "W", default_value_t = Costs::default().clearance_weight,
          allow_hyphen_values = true, value_parser = value::within(0.0, 1000.0))]
    pub clearance_weight: f64,
    /// Footprint clearance beyond which the clearance cost is 0 (m).
    #[arg(long, value_name = "M", default_value_t = Costs::default().inflation_radius,
          allow_hyphen_values = true, value_parser = value::within(0.001, 100.0))]
    pub inflation_radius: f64,
    /// How fast the clearance cost falls off with clearance (1/m; 0 is a linear ramp).
    #[arg(long, value_name = "PER_M", default_value_t = Costs::default().clearance_decay,
          allow_hyphen_values = true, value_parser = value::within(0.0, 1000.0))]
    pub clearance_decay: f64,
    /// Cost per metre per squared curvature (prefers wide turns and straight lines).
    #[arg(long, value_name = "W", default_value_t = Costs::default().bending_weight,
          allow_hyphen_values = true, value_parser = value::within(0.0, 1000.0))]
    pub bending_weight: f64,
    /// Cost per change of turn direction, left to right or back (m).
    #[arg(long, value_name = "M", default_value_t = Costs::default().turn_change_penalty,
          allow_hyphen_values = true, value_parser = value::within(0.0, 1000.0))]
    pub turn_change_penalty: f64,
    /// Extra cost per metre driven over a map cell of cost 100, in proportion to the cost
    /// (cost layers from `mode: scale` / `raw` maps and keepout masks; 0 ignores them).
    #[arg(long, value_name = "W", default_value_t = Costs::default().map_cost_weight,
          allow_hyphen_values = true, value_parser = value::within(0.0, 1000.0))]
    pub map_cost_weight: f64,
}

/// Parses `POS` or `POS,YAW` (both finite and > 0; YAW at most pi).
fn parse_tolerance(s: &str) -> Result<GoalTolerance, String> {
    let (pos, yaw) = match s.split_once(',') {
        Some((p, y)) => (p, Some(y)),
        None => (s, None),
    };
    let position = value::positive(pos).map_err(|e| format!("position {e}"))?;
    let yaw = match yaw {
        None => GoalTolerance::default().yaw,
        Some(y) => Some(
            value::within(1e-6, std::f64::consts::PI)(y).map_err(|e| format!("yaw {e} (rad)"))?,
        ),
    };
    Ok(GoalTolerance { position, yaw })
}

impl PlanSetup {
    /// The map source these arguments name.
    pub(crate) fn source(&self) -> MapSource {
        MapSource {
            file: self.map.clone(),
            resolution: self.resolution,
            upsample: self.upsample,
            allow_unknown: self.allow_unknown,
            keepout: self.keepout.clone(),
            speed_mask: self.speed_mask.clone(),
        }
    }

    /// The default config with the given overrides.
    pub fn config(&self) -> PlannerConfig {
        PlannerConfig {
            heuristic_weight: self.heuristic_weight,
            cell: self.lattice_cell,
            yaw_bins: self.yaw_bins,
            turn_levels: self.turn_levels,
            ..PlannerConfig::default()
        }
    }

    /// A planner with its per-vehicle tables built, so plan times exclude start-up work.
    pub(crate) fn planner(&self) -> Result<Planner, CliError> {
        let kind: ModelKind = self.model.parse()?;
        let vehicle = VehicleProfile::load_or_default(self.vehicle.as_deref())?;
        super::progress::during(
            "building the planner's tables",
            || -> Result<_, CliError> {
                let planner = Planner::for_profile(&vehicle, kind, self.config())?;
                planner.warm_up();
                Ok(planner)
            },
        )
    }

    /// A request from `start` to `goal` in the chosen mode, budget and tolerance;
    /// `yaw_free` accepts any final heading.
    pub(crate) fn request(
        &self,
        start: Pose2,
        goal: Pose2,
        yaw_free: bool,
    ) -> Result<PlanRequest, CliError> {
        let mode: PlanMode = self.mode.parse()?;
        let mut request = PlanRequest::new(start, goal).with_mode(mode);
        request.time_budget = Duration::from_millis(self.time_budget_ms);
        request.safety_margin = self.safety_margin;
        request.tolerance = self.goal_tolerance;
        request.costs = Costs {
            clearance_weight: self.clearance_weight,
            inflation_radius: self.inflation_radius,
            clearance_decay: self.clearance_decay,
            bending_weight: self.bending_weight,
            turn_change_penalty: self.turn_change_penalty,
            map_cost_weight: self.map_cost_weight,
            ..Costs::default()
        };
        if yaw_free {
            request.tolerance.yaw = None;
        }
        Ok(request)
    }
}

/// Arguments of `trackplan plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Map, vehicle, mode and search settings.
    #[command(flatten)]
    pub setup: PlanSetup,
    /// Start pose `x,y,yaw` (m, m, rad).
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal pose `x,y,yaw` (m, m, rad); yaw `any` accepts any heading.
    #[arg(long, allow_hyphen_values = true)]
    pub goal: String,
    /// The motion at `--start` (default at rest).
    #[command(flatten)]
    pub start_state: StartStateArgs,
    /// When the moving start cannot stop before an obstacle, answer with the best stopping
    /// path (braking at once; `stats.stopping` in the JSON) instead of the error
    /// `cannot_stop`.
    #[arg(long, requires = "start_speed")]
    pub stop_when_blocked: bool,
    /// Sensor points to avoid: `x y` (m) per line, or CSV with an `x,y` header.
    #[arg(long, value_name = "FILE")]
    pub points: Option<PathBuf>,
    /// Write the dense poses to FILE: CSV (`x,y,yaw,path_yaw`; yaw is the body heading, side
    /// slip included) or JSON, by the extension.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also time the path: sprocket profile, tracking references, duration and energy.
    #[arg(long)]
    pub profile: bool,
    /// Sample period of the profile and references (s, 0.001 to 10, as the service takes).
    #[arg(long, value_name = "S", default_value_t = 0.02, requires = "profile",
          allow_hyphen_values = true,
          value_parser = value::within(trackplan::profile::MIN_SAMPLE_PERIOD,
                                       trackplan::profile::MAX_SAMPLE_PERIOD))]
    pub dt: f64,
    /// Draw the map, the path (coloured by segment kind, dashed in reverse), footprints and
    /// the least clearance to FILE (SVG).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Draw the actuator commands over time, with the limits, to FILE (SVG): sprocket speeds
    /// and body speed, or a tricycle's steering angle and drive-wheel speed.
    #[arg(long, value_name = "FILE")]
    pub profile_svg: Option<PathBuf>,
    /// Write the plan as a VDA 5050 2.1 order (JSON) to FILE: nodes, and edges with NURBS
    /// trajectories and the timed plan's peak speeds.
    #[arg(long, value_name = "FILE")]
    pub vda5050: Option<PathBuf>,
}

/// The motion at the start, for `plan` and `simulate`.
#[derive(Debug, Args)]
pub struct StartStateArgs {
    /// Plan from a moving start: signed speed along the path at `--start` (m/s, negative
    /// reversing; 0 is at rest). The plan continues the motion until the vehicle could stop,
    /// and its profile (and `simulate`'s robot) starts at this speed.
    #[arg(
        long,
        value_name = "V",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub start_speed: f64,
    /// The path curvature the moving start is on (1/m, left positive).
    #[arg(
        long,
        value_name = "K",
        default_value_t = 0.0,
        allow_hyphen_values = true,
        requires = "start_speed"
    )]
    pub start_curvature: f64,
}

impl StartStateArgs {
    /// The start state these options give.
    pub fn motion(&self) -> MotionState {
        MotionState {
            speed: self.start_speed,
            curvature: self.start_curvature,
        }
    }
}

/// Parses `x,y,yaw`, where the goal's yaw may be `any`.
pub(crate) fn parse_goal(s: &str) -> Result<(Pose2, bool), String> {
    match s.rsplit_once(',') {
        Some((xy, yaw)) if yaw.trim() == "any" => parse_pose(&format!("{xy},0")).map(|p| (p, true)),
        _ => parse_pose(s).map(|p| (p, false)),
    }
}

/// How `--out` writes poses.
#[derive(Debug, Clone, Copy)]
enum PoseFormat {
    Csv,
    Json,
}

fn pose_format(file: &Path) -> Result<PoseFormat, CliError> {
    match file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("csv") => Ok(PoseFormat::Csv),
        Some("json") => Ok(PoseFormat::Json),
        _ => Err(format!(
            "--out {}: the file must end in .csv or .json",
            file.display()
        )
        .into()),
    }
}

fn write_poses(file: &Path, format: PoseFormat, r: &PlanResult) -> Result<(), CliError> {
    let rows = r.poses.iter().zip(&r.path_yaw);
    let text = match format {
        PoseFormat::Csv => {
            let mut t = String::from("x,y,yaw,path_yaw\n");
            for (p, a) in rows {
                t.push_str(&format!("{},{},{},{}\n", p.x, p.y, p.yaw, a));
            }
            t
        }
        PoseFormat::Json => {
            let v: Vec<Value> = rows
                .map(|(p, a)| json!({"x": p.x, "y": p.y, "yaw": p.yaw, "path_yaw": a}))
                .collect();
            format!("{}\n", Value::from(v))
        }
    };
    std::fs::write(file, text).map_err(|e| format!("cannot write {}: {e}", file.display()).into())
}

/// Largest points file read (bytes): room for the point limit with comments.
const MAX_POINTS_FILE_BYTES: u64 = 64 << 20;

/// Reads sensor points: `x y` or `x,y` per line; blank lines and `#` comments are skipped,
/// and a first line that is not two numbers is taken as a CSV header. At most
/// [`limits::DEFAULT_MAX_OBSTACLE_POINTS`] points, each within
/// [`limits::MAX_POSE_COORDINATE`], from a file of at most 64 MiB. Errors name file:line.
pub(crate) fn read_points(file: &Path) -> Result<Vec<Point2>, CliError> {
    use std::io::Read;
    let cannot = |e: std::io::Error| format!("cannot read {}: {e}", file.display());
    let mut bytes = Vec::new();
    std::fs::File::open(file)
        .map_err(cannot)?
        .take(MAX_POINTS_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_POINTS_FILE_BYTES {
        return Err(format!(
            "{}: larger than the 64 MiB a points file may be",
            file.display()
        )
        .into());
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        format!(
            "{}: not a text file (invalid UTF-8 at byte {})",
            file.display(),
            e.utf8_error().valid_up_to()
        )
    })?;
    let in_range = |v: f64| v.is_finite() && v.abs() <= limits::MAX_POSE_COORDINATE;
    let mut points = Vec::new();
    let mut seen_line = false;
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let numbers: Option<Vec<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        let first = !seen_line;
        seen_line = true;
        match numbers {
            Some(v) if v.len() == 2 && v.iter().all(|&x| in_range(x)) => {
                if points.len() == limits::DEFAULT_MAX_OBSTACLE_POINTS {
                    return Err(format!(
                        "{}:{}: more than {} points",
                        file.display(),
                        i + 1,
                        limits::DEFAULT_MAX_OBSTACLE_POINTS
                    )
                    .into());
                }
                points.push(Point2::new(v[0], v[1]));
            }
            None if first && fields.len() == 2 => {} // a CSV header such as `x,y`
            _ => {
                let shown: String = line.chars().take(40).collect();
                return Err(format!(
                    "{}:{}: expected two numbers `x y` (m), each finite and within \
                     {:e} m, got `{shown}`",
                    file.display(),
                    i + 1,
                    limits::MAX_POSE_COORDINATE
                )
                .into());
            }
        }
    }
    Ok(points)
}

/// Runs `trackplan plan`.
pub fn run(args: PlanArgs) -> Result<(), CliError> {
    let start = parse_pose(&args.start)?;
    let (goal, yaw_free) = parse_goal(&args.goal)?;
    let mut request = args.setup.request(start, goal, yaw_free)?;
    request.start_state = args.start_state.motion();
    request.stop_when_blocked = args.stop_when_blocked;
    let out_format = args.out.as_deref().map(pose_format).transpose()?;
    let points = match &args.points {
        Some(file) => {
            let points = read_points(file)?;
            Some(Arc::new(
                PointObstacles::new(&points).map_err(|e| format!("{}: {e}", file.display()))?,
            ))
        }
        None => None,
    };
    let planner = args.setup.planner()?;
    let map = args.setup.source().load()?;
    // The distance transform and the heuristic's grid are per-map work, outside the budget.
    super::progress::during("preparing the map", || planner.prepare(&map));
    let profiler = match args.profile || args.profile_svg.is_some() {
        true => Some(profile::profiler(&planner, args.dt)?),
        false => None,
    };
    let obstacles = points.clone();
    let (result, timed) =
        match plan_and_time(&planner, &map, obstacles, &request, profiler.as_ref()) {
            Ok(t) => (Ok(t.plan), t.timed),
            Err(PipelineError::Plan(e)) => (Err(e), None),
            Err(e) => return Err(e.to_string().into()),
        };
    if let (Ok(r), Some(file), Some(format)) = (&result, &args.out, out_format) {
        write_poses(file, format, r)?;
    }
    if let Some(file) = &args.svg {
        let plan = result.as_ref().map(|r| (planner.model().kind().name(), r));
        pictures::write_plan_svg(file, &map, planner.footprint(), points, (start, goal), plan)?;
    }
    if let (Ok(r), Some(file)) = (&result, &args.vda5050) {
        let trajectory = timed.as_ref().map(|t| &t.trajectory);
        let context = (&planner, &map, &request);
        super::export::write_vda5050(file, &args.setup, r, trajectory, context)?;
    }
    if let (Some(t), Some(file)) = (&timed, &args.profile_svg) {
        pictures::write_profile_svg(file, planner.vehicle(), &t.profile, &t.reference)?;
    }
    match (&result, args.json) {
        (Ok(r), true) => {
            let mut value = result_json(r);
            value["already_at_goal"] = json!(r.segments.is_empty());
            if let Some(t) = timed.as_ref().filter(|_| args.profile) {
                profile::add_json(&mut value, t);
            }
            emit_json(&value)?;
        }
        (Ok(r), false) => {
            print_text(r, &request)?;
            if let Some(t) = timed.as_ref().filter(|_| args.profile) {
                profile::print_text(t)?;
            }
        }
        (Err(e), true) => {
            let mut value = json!({"status": e.code(), "message": e.to_string()});
            if let PlanError::CannotStop { stopping, .. } = e {
                value["stopping"] = json!(stopping);
            }
            emit_json(&value)?;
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
        "segments": r.segments.iter().map(|g| {
            let mut row = json!({
                "kind": g.kind(), "x": g.start.x, "y": g.start.y, "yaw": g.start.yaw,
                "length": g.length(), "curvature": g.curvature(),
                "curvature_end": g.curvature_end(), "direction": g.direction(),
            });
            match g.command {
                Actuation::Tracks(w) => row["sprockets"] = json!([w.left, w.right]),
                Actuation::Steer(c) => row["steering"] = json!([c.steering_angle, c.drive_speed]),
            }
            row
        }).collect::<Vec<_>>(),
        "poses": r.poses.iter().map(|p| [p.x, p.y, p.yaw]).collect::<Vec<_>>(),
        "path_yaw": r.path_yaw,
        "stats": {
            "planning_ms": s.planning_ms, "expansions": s.expansions, "shots": s.shots,
            "length": s.length, "safety_margin": s.safety_margin,
            "reverse_length": s.reverse_length, "cusps": s.cusps, "pivot_angle": s.pivot_angle,
            "min_clearance": s.min_clearance, "cost": s.cost,
            "total_turning": s.total_turning, "bending_energy": s.bending_energy,
            "curvature_sign_changes": s.curvature_sign_changes,
            "max_curvature_jump": s.max_curvature_jump, "segments": s.segments,
            "reused": s.reused, "stopping": s.stopping,
        },
    })
}

fn print_text(r: &PlanResult, request: &PlanRequest) -> Result<(), CliError> {
    let s = r.stats;
    if r.segments.is_empty() {
        let d = request.start.position().distance(request.goal.position());
        return outln!(
            "plan: nothing to drive: the start is already within the goal tolerance ({} m away, \
             tolerance {} m; see --goal-tolerance)",
            short(d),
            short(request.tolerance.position)
        );
    }
    if s.stopping {
        outln!(
            "plan: a stopping path: the vehicle cannot stop before an obstacle, so it brakes at once and stops short of the goal"
        )?;
    }
    outln!(
        "plan: {:.2} m ({:.2} m reverse), {} cusps, {:.2} rad pivoted, min clearance {:.3} m, {} expansions, {:.1} ms",
        s.length, s.reverse_length, s.cusps, s.pivot_angle, s.min_clearance, s.expansions, s.planning_ms
    )?;
    outln!(
        "shape: {} segments, {:.2} rad total turning, bending energy {:.2} 1/m, {} curvature sign changes",
        s.segments, s.total_turning, s.bending_energy, s.curvature_sign_changes
    )?;
    outln!(
        "  {:<10} {:>8} {:>8} {:>8}  {:>8}  {:>8}  {:>10}  {:>10}  {:>3}  {:>15}",
        "kind",
        "x m",
        "y m",
        "yaw rad",
        "length m",
        "turn rad",
        "curv 1/m",
        "to 1/m",
        "dir",
        match r.segments.first().map(|g| g.command) {
            Some(Actuation::Steer(_)) => "drive rad/s, steer rad",
            _ => "sprockets rad/s",
        }
    )?;
    for g in &r.segments {
        let (length, turn) = if g.is_pivot() {
            (
                "-".to_string(),
                format!("{:+.3}", g.length() * f64::from(g.direction())),
            )
        } else {
            (format!("{:.3}", g.length()), "-".to_string())
        };
        let to = if g.kind() == SegmentKind::Transition {
            format!("{:+.4}", g.curvature_end())
        } else {
            "-".to_string()
        };
        outln!(
            "  {:<10} {:8.3} {:8.3} {:8.3}  {:>8}  {:>8}  {:>+10.4}  {:>10}  {:>+3}  {:+7.2} {:+7.2}",
            format!("{:?}", g.kind()).to_lowercase(),
            g.start.x,
            g.start.y,
            g.start.yaw,
            length,
            turn,
            g.curvature(),
            to,
            g.direction(),
            g.command.wheel_speeds()[0],
            match g.command {
                Actuation::Tracks(w) => w.right,
                Actuation::Steer(c) => c.steering_angle,
            }
        )?;
    }
    Ok(())
}

/// `plan --profile`: the timed path, in its own functions so the planning code stays apart.
mod profile {
    use super::CliError;
    use crate::cli::outln;
    use serde_json::{json, Value};
    use std::sync::Arc;
    use trackplan::pipeline::Timed;
    use trackplan::plan::Planner;
    use trackplan::profile::{ActuatorProfile, ProfileConfig, Profiler};

    /// The profiler for `planner`'s turning model and vehicle, sampling every `dt` s.
    pub(super) fn profiler(planner: &Planner, dt: f64) -> Result<Profiler, CliError> {
        let config = ProfileConfig {
            sample_period: dt,
            ..ProfileConfig::default()
        };
        Ok(Profiler::for_profile(
            Arc::new(planner.model().clone()),
            planner.vehicle(),
            config,
        )?)
    }

    /// Adds `profile`, `reference`, `stats.duration_s` and `stats.energy_j` to a plan's JSON.
    pub(super) fn add_json(value: &mut Value, t: &Timed) {
        value["profile"] = match &t.profile {
            ActuatorProfile::Sprockets(p) => p
                .samples
                .iter()
                .map(|s| {
                    json!({"t": s.t, "wl": s.wl, "wr": s.wr, "torque_l": s.torque_l,
                           "torque_r": s.torque_r, "power": s.power,
                           "fitted_domain": s.fitted_domain})
                })
                .collect(),
            ActuatorProfile::Steering(p) => p
                .samples
                .iter()
                .map(|s| {
                    json!({"t": s.t, "steering_angle": s.steering_angle,
                           "steering_rate": s.steering_rate, "drive_speed": s.drive_speed,
                           "drive_torque": s.drive_torque, "power": s.power})
                })
                .collect(),
        };
        value["reference"] = t
            .reference
            .iter()
            .map(|r| {
                json!({"t": r.t, "x": r.pose.x, "y": r.pose.y, "yaw": r.pose.yaw, "v": r.v,
                       "w": r.w, "dv": r.dv, "dw": r.dw, "curvature": r.curvature,
                       "direction": r.direction, "segment": r.segment})
            })
            .collect();
        value["stats"]["duration_s"] = json!(t.profile.duration());
        value["stats"]["energy_j"] = json!(t.profile.energy());
    }

    pub(super) fn print_text(t: &Timed) -> Result<(), CliError> {
        match &t.profile {
            ActuatorProfile::Sprockets(p) => outln!(
                "profile: {:.2} s, {:.1} J, peak sprocket {:.2} rad/s, {} of {} samples outside the fitted model's domain",
                p.duration,
                p.energy,
                p.peak_sprocket_speed,
                p.outside_fitted_domain,
                p.samples.len()
            ),
            ActuatorProfile::Steering(p) => outln!(
                "profile: {:.2} s, {:.1} J, peak drive wheel {:.2} rad/s, peak steering rate {:.3} rad/s, {} samples",
                p.duration,
                p.energy,
                p.peak_drive_speed,
                p.peak_steering_rate,
                p.samples.len()
            ),
        }
    }
}

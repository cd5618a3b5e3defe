//! `trackplan plan`: one plan on a map file.

use super::map::{parse_pose, MapSource};
use super::{print_json, CliError};
use clap::Args;
use serde_json::{json, Value};
use std::path::PathBuf;
use std::time::Duration;
use trackplan::geometry::Pose2;
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::{PlanMode, PlanRequest, PlanResult, Planner, PlannerConfig};

/// What `plan` and `bench` share: the map, the vehicle and model, the mode, the budget and
/// the search tunables (defaults: [`PlannerConfig::default`]).
#[derive(Debug, Args)]
pub struct PlanSetup {
    /// Map file (`.yaml` ROS, `.pgm`, `.map` MovingAI).
    #[arg(long = "map")]
    pub map: PathBuf,
    /// Resolution (m/cell) for formats that carry none.
    #[arg(long)]
    pub resolution: Option<f64>,
    /// Split every map cell into K x K cells (for coarse grids such as MovingAI maps).
    #[arg(long, default_value_t = 1)]
    pub upsample: usize,
    /// Allowed motions: tracked (forward, reverse, pivots), forward, or reverse.
    #[arg(long, default_value = "tracked")]
    pub mode: String,
    /// Turning model for the primitives: fitted, physics or ideal.
    #[arg(long, default_value = "fitted")]
    pub model: String,
    /// Vehicle profile (TOML); default: the paper's Table 1.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Wall-clock budget per plan (ms).
    #[arg(long, default_value_t = 1000)]
    pub time_budget_ms: u64,
    /// Clearance to keep from obstacles (m); reduced to what the start and goal have.
    #[arg(long, default_value_t = 0.0)]
    pub safety_margin: f64,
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

impl PlanSetup {
    /// The map source these arguments name.
    pub(crate) fn source(&self) -> MapSource {
        MapSource {
            file: self.map.clone(),
            resolution: self.resolution,
            upsample: self.upsample,
        }
    }

    /// The default config with the given overrides.
    pub fn config(&self) -> PlannerConfig {
        let mut c = PlannerConfig::default();
        c.heuristic_weight = self.heuristic_weight.unwrap_or(c.heuristic_weight);
        c.cell = self.lattice_cell.unwrap_or(c.cell);
        c.yaw_bins = self.yaw_bins.unwrap_or(c.yaw_bins);
        c.turn_levels = self.turn_levels.unwrap_or(c.turn_levels);
        c
    }

    /// A planner with its per-vehicle tables built, so plan times exclude start-up work.
    pub(crate) fn planner(&self) -> Result<Planner, CliError> {
        let kind: ModelKind = self.model.parse()?;
        let vehicle = Vehicle::load_or_default(self.vehicle.as_deref())?;
        let planner = Planner::new(&vehicle, kind, self.config())?;
        planner.warm_up();
        Ok(planner)
    }

    /// A request from `start` to `goal` in the chosen mode and budget.
    pub(crate) fn request(&self, start: Pose2, goal: Pose2) -> Result<PlanRequest, CliError> {
        if self.time_budget_ms == 0 {
            return Err("--time-budget-ms must be positive".into());
        }
        let mode: PlanMode = self.mode.parse()?;
        let mut request = PlanRequest::new(start, goal).with_mode(mode);
        request.time_budget = Duration::from_millis(self.time_budget_ms);
        request.safety_margin = self.safety_margin;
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
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also time the path: sprocket profile, tracking references, duration and energy.
    #[arg(long)]
    pub profile: bool,
    /// Sample period of the profile and references (s).
    #[arg(long, default_value_t = 0.02, requires = "profile")]
    pub dt: f64,
}

/// Parses `x,y,yaw`, where the goal's yaw may be `any`.
pub(crate) fn parse_goal(s: &str) -> Result<(Pose2, bool), String> {
    match s.rsplit_once(',') {
        Some((xy, yaw)) if yaw.trim() == "any" => parse_pose(&format!("{xy},0")).map(|p| (p, true)),
        _ => parse_pose(s).map(|p| (p, false)),
    }
}

/// Runs `trackplan plan`.
pub fn run(args: PlanArgs) -> Result<(), CliError> {
    let start = parse_pose(&args.start)?;
    let (goal, yaw_free) = parse_goal(&args.goal)?;
    let mut request = args.setup.request(start, goal)?;
    if yaw_free {
        request.tolerance.yaw = None;
    }
    let planner = args.setup.planner()?;
    let map = args.setup.source().load()?;
    // The distance transform and the heuristic's grid are per-map work, outside the budget.
    planner.prepare(&map);
    let result = planner.plan(&map, None, &request);
    let timed = match (&result, args.profile) {
        (Ok(r), true) => Some(profile::timed(&args.setup, r, args.dt)?),
        _ => None,
    };
    match (&result, args.json) {
        (Ok(r), true) => {
            let mut value = result_json(r);
            if let Some(t) = &timed {
                profile::add_json(&mut value, t);
            }
            print_json(&value);
        }
        (Ok(r), false) => {
            print_text(r);
            if let Some(t) = &timed {
                profile::print_text(t);
            }
        }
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
            "planning_ms": s.planning_ms, "expansions": s.expansions, "shots": s.shots,
            "length": s.length, "safety_margin": s.safety_margin,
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

/// `plan --profile`: the timed path, in its own functions so the planning code stays apart.
mod profile {
    use super::{CliError, PlanSetup};
    use serde_json::{json, Value};
    use std::sync::Arc;
    use trackplan::model::{ModelKind, TurningModel, Vehicle};
    use trackplan::plan::segment::to_path;
    use trackplan::plan::PlanResult;
    use trackplan::profile::{ProfileConfig, Profiler, Reference, SprocketProfile};

    /// A profiled plan.
    pub(super) struct Timed {
        pub profile: SprocketProfile,
        pub reference: Vec<Reference>,
    }

    /// Profiles `plan` with the setup's vehicle and turning model, sampled every `dt` s.
    pub(super) fn timed(setup: &PlanSetup, plan: &PlanResult, dt: f64) -> Result<Timed, CliError> {
        let kind: ModelKind = setup.model.parse()?;
        let vehicle = Vehicle::load_or_default(setup.vehicle.as_deref())?;
        let model = Arc::new(TurningModel::build(kind, &vehicle)?);
        let config = ProfileConfig {
            sample_period: dt,
            ..ProfileConfig::default()
        };
        let profiler = Profiler::new(model, &vehicle, config)?;
        let trajectory = profiler.trajectory(&to_path(&plan.segments)?)?;
        Ok(Timed {
            profile: profiler.sprocket_profile(&trajectory)?,
            reference: trajectory.sample(dt),
        })
    }

    /// Adds `profile`, `reference`, `stats.duration_s` and `stats.energy_j` to a plan's JSON.
    pub(super) fn add_json(value: &mut Value, t: &Timed) {
        value["profile"] = t
            .profile
            .samples
            .iter()
            .map(|s| {
                json!({"t": s.t, "wl": s.wl, "wr": s.wr, "torque_l": s.torque_l,
                       "torque_r": s.torque_r, "power": s.power,
                       "fitted_domain": s.fitted_domain})
            })
            .collect();
        value["reference"] = t
            .reference
            .iter()
            .map(|r| {
                json!({"t": r.t, "x": r.pose.x, "y": r.pose.y, "yaw": r.pose.yaw, "v": r.v,
                       "w": r.w, "dv": r.dv, "dw": r.dw, "curvature": r.curvature,
                       "direction": r.direction, "segment": r.segment})
            })
            .collect();
        value["stats"]["duration_s"] = json!(t.profile.duration);
        value["stats"]["energy_j"] = json!(t.profile.energy);
    }

    pub(super) fn print_text(t: &Timed) {
        let p = &t.profile;
        println!(
            "profile: {:.2} s, {:.1} J, peak sprocket {:.2} rad/s, {} of {} samples outside the fitted model's domain",
            p.duration,
            p.energy,
            p.peak_sprocket_speed,
            p.outside_fitted_domain,
            p.samples.len()
        );
    }
}

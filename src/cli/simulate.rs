//! `trackplan simulate`: plan, time and drive one path in closed loop on the MWD physics
//! (or a tricycle's own plant), optionally perturbed, and report how well it was tracked; or
//! many routes from a pairs or scenario file, with a row each and a summary (`batch.rs`).

mod batch;

use super::map::parse_pose;
use super::plan::{parse_goal, PlanSetup, StartStateArgs};
use super::routes::RouteArgs;
use super::{emit_json, outln, CliError};
use clap::{ArgGroup, Args};
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use trackplan::control::Variant;
use trackplan::geometry::{Point2, MAX_WORLD_COORDINATE};
use trackplan::map::{CollisionChecker, Footprint};
use trackplan::model::{Tricycle, Vehicle, VehicleProfile};
use trackplan::pipeline::{self, plan_and_time, PipelineError};
use trackplan::profile::{ProfileConfig, Profiler, Trajectory};
use trackplan::sim::{
    check_tricycle_config, outline_points, simulate, simulate_monitored, simulate_open_loop,
    simulate_replanning, simulate_tricycle, AppearingDisc, MonitorConfig, MonitorReport,
    Perturbations, ReplanConfig, ReplanQuery, RestReplanner, SimConfig, SimReport,
};

/// Arguments of `trackplan simulate`.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("route").required(true).args(["start", "pairs", "scen"])))]
pub struct SimulateArgs {
    /// Map, vehicle, mode and search settings.
    #[command(flatten)]
    pub setup: PlanSetup,
    /// Start pose `x,y,yaw` (m, m, rad).
    #[arg(long, allow_hyphen_values = true, requires = "goal")]
    pub start: Option<String>,
    /// Goal pose `x,y,yaw` (m, m, rad); yaw `any` accepts any heading.
    #[arg(long, allow_hyphen_values = true, requires = "start")]
    pub goal: Option<String>,
    /// Many routes instead of one (`--pairs`, `--scen`, `--count`): each is planned, timed
    /// and simulated with the same options, route `i` with seed `--seed` + `i`; the output is
    /// a row per route and a summary.
    #[command(flatten)]
    pub routes: RouteArgs,
    /// The motion at `--start` (default at rest).
    #[command(flatten)]
    pub start_state: StartStateArgs,
    /// Perturbations, e.g. `com=0.1,friction=0.7,radius=1.03,start=0.2/10,noise=0.01`
    /// (centre of mass forward[/left] m, friction and radius factors, start offset left m /
    /// heading degrees, measurement noise m and rad).
    #[arg(long, default_value = "")]
    pub perturb: String,
    /// Seed of the measurement noise (of the first route with `--pairs` or `--scen`).
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    pub seed: u64,
    /// Controller: full, adaptive (full plus an online estimate of the ICR offset), plain,
    /// integral or pivot-safe; or open-loop, which replays the timed profile (sampled every
    /// 20 ms) with no feedback.
    #[arg(long, default_value = "full")]
    pub controller: String,
    /// The vehicle the simulated robot really is (TOML): its physics, limits and footprint,
    /// while planning, timing and the controller use `--vehicle` [default: `--vehicle`].
    /// `--perturb` applies to it.
    #[arg(long, value_name = "FILE")]
    pub plant_vehicle: Option<PathBuf>,
    /// Run the safety monitor: replan from the robot's pose before it moves when it starts
    /// more than 0.05 m off the plan's start, slow the reference when the tracking error uses
    /// 40 % of the path's clearance there, stop and replan from the robot's pose at 80 %.
    #[arg(long, conflicts_with = "obstacles")]
    pub monitor: bool,
    /// Write every simulation step to this CSV file.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["pairs", "scen"])]
    pub csv: Option<PathBuf>,
    /// Draw the map, the planned path and the simulated robot's trace to FILE (SVG).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["pairs", "scen"])]
    pub svg: Option<PathBuf>,
    /// A disc obstacle `T,X,Y,R` that appears at time `T` (s) at `(X, Y)` (m) with radius `R`
    /// (m), unknown to the first plan; repeatable. The simulation then replans around it.
    #[arg(long = "obstacle", value_name = "T,X,Y,R", allow_hyphen_values = true,
          conflicts_with_all = ["pairs", "scen"])]
    pub obstacles: Vec<String>,
    /// How often the followed trajectory is checked against the obstacles seen, and replanned
    /// when one blocks it (Hz, with --obstacle).
    #[arg(long, value_name = "H", default_value_t = 5.0,
          value_parser = super::value::within(0.1, 1000.0))]
    pub replan_hz: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Parses `T,X,Y,R`.
fn parse_obstacle(text: &str) -> Result<AppearingDisc, CliError> {
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--obstacle `{text}`: expected T,X,Y,R (s, m, m, m)"))?;
    match v[..] {
        [at, x, y, radius]
            if at.is_finite()
                && at >= 0.0
                && x.is_finite()
                && y.is_finite()
                && x.abs() <= MAX_WORLD_COORDINATE
                && y.abs() <= MAX_WORLD_COORDINATE
                && radius.is_finite()
                && radius > 0.0
                && radius <= MAX_DISC_RADIUS =>
        {
            Ok(AppearingDisc {
                at,
                centre: Point2::new(x, y),
                radius,
            })
        }
        _ => Err(format!(
            "--obstacle `{text}`: expected T,X,Y,R with T >= 0 s, X and Y finite metres within \
             ±{MAX_WORLD_COORDINATE:e} and 0 < R <= {MAX_DISC_RADIUS} m"
        )
        .into()),
    }
}

/// The largest obstacle disc `--obstacle` takes (m): its outline is a few hundred points.
const MAX_DISC_RADIUS: f64 = 10.0;

/// `--controller`: a feedback variant, or `None` for `open-loop`.
fn parse_variant(s: &str) -> Result<Option<Variant>, CliError> {
    Ok(Some(match s {
        "full" => Variant::FULL,
        "plain" => Variant::PLAIN,
        "integral" => Variant::INTEGRAL,
        "pivot-safe" => Variant::PIVOT_SAFE,
        "adaptive" => Variant::ADAPTIVE,
        "open-loop" => return Ok(None),
        other => {
            return Err(format!(
            "unknown controller `{other}`; expected full, adaptive, plain, integral, pivot-safe or open-loop"
        )
            .into())
        }
    }))
}

/// The simulated robot.
enum Plant {
    /// The MWD physics of this tracked vehicle (`--plant-vehicle`, else the planning one).
    Tracked(Vehicle),
    /// The tricycle's reduced dynamics and hub motor ([`simulate_tricycle`]).
    Tricycle(Tricycle),
}

/// How the simulated robot is driven, and the robot: a tracked plant under the
/// perturbations, with feedback or open loop, or a tricycle's own plant.
struct Drive {
    plant: Plant,
    config: SimConfig,
    /// Replay the profile without feedback.
    open_loop: bool,
    /// The safety monitor's settings, when it runs.
    monitor: Option<MonitorConfig>,
}

impl Drive {
    /// From the options; `planning` is the vehicle the planner and controller use. The
    /// options a tricycle's plant does not take are refused by name.
    fn new(args: &SimulateArgs, planning: &VehicleProfile) -> Result<Self, CliError> {
        let perturbations: Perturbations = args.perturb.parse()?;
        let variant = parse_variant(&args.controller)?;
        let config = SimConfig {
            perturbations,
            seed: args.seed,
            variant: variant.unwrap_or_default(),
            record: args.csv.is_some() || args.svg.is_some(),
            ..SimConfig::default()
        };
        let plant = match planning {
            VehicleProfile::Tracked(v) => Plant::Tracked(match &args.plant_vehicle {
                Some(file) => Vehicle::from_file(file)?,
                None => v.clone(),
            }),
            VehicleProfile::Tricycle(t) => {
                refuse_for_tricycle(args, variant.is_none())?;
                check_tricycle_config(&config)?;
                Plant::Tricycle(t.clone())
            }
        };
        Ok(Self {
            plant,
            config,
            open_loop: variant.is_none(),
            monitor: args.monitor.then(MonitorConfig::default),
        })
    }

    /// The tracked plant, `None` for a tricycle.
    fn tracked(&self) -> Option<&Vehicle> {
        match &self.plant {
            Plant::Tracked(v) => Some(v),
            Plant::Tricycle(_) => None,
        }
    }

    /// What the robot is driven on, for picture titles.
    fn plant_name(&self) -> &'static str {
        match self.plant {
            Plant::Tracked(_) => "the MWD physics",
            Plant::Tricycle(_) => "the tricycle dynamics",
        }
    }

    /// The checker of the plant's footprint on `map`.
    fn checker(&self, map: &trackplan::map::MapHandle) -> Result<CollisionChecker, CliError> {
        let footprint = match &self.plant {
            Plant::Tracked(v) => Footprint::from_vehicle(v)?,
            Plant::Tricycle(t) => Footprint::new(t.footprint_length, t.footprint_width)
                .and_then(|f| f.with_offset(t.footprint_offset))?,
        };
        Ok(CollisionChecker::new(map.clone(), footprint))
    }

    /// Drives `trajectory` with noise seed `seed`; the monitor, when it runs, has the robot
    /// replanned by `replan`.
    fn run(
        &self,
        trajectory: &Trajectory,
        checker: &CollisionChecker,
        seed: u64,
        replan: &mut RestReplanner,
    ) -> Result<(SimReport, Option<MonitorReport>), trackplan::sim::SimError> {
        let config = SimConfig {
            seed,
            ..self.config
        };
        let plant = match &self.plant {
            Plant::Tricycle(t) => {
                return Ok((
                    simulate_tricycle(trajectory, t, Some(checker), &config)?,
                    None,
                ))
            }
            Plant::Tracked(v) => v,
        };
        if self.open_loop {
            let period = ProfileConfig::default().sample_period;
            let report = simulate_open_loop(trajectory, plant, Some(checker), &config, period)?;
            Ok((report, None))
        } else if let Some(monitor) = &self.monitor {
            let (report, events) =
                simulate_monitored(trajectory, plant, checker, &config, monitor, replan)?;
            Ok((report, Some(events)))
        } else {
            Ok((simulate(trajectory, plant, Some(checker), &config)?, None))
        }
    }
}

/// The options that drive or describe a tracked plant, refused for a tricycle by name.
fn refuse_for_tricycle(args: &SimulateArgs, open_loop: bool) -> Result<(), CliError> {
    for (given, option) in [
        (args.plant_vehicle.is_some(), "--plant-vehicle"),
        (args.monitor, "--monitor"),
        (!args.obstacles.is_empty(), "--obstacle"),
    ] {
        if given {
            return Err(format!("{option} simulates tracked vehicles only so far").into());
        }
    }
    if args.csv.is_some() {
        return Err("--csv writes a sprocket-speed driving log: a tricycle has none".into());
    }
    if open_loop {
        return Err(
            "--controller open-loop replays sprocket speeds: a tricycle needs a controller".into(),
        );
    }
    Ok(())
}

/// Plans `request` again from `pose` at rest and times it ([`pipeline::replan`]): what the
/// monitor asks for after a stop.
fn rest_replanner<'a>(
    planner: &'a trackplan::plan::Planner,
    map: &'a trackplan::map::MapHandle,
    profiler: &'a Profiler,
    request: &'a trackplan::plan::PlanRequest,
) -> impl FnMut(trackplan::geometry::Pose2) -> Result<Option<Trajectory>, String> + 'a {
    move |pose| {
        let rest = (pose, trackplan::path::MotionState::REST);
        pipeline::replan(planner, map, profiler, request, rest, &[]).map_err(|e| e.to_string())
    }
}

/// The monitor's part of the JSON form of a simulation.
fn monitor_json(m: &MonitorReport) -> serde_json::Value {
    json!({
        "slowdowns": m.slowdowns,
        "stops": m.stops,
        "replans": m.replans,
        "rejoined": m.rejoined,
        "slowed_fraction": m.slowed_fraction,
        "gave_up": m.gave_up,
    })
}

/// Runs `trackplan simulate`.
pub fn run(args: SimulateArgs) -> Result<(), CliError> {
    if args.routes.given() {
        return batch::run(&args);
    }
    let (Some(start), Some(goal)) = (&args.start, &args.goal) else {
        return Err("--start and --goal, or --pairs or --scen, are required".into());
    };
    let start = parse_pose(start)?;
    let (goal, yaw_free) = parse_goal(goal)?;
    let mut request = args.setup.request(start, goal, yaw_free)?;
    request.start_state = args.start_state.motion();
    let planner = args.setup.planner()?;
    let map = args.setup.source().load()?;
    let drive = Drive::new(&args, planner.vehicle())?;
    if drive.open_loop && !args.obstacles.is_empty() {
        return Err("--obstacle needs feedback: replanning splices trajectories a controller follows; use a --controller other than open-loop".into());
    }
    let model = Arc::new(planner.model().clone());
    let profiler = Profiler::for_profile(model, planner.vehicle(), ProfileConfig::default())?;
    let (plan, timed) = match plan_and_time(&planner, &map, None, &request, Some(&profiler)) {
        Ok(t) => (t.plan, t.timed),
        Err(PipelineError::Plan(e)) => return Err(e.into()),
        Err(e) => return Err(e.to_string().into()),
    };
    let Some(timed) = timed else {
        return Err(format!(
            "nothing to simulate: the start is already within {} m of the goal (see --goal-tolerance)",
            super::short(request.tolerance.position)
        )
        .into());
    };
    let trajectory = timed.trajectory;
    let checker = drive.checker(&map)?;
    let discs: Vec<AppearingDisc> = args
        .obstacles
        .iter()
        .map(|o| parse_obstacle(o))
        .collect::<Result<_, _>>()?;
    let mut monitored = None;
    let (report, replans) = if discs.is_empty() {
        let mut replan = rest_replanner(&planner, &map, &profiler, &request);
        let (report, events) = drive.run(&trajectory, &checker, args.seed, &mut replan)?;
        monitored = events;
        (report, None)
    } else {
        let config_replan = ReplanConfig {
            rate_hz: args.replan_hz,
            discs,
            min_latency: MIN_LATENCY,
            goal: (goal.position(), request.tolerance.position + GOAL_SLACK),
        };
        let mut replanner = |q: &ReplanQuery| -> Result<Trajectory, String> {
            let points = outline_points(q.discs);
            pipeline::replan(
                &planner,
                &map,
                &profiler,
                &request,
                (q.pose, q.motion),
                &points,
            )
            .map_err(|e| e.to_string())?
            .ok_or_else(|| "already at the goal".to_string())
        };
        let plant = drive
            .tracked()
            .ok_or("--obstacle simulates tracked vehicles only so far")?;
        let (report, replans) = simulate_replanning(
            trajectory.clone(),
            plant,
            Some(&checker),
            &drive.config,
            &config_replan,
            &mut replanner,
        )?;
        (report, Some(replans))
    };
    if let Some(file) = &args.csv {
        write_csv(file, &report)?;
    }
    if let Some(file) = &args.svg {
        let model = planner.model().kind().name();
        let trace = super::pictures::simulation_trace(&report, model, drive.plant_name());
        let footprint = checker.footprint();
        super::pictures::write_simulation_svg(file, &map, footprint, (start, goal), &plan, trace)?;
    }
    if args.json {
        let mut value = report_json(&report, trajectory.duration(), plan.stats.length);
        if let Some(m) = &monitored {
            value["monitor"] = monitor_json(m);
        }
        if let Some(r) = &replans {
            value["collision_free"] =
                json!(report.collision_free.map(|c| c && r.clear_of_obstacles));
            value["replans"] = json!(r.replans);
            value["replans_spliced"] = json!(r.spliced);
            value["replans_dropped"] = json!(r.dropped);
            value["replan_ms_max"] = json!(r.replan_ms_max);
            value["min_speed_after_obstacle_mps"] = json!(r.min_speed_after_obstacle_mps);
            value["reached_goal"] = json!(r.reached_goal);
            value["replan_error"] = json!(r.first_error);
        }
        emit_json(&value)?;
    } else {
        print_text(&report, trajectory.duration(), plan.stats.length)?;
        if let Some(r) = &replans {
            outln!(
                "replans: {} ({} spliced, {} dropped), longest {:.1} ms; lowest speed in the 3 s \
                 after the first obstacle {}; clear of the obstacles: {}; reached the goal: {}",
                r.replans,
                r.spliced,
                r.dropped,
                r.replan_ms_max,
                r.min_speed_after_obstacle_mps
                    .map_or("-".to_string(), |v| format!("{v:.3} m/s")),
                r.clear_of_obstacles,
                r.reached_goal
            )?;
        }
    }
    Ok(())
}

/// The least latency a replan is made for (s): a plan from the state 50 ms ahead.
const MIN_LATENCY: f64 = 0.05;

/// How far (m) beyond the goal tolerance the robot may come to rest and still have reached
/// the goal: the tracking error at rest.
const GOAL_SLACK: f64 = 0.05;

/// The documented JSON form of a simulation.
pub fn report_json(r: &SimReport, duration: f64, length: f64) -> serde_json::Value {
    json!({
        "status": "ok",
        "path_length_m": length,
        "duration_s": duration,
        "max_cross_track_m": r.max_cross_track_m,
        "rms_cross_track_m": r.rms_cross_track_m,
        "max_cross_track_after_3s_m": r.max_cross_track_after_3s_m,
        "max_heading_error_rad": r.max_heading_error_rad,
        "final_position_error_m": r.final_position_error_m,
        "final_heading_error_rad": r.final_heading_error_rad,
        "saturated_fraction": r.saturated_fraction,
        "collision_free": r.collision_free,
        "physics_failures": r.physics_failures,
    })
}

fn print_text(r: &SimReport, duration: f64, length: f64) -> Result<(), CliError> {
    outln!("path {length:.2} m in {duration:.2} s")?;
    outln!(
        "cross-track: max {:.4} m, rms {:.4} m, max after 3 s {:.4} m",
        r.max_cross_track_m,
        r.rms_cross_track_m,
        r.max_cross_track_after_3s_m
    )?;
    outln!(
        "final: position {:.4} m, heading {:.4} rad; saturated {:.1} % of steps; collision-free: {}",
        r.final_position_error_m,
        r.final_heading_error_rad,
        100.0 * r.saturated_fraction,
        r.collision_free.unwrap_or(false)
    )
}

fn write_csv(file: &PathBuf, r: &SimReport) -> Result<(), CliError> {
    let mut out = std::io::BufWriter::new(
        std::fs::File::create(file).map_err(|e| format!("cannot write {}: {e}", file.display()))?,
    );
    writeln!(
        out,
        "t,x,y,yaw,x_ref,y_ref,yaw_ref,wl,wr,cmd_l,cmd_r,cross_track"
    )?;
    for s in &r.samples {
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            s.t,
            s.x,
            s.y,
            s.yaw,
            s.x_ref,
            s.y_ref,
            s.yaw_ref,
            s.wl,
            s.wr,
            s.cmd_l,
            s.cmd_r,
            s.cross_track
        )?;
    }
    out.flush()?;
    Ok(())
}

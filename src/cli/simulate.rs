//! `trackplan simulate`: plan, time and drive one path in closed loop on the MWD physics,
//! optionally perturbed, and report how well it was tracked.

use super::map::parse_pose;
use super::plan::{parse_goal, PlanSetup};
use super::{emit_json, outln, CliError};
use clap::Args;
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use trackplan::control::Variant;
use trackplan::map::{CollisionChecker, Footprint};
use trackplan::model::Vehicle;
use trackplan::pipeline::{plan_and_time, PipelineError};
use trackplan::profile::{ProfileConfig, Profiler};
use trackplan::sim::{simulate, Perturbations, SimConfig, SimReport};

/// Arguments of `trackplan simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Map, vehicle, mode and search settings.
    #[command(flatten)]
    pub setup: PlanSetup,
    /// Start pose `x,y,yaw` (m, m, rad).
    #[arg(long, allow_hyphen_values = true)]
    pub start: String,
    /// Goal pose `x,y,yaw` (m, m, rad); yaw `any` accepts any heading.
    #[arg(long, allow_hyphen_values = true)]
    pub goal: String,
    /// Perturbations, e.g. `com=0.1,friction=0.7,radius=1.03,start=0.2/10,noise=0.01`
    /// (centre of mass forward[/left] m, friction and radius factors, start offset left m /
    /// heading degrees, measurement noise m and rad).
    #[arg(long, default_value = "")]
    pub perturb: String,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    pub seed: u64,
    /// Controller: full, plain, integral or pivot-safe.
    #[arg(long, default_value = "full")]
    pub controller: String,
    /// Write every simulation step to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Draw the map, the planned path and the simulated robot's trace to FILE (SVG).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn parse_variant(s: &str) -> Result<Variant, CliError> {
    Ok(match s {
        "full" => Variant::FULL,
        "plain" => Variant::PLAIN,
        "integral" => Variant::INTEGRAL,
        "pivot-safe" => Variant::PIVOT_SAFE,
        other => {
            return Err(format!(
                "unknown controller `{other}`; expected full, plain, integral or pivot-safe"
            )
            .into())
        }
    })
}

/// Runs `trackplan simulate`.
pub fn run(args: SimulateArgs) -> Result<(), CliError> {
    let start = parse_pose(&args.start)?;
    let (goal, yaw_free) = parse_goal(&args.goal)?;
    let perturbations: Perturbations = args.perturb.parse()?;
    let variant = parse_variant(&args.controller)?;
    let request = args.setup.request(start, goal, yaw_free)?;
    let planner = args.setup.planner()?;
    let map = args.setup.source().load()?;
    let vehicle = Vehicle::load_or_default(args.setup.vehicle.as_deref())?;
    let model = Arc::new(planner.model().clone());
    let profiler = Profiler::new(model, &vehicle, ProfileConfig::default())?;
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
    let checker = CollisionChecker::new(map.clone(), Footprint::from_vehicle(&vehicle)?);
    let config = SimConfig {
        perturbations,
        seed: args.seed,
        variant,
        record: args.csv.is_some() || args.svg.is_some(),
        ..SimConfig::default()
    };
    let report = simulate(&trajectory, &vehicle, Some(&checker), &config)?;
    if let Some(file) = &args.csv {
        write_csv(file, &report)?;
    }
    if let Some(file) = &args.svg {
        let trace = super::pictures::simulation_trace(&report, &args.setup.model);
        let footprint = checker.footprint();
        super::pictures::write_simulation_svg(file, &map, footprint, (start, goal), &plan, trace)?;
    }
    if args.json {
        emit_json(&report_json(
            &report,
            trajectory.duration(),
            plan.stats.length,
        ))?;
    } else {
        print_text(&report, trajectory.duration(), plan.stats.length)?;
    }
    Ok(())
}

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

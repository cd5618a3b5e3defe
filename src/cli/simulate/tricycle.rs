//! `trackplan simulate --vehicle TRICYCLE.toml`: one route in closed loop on the tricycle's
//! plant ([`trackplan::sim::simulate_tricycle`]), with `--svg` drawing its trace; the options
//! that describe tracks or drive the tracked plant's monitor and replanning are refused by
//! name.

use super::{parse_variant, print_text, report_json, SimulateArgs};
use crate::cli::{emit_json, pictures, CliError};
use std::sync::Arc;
use trackplan::map::CollisionChecker;
use trackplan::model::Tricycle;
use trackplan::pipeline::{plan_and_time, PipelineError};
use trackplan::plan::{PlanRequest, Planner};
use trackplan::profile::{ProfileConfig, Profiler};
use trackplan::sim::{simulate_tricycle, Perturbations, SimConfig};

/// Plans, times and drives `request` for `tricycle` on the setup's map.
pub(super) fn run(
    args: &SimulateArgs,
    planner: &Planner,
    tricycle: &Tricycle,
    request: &PlanRequest,
) -> Result<(), CliError> {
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
    let Some(variant) = parse_variant(&args.controller)? else {
        return Err(
            "--controller open-loop replays sprocket speeds: a tricycle needs a controller".into(),
        );
    };
    let perturbations: Perturbations = args.perturb.parse()?;
    let config = SimConfig {
        perturbations,
        seed: args.seed,
        variant,
        record: args.svg.is_some(),
        ..SimConfig::default()
    };
    let map = args.setup.source().load()?;
    let profiler = Profiler::for_profile(
        Arc::new(planner.model().clone()),
        planner.vehicle(),
        ProfileConfig::default(),
    )?;
    let (plan, timed) = match plan_and_time(planner, &map, None, request, Some(&profiler)) {
        Ok(t) => (t.plan, t.timed),
        Err(PipelineError::Plan(e)) => return Err(e.into()),
        Err(e) => return Err(e.to_string().into()),
    };
    let Some(timed) = timed else {
        return Err("nothing to simulate: the start is already at the goal".into());
    };
    let checker = CollisionChecker::new(map.clone(), planner.footprint().clone());
    let report = simulate_tricycle(&timed.trajectory, tricycle, Some(&checker), &config)?;
    if let Some(file) = &args.svg {
        let model = planner.model().kind().name();
        let trace = pictures::simulation_trace(&report, model, "the tricycle dynamics");
        let ends = (request.start, request.goal);
        pictures::write_simulation_svg(file, &map, planner.footprint(), ends, &plan, trace)?;
    }
    let duration = timed.trajectory.duration();
    if args.json {
        emit_json(&report_json(&report, duration, plan.stats.length))
    } else {
        print_text(&report, duration, plan.stats.length)
    }
}

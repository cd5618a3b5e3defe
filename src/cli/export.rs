//! `plan --vda5050`: the plan as a VDA 5050 order, drawn up by `trackplan::export`.

use super::plan::PlanSetup;
use super::CliError;
use std::path::Path;
use std::sync::Arc;
use trackplan::export::{to_vda5050_json, OrderOptions};
use trackplan::map::MapHandle;
use trackplan::pipeline::speed_zones;
use trackplan::plan::segment::to_path;
use trackplan::plan::{PlanRequest, PlanResult, Planner};
use trackplan::profile::{ProfileConfig, Profiler, Stop, Trajectory};

/// Writes `plan` as a VDA 5050 order to `file`: the map id is the map file's name without
/// its extension, and each edge's `maxSpeed` is the timed plan's peak speed there (the
/// plan is timed here with the default profile, from `request`'s start state and within
/// `map`'s speed zones for `planner`'s vehicle, when `timed` is `None`).
pub(crate) fn write_vda5050(
    file: &Path,
    setup: &PlanSetup,
    plan: &PlanResult,
    timed: Option<&Trajectory>,
    (planner, map, request): (&Planner, &MapHandle, &PlanRequest),
) -> Result<(), CliError> {
    let trajectory = if timed.is_some() || plan.segments.is_empty() {
        None
    } else {
        let model = Arc::new(planner.model().clone());
        let profiler = Profiler::for_profile(model, planner.vehicle(), ProfileConfig::default())?;
        let zones = speed_zones(planner, map, &profiler);
        let path = to_path(&plan.segments)?;
        Some(profiler.trajectory_in(
            &path,
            request.start_state,
            zones.as_ref(),
            &Stop::default(),
        )?)
    };
    let options = OrderOptions {
        map_id: setup
            .map
            .file_stem()
            .map_or_else(|| "map".into(), |s| s.to_string_lossy().into_owned()),
        ..OrderOptions::default()
    };
    let json = to_vda5050_json(plan, &options, timed.or(trajectory.as_ref()))?;
    std::fs::write(file, json + "\n")
        .map_err(|e| format!("cannot write {}: {e}", file.display()).into())
}

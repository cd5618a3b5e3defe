//! `plan --vda5050`: the plan as a VDA 5050 order, drawn up by `trackplan::export`.

use super::plan::PlanSetup;
use super::CliError;
use std::path::Path;
use std::sync::Arc;
use trackplan::export::{to_vda5050_json, OrderOptions};
use trackplan::model::{ModelKind, TurningModel, Vehicle};
use trackplan::plan::segment::to_path;
use trackplan::plan::PlanResult;
use trackplan::profile::{ProfileConfig, Profiler, Trajectory};

/// Writes `plan` as a VDA 5050 order to `file`: the map id is the map file's name without
/// its extension, and each edge's `maxSpeed` is the timed plan's peak speed there (the
/// plan is timed here with the default profile when `timed` is `None`).
pub(crate) fn write_vda5050(
    file: &Path,
    setup: &PlanSetup,
    plan: &PlanResult,
    timed: Option<&Trajectory>,
) -> Result<(), CliError> {
    let trajectory = if timed.is_some() || plan.segments.is_empty() {
        None
    } else {
        let kind: ModelKind = setup.model.parse()?;
        let vehicle = Vehicle::load_or_default(setup.vehicle.as_deref())?;
        let model = Arc::new(TurningModel::build(kind, &vehicle)?);
        let profiler = Profiler::new(model, &vehicle, ProfileConfig::default())?;
        Some(profiler.trajectory(&to_path(&plan.segments)?)?)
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

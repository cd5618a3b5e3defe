//! The pictures the commands write (`plan --svg`, `plan --profile-svg`, `simulate --svg`),
//! drawn by `trackplan::viz`.

use super::CliError;
use std::path::Path;
use std::sync::Arc;
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{CollisionChecker, Footprint, MapHandle, PointObstacles};
use trackplan::model::VehicleProfile;
use trackplan::plan::{PlanError, PlanResult};
use trackplan::profile::{ActuatorProfile, Reference};
use trackplan::sim::SimReport;
use trackplan::viz::{self, MapPicture, TraceLayer};

/// How far past the plan's own minimum the clearance point search looks (m): the exact
/// clearance beyond it is not needed to find the nearest pose.
const CLEARANCE_SLACK: f64 = 0.05;

/// Writes `svg` to `file`, naming the file on failure.
pub(crate) fn write(file: &Path, svg: &str) -> Result<(), CliError> {
    std::fs::write(file, svg).map_err(|e| format!("cannot write {}: {e}", file.display()).into())
}

/// The map picture of one plan from `start` to `goal`, with its least-clearance pose.
pub(crate) fn plan_picture<'a>(
    map: &'a MapHandle,
    footprint: &'a Footprint,
    points: Option<Arc<PointObstacles>>,
    ends: (Pose2, Pose2),
    plan: &'a PlanResult,
) -> MapPicture<'a> {
    let mut checker = CollisionChecker::new(map.clone(), footprint.clone());
    let mut shown = Vec::new();
    if let Some(points) = points {
        shown = points.points().collect();
        checker = checker.with_obstacles(points);
    }
    viz::plan_picture(
        (map.grid(), &checker),
        footprint,
        shown,
        ends,
        plan,
        CLEARANCE_SLACK,
    )
}

/// A one-line title for a plan: its length, clearance and planning time.
pub(crate) fn plan_title(label: &str, plan: &PlanResult) -> String {
    let s = plan.stats;
    format!(
        "{label}{:.2} m, {} segments, {} cusps, {:.2} rad pivoted, min clearance {:.3} m, {:.1} ms",
        s.length, s.segments, s.cusps, s.pivot_angle, s.min_clearance, s.planning_ms
    )
}

/// The map picture of a request that failed: the start, the goal and `title`.
pub(crate) fn failure_picture<'a>(
    map: &'a MapHandle,
    footprint: &'a Footprint,
    (start, goal): (Pose2, Pose2),
    title: String,
) -> MapPicture<'a> {
    let mut picture = MapPicture::new(map.grid(), footprint);
    picture.title = title;
    picture.start = Some(start);
    picture.goal = Some(goal);
    picture
}

/// `plan --svg`: the map, the plan and its clearance, or for a failed plan the start, the
/// goal and the error.
pub(crate) fn write_plan_svg(
    file: &Path,
    map: &MapHandle,
    footprint: &Footprint,
    points: Option<Arc<PointObstacles>>,
    ends: (Pose2, Pose2),
    plan: Result<(&str, &PlanResult), &PlanError>,
) -> Result<(), CliError> {
    let picture = match plan {
        Ok((model, plan)) => {
            let mut picture = plan_picture(map, footprint, points, ends, plan);
            picture.title = plan_title(&format!("{model} model: "), plan);
            picture
        }
        Err(e) => failure_picture(map, footprint, ends, format!("no plan: {}", e.code())),
    };
    write(file, &picture.to_svg()?)
}

/// `plan --profile-svg`: the actuator commands with the vehicle's limits.
pub(crate) fn write_profile_svg(
    file: &Path,
    vehicle: &VehicleProfile,
    profile: &ActuatorProfile,
    reference: &[Reference],
) -> Result<(), CliError> {
    write(
        file,
        &viz::actuator_profile_svg(profile, reference, vehicle)?,
    )
}

/// The simulated robot's positions and a title with the planning model, the plant it was
/// driven on and how well the robot tracked the path.
pub(crate) fn simulation_trace(
    report: &SimReport,
    model: &str,
    plant: &str,
) -> (Vec<Point2>, String) {
    let trace = report
        .samples
        .iter()
        .map(|s| Point2::new(s.x, s.y))
        .collect();
    let title = format!(
        "{model} model plan on {plant}: max cross-track {:.3} m, final error {:.3} m",
        report.max_cross_track_m, report.final_position_error_m
    );
    (trace, title)
}

/// `simulate --svg`: the plan as the reference and the simulated robot's trace over it.
pub(crate) fn write_simulation_svg(
    file: &Path,
    map: &MapHandle,
    footprint: &Footprint,
    ends: (Pose2, Pose2),
    plan: &PlanResult,
    (trace, title): (Vec<Point2>, String),
) -> Result<(), CliError> {
    let mut picture = plan_picture(map, footprint, None, ends, plan);
    picture.title = title;
    picture.traces.push(TraceLayer {
        label: "simulated".into(),
        points: trace,
        colour: viz::map_svg::TRACE_COLOUR,
    });
    write(file, &picture.to_svg()?)
}

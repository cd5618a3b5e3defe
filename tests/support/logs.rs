//! Driving logs for the calibration tests: closed-loop runs of a perturbed robot on the
//! shipped warehouse, recorded the way a robot logs them (pose and measured sprocket speeds).

use super::plan::{planner, profiler};
use std::sync::OnceLock;
use trackplan::geometry::Pose2;
use trackplan::model::calibrate::{DrivingLog, LogSample};
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::segment::to_path;
use trackplan::plan::PlanRequest;
use trackplan::sim::{simulate, Perturbations, SimConfig};

/// The closed-loop run from `start` to `goal` on the shipped warehouse, planned for the
/// default vehicle and driven by `plant` with the centre of mass `com_x` forward and friction
/// scaled by `friction`, as a driving log of the plant's pose and sprocket speeds.
pub fn drive(
    name: &str,
    (start, goal): (Pose2, Pose2),
    plant: &Vehicle,
    com_x: f64,
    friction: f64,
) -> DrivingLog {
    let map = super::plan::shipped("warehouse");
    let mut req = PlanRequest::new(start, goal);
    req.time_budget = std::time::Duration::from_secs(20);
    let plan = planner().plan(&map, None, &req).unwrap();
    let path = to_path(&plan.segments).unwrap();
    let trajectory = profiler(ModelKind::Fitted).trajectory(&path).unwrap();
    let config = SimConfig {
        perturbations: Perturbations {
            com_x,
            friction_scale: friction,
            ..Perturbations::default()
        },
        record: true,
        ..SimConfig::default()
    };
    let report = simulate(&trajectory, plant, None, &config).unwrap();
    DrivingLog {
        name: name.to_string(),
        samples: report
            .samples
            .iter()
            .map(|s| LogSample {
                t: s.t,
                x: s.x,
                y: s.y,
                yaw: s.yaw,
                left: s.wl,
                right: s.wr,
            })
            .collect(),
    }
}

/// Three warehouse routes (the shipped pairs file's first, seventh and eighth), driven by the
/// default vehicle with the centre of mass `com_x` forward and friction scaled by `friction`.
pub fn routes(com_x: f64, friction: f64) -> Vec<DrivingLog> {
    routes_of(&Vehicle::default(), com_x, friction)
}

/// [`routes`] driven by `plant`.
#[allow(clippy::approx_constant)] // the pairs file's poses, verbatim
pub fn routes_of(plant: &Vehicle, com_x: f64, friction: f64) -> Vec<DrivingLog> {
    let pose = Pose2::new;
    [
        (pose(2.0, 3.0, 1.5708), pose(20.0, 16.0, 0.0)),
        (pose(28.0, 3.0, 3.1416), pose(6.0, 16.0, 1.5708)),
        (pose(27.0, 10.0, 1.5708), pose(15.0, 10.0, 3.1416)),
    ]
    .iter()
    .enumerate()
    .map(|(i, &pair)| drive(&format!("route {i}"), pair, plant, com_x, friction))
    .collect()
}

/// The three routes with the centre of mass 0.1 m forward and friction x 0.7, run once.
pub fn perturbed_logs() -> &'static [DrivingLog] {
    static LOGS: OnceLock<Vec<DrivingLog>> = OnceLock::new();
    LOGS.get_or_init(|| routes(0.1, 0.7))
}

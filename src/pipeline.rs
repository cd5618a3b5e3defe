//! Plan, then time: the one pipeline the gRPC service, `trackplan plan --profile` and
//! `trackplan simulate` run, so a request is planned and timed the same way wherever it comes
//! from.
//!
//! It sits above [`crate::plan`] and [`crate::profile`] (it uses both) and below
//! [`crate::control`] and [`crate::sim`]. One budget covers both stages: the planner gets
//! [`PLAN_SHARE`] of it when the plan is to be timed, and timing runs until the budget's end
//! (or the cancel flag), with at most [`crate::profile::ProfileConfig::max_samples`] samples.
//! A plan that finishes early leaves the rest of its budget to timing; an ordinary plan and
//! its profile take a few milliseconds of a one-second budget (see `docs/benchmarks.md`).
//! Timing keeps the map's speed limits ([`SpeedZones`]) under the planner's footprint.

use crate::map::{MapHandle, PointObstacles};
use crate::path::{MotionState, PathError};
use crate::plan::segment::to_path;
use crate::plan::{PlanError, PlanRequest, PlanResult, Planner};
use crate::profile::{
    ProfileError, Profiler, Reference, SpeedZones, SprocketProfile, Stop, Trajectory,
};
use std::sync::Arc;
use std::time::Instant;
use thiserror::Error;

/// The share of the budget the planner gets when its plan is to be timed (dimensionless):
/// the rest is timing's, however long the search took.
pub const PLAN_SHARE: f64 = 0.8;

/// A plan's time law: the trajectory, and its samples.
#[derive(Debug, Clone)]
pub struct Timed {
    /// The timed path, evaluable at any time.
    pub trajectory: Trajectory,
    /// Sprocket speeds, torques and energy every sample period.
    pub profile: SprocketProfile,
    /// Tracking references every sample period.
    pub reference: Vec<Reference>,
}

/// A plan and, when asked for and the plan moves at all, its time law.
#[derive(Debug, Clone)]
pub struct TimedPlan {
    /// The plan.
    pub plan: PlanResult,
    /// Its timing; `None` when not asked for or when the start already meets the goal.
    pub timed: Option<Timed>,
}

/// Why the pipeline gave no answer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PipelineError {
    /// Planning failed (bad request, no path, timeout, cancelled).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The planned segments do not make a path (a planner fault).
    #[error("the plan's segments do not make a path: {0}")]
    Path(#[from] PathError),
    /// Timing the plan failed; the plan itself is in `plan`.
    #[error("{source}")]
    Timing {
        /// What went wrong.
        source: ProfileError,
        /// The plan that could not be timed.
        plan: Box<PlanResult>,
    },
}

/// Plans `request` on `map` and, when `profiler` is given, times the plan, all within
/// `request.time_budget` and `request.cancel`.
pub fn plan_and_time(
    planner: &Planner,
    map: &MapHandle,
    obstacles: Option<Arc<PointObstacles>>,
    request: &PlanRequest,
    profiler: Option<&Profiler>,
) -> Result<TimedPlan, PipelineError> {
    let started = Instant::now();
    let Some(profiler) = profiler else {
        let plan = planner.plan(map, obstacles, request)?;
        return Ok(TimedPlan { plan, timed: None });
    };
    let mut plan_request = request.clone();
    plan_request.time_budget = request.time_budget.mul_f64(PLAN_SHARE);
    let plan = planner.plan(map, obstacles, &plan_request)?;
    if plan.segments.is_empty() {
        return Ok(TimedPlan { plan, timed: None });
    }
    let stop = Stop::new(
        started.checked_add(request.time_budget),
        request.cancel.clone(),
    );
    let path = to_path(&plan.segments)?;
    let zones = speed_zones(planner, map, profiler);
    match time(profiler, &path, request.start_state, zones.as_ref(), &stop) {
        Ok(timed) => Ok(TimedPlan {
            plan,
            timed: Some(timed),
        }),
        Err(source) => Err(PipelineError::Timing {
            source,
            plan: Box::new(plan),
        }),
    }
}

/// The speed limits of `map` for `planner`'s vehicle, if the map has a speed mask.
pub fn speed_zones(planner: &Planner, map: &MapHandle, profiler: &Profiler) -> Option<SpeedZones> {
    SpeedZones::new(
        map,
        planner.footprint(),
        Some(planner.slip().clone()),
        profiler.top_speed(),
    )
}

/// Times `segments` (a plan's, or the stopping path of [`PlanError::CannotStop`]) from
/// `start`, within `zones` and `stop`.
pub fn time_segments(
    profiler: &Profiler,
    segments: &[crate::plan::Segment],
    start: MotionState,
    zones: Option<&SpeedZones>,
    stop: &Stop,
) -> Result<Timed, PipelineError> {
    let path = to_path(segments)?;
    time(profiler, &path, start, zones, stop).map_err(|source| PipelineError::Timing {
        source,
        plan: Box::default(),
    })
}

/// A replan from a moving robot: `request` from `pose` in `motion`, avoiding `points` (sensor
/// points, world frame), timed by `profiler`. When the robot cannot stop before an obstacle
/// ([`PlanError::CannotStop`]) the answer is its stopping trajectory ([`time_stopping`]), so
/// a caller that follows every answer brakes at once. `None` when the robot is already at
/// the goal.
pub fn replan(
    planner: &Planner,
    map: &MapHandle,
    profiler: &Profiler,
    request: &PlanRequest,
    (pose, motion): (crate::geometry::Pose2, MotionState),
    points: &[crate::geometry::Point2],
) -> Result<Option<Trajectory>, PipelineError> {
    let mut again = request.clone();
    again.start = pose;
    again.start_state = motion;
    let obstacles = if points.is_empty() {
        None
    } else {
        let points = PointObstacles::new(points)
            .map_err(|e| PlanError::Internal(crate::plan::InternalError::Obstacles(e)))?;
        Some(Arc::new(points))
    };
    match plan_and_time(planner, map, obstacles, &again, Some(profiler)) {
        Ok(t) => Ok(t.timed.map(|t| t.trajectory)),
        Err(PipelineError::Plan(PlanError::CannotStop { stopping, .. })) => {
            let stop = Stop::new(
                Instant::now().checked_add(request.time_budget),
                request.cancel.clone(),
            );
            let zones = speed_zones(planner, map, profiler);
            Ok(Some(
                time_stopping(profiler, &stopping, motion, zones.as_ref(), &stop)?.trajectory,
            ))
        }
        Err(e) => Err(e),
    }
}

/// Times the stopping path of [`PlanError::CannotStop`] from `start` so that the vehicle
/// brakes at once: the shortest prefix of `segments` the profile can stop on (to 1 mm, by
/// bisection), which the time-optimal law can only drive by braking all the way. Errors when
/// not even the whole path is long enough.
pub fn time_stopping(
    profiler: &Profiler,
    segments: &[crate::plan::Segment],
    start: MotionState,
    zones: Option<&SpeedZones>,
    stop: &Stop,
) -> Result<Timed, PipelineError> {
    let total: f64 = segments.iter().map(|s| s.length()).sum();
    let mut best = time_segments(profiler, segments, start, zones, stop)?;
    let (mut short, mut long) = (0.0, total);
    while long - short > 1e-3 {
        stop.check("timing")
            .map_err(|source| PipelineError::Timing {
                source,
                plan: Box::default(),
            })?;
        let mid = 0.5 * (short + long);
        match time_segments(profiler, &prefix(segments, mid), start, zones, stop) {
            Ok(timed) => {
                best = timed;
                long = mid;
            }
            Err(_) => short = mid,
        }
    }
    Ok(best)
}

/// The first `length` (m) of the drives `segments`.
fn prefix(segments: &[crate::plan::Segment], length: f64) -> Vec<crate::plan::Segment> {
    let mut out = Vec::new();
    let mut left = length;
    for s in segments {
        if left <= 1e-9 {
            break;
        }
        if s.length() <= left {
            out.push(*s);
            left -= s.length();
            continue;
        }
        let (k0, k1) = (s.curvature(), s.curvature_end());
        let k = k0 + (k1 - k0) * left / s.length();
        let mut cut = crate::plan::Segment::transition(s.start, left, k0, k, s.direction());
        cut.sprockets = s.sprockets;
        out.push(cut);
        break;
    }
    out
}

fn time(
    profiler: &Profiler,
    path: &crate::path::Path,
    start: MotionState,
    zones: Option<&SpeedZones>,
    stop: &Stop,
) -> Result<Timed, ProfileError> {
    let trajectory = profiler.trajectory_to_sample(path, start, zones, stop)?;
    let profile = profiler.sprocket_profile_until(&trajectory, stop)?;
    let reference = profiler.references(&trajectory, stop)?;
    Ok(Timed {
        trajectory,
        profile,
        reference,
    })
}

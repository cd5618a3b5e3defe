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
    ActuatorProfile, ProfileError, Profiler, Reference, SpeedZones, Stop, Trajectory,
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
    pub profile: ActuatorProfile,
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
/// `request.time_budget` and `request.cancel`. With [`PlanRequest::stop_when_blocked`], a
/// moving start that cannot stop before an obstacle is answered with its stopping path
/// ([`stopping_plan`]) instead of [`PlanError::CannotStop`].
pub fn plan_and_time(
    planner: &Planner,
    map: &MapHandle,
    obstacles: Option<Arc<PointObstacles>>,
    request: &PlanRequest,
    profiler: Option<&Profiler>,
) -> Result<TimedPlan, PipelineError> {
    let started = Instant::now();
    let mut plan_request = request.clone();
    if profiler.is_some() {
        plan_request.time_budget = request.time_budget.mul_f64(PLAN_SHARE);
    }
    let plan = match planner.plan(map, obstacles.clone(), &plan_request) {
        Err(PlanError::CannotStop { stopping, .. }) if request.stop_when_blocked => {
            let stop = Stop::new(
                started.checked_add(request.time_budget),
                request.cancel.clone(),
            );
            let searched_ms = started.elapsed().as_secs_f64() * 1e3;
            let mut answer = stopping_plan(
                planner,
                (map, obstacles),
                request,
                profiler,
                &stopping,
                &stop,
            )?;
            answer.plan.stats.planning_ms += searched_ms;
            return Ok(answer);
        }
        planned => planned?,
    };
    let Some(profiler) = profiler else {
        return Ok(TimedPlan { plan, timed: None });
    };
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
/// the answer is its stopping trajectory ([`PlanRequest::stop_when_blocked`]), so a caller
/// that follows every answer brakes at once. `None` when the robot is already at the goal.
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
    again.stop_when_blocked = true;
    let obstacles = if points.is_empty() {
        None
    } else {
        let points = PointObstacles::new(points)
            .map_err(|e| PlanError::Internal(crate::plan::InternalError::Obstacles(e)))?;
        Some(Arc::new(points))
    };
    let planned = plan_and_time(planner, map, obstacles, &again, Some(profiler))?;
    Ok(planned.timed.map(|t| t.trajectory))
}

/// The answer to a moving start that cannot stop before an obstacle: `stopping` (the best
/// stopping path of [`PlanError::CannotStop`]), with `profiler` timed to brake at once and
/// cut where the vehicle comes to rest ([`time_stopping`]), then measured as a plan on `map`
/// with `obstacles` ([`Planner::describe`]) and marked [`crate::plan::PlanStats::stopping`].
/// Without a profiler the path is the planner's, which ends where braking at the sprocket
/// limits stops.
pub fn stopping_plan(
    planner: &Planner,
    (map, obstacles): (&MapHandle, Option<Arc<PointObstacles>>),
    request: &PlanRequest,
    profiler: Option<&Profiler>,
    stopping: &[crate::plan::Segment],
    stop: &Stop,
) -> Result<TimedPlan, PipelineError> {
    let (segments, timed) = match profiler {
        Some(profiler) => {
            let zones = speed_zones(planner, map, profiler);
            let (segments, timed) = time_stopping(
                profiler,
                stopping,
                request.start_state,
                zones.as_ref(),
                stop,
            )?;
            (segments, Some(timed))
        }
        None => (stopping.to_vec(), None),
    };
    let mut measured = request.clone();
    if let Some(deadline) = stop.deadline {
        // What is left of the budget, and never nothing: a zero budget is a bad request.
        let left = deadline.saturating_duration_since(Instant::now());
        measured.time_budget = left.max(std::time::Duration::from_millis(1));
    }
    let mut plan = planner.describe(map, obstacles, &measured, segments)?;
    plan.stats.stopping = true;
    Ok(TimedPlan { plan, timed })
}

/// Times the stopping path of [`PlanError::CannotStop`] from `start` so that the vehicle
/// brakes at once: the shortest prefix of `segments` the profile can stop on (to 1 mm, by
/// bisection), which the time-optimal law can only drive by braking all the way. The
/// planner's stopping path ends where braking within its own bounds stops; the profile keeps
/// a reserve, so where it needs more the last curvature is driven on until it stops (at most
/// [`STOPPING_EXTENSIONS`] times the path's length again). Where the path bends faster than
/// the profile can follow at that speed (at the top speed, any bend), the answer is braking on
/// the start's own curvature instead. Gives the driven segments and their timing.
pub fn time_stopping(
    profiler: &Profiler,
    segments: &[crate::plan::Segment],
    start: MotionState,
    zones: Option<&SpeedZones>,
    stop: &Stop,
) -> Result<(Vec<crate::plan::Segment>, Timed), PipelineError> {
    let stopped = |e| PipelineError::Timing {
        source: e,
        plan: Box::default(),
    };
    let internal = |e: crate::model::ModelError| PlanError::Internal(e.into());
    let given: f64 = segments.iter().map(|s| s.length()).sum();
    let mut on_course = Vec::new();
    if let Some(first) = segments.first() {
        let direction = if start.speed < 0.0 { -1 } else { 1 };
        let mut brake = [crate::plan::Segment::drive(
            first.start,
            given,
            start.curvature,
            direction,
        )];
        crate::plan::postprocess::assign_commands(&mut brake, profiler.model())
            .map_err(internal)?;
        on_course.extend(brake);
    }
    let mut failed = None;
    for mut path in [segments.to_vec(), on_course] {
        let mut timed = time_segments(profiler, &path, start, zones, stop);
        for _ in 0..STOPPING_EXTENSIONS {
            if timed.is_ok() {
                break;
            }
            stop.check("timing").map_err(stopped)?;
            path = driven_on(&path, given, profiler).map_err(internal)?;
            timed = time_segments(profiler, &path, start, zones, stop);
        }
        match timed {
            Ok(timed) => return shortest_stop(profiler, path, timed, (start, zones, stop)),
            Err(e) => failed = Some(e),
        }
    }
    Err(failed.unwrap_or_else(|| PathError::Empty.into()))
}

/// The shortest prefix of `path` (timed as `timed`) that the profile stops on, to 1 mm.
fn shortest_stop(
    profiler: &Profiler,
    path: Vec<crate::plan::Segment>,
    timed: Timed,
    (start, zones, stop): (MotionState, Option<&SpeedZones>, &Stop),
) -> Result<(Vec<crate::plan::Segment>, Timed), PipelineError> {
    let total: f64 = path.iter().map(|s| s.length()).sum();
    let (mut short, mut long) = (0.0, total);
    let mut best = (path, timed);
    while long - short > 1e-3 {
        stop.check("timing")
            .map_err(|source| PipelineError::Timing {
                source,
                plan: Box::default(),
            })?;
        let mid = 0.5 * (short + long);
        let cut = prefix(&best.0, mid);
        match time_segments(profiler, &cut, start, zones, stop) {
            Ok(timed) => {
                best = (cut, timed);
                long = mid;
            }
            Err(_) => short = mid,
        }
    }
    Ok(best)
}

/// How many times [`time_stopping`] drives a stopping path on by its given length.
pub const STOPPING_EXTENSIONS: usize = 3;

/// `segments` with their last curvature driven on for `extra` m more (in its direction).
fn driven_on(
    segments: &[crate::plan::Segment],
    extra: f64,
    profiler: &Profiler,
) -> Result<Vec<crate::plan::Segment>, crate::model::ModelError> {
    let mut out = segments.to_vec();
    match out.last_mut() {
        Some(last) if !last.is_pivot() && last.curvature() == last.curvature_end() => {
            *last = last.with_length(last.length() + extra);
        }
        Some(last) if !last.is_pivot() => {
            let (end, k, dir) = (last.end(), last.curvature_end(), last.direction());
            let mut on = [crate::plan::Segment::drive(end, extra, k, dir)];
            crate::plan::postprocess::assign_commands(&mut on, profiler.model())?;
            out.extend(on);
        }
        _ => {}
    }
    Ok(out)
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
        cut.command = s.command;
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
    let profile = profiler.actuator_profile_until(&trajectory, stop)?;
    let reference = profiler.references(&trajectory, stop)?;
    Ok(Timed {
        trajectory,
        profile,
        reference,
    })
}

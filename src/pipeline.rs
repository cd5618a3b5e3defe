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

use crate::map::{MapHandle, PointObstacles};
use crate::path::PathError;
use crate::plan::segment::to_path;
use crate::plan::{PlanError, PlanRequest, PlanResult, Planner};
use crate::profile::{ProfileError, Profiler, Reference, SprocketProfile, Stop, Trajectory};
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
    match time(profiler, &path, &stop) {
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

fn time(profiler: &Profiler, path: &crate::path::Path, stop: &Stop) -> Result<Timed, ProfileError> {
    let trajectory = profiler.trajectory_until(path, stop)?;
    let profile = profiler.sprocket_profile_until(&trajectory, stop)?;
    let reference = profiler.references(&trajectory, stop)?;
    Ok(Timed {
        trajectory,
        profile,
        reference,
    })
}

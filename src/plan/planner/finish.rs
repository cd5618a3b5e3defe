//! The stages of [`Planner::plan`] after the search (shortcut, relax, smooth, verify), each
//! within the budget, and the result with its dense poses and statistics.

use super::{Planner, Searched};
use crate::geometry::{wrap_angle, Pose2};
use crate::map::{CollisionChecker, MapHandle};
use crate::path::{sample_segments, PathSample, PathSegment};
use crate::plan::budget::{past, Budget, StageOutcome, StageReport, Stages};
use crate::plan::cost::{Arrival, CostModel};
use crate::plan::error::PlanError;
use crate::plan::measures;
use crate::plan::postprocess::{assign_commands, cusps, shortcut, ShotContext};
use crate::plan::relax::relax_joints;
use crate::plan::request::PlanRequest;
use crate::plan::result::{PlanResult, PlanStats};
use crate::plan::segment::{merge, Segment};
use crate::plan::smooth::{smooth, SmoothLimits};
use crate::plan::turns::{fit_turns, GoalSlack};
use std::time::Instant;

/// Largest curvature step (1/m) between drives in one direction that counts as continuous:
/// [`crate::plan::Tuning::step_tolerance`].
const STEP_TOLERANCE: f64 = crate::plan::tuning::TUNING.step_tolerance;

/// True when no curvature step between drives exceeds [`STEP_TOLERANCE`].
fn continuous(segments: &[Segment]) -> bool {
    measures::max_curvature_jump(segments) <= STEP_TOLERANCE
}

/// Distance travelled along `segments` (m).
fn travel(segments: &[Segment]) -> f64 {
    segments.iter().map(Segment::travel).sum()
}

/// The smooth and verify stages, run on one path or another, their times added up.
struct Smoothing<'a> {
    checker: &'a CollisionChecker,
    model: &'a CostModel<'a>,
    limits: SmoothLimits,
    /// Where the path's end may land when a turn is fitted.
    goal: Option<GoalSlack>,
    stages: &'a mut Stages,
}

impl Smoothing<'_> {
    /// `segments` smoothed and verified collision free by `deadline`, or `None` (no time, or
    /// the result does not pass the fine swept check).
    fn run(&mut self, segments: &[Segment], deadline: Option<Instant>) -> Option<Vec<Segment>> {
        if past(deadline) {
            return None;
        }
        let began = Instant::now();
        let (smoothed, done) = smooth(segments, self.checker, self.model, self.limits, deadline);
        // Turn fitting gets half of what is left, so the verify stage keeps its time.
        let fitting = deadline.map(|d| {
            let now = Instant::now();
            now + d.saturating_duration_since(now) / 2
        });
        let smoothed = fit_turns(
            smoothed,
            self.checker,
            self.model,
            self.limits,
            self.goal,
            fitting,
        );
        let done = done && !past(deadline);
        self.stages.smooth = add(self.stages.smooth, StageReport::since(began, done));
        let began = Instant::now();
        let mut verdict = Some(true);
        for s in &smoothed {
            if past(deadline) {
                verdict = None;
                break;
            }
            if !self.checker.motion_free_fine(s.start, &s.shape) {
                verdict = Some(false);
                break;
            }
        }
        self.stages.verify = add(
            self.stages.verify,
            StageReport::since(began, verdict.is_some()),
        );
        (verdict == Some(true)).then_some(smoothed)
    }
}

/// Two runs of one stage: their times added, stopped if either stopped.
fn add(a: StageReport, b: StageReport) -> StageReport {
    let outcome = if a.outcome == StageOutcome::Stopped {
        a.outcome
    } else {
        b.outcome
    };
    StageReport {
        outcome,
        ms: a.ms + b.ms,
    }
}

impl Planner {
    /// The stages after the search: shortcut, relax, smooth and verify each improve a valid
    /// path and stop at the budget's deadline less the reserve for the result of the path
    /// they hold, which they keep; then the sprocket commands.
    pub(super) fn post_process(
        &self,
        raw: Vec<Segment>,
        checker: &CollisionChecker,
        request: &PlanRequest,
        budget: &Budget,
        stages: &mut Stages,
    ) -> Result<Vec<Segment>, PlanError> {
        let model = CostModel::new(&request.costs, checker);
        let shot = |deadline| ShotContext {
            arrival: crate::plan::hybrid::start_arrival(request),
            checker,
            radius: self.min_radius(),
            mode: request.mode,
            model: &model,
            deadline,
        };
        let deadline = |segs: &[Segment]| budget.improve_deadline(travel(segs));
        // The search's own chain is collision free by its checks: the first valid answer.
        let chain = merge(&raw);
        let mut best = chain.clone();
        let d = deadline(&best);
        if !past(d) {
            let began = Instant::now();
            let (segs, done) = shortcut(best, &shot(d), self.config.shortcut_attempts);
            stages.shortcut = StageReport::since(began, done);
            best = segs;
        }
        // The shots' joints are search poses at lattice headings: turn them where that
        // saves an S-bend (or any cost).
        let d = deadline(&best);
        if !past(d) {
            let mut anchors: Vec<Pose2> = raw.iter().map(|s| s.start).collect();
            anchors.extend(raw.last().map(|s| s.end()));
            let began = Instant::now();
            let (segs, done) = relax_joints(best, &anchors, &shot(d));
            stages.relax = StageReport::since(began, done);
            best = segs;
        }
        let mut smoothing = Smoothing {
            checker,
            model: &model,
            limits: self.smooth_limits,
            goal: Some(GoalSlack::new(request.goal, request.tolerance)),
            stages,
        };
        let smoothed = smoothing.run(&best, deadline(&best));
        // A curvature step the smoother could not remove (a shot hugging an obstacle): the
        // search's chain, smoothed, may do without.
        let segments = match smoothed {
            Some(s) if continuous(&s) => s,
            smoothed => {
                let alternative = smoothing
                    .run(&chain, deadline(&chain))
                    .filter(|a| smoothed.is_none() || continuous(a));
                alternative.or(smoothed).unwrap_or(best)
            }
        };
        // Sections meet in the middle of lines and arcs: one shape, one segment.
        let mut segments = merge(&segments);
        assign_commands(&mut segments, &self.model).map_err(|e| PlanError::Internal(e.into()))?;
        Ok(segments)
    }

    /// The result for `segments`, a path the planner did not search (such as the stopping
    /// path of [`PlanError::CannotStop`]) whose first segment starts at `request.start`:
    /// its dense poses and statistics, measured on `map` with `obstacles` as a plan's are,
    /// with no safety margin. Within `request.time_budget` (the point obstacles' overlay).
    pub fn describe(
        &self,
        map: &MapHandle,
        obstacles: Option<std::sync::Arc<crate::map::PointObstacles>>,
        request: &PlanRequest,
        segments: Vec<Segment>,
    ) -> Result<PlanResult, PlanError> {
        let budget = Budget::new(Instant::now(), request.time_budget);
        let request = self.normalise(request)?;
        self.check_map_size(map)?;
        let mut exact =
            CollisionChecker::new(map.clone(), self.footprint.clone()).with_slip(self.slip.clone());
        if let Some(overlay) = self.overlay(map, obstacles, &request, &budget)? {
            exact = exact.with_own_overlay(overlay);
        }
        let searched = Searched {
            raw: Vec::new(),
            expansions: 0,
            shots: 0,
        };
        let stages = Stages::default();
        Ok(self.assemble(
            map, &exact, &exact, &request, segments, searched, 0.0, &budget, stages,
        ))
    }

    /// The result: segments, dense poses and statistics.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn assemble(
        &self,
        map: &MapHandle,
        exact: &CollisionChecker,
        checker: &CollisionChecker,
        request: &PlanRequest,
        segments: Vec<Segment>,
        searched: Searched,
        margin: f64,
        budget: &Budget,
        stages: Stages,
    ) -> PlanResult {
        let res = map.grid().resolution();
        let placed: Vec<PathSegment> = segments
            .iter()
            .map(|s| PathSegment {
                start: s.start,
                shape: s.shape,
            })
            .collect();
        let samples = if segments.is_empty() {
            vec![PathSample {
                pose: request.start,
                segment: 0,
                travelled: 0.0,
                curvature: 0.0,
                direction: None,
            }]
        } else {
            sample_segments(&placed, res, res / self.footprint.circumscribed_radius())
        };
        let path_yaw: Vec<f64> = samples.iter().map(|p| p.pose.yaw).collect();
        let last = samples.len().saturating_sub(1);
        // The first and last poses are at rest, where there is no side slip: the request's
        // start, and the end within the goal tolerance.
        let poses: Vec<Pose2> = samples
            .iter()
            .enumerate()
            .map(|(k, p)| match p.direction {
                _ if k == 0 || k == last => p.pose,
                None => p.pose,
                Some(d) => Pose2::new(
                    p.pose.x,
                    p.pose.y,
                    wrap_angle(p.pose.yaw + self.slip.at(p.curvature, d.sign() as i8)),
                ),
            })
            .collect();
        let stats = PlanStats {
            planning_ms: 0.0,
            expansions: searched.expansions,
            shots: searched.shots,
            stages,
            reused: false,
            stopping: false,
            safety_margin: margin,
            // `0.0 +`: an empty f64 sum is -0.0, which prints as "-0.00".
            length: 0.0 + segments.iter().map(Segment::travel).sum::<f64>(),
            reverse_length: 0.0
                + segments
                    .iter()
                    .filter(|s| !s.is_pivot() && s.direction() < 0)
                    .map(|s| s.length())
                    .sum::<f64>(),
            cusps: cusps(&segments),
            pivot_angle: 0.0
                + segments
                    .iter()
                    .filter(|s| s.is_pivot())
                    .map(|s| s.length())
                    .sum::<f64>(),
            min_clearance: measures::min_clearance(exact, &poses),
            total_turning: measures::total_turning(&segments),
            bending_energy: measures::bending_energy(&segments),
            curvature_sign_changes: measures::sign_changes(&segments),
            max_curvature_jump: measures::max_curvature_jump(&segments),
            segments: segments.len(),
            cost: CostModel::new(&request.costs, checker).path(&segments, Arrival::REST),
        };
        // Timed last: the measures above are part of the answer.
        let stats = PlanStats {
            planning_ms: budget.elapsed_ms(),
            ..stats
        };
        PlanResult {
            segments,
            poses,
            path_yaw,
            stats,
        }
    }
}

//! The finishing steps of [`Planner::plan`]: shortcutting and smoothing the raw path, and
//! the result with its dense poses and statistics.

use super::Planner;
use crate::geometry::{wrap_angle, Pose2};
use crate::map::{CollisionChecker, MapHandle};
use crate::plan::cost::{Arrival, CostModel};
use crate::plan::error::PlanError;
use crate::plan::fine_sweep::fine_motion_free;
use crate::plan::measures;
use crate::plan::postprocess::{assign_sprockets, cusps, shortcut, ShotContext};
use crate::plan::relax::relax_joints;
use crate::plan::request::PlanRequest;
use crate::plan::result::{PlanResult, PlanStats};
use crate::plan::segment::{merge, sample_along, PathSample, Segment};
use crate::plan::smooth::smooth;
use std::time::Instant;

/// Largest curvature step (1/m) between drives in one direction that counts as continuous.
const STEP_TOLERANCE: f64 = 0.01;
impl Planner {
    /// Shortcuts the raw path, re-checks every segment and assigns sprocket commands.
    pub(super) fn post_process(
        &self,
        raw: Vec<Segment>,
        checker: &CollisionChecker,
        request: &PlanRequest,
        deadline: Option<Instant>,
    ) -> Result<Vec<Segment>, PlanError> {
        let model = CostModel::new(&request.costs, checker);
        let shot = ShotContext {
            checker,
            radius: self.min_radius(),
            mode: request.mode,
            model: &model,
        };
        let mut segments = shortcut(raw.clone(), &shot, self.config.shortcut_attempts, deadline);
        // The shots' joints are search poses at lattice headings: turn them where that
        // saves an S-bend (or any cost), within the same share of the budget.
        let mut anchors: Vec<Pose2> = raw.iter().map(|s| s.start).collect();
        anchors.extend(raw.last().map(|s| s.end()));
        segments = relax_joints(segments, &anchors, &shot, deadline);
        segments = smooth(&segments, checker, &model, self.smooth_limits);
        let free = |segs: &[Segment]| segs.iter().all(|s| fine_motion_free(checker, &s.motion()));
        let continuous = |segs: &[Segment]| measures::max_curvature_jump(segs) <= STEP_TOLERANCE;
        if !free(&segments) || !continuous(&segments) {
            // Never return an unchecked path, and avoid a curvature step the smoother could
            // not remove (a shot hugging an obstacle): the search's own (checked) chain,
            // smoothed, may do better; otherwise it is the fallback for an unchecked path.
            let raw = merge(&raw);
            let alternative = smooth(&raw, checker, &model, self.smooth_limits);
            let alternative_free = free(&alternative);
            if !free(&segments) || (alternative_free && continuous(&alternative)) {
                segments = if alternative_free { alternative } else { raw };
            }
        }
        assign_sprockets(&mut segments, &self.model).map_err(|e| PlanError::Internal(e.into()))?;
        Ok(segments)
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
        expansions: usize,
        shots: usize,
        margin: f64,
        started: Instant,
    ) -> PlanResult {
        let res = map.grid().resolution();
        let samples = if segments.is_empty() {
            vec![PathSample {
                pose: request.start,
                curvature: 0.0,
                direction: 0,
            }]
        } else {
            sample_along(&segments, res, res / self.footprint.circumscribed_radius())
        };
        let path_yaw: Vec<f64> = samples.iter().map(|p| p.pose.yaw).collect();
        let last = samples.len().saturating_sub(1);
        // The first and last poses are at rest, where there is no side slip: they are the
        // request's start and goal.
        let poses: Vec<Pose2> = samples
            .iter()
            .enumerate()
            .map(|(k, p)| match p.direction {
                _ if k == 0 || k == last => p.pose,
                0 => p.pose,
                d => Pose2::new(
                    p.pose.x,
                    p.pose.y,
                    wrap_angle(p.pose.yaw + self.slip.at(p.curvature, d)),
                ),
            })
            .collect();
        let stats = PlanStats {
            planning_ms: 0.0,
            expansions,
            shots,
            safety_margin: margin,
            // `0.0 +`: an empty f64 sum is -0.0, which prints as "-0.00".
            length: 0.0 + segments.iter().map(Segment::travel).sum::<f64>(),
            reverse_length: 0.0
                + segments
                    .iter()
                    .filter(|s| !s.is_pivot() && s.direction < 0)
                    .map(|s| s.length)
                    .sum::<f64>(),
            cusps: cusps(&segments),
            pivot_angle: 0.0
                + segments
                    .iter()
                    .filter(|s| s.is_pivot())
                    .map(|s| s.length)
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
            planning_ms: started.elapsed().as_secs_f64() * 1e3,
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

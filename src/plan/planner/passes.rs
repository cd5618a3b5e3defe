//! The search step of [`Planner::plan`]: hybrid A* in passes, and the raw segments it finds.

use super::Planner;
use crate::map::CollisionChecker;
use crate::plan::analytic::CurveKind;
use crate::plan::budget::Budget;
use crate::plan::error::{Approach, NoPathReason, PlanError};
use crate::plan::hybrid::HybridProblem;
use crate::plan::obstacle_heuristic::LazyDistance;
use crate::plan::request::{PlanMode, PlanRequest};
use crate::plan::search::{search, Outcome, Stop};
use crate::plan::segment::Segment;
use crate::plan::tight::FineMoves;
use std::time::Instant;

/// What the search hands to post-processing.
pub(super) struct Searched {
    pub raw: Vec<Segment>,
    pub expansions: usize,
    pub shots: usize,
}

impl Planner {
    /// Hybrid A* in passes: the lattice (fine only at tight spots), then, when that
    /// exhausts and the 2D relaxation leaves the goal reachable, the refining pass that
    /// checks every rejected move with the exact fine sweep. Returns the raw segments.
    pub(super) fn search(
        &self,
        checker: &CollisionChecker,
        distance: &mut LazyDistance,
        request: &PlanRequest,
        budget: &Budget,
        deadline: Option<Instant>,
    ) -> Result<Searched, PlanError> {
        let table = match request.mode {
            PlanMode::Forward => self.curve_table(CurveKind::Dubins),
            _ => self.curve_table(CurveKind::ReedsShepp),
        };
        let primitives = self.primitives(request.mode);
        let (w, h) = checker.map().grid().extent();
        let fine = FineMoves::new(
            primitives,
            request.mode,
            checker.map().grid().origin(),
            self.config.cell,
            self.config.yaw_bins,
            w.max(h),
        );
        let mut problem = HybridProblem::new(
            checker,
            primitives,
            table,
            distance,
            request,
            &fine,
            &self.config,
            self.min_radius(),
            deadline,
        );
        let start = problem.start();
        let mut outcome = search(&mut problem, start, self.config.heuristic_weight);
        if let Outcome::Exhausted {
            expansions,
            closest: Some(_),
        } = outcome
        {
            problem.next_pass(true, expansions);
            outcome = search(&mut problem, start, self.config.heuristic_weight);
        }
        let total = |n: usize| problem.spent + n;
        let (path, finished, expansions) = match outcome {
            Outcome::Found {
                path,
                finished,
                expansions,
            } => (path, finished, total(expansions)),
            Outcome::Exhausted {
                expansions,
                closest,
            } => {
                return Err(PlanError::NoValidPath {
                    expansions: total(expansions),
                    reason: if closest.is_none() {
                        NoPathReason::Unreachable2D
                    } else {
                        NoPathReason::SearchExhausted
                    },
                })
            }
            Outcome::Stopped {
                reason: Stop::Cancelled,
                expansions,
                ..
            } => {
                return Err(PlanError::Cancelled {
                    expansions: total(expansions),
                })
            }
            Outcome::Stopped {
                reason: Stop::Budget,
                expansions,
                closest,
            } => {
                return Err(PlanError::Timeout {
                    elapsed_ms: budget.elapsed_ms(),
                    expansions: total(expansions),
                    closest: closest.map(|s| Approach {
                        pose: s.pose,
                        distance: s.pose.position().distance(request.goal.position()),
                    }),
                })
            }
        };
        // Rebuild the exact geometry of the move chain, then the analytic tail.
        let mut raw: Vec<Segment> = path
            .windows(2)
            .filter_map(|w| {
                problem.step(w[0].0.pose, w[1].1.expect("non-start nodes have actions"))
            })
            .collect();
        if finished {
            raw.append(&mut problem.tail);
        }
        Ok(Searched {
            raw,
            expansions,
            shots: problem.shots,
        })
    }
}

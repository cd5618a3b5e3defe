//! The one budget of a plan and the report of its stages.
//!
//! A plan runs its stages in order: **prepare** (the map's distance transform and row bits,
//! when not done yet), **search** (hybrid A*, analytic expansion included), **shortcut**,
//! **relax**, **smooth**, **verify**, then the result (dense poses and measures). Every stage
//! is handed its deadline by one [`Budget`]:
//!
//! - the search stops at the deadline less the result's reserve (see [`Budget::reserve`]),
//!   capped at a tenth of the budget, so a timeout never comes before 0.9 x the budget;
//! - the stages after it are anytime: each improves a valid path and stops at the deadline
//!   less the reserve of the path it holds, keeping the best it has; the answer is the path
//!   the search found, improved as far as time allowed, never a timeout.
//!
//! The reserve is what building the result of a path of a given length takes (sampling the
//! dense poses, the exact minimum clearance and the other measures), with room to spare, so
//! an answer comes within the budget and about a millisecond; `trackplan bench` reports
//! each answer's time and which stages ran.

use serde::Serialize;
use std::time::{Duration, Instant};

/// The reserve for building the result: a fixed part (s) ...
const RESERVE_FIXED: f64 = crate::plan::tuning::TUNING.reserve_fixed;

/// ... and a part per metre of path (s/m).
const RESERVE_PER_METRE: f64 = crate::plan::tuning::TUNING.reserve_per_metre;

/// The search's reserve is at most this fraction of the budget.
const SEARCH_RESERVE_CAP: f64 = crate::plan::tuning::TUNING.search_reserve_cap;

/// The time a plan may take, from when it started.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Budget {
    started: Instant,
    limit: Duration,
}

impl Budget {
    /// A budget of `limit` from `started`.
    pub(crate) fn new(started: Instant, limit: Duration) -> Self {
        Self { started, limit }
    }

    /// Time spent so far (ms).
    pub(crate) fn elapsed_ms(&self) -> f64 {
        self.started.elapsed().as_secs_f64() * 1e3
    }

    /// When the whole budget is spent (`None` when that is past any representable instant).
    pub(crate) fn deadline(&self) -> Option<Instant> {
        self.started.checked_add(self.limit)
    }

    /// The deadline less `reserve` (never before the start).
    pub(crate) fn until(&self, reserve: Duration) -> Option<Instant> {
        self.started.checked_add(self.limit.saturating_sub(reserve))
    }

    /// Where the search stops for a path of about `metres` (m): the deadline less its
    /// result's reserve, at most a tenth of the budget.
    pub(crate) fn search_deadline(&self, metres: f64) -> Option<Instant> {
        let cap = self.limit.mul_f64(SEARCH_RESERVE_CAP);
        self.until(Self::reserve(metres).min(cap))
    }

    /// Where an improving stage stops when it holds a path of `metres` (m).
    pub(crate) fn improve_deadline(&self, metres: f64) -> Option<Instant> {
        self.until(Self::reserve(metres))
    }

    /// The time set aside to build the result of a path of `metres` (m).
    pub(crate) fn reserve(metres: f64) -> Duration {
        let metres = if metres.is_finite() {
            metres.max(0.0)
        } else {
            0.0
        };
        Duration::from_secs_f64(RESERVE_FIXED + RESERVE_PER_METRE * metres)
    }
}

/// True once `deadline` has passed.
pub(crate) fn past(deadline: Option<Instant>) -> bool {
    deadline.is_some_and(|d| Instant::now() >= d)
}

/// How a stage ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StageOutcome {
    /// Not run: nothing to do, or no time left when its turn came.
    #[default]
    Skipped,
    /// Ran to completion.
    Done,
    /// Stopped at its deadline; its result so far is used.
    Stopped,
}

/// One stage's time and outcome.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StageReport {
    /// How it ended.
    pub outcome: StageOutcome,
    /// Wall-clock time it took (ms).
    pub ms: f64,
}

impl StageReport {
    /// A stage that began at `began` and ended now, complete or not.
    pub(crate) fn since(began: Instant, complete: bool) -> Self {
        Self {
            outcome: if complete {
                StageOutcome::Done
            } else {
                StageOutcome::Stopped
            },
            ms: began.elapsed().as_secs_f64() * 1e3,
        }
    }
}

/// The pipeline's stages, in order, as they ran for one plan.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Stages {
    /// The map's distance transform and row bits (skipped when prepared already).
    pub prepare: StageReport,
    /// Checking whether the previous plan's rest still serves (skipped without one); when
    /// it does, the stages after it are skipped.
    pub reuse: StageReport,
    /// Hybrid A* with analytic expansion.
    pub search: StageReport,
    /// Replacing sub-paths by cheaper analytic shots.
    pub shortcut: StageReport,
    /// Turning the shots' joints where that saves cost.
    pub relax: StageReport,
    /// Curvature-continuous runs.
    pub smooth: StageReport,
    /// The fine swept check of the smoothed path.
    pub verify: StageReport,
}

impl Stages {
    /// The stages with their names, in order.
    pub fn named(&self) -> [(&'static str, StageReport); 7] {
        [
            ("prepare", self.prepare),
            ("reuse", self.reuse),
            ("search", self.search),
            ("shortcut", self.shortcut),
            ("relax", self.relax),
            ("smooth", self.smooth),
            ("verify", self.verify),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_search_reserve_is_capped_at_a_tenth_of_the_budget() {
        let t = Instant::now();
        let budget = Budget::new(t, Duration::from_millis(5));
        // 2000 m would reserve 8.3 ms; the search still gets 4.5 ms.
        let stop = budget.search_deadline(2000.0).unwrap();
        assert_eq!(stop - t, Duration::from_micros(4500));
        // A short path reserves less than the cap.
        let stop = budget.search_deadline(10.0).unwrap();
        assert_eq!(stop - t, Duration::from_millis(5) - Budget::reserve(10.0));
        // Improving stages get the deadline less the whole reserve, never before the start.
        assert_eq!(budget.improve_deadline(2000.0).unwrap(), t);
        assert_eq!(Budget::reserve(f64::NAN), Budget::reserve(0.0));
    }
}

//! What a successful plan returns.

use super::budget::Stages;
use super::segment::Segment;
use crate::geometry::Pose2;
use serde::Serialize;

/// Numbers about a plan.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PlanStats {
    /// Wall-clock planning time (ms).
    pub planning_ms: f64,
    /// Search expansions.
    pub expansions: usize,
    /// Analytic shots tried during the search.
    pub shots: usize,
    /// How each pipeline stage ran: its time and whether it completed, stopped at the
    /// deadline (its result so far used) or was skipped.
    pub stages: Stages,
    /// True when the plan is the rest of the request's previous plan
    /// ([`crate::plan::PlanRequest::previous`]), found without a search.
    pub reused: bool,
    /// True when the plan is a stopping path, not a way to the goal: the vehicle was moving,
    /// every way on collides before it can stop, and the request asked for the best stopping
    /// path ([`crate::plan::PlanRequest::stop_when_blocked`]). It ends at rest short of the
    /// goal.
    pub stopping: bool,
    /// Distance driven by the body origin (m).
    pub length: f64,
    /// Of which in reverse (m).
    pub reverse_length: f64,
    /// Direction switches between forward and reverse.
    pub cusps: usize,
    /// Total heading change pivoted in place (rad).
    pub pivot_angle: f64,
    /// Smallest footprint clearance along the path (m): the exact distance from the real
    /// footprint (at its body heading, side slip included) to the nearest obstacle, over the
    /// dense poses in [`PlanResult::poses`].
    pub min_clearance: f64,
    /// Total absolute turning (rad): `integral of |kappa| ds` over drives plus every pivot's
    /// angle.
    pub total_turning: f64,
    /// Bending energy `integral of kappa² ds` over drives (1/m).
    pub bending_energy: f64,
    /// How often the drives' curvature changes sign (values within 1e-3 1/m of zero are
    /// skipped), over the whole path.
    pub curvature_sign_changes: usize,
    /// Largest jump of curvature (1/m) between consecutive drives in the same direction with
    /// no pivot between (0 for a curvature-continuous path).
    pub max_curvature_jump: f64,
    /// Number of segments.
    pub segments: usize,
    /// Safety margin the plan keeps (m): the request's, reduced to the start and goal
    /// clearance when they have less.
    pub safety_margin: f64,
    /// Path cost under the request's costs (m).
    pub cost: f64,
}

/// A collision-free path from start to goal.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct PlanResult {
    /// Maximal segments of constant command, in order.
    pub segments: Vec<Segment>,
    /// Poses along the path, at most one map cell (and a small heading step) apart. `yaw` is
    /// the *body* heading: the path heading plus the side slip the turning model predicts at
    /// the planned speed (what the footprint is checked at); the first and last poses, at
    /// rest, have none.
    pub poses: Vec<Pose2>,
    /// The path heading at each of [`PlanResult::poses`] (rad): the body heading the geometry
    /// has without side slip (the direction of travel forward, its opposite in reverse).
    pub path_yaw: Vec<f64>,
    /// Statistics.
    pub stats: PlanStats,
}

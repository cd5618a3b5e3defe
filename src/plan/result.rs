//! What a successful plan returns.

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
    /// Distance driven by the body origin (m).
    pub length: f64,
    /// Of which in reverse (m).
    pub reverse_length: f64,
    /// Direction switches between forward and reverse.
    pub cusps: usize,
    /// Total heading change pivoted in place (rad).
    pub pivot_angle: f64,
    /// Smallest footprint clearance along the path (m): the smallest lower-bound clearance
    /// of the real footprint over poses sampled every half cell of corner travel.
    pub min_clearance: f64,
    /// Safety margin the plan keeps (m): the request's, reduced to the start and goal
    /// clearance when they have less.
    pub safety_margin: f64,
    /// Path cost under the request's costs (m).
    pub cost: f64,
}

/// A collision-free path from start to goal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanResult {
    /// Maximal segments of constant command, in order.
    pub segments: Vec<Segment>,
    /// Poses along the path, at most one map cell (and a small heading step) apart.
    pub poses: Vec<Pose2>,
    /// Statistics.
    pub stats: PlanStats,
}

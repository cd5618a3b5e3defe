//! Why a plan failed. Names follow Nav2's planner error codes so fleet software can map them.

use thiserror::Error;

/// A planning failure.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The request itself is malformed (NaN, non-positive tolerance, ...).
    #[error("invalid request: {0}")]
    InvalidRequest(String),
    /// The start position is not on the map.
    #[error("start ({x:.3}, {y:.3}) is outside the map")]
    StartOutsideMap {
        /// Start x (m).
        x: f64,
        /// Start y (m).
        y: f64,
    },
    /// The goal position is not on the map.
    #[error("goal ({x:.3}, {y:.3}) is outside the map")]
    GoalOutsideMap {
        /// Goal x (m).
        x: f64,
        /// Goal y (m).
        y: f64,
    },
    /// The footprint at the start pose collides.
    #[error("start pose ({x:.3}, {y:.3}, {yaw:.3}) is in collision")]
    StartOccupied {
        /// Start x (m).
        x: f64,
        /// Start y (m).
        y: f64,
        /// Start yaw (rad).
        yaw: f64,
    },
    /// The footprint at the goal pose collides (with any heading when the yaw is free).
    #[error("goal pose ({x:.3}, {y:.3}, {yaw:.3}) is in collision")]
    GoalOccupied {
        /// Goal x (m).
        x: f64,
        /// Goal y (m).
        y: f64,
        /// Goal yaw (rad).
        yaw: f64,
    },
    /// The search space was exhausted without reaching the goal.
    #[error(
        "no valid path: the search exhausted {expansions} expansions without reaching the goal"
    )]
    NoValidPath {
        /// Expansions made.
        expansions: usize,
    },
    /// The time or expansion budget ran out first.
    #[error("timed out after {elapsed_ms:.1} ms and {expansions} expansions")]
    Timeout {
        /// Time spent (ms).
        elapsed_ms: f64,
        /// Expansions made.
        expansions: usize,
    },
    /// The caller's cancellation flag was set.
    #[error("cancelled after {expansions} expansions")]
    Cancelled {
        /// Expansions made.
        expansions: usize,
    },
}

impl PlanError {
    /// A stable snake-case code for JSON and gRPC mapping.
    pub fn code(&self) -> &'static str {
        match self {
            PlanError::InvalidRequest(_) => "invalid_request",
            PlanError::StartOutsideMap { .. } => "start_outside_map",
            PlanError::GoalOutsideMap { .. } => "goal_outside_map",
            PlanError::StartOccupied { .. } => "start_occupied",
            PlanError::GoalOccupied { .. } => "goal_occupied",
            PlanError::NoValidPath { .. } => "no_valid_path",
            PlanError::Timeout { .. } => "timeout",
            PlanError::Cancelled { .. } => "cancelled",
        }
    }
}

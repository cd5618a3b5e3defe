//! Why a plan failed. Names follow Nav2's planner error codes so fleet software can map them.

use crate::geometry::Pose2;
use std::fmt;
use thiserror::Error;

/// Why a request has no path: which proof the planner has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoPathReason {
    /// The 2D relaxation has no route: the inscribed disc cannot get from the start to the
    /// goal through cells where it may fit, so no footprint pose can either (no search ran).
    Unreachable2D,
    /// The search exhausted every state it could reach at its finest resolution: the lattice
    /// with the exact fine sweeps everywhere and the fine lattice and fine motions at tight
    /// spots.
    SearchExhausted,
}

impl fmt::Display for NoPathReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NoPathReason::Unreachable2D => {
                "the 2D relaxation proves the goal unreachable (no room for the inscribed disc)"
            }
            NoPathReason::SearchExhausted => {
                "the search exhausted every reachable state at its finest resolution"
            }
        })
    }
}

/// The best partial result of a failed search: the expanded pose closest to the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// The pose (world frame) of the expanded state with the lowest heuristic.
    pub pose: Pose2,
    /// Its straight-line distance to the goal position (m).
    pub distance: f64,
}

/// ", closest approach ..." for a timeout message, or nothing.
fn closest_text(closest: &Option<Approach>) -> String {
    match closest {
        Some(a) => format!(
            "; closest approach {:.3} m from the goal at ({:.3}, {:.3}, {:.3})",
            a.distance, a.pose.x, a.pose.y, a.pose.yaw
        ),
        None => String::new(),
    }
}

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
    /// There is no path, and the planner knows why (`reason`).
    #[error("no valid path: {reason} ({expansions} expansions)")]
    NoValidPath {
        /// Expansions made.
        expansions: usize,
        /// Which proof: the 2D relaxation, or an exhausted search at the finest resolution.
        reason: NoPathReason,
    },
    /// The time or expansion budget ran out first; a path may still exist.
    #[error(
        "timed out after {elapsed_ms:.1} ms and {expansions} expansions{}",
        closest_text(.closest)
    )]
    Timeout {
        /// Time spent (ms).
        elapsed_ms: f64,
        /// Expansions made.
        expansions: usize,
        /// The closest approach to the goal, when the search expanded anything.
        closest: Option<Approach>,
    },
    /// The caller's cancellation flag was set.
    #[error("cancelled after {expansions} expansions")]
    Cancelled {
        /// Expansions made.
        expansions: usize,
    },
    /// The planner failed on a valid request: a bug, not the caller's fault.
    #[error("internal planner failure: {0}")]
    Internal(#[from] InternalError),
}

/// What failed inside the planner.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InternalError {
    /// The turning model refused a command for a segment the search produced.
    #[error("the turning model refused a planned segment: {0}")]
    Model(#[from] crate::model::ModelError),
    /// The footprint grown by the safety margin was refused.
    #[error("the footprint grown by the safety margin was refused: {0}")]
    Footprint(#[from] crate::map::FootprintError),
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
            PlanError::Internal(_) => "internal",
        }
    }
}

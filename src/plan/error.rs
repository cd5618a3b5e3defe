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
    /// The request itself is malformed (NaN, non-positive tolerance, ...): which field, its
    /// value and what is allowed.
    #[error("invalid request: {0}")]
    InvalidRequest(#[from] RequestError),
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
    /// The vehicle is moving and every way of continuing its motion collides before it can
    /// stop: an obstacle is closer than the stopping distance. `stopping` is the best
    /// stopping path there is (the candidate that stays free longest), for the caller to
    /// time and brake along.
    #[error(
        "cannot stop in time: from {speed:.3} m/s the vehicle needs {stopping_distance:.3} m \
         and every way on collides within {free_distance:.3} m"
    )]
    CannotStop {
        /// Start speed (m/s, signed).
        speed: f64,
        /// Length of the shortest lead-in that stops (m).
        stopping_distance: f64,
        /// How far the best stopping path stays free (m).
        free_distance: f64,
        /// The best stopping path: a clothoid and an arc or line from the start.
        stopping: Vec<super::segment::Segment>,
    },
    /// The planner failed on a valid request: a bug, not the caller's fault.
    #[error("internal planner failure: {0}")]
    Internal(#[from] InternalError),
}

pub(crate) use super::limits::{MAX_POSITION_TOLERANCE, MAX_SAFETY_MARGIN};

/// Lattice cells per map side the search keys can address: a map side must be shorter than
/// this many [`crate::plan::PlannerConfig::cell`]s.
pub(crate) const MAX_LATTICE_CELLS: u32 = 1 << 21;

/// A plan request (or the map it is planned on) the planner refuses: which field, its value
/// and what is allowed. See [`crate::plan::PlanRequest::validate`].
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum RequestError {
    /// A start coordinate is NaN or infinite.
    #[error(
        "`start` = ({x}, {y}, {yaw}) is not a finite pose: x, y (m) and yaw (rad) must all \
         be finite"
    )]
    NonFiniteStart {
        /// Start x (m).
        x: f64,
        /// Start y (m).
        y: f64,
        /// Start yaw (rad).
        yaw: f64,
    },
    /// A goal coordinate is NaN or infinite.
    #[error(
        "`goal` = ({x}, {y}, {yaw}) is not a finite pose: x, y (m) and yaw (rad) must all \
         be finite"
    )]
    NonFiniteGoal {
        /// Goal x (m).
        x: f64,
        /// Goal y (m).
        y: f64,
        /// Goal yaw (rad).
        yaw: f64,
    },
    /// A start or goal coordinate or yaw is beyond [`crate::plan::limits`].
    #[error(
        "`{field}` = ({x}, {y}, {yaw}) is out of range: x and y must be within ±{:e} m and yaw \
         within ±{:e} rad",
        super::limits::MAX_POSE_COORDINATE,
        super::limits::MAX_YAW
    )]
    PoseOutOfRange {
        /// `start` or `goal`.
        field: &'static str,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
        /// yaw (rad).
        yaw: f64,
    },
    /// The position tolerance is not a positive number of metres.
    #[error(
        "`tolerance.position` = {value} m is out of range: must be finite, > 0 and at most \
         {MAX_POSITION_TOLERANCE} m"
    )]
    PositionTolerance {
        /// The refused tolerance (m).
        value: f64,
    },
    /// The yaw tolerance is not a positive number of radians.
    #[error(
        "`tolerance.yaw` = {value} rad is out of range: must be finite and > 0 rad \
         (None accepts any heading)"
    )]
    YawTolerance {
        /// The refused tolerance (rad).
        value: f64,
    },
    /// The start state is not one the vehicle can be in for this request.
    #[error("`start_state` = {speed} m/s on curvature {curvature} 1/m is refused: {reason}")]
    StartState {
        /// Signed speed (m/s).
        speed: f64,
        /// Curvature (1/m).
        curvature: f64,
        /// Why.
        reason: &'static str,
    },
    /// The previous plan given to continue is not a plan.
    #[error("`previous` segment {index} is refused: {reason}")]
    Previous {
        /// The segment at fault (0-based; the count for a plan too long).
        index: usize,
        /// Why.
        reason: &'static str,
    },
    /// A cost is out of its range.
    #[error("`costs.{field}` = {value} is out of range: must be {allowed}")]
    Cost {
        /// The [`crate::plan::Costs`] field.
        field: &'static str,
        /// The refused value (in the field's unit).
        value: f64,
        /// What the field allows.
        allowed: &'static str,
    },
    /// The safety margin is negative, too large or not a number.
    #[error(
        "`safety_margin` = {value} m is out of range: must be finite, 0 to {MAX_SAFETY_MARGIN} m"
    )]
    SafetyMargin {
        /// The refused margin (m).
        value: f64,
    },
    /// The time budget is zero.
    #[error("`time_budget` = 0 s is out of range: must be positive")]
    ZeroTimeBudget,
    /// The expansion budget is zero.
    #[error("`max_expansions` = 0 is out of range: must be at least 1")]
    ZeroExpansions,
    /// The map has more lattice cells per side than the search keys address.
    #[error(
        "the map ({width} m x {height} m) is too large for lattice cells of {cell} m: each side \
         must be shorter than {MAX_LATTICE_CELLS} cells = {max_side} m"
    )]
    MapTooLarge {
        /// Map width (m).
        width: f64,
        /// Map height (m).
        height: f64,
        /// The planner's lattice cell (m).
        cell: f64,
        /// The longest side allowed with this cell (m).
        max_side: f64,
    },
}

impl RequestError {
    /// The [`crate::plan::PlanRequest`] field at fault (`tolerance.yaw`, `costs.cusp_penalty`,
    /// ...), or `None` for the map.
    pub fn field(&self) -> Option<String> {
        Some(match self {
            RequestError::NonFiniteStart { .. } => "start".into(),
            RequestError::NonFiniteGoal { .. } => "goal".into(),
            RequestError::PoseOutOfRange { field, .. } => (*field).into(),
            RequestError::PositionTolerance { .. } => "tolerance.position".into(),
            RequestError::YawTolerance { .. } => "tolerance.yaw".into(),
            RequestError::Cost { field, .. } => format!("costs.{field}"),
            RequestError::SafetyMargin { .. } => "safety_margin".into(),
            RequestError::ZeroTimeBudget => "time_budget".into(),
            RequestError::ZeroExpansions => "max_expansions".into(),
            RequestError::StartState { .. } => "start_state".into(),
            RequestError::Previous { .. } => "previous".into(),
            RequestError::MapTooLarge { .. } => return None,
        })
    }
}

/// A configuration refused: planner tunables ([`crate::plan::PlannerConfig::validate`]) or the
/// service's settings (`trackplan::service::ServiceConfig`, its TOML file and flags). One type,
/// so the library, the service and the CLI name a bad setting the same way.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A real-valued field out of range.
    #[error("`{field}` = {value} is out of range: must be {allowed}")]
    Number {
        /// The field (the config's key or struct field).
        field: &'static str,
        /// The refused value (in the field's unit).
        value: f64,
        /// What the field allows.
        allowed: &'static str,
    },
    /// A count out of range.
    #[error("`{field}` = {value} is out of range: must be {allowed}")]
    Count {
        /// The field (the config's key or struct field).
        field: &'static str,
        /// The refused value.
        value: u64,
        /// What the field allows.
        allowed: &'static str,
    },
    /// A pivot step outside 1 to half a turn of yaw bins.
    #[error(
        "`pivot_bins` = {bins:?} is out of range: each must be 1 to yaw_bins / 2 = {} \
         (yaw_bins = {yaw_bins})",
        yaw_bins / 2
    )]
    PivotBins {
        /// The refused pivot steps (yaw bins).
        bins: [usize; 2],
        /// The config's heading bins.
        yaw_bins: usize,
    },
    /// A config file could not be read.
    #[error("cannot read config {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// A config file is not valid TOML for its settings.
    #[error("config {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What is wrong, with its line.
        message: String,
    },
}

impl ConfigError {
    /// The field at fault, or `None` when the file as a whole was refused.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            ConfigError::Number { field, .. } | ConfigError::Count { field, .. } => Some(field),
            ConfigError::PivotBins { .. } => Some("pivot_bins"),
            ConfigError::Io { .. } | ConfigError::Parse { .. } => None,
        }
    }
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
    /// Obstacle points made by the caller's own code (a replan's) were refused.
    #[error("obstacle points were refused: {0}")]
    Obstacles(#[from] crate::map::ObstacleError),
}

impl PlanError {
    /// Every [`Self::code`], in the order of the variants.
    pub const CODES: [&'static str; 10] = [
        "invalid_request",
        "start_outside_map",
        "goal_outside_map",
        "start_occupied",
        "goal_occupied",
        "no_valid_path",
        "timeout",
        "cancelled",
        "cannot_stop",
        "internal",
    ];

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
            PlanError::CannotStop { .. } => "cannot_stop",
            PlanError::Internal(_) => "internal",
        }
    }
}

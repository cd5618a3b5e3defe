//! Hybrid A* over turning-model arcs.
//!
//! - [`planner`]: the entry point, [`Planner::plan`].
//! - [`request`], [`error`], [`result`], [`segment`]: what goes in and comes out.
//! - [`cost`]: the one cost model (length, reverse, cusps, pivots, bending, clearance).
//! - [`search`]: the A* core, generic over the problem.
//! - [`hybrid`]: the hybrid-A* problem (lattice, successors, heuristic, analytic finish).
//! - [`primitives`]: motion primitives from the turning model.
//! - [`tight`], [`fine_sweep`]: the fallback at tight spots (fine lattice, fine motions,
//!   stand-in goal targets) and its exact fine swept check.
//! - [`obstacle_heuristic`]: the 2D obstacle-aware distance, cached per map and goal.
//! - [`analytic`], [`shots`]: Dubins, Reeds–Shepp and pivot shots.
//! - [`postprocess`]: shortcutting, sprocket commands, statistics.
//! - [`smooth`]: curvature-continuous runs (clothoid transitions), tiny pieces removed.
//! - [`measures`]: turning, bending, curvature sign changes and jumps, exact clearance.
//! - [`lower_bound`]: the any-angle 2D reference length the benchmark compares against.

pub mod analytic;
pub mod cost;
pub mod error;
pub mod fine_sweep;
pub mod hybrid;
pub mod lower_bound;
pub mod measures;
pub mod obstacle_heuristic;
pub mod planner;
pub mod postprocess;
pub mod primitives;
pub mod request;
pub mod result;
pub mod search;
pub mod segment;
pub mod shots;
pub mod smooth;
pub mod tight;

pub use error::{Approach, ConfigError, InternalError, NoPathReason, PlanError, RequestError};
pub use planner::{Planner, PlannerError};
pub use request::{Costs, GoalTolerance, PlanMode, PlanRequest, PlannerConfig, UnknownMode};
pub use result::{PlanResult, PlanStats};
pub use segment::{Segment, SegmentKind};

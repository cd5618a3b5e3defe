//! Hybrid A* over turning-model arcs.
//!
//! - `planner.rs`: the entry point, [`Planner::plan`], with its caches; `planner/passes.rs`
//!   (the search passes) and `planner/finish.rs` (shortcut, smoothing, the result).
//! - `request.rs`, `error.rs`, `result.rs`, [`segment`]: what goes in ([`PlanRequest`],
//!   [`PlannerConfig`]) and comes out ([`PlanResult`], [`PlanError`], [`Segment`]).
//! - `cost.rs`: the one cost model (length, reverse, cusps, pivots, bending, turn changes,
//!   clearance).
//! - `lead_in.rs`: how a plan from a moving start begins (continuing the motion until the
//!   vehicle could stop).
//! - `search.rs`: the A* core, generic over the problem.
//! - `hybrid.rs`: the hybrid-A* problem (lattice, successors, heuristic, analytic finish).
//! - [`primitives`]: motion primitives from the turning model.
//! - `tight.rs`: the fallback at tight spots (fine lattice, fine motions,
//!   stand-in goal targets); the fine swept check itself is the map's `motion_free_fine`.
//! - [`obstacle_heuristic`]: the 2D obstacle-aware distance, cached per map and goal.
//! - [`analytic`], [`shots`]: Dubins, Reeds–Shepp and pivot shots.
//! - `postprocess.rs`: shortcutting, sprocket commands, statistics.
//! - `smooth.rs`: curvature-continuous runs (clothoid transitions), tiny pieces removed.
//! - [`measures`]: turning, bending, curvature sign changes and jumps, exact clearance.
//!
//! The modules linked above are public; those named by file are internal. Of the public
//! ones, all but [`segment`] are advanced API (see each module).

pub mod analytic;
pub(crate) mod budget;
pub(crate) mod cost;
pub(crate) mod error;
pub(crate) mod hybrid;
pub(crate) mod lead_in;
pub mod limits;
pub mod measures;
pub mod obstacle_heuristic;
pub(crate) mod planner;
pub(crate) mod postprocess;
pub mod primitives;
pub(crate) mod relax;
pub(crate) mod request;
pub(crate) mod result;
pub(crate) mod search;
pub mod segment;
pub mod shots;
pub(crate) mod smooth;
pub(crate) mod tight;
pub mod tuning;
pub(crate) mod turns;

pub use budget::{StageOutcome, StageReport, Stages};
pub use error::{Approach, ConfigError, InternalError, NoPathReason, PlanError, RequestError};
pub use planner::{Planner, PlannerError};
pub use request::{
    Costs, GoalTolerance, PlanMode, PlanRequest, PlannerConfig, UnknownMode, MAX_PREVIOUS_SEGMENTS,
};
pub use result::{PlanResult, PlanStats};
pub use segment::{Segment, SegmentKind};
pub use tuning::{Tuning, TUNING};

/// Maps the planner's unit tests share.
#[cfg(test)]
pub(crate) mod fixtures {
    use crate::geometry::Pose2;
    use crate::map::{Cell, CollisionChecker, Footprint, MapHandle, MapLimits, OccupancyGrid};

    /// An open 20 m x 20 m map of 0.1 m cells, checked with a 0.8 m x 0.6 m footprint.
    pub(crate) fn open_checker() -> CollisionChecker {
        let g = OccupancyGrid::filled(
            200,
            200,
            0.1,
            Pose2::default(),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap();
        CollisionChecker::new(MapHandle::new(g), Footprint::new(0.8, 0.6).unwrap())
    }
}

//! Analytic curves for the planner's analytic expansion and heuristic: Dubins (forward only)
//! and Reeds–Shepp (forward and reverse) shortest paths on circles of one turning radius, and
//! an obstacle-free distance table built from them.
//!
//! - [`path`]: the shared path type ([`AnalyticPath`], [`CurveSegment`], [`Steering`]) and the
//!   sign conventions for reverse driving and curvature.
//! - [`dubins`]: the six Dubins words.
//! - [`reeds_shepp`]: the 48 Reeds–Shepp words.
//! - [`table`]: [`CurveDistanceTable`], a precomputed shortest-length lookup.

pub mod dubins;
pub mod path;
pub mod reeds_shepp;
pub mod table;

pub use dubins::{dubins_all, dubins_shortest, dubins_word, DubinsWord};
pub use path::{AnalyticPath, CurveSegment, Steering, WordName, MAX_SEGMENTS};
pub use reeds_shepp::{reeds_shepp_all, reeds_shepp_shortest};
pub use table::{CurveDistanceTable, CurveKind, TableConfig};

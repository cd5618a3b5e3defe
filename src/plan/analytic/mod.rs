//! Analytic curves for the planner's analytic expansion and heuristic: Dubins (forward only)
//! and Reeds–Shepp (forward and reverse) shortest paths on circles of one turning radius, and
//! an obstacle-free distance table built from them.
//!
//! - `path.rs`: the shared path type ([`AnalyticPath`], [`CurveSegment`], [`Steering`]) and
//!   the sign conventions for reverse driving and curvature.
//! - `dubins.rs`: the six Dubins words ([`dubins_shortest`], [`dubins_all`]).
//! - `reeds_shepp.rs`: the 48 Reeds–Shepp words ([`reeds_shepp_shortest`],
//!   [`reeds_shepp_all`]).
//! - `table.rs`: [`CurveDistanceTable`], a precomputed shortest-length lookup.
//!
//! **Advanced API.** The planner uses these curves for its shots and heuristic; they are
//! public for the tests that check them against brute force and for the benchmarks. Plan with
//! [`crate::Planner`].

pub(crate) mod dubins;
pub(crate) mod path;
pub(crate) mod reeds_shepp;
pub(crate) mod table;

pub use dubins::{dubins_all, dubins_shortest, dubins_word, DubinsWord};
pub use path::{AnalyticPath, CurveSegment, Steering, WordName, MAX_SEGMENTS};
pub use reeds_shepp::{reeds_shepp_all, reeds_shepp_shortest};
pub use table::{CurveDistanceTable, CurveKind, TableConfig};

//! Occupancy grids, map formats, clearance and footprint collision checks.
//!
//! - `grid.rs`: the grid itself ([`OccupancyGrid`], [`Cell`]), its limits ([`MapLimits`]) and
//!   its version hash.
//! - `load.rs`: the one entry point, [`load_map`] with [`LoadOptions`], over the formats in
//!   [`ros`] (YAML through `yaml.rs`, images through [`raster`]) and [`movingai`].
//! - [`filters`]: Nav2 costmap-filter masks: keepout merged into their map's cells and
//!   costs, speed limits held as the grid's [`SpeedMask`] (`speed.rs`).
//! - `registry.rs`: every map under a directory, by id and version ([`MapRegistry`]).
//! - `distance_field.rs` (the distance transform, [`ClearanceField`]), `rows.rs` (the blocked
//!   cell bits, [`BlockedRows`]): per-map derived fields, cached in a [`MapHandle`].
//! - The one collision and clearance API, [`CollisionChecker`], over [`Footprint`] and
//!   [`PointObstacles`] (rasterised per request into a [`PointOverlay`]): `collision.rs` (pose tests and clearance bounds), `exact_clearance.rs`
//!   (exact distances), `motion.rs` (the swept check of a start pose and a
//!   [`crate::geometry::Shape`]) and `fine_sweep.rs` (its fine mode for tight spots).
//!
//! Imports `geometry` and `model`, never `plan`.

pub(crate) mod collision;
pub(crate) mod distance_field;
pub(crate) mod error;
pub(crate) mod exact_clearance;
pub mod filters;
pub(crate) mod fine_sweep;
pub(crate) mod footprint;
pub(crate) mod grid;
pub(crate) mod guarantee;
pub(crate) mod handle;
pub(crate) mod load;
pub(crate) mod motion;
pub mod movingai;
pub(crate) mod obstacles;
pub(crate) mod overlay;
pub mod raster;
pub(crate) mod registry;
pub mod ros;
pub(crate) mod rows;
pub(crate) mod slip;
pub mod speed;
pub(crate) mod text;
pub(crate) mod yaml;

pub use collision::{CollisionChecker, POINT_REACH_EXTRA};
pub use distance_field::ClearanceField;
pub use error::MapError;
pub use footprint::{CoverDisc, Footprint, FootprintError};
pub use grid::{
    Cell, MapLimits, OccupancyGrid, MAX_COORDINATE, MAX_COST, MAX_RESOLUTION, MIN_RESOLUTION,
    NEIGHBOURS_8,
};
pub use guarantee::{Estimate, Exact, LowerBound};
pub use handle::MapHandle;
pub(crate) use handle::WeakMapHandle;
pub use load::{load_map, LoadOptions};
pub(crate) use motion::SweepStart;
pub use motion::DEFAULT_SWEEP_STEP;
pub use obstacles::{ObstacleError, PointObstacles};
pub use overlay::PointOverlay;
pub use registry::{MapRegistry, DEFAULT_MAP_DIR};
pub use rows::BlockedRows;
pub use slip::SlipCurve;
pub use speed::{SpeedMask, SpeedUnit};

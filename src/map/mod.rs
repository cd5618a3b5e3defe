//! Occupancy grids, map formats, clearance and footprint collision checks.
//!
//! - [`grid`]: the grid itself, its limits and its version hash.
//! - [`ros`] / [`pgm`], [`movingai`], [`load`]: file formats and the one entry point.
//! - [`registry`]: every map under a directory, by id and version.
//! - [`clearance`], [`rows`]: per-map derived fields, cached in a [`MapHandle`].
//! - [`footprint`], [`obstacles`], [`collision`], [`motion`]: pose and swept checks.
//! - [`generate`]: the maps the project ships in `maps/`.
//!
//! Imports `geometry` and `model`, never `plan`.

pub mod clearance;
pub mod collision;
pub mod distance;
pub mod error;
pub mod footprint;
pub mod generate;
pub mod grid;
pub mod handle;
pub mod load;
pub mod motion;
pub mod movingai;
pub mod obstacles;
pub mod pgm;
pub mod registry;
pub mod ros;
pub mod rows;
pub mod slip;
mod text;

pub use clearance::ClearanceField;
pub use collision::CollisionChecker;
pub use error::MapError;
pub use footprint::{CoverDisc, Footprint, FootprintError};
pub use grid::{
    Cell, MapLimits, OccupancyGrid, MAX_COORDINATE, MAX_RESOLUTION, MIN_RESOLUTION, NEIGHBOURS_8,
};
pub use handle::MapHandle;
pub use load::{load_map, LoadOptions};
pub use motion::Motion;
pub use movingai::{FileCell, Scenario};
pub use obstacles::{ObstacleError, PointObstacles};
pub use registry::MapRegistry;
pub use rows::BlockedRows;
pub use slip::SlipCurve;

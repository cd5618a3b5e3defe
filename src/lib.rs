//! trackplan: real-time motion planning for tracked (skid-steer) robots, and for front-steer
//! tricycles through the same API.
//!
//! Data flows one way; lower layers never import higher ones:
//!
//! - [`geometry`]: small value types shared by every layer (`Pose2`, `Point2`) and the one
//!   motion vocabulary (`Shape`: lines, arcs, clothoids, pivots) with its integrator.
//! - [`model`]: vehicle profiles of either kind, MWD friction physics, DDV closed forms, the
//!   fitted turning model and its inverse (sprocket speeds for a wanted arc), and the
//!   tricycle's kinematics behind the same [`TurningModel`].
//! - [`map`]: occupancy grids, file formats, clearance and footprint collision checks.
//! - [`path`]: the neutral path: shapes placed from a start pose, and their dense poses.
//! - [`plan`]: hybrid A* over turning-model arcs, in stages that share one time budget.
//! - [`profile`]: time-optimal speed along a path, sprocket-speed profiles with torques and
//!   energy, and tracking references evaluable at any time.
//! - [`control`]: backstepping trajectory tracking (plain, integral, pivot-safe).
//! - [`sim`]: closed-loop simulation on the MWD physics with perturbations, and a tricycle's
//!   on its reduced dynamics and hub motor.
//! - `service` (feature `service`): the gRPC service.
//! - `export` (feature `vda5050`): plans as VDA 5050 orders with NURBS trajectories.
//! - `viz` (feature `viz`): pictures of maps, plans, profiles and benchmarks as SVG.
//! - [`tools`]: benchmark and test tooling (reference lengths, map generation, benchmark
//!   files), not part of the planning API and not re-exported.
//!
//! The `trackplan` command line lives on the binary side (feature `cli`), so library users
//! compile neither clap nor the service unless they ask for them.
//!
//! Units are SI everywhere (m, s, rad, N). World frame: x right, y up, yaw CCW from +x.
//! Body frame: x forward, y left.
//!
//! # The main API
//!
//! The crate root re-exports what a planning application needs, so one `use trackplan::...`
//! line reaches it:
//!
//! - maps: [`load_map`] with [`LoadOptions`] (ROS YAML, PGM, MovingAI), or an
//!   [`OccupancyGrid`] built in code; [`MapHandle`] shares one with its derived fields;
//!   [`PointObstacles`] for sensor points. Errors: [`MapError`].
//! - the vehicle and its turning model: [`Vehicle`], [`ModelKind`], [`TurningModel`],
//!   [`SprocketSpeeds`]; [`model::VehicleProfile`] for either kind (a tracked [`Vehicle`] or a
//!   [`model::Tricycle`]), planned with [`Planner::for_profile`] and timed with
//!   [`Profiler::for_profile`]. Errors: [`VehicleError`], [`ModelError`].
//! - planning: [`Planner`] (built once per vehicle, [`PlannerConfig`]), [`PlanRequest`] with
//!   [`PlanMode`], [`GoalTolerance`] and [`Costs`]; it returns a [`PlanResult`] of
//!   [`Segment`]s ([`SegmentKind`]) and [`PlanStats`], or a [`PlanError`] (a
//!   [`RequestError`] when the request itself is out of range). [`Planner::new`] fails with a
//!   [`PlannerError`] (a [`ConfigError`] for an out-of-range config).
//! - timing the path: [`to_path`] turns segments into a [`Path`]; a [`Profiler`] with
//!   [`ProfileConfig`] gives its time-optimal [`Trajectory`] (tracking [`Reference`]s at any
//!   time) and [`SprocketProfile`]. Errors: [`ProfileError`].
//! - [`Pose2`] and [`Point2`] everywhere (m, rad).
//!
//! The modules hold the rest; modules marked **advanced API** in their docs are public for
//! the binary, tests and benchmarks and may change.
//!
//! ```
//! use std::sync::Arc;
//! use trackplan::{
//!     to_path, Cell, MapHandle, MapLimits, ModelKind, OccupancyGrid, PlanRequest, Planner,
//!     PlannerConfig, Pose2, ProfileConfig, Profiler, Vehicle,
//! };
//!
//! // A 20 m x 10 m room at 5 cm per cell with a wall from the floor to y = 7 m at x = 10 m.
//! let mut grid = OccupancyGrid::filled(
//!     400, 200, 0.05, Pose2::default(), Cell::Free, MapLimits::default(),
//! )?;
//! for j in 0..140 {
//!     for i in 198..202 {
//!         grid.set(i, j, Cell::Occupied);
//!     }
//! }
//! let map = MapHandle::new(grid);
//!
//! let vehicle = Vehicle::default();
//! let planner = Planner::new(&vehicle, ModelKind::Fitted, PlannerConfig::default())?;
//! planner.prepare(&map); // per-map work, outside any plan's budget
//!
//! let request = PlanRequest::new(Pose2::new(5.0, 2.0, 0.0), Pose2::new(15.0, 2.0, 0.0));
//! let plan = planner.plan(&map, None, &request)?;
//! let end = plan.poses.last().expect("a path has poses");
//! assert!(end.position().distance(request.goal.position()) <= request.tolerance.position);
//! assert!(plan.stats.length > 10.0); // around the wall, not through it
//!
//! // How long the vehicle takes to drive it.
//! let profiler = Profiler::new(
//!     Arc::new(planner.model().clone()),
//!     &vehicle,
//!     ProfileConfig::default(),
//! )?;
//! let trajectory = profiler.trajectory(&to_path(&plan.segments)?)?;
//! assert!(trajectory.duration() > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod control;
#[cfg(feature = "vda5050")]
pub mod export;
pub mod geometry;
pub mod map;
pub mod model;
pub mod path;
pub mod pipeline;
pub mod plan;
pub mod profile;
#[cfg(feature = "service")]
pub mod service;
pub mod sim;
pub mod tools;
#[cfg(feature = "viz")]
pub mod viz;

pub use geometry::{Point2, Pose2};
pub use map::{
    load_map, Cell, LoadOptions, MapError, MapHandle, MapLimits, OccupancyGrid, PointObstacles,
};
pub use model::{ModelError, ModelKind, SprocketSpeeds, TurningModel, Vehicle, VehicleError};
pub use path::Path;
pub use plan::segment::to_path;
pub use plan::{
    ConfigError, Costs, GoalTolerance, PlanError, PlanMode, PlanRequest, PlanResult, PlanStats,
    Planner, PlannerConfig, PlannerError, RequestError, Segment, SegmentKind,
};
pub use profile::{ProfileConfig, ProfileError, Profiler, Reference, SprocketProfile, Trajectory};

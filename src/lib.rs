//! trackplan: real-time motion planning for tracked (skid-steer) robots.
//!
//! Data flows one way; lower layers never import higher ones:
//!
//! - [`geometry`]: small value types shared by every layer (`Pose2`, `Point2`).
//! - [`model`]: vehicle profile, MWD friction physics, DDV closed forms, the fitted
//!   turning model and its inverse (sprocket speeds for a wanted arc).
//! - [`map`]: occupancy grids, file formats, clearance and footprint collision checks.
//! - [`path`]: the neutral path type (drives along lines, arcs and clothoids; pivots).
//! - [`plan`]: hybrid A* over turning-model arcs.
//! - [`profile`]: time-optimal speed along a path, sprocket-speed profiles with torques and
//!   energy, and tracking references evaluable at any time.
//! - [`control`]: backstepping trajectory tracking (plain, integral, pivot-safe).
//! - [`sim`]: closed-loop simulation on the MWD physics with perturbations.
//! - [`service`] (feature `service`): the gRPC service.
//!
//! The `trackplan` command line lives on the binary side (feature `cli`), so library users
//! compile neither clap nor the service unless they ask for them.
//!
//! Units are SI everywhere (m, s, rad, N). World frame: x right, y up, yaw CCW from +x.
//! Body frame: x forward, y left.

pub mod control;
pub mod geometry;
pub mod map;
pub mod model;
pub mod path;
pub mod plan;
pub mod profile;
#[cfg(feature = "service")]
pub mod service;
pub mod sim;

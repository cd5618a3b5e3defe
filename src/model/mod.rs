//! The tracked-vehicle turning model: vehicle profile, MWD physics, DDV closed forms,
//! the fitted model and its inverse.

pub mod ddv;
pub mod fit;
pub mod fitted;
pub mod ideal;
pub mod motion;
pub mod physics;
pub mod table;
pub mod turning;
pub mod vehicle;

pub use fit::{fit, FitCoefficients, FitError, FitGrid, FitReport};
pub use fitted::FittedModel;
pub use ideal::IdealModel;
pub use motion::{BodyMotion, SprocketSpeeds};
pub use physics::{MwdSolver, PhysicsError, SteadyTurn};
pub use table::PhysicsTable;
pub use turning::{ModelError, ModelKind, TurningModel};
pub use vehicle::{Vehicle, VehicleError, DEFAULT_VEHICLE_TOML};

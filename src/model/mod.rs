//! The tracked-vehicle turning model: vehicle profile, MWD physics, DDV closed forms,
//! the fitted model and its inverse; calibration from logs; drive sizing; and the
//! front-steer tricycle's profile and kinematics (`tricycle`), which the same
//! [`TurningModel`] carries so the planner and profiler serve both kinds.

pub mod calibrate;
pub mod ddv;
pub(crate) mod fit;
pub(crate) mod fitted;
pub(crate) mod ideal;
pub(crate) mod kind;
pub(crate) mod loaded;
pub(crate) mod measured;
pub(crate) mod motion;
pub(crate) mod physics;
pub(crate) mod profile;
pub mod sizing;
pub(crate) mod table;
pub mod tricycle;
pub(crate) mod tricycle_profile;
pub(crate) mod turning;
pub(crate) mod vehicle;

pub use fit::{fit, FitCoefficients, FitError, FitGrid, FitReport};
pub use fitted::FittedModel;
pub use ideal::IdealModel;
pub use loaded::LoadedMwd;
pub use measured::MeasuredTurning;
pub use motion::{Actuation, BodyMotion, SprocketSpeeds, SteerCommand};
pub use physics::{MwdSolver, PhysicsError, Side, SolverOptions, SteadyTurn, WheelForce};
pub use profile::{VehicleKind, VehicleProfile};
pub use table::PhysicsTable;
pub use tricycle_profile::{HubMotor, Tricycle, MOTOR_RANGES, TRICYCLE_RANGES, TRICYCLE_TOML};
pub use turning::{ModelError, ModelKind, TurningModel};
pub use vehicle::{
    FieldRange, Vehicle, VehicleError, DEFAULT_VEHICLE_TOML, FIELD_RANGES, MAX_NAME_CHARS,
};

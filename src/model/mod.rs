//! The tracked-vehicle turning model: vehicle profile, MWD physics, DDV closed forms,
//! the fitted model and its inverse.

pub mod vehicle;

pub use vehicle::{Vehicle, VehicleError};

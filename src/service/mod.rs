//! The gRPC service (`trackplan.v1`): planning, the turning model, maps and vehicles, plus
//! the standard health and reflection services.
//!
//! - [`proto`]: the generated messages, clients and servers.
//! - [`planner`], [`turning_model`], [`maps`], [`vehicles`]: one file per gRPC service.
//! - [`convert`]: proto <-> library types, with field-by-field validation.
//! - [`status`]: errors as gRPC statuses with machine-readable reasons.
//! - [`state`]: the registries of maps and vehicles, their prepared planners, in-flight plans.
//! - [`pool`], [`deadline`]: the bounded planning pool and the deadline arithmetic.
//! - [`metrics`]: Prometheus counters and histograms.
//! - [`config`], [`server`]: the settings, and the wiring that starts and stops it all.

pub mod config;
pub mod convert;
pub mod deadline;
pub mod maps;
pub mod metrics;
pub mod planner;
pub mod pool;
pub mod proto;
pub mod server;
pub mod state;
pub mod status;
pub mod turning_model;
pub mod vehicles;

pub use config::{ConfigError, ServiceConfig};
pub use server::{start, start_with_state, RunningServer, ServiceError};
pub use state::{ServiceState, DEFAULT_VEHICLE_ID};

//! The gRPC service (`trackplan.v1`): planning, the turning model, maps and vehicles, plus
//! the standard health and reflection services.
//!
//! - [`proto`]: the generated messages, clients and servers.
//! - `planner.rs` (with `stream.rs` for PlanStream), `turning_model.rs`, `maps.rs`,
//!   `vehicles.rs`: one file per gRPC service.
//! - [`convert`]: proto <-> library types, with field-by-field validation; `masks.rs` the
//!   speed and keepout masks, `segments.rs` a previous plan's segments.
//! - [`status`]: errors as gRPC statuses with machine-readable reasons.
//! - [`state`]: the registries of maps and vehicles, their prepared planners, in-flight plans.
//! - [`pool`], `deadline.rs`: the bounded planning pool and the deadline arithmetic.
//! - [`metrics`]: Prometheus counters and histograms.
//! - `store.rs`: durable puts (atomic writes into the served directories) and the poller
//!   that loads what changes there, so replicas on one directory converge.
//! - [`viewer`]: the browser viewer on the HTTP listener, planning through the same path.
//! - `config.rs` ([`ServiceConfig`]), `server.rs` ([`start`], [`RunningServer`]): the
//!   settings, and the wiring that starts and stops it all.
//!
//! A server needs [`ServiceConfig`] and [`start`]; a Rust client needs [`proto`]. The other
//! public modules are advanced API for the `trackplan` binary and the service tests.

pub(crate) mod calibrate;
pub(crate) mod caller_codes;
pub(crate) mod config;
pub mod convert;
pub(crate) mod deadline;
pub(crate) mod maps;
pub(crate) mod masks;
pub mod metrics;
pub(crate) mod planner;
pub mod pool;
pub(crate) mod profiles;
pub mod proto;
pub(crate) mod segments;
pub(crate) mod server;
pub mod state;
pub mod status;
pub(crate) mod store;
pub(crate) mod stream;
pub(crate) mod turning_model;
pub(crate) mod vehicles;
pub mod viewer;

pub use config::ServiceConfig;
pub use server::{start, start_with_state, RunningServer, ServiceError};
pub use state::{ServiceState, DEFAULT_VEHICLE_ID};

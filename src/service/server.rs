//! Wires the gRPC services, health and reflection onto a listener, and shuts them down:
//! on the signal, health turns NOT_SERVING and new calls get UNAVAILABLE for the drain
//! delay, then the listener closes and in-flight plans have the grace period to finish before
//! they are cancelled. The optional HTTP listener serves `/metrics` and the browser viewer.

use super::config::ServiceConfig;
use super::maps::MapsService;
use super::planner::PlannerService;
use super::proto;
use super::state::{ServiceState, StateError};
use super::turning_model::TurningModelService;
use super::vehicles::VehiclesService;
use crate::plan::ConfigError;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;
use thiserror::Error;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use tonic::server::NamedService;
use tonic_health::ServingStatus;

/// Why the server could not start or stopped with an error.
#[derive(Debug, Error)]
pub enum ServiceError {
    /// The configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A map or vehicle failed to load.
    #[error(transparent)]
    State(#[from] StateError),
    /// A listener could not be bound.
    #[error("cannot listen on {addr}: {message}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// The operating system's reason.
        message: String,
    },
    /// The gRPC transport failed.
    #[error("gRPC transport: {0}")]
    Transport(String),
    /// Reflection could not be built from the descriptors.
    #[error("reflection service: {0}")]
    Reflection(String),
    /// A background task failed.
    #[error("server task: {0}")]
    Task(String),
}

/// How long the shutdown waits for the planning workers after the transport has closed.
const WORKER_JOIN_LIMIT: Duration = Duration::from_secs(1);

/// The gRPC names of the trackplan services.
pub(crate) fn service_names() -> [&'static str; 4] {
    [
        <proto::planner_server::PlannerServer<PlannerService> as NamedService>::NAME,
        <proto::turning_model_server::TurningModelServer<TurningModelService> as NamedService>::NAME,
        <proto::maps_server::MapsServer<MapsService> as NamedService>::NAME,
        <proto::vehicles_server::VehiclesServer<VehiclesService> as NamedService>::NAME,
    ]
}

/// A server running on the tokio runtime.
#[derive(Debug)]
pub struct RunningServer {
    addr: SocketAddr,
    http_addr: Option<SocketAddr>,
    state: Arc<ServiceState>,
    stop: watch::Sender<bool>,
    task: JoinHandle<Result<(), ServiceError>>,
}

impl RunningServer {
    /// Where gRPC listens.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Where the HTTP listener (`/metrics` and the viewer) listens, if enabled.
    pub fn http_addr(&self) -> Option<SocketAddr> {
        self.http_addr
    }

    /// [`Self::http_addr`], under the name it had when it served only `/metrics`.
    pub fn metrics_addr(&self) -> Option<SocketAddr> {
        self.http_addr
    }

    /// The shared state (maps, vehicles, pool).
    pub fn state(&self) -> &Arc<ServiceState> {
        &self.state
    }

    /// Starts the shutdown sequence; [`Self::wait`] returns when it is done.
    pub fn begin_shutdown(&self) {
        self.stop.send_replace(true);
    }

    /// Waits until the server has stopped.
    pub async fn wait(self) -> Result<(), ServiceError> {
        let result = self
            .task
            .await
            .map_err(|e| ServiceError::Task(e.to_string()))?;
        let state = self.state.clone();
        // Every plan has been answered or cancelled by now and stops within milliseconds of
        // its cancel flag; a worker that does not (a fault) must not keep the process alive.
        let join = tokio::task::spawn_blocking(move || {
            state.setup.shutdown();
            state.pool.shutdown();
        });
        if tokio::time::timeout(WORKER_JOIN_LIMIT, join).await.is_err() {
            tracing::error!(
                busy = self.state.pool.busy(),
                "planning workers did not stop after the grace period; exiting without them"
            );
        }
        result
    }
}

/// Loads maps and vehicles (building every planner and preparing every map) and starts
/// serving.
pub async fn start(config: ServiceConfig) -> Result<RunningServer, ServiceError> {
    config.validate()?;
    let state = tokio::task::spawn_blocking(move || ServiceState::load(config))
        .await
        .map_err(|e| ServiceError::Task(e.to_string()))??;
    start_with_state(Arc::new(state)).await
}

async fn bind(addr: SocketAddr) -> Result<TcpListener, ServiceError> {
    TcpListener::bind(addr)
        .await
        .map_err(|e| ServiceError::Bind {
            addr,
            message: e.to_string(),
        })
}

/// Starts serving `state`.
pub async fn start_with_state(state: Arc<ServiceState>) -> Result<RunningServer, ServiceError> {
    let listener = bind(state.config.listen).await?;
    let addr = listener.local_addr().map_err(|e| ServiceError::Bind {
        addr: state.config.listen,
        message: e.to_string(),
    })?;
    let (stop, stopped) = watch::channel(false);
    let http_addr = match state.config.http_addr {
        Some(at) => {
            let listener = bind(at).await?;
            let bound = listener.local_addr().unwrap_or(at);
            let (state, mut stopped) = (state.clone(), stopped.clone());
            tokio::spawn(async move {
                let signal = async move {
                    let _ = stopped.wait_for(|s| *s).await;
                };
                if let Err(e) = serve_http(listener, state, signal).await {
                    tracing::error!(error = %e, "HTTP listener failed");
                }
            });
            Some(bound)
        }
        None => None,
    };

    if state.config.reload_interval_ms > 0 {
        let interval = Duration::from_millis(state.config.reload_interval_ms);
        tokio::spawn(super::store::poll(state.clone(), interval, stopped.clone()));
    }
    let (health, health_service) = tonic_health::server::health_reporter();
    for name in service_names() {
        health
            .set_service_status(name, ServingStatus::Serving)
            .await;
    }
    let reflection_v1 = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(proto::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        // The error details (ErrorInfo, BadRequest), so reflection clients can print them.
        .register_encoded_file_descriptor_set(tonic_types::pb::FILE_DESCRIPTOR_SET)
        .build_v1()
        .map_err(|e| ServiceError::Reflection(e.to_string()))?;
    let reflection_v1alpha = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(proto::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        // The error details (ErrorInfo, BadRequest), so reflection clients can print them.
        .register_encoded_file_descriptor_set(tonic_types::pb::FILE_DESCRIPTOR_SET)
        .build_v1alpha()
        .map_err(|e| ServiceError::Reflection(e.to_string()))?;

    let (max_in, max_out) = (
        state.config.max_request_bytes,
        state.config.max_response_bytes,
    );
    let planner = proto::planner_server::PlannerServer::new(PlannerService::new(state.clone()))
        .max_decoding_message_size(max_in)
        .max_encoding_message_size(max_out);
    let turning = proto::turning_model_server::TurningModelServer::new(TurningModelService::new(
        state.clone(),
    ))
    .max_decoding_message_size(max_in)
    .max_encoding_message_size(max_out);
    let maps = proto::maps_server::MapsServer::new(MapsService::new(state.clone()))
        .max_decoding_message_size(max_in)
        .max_encoding_message_size(max_out);
    let vehicles = proto::vehicles_server::VehiclesServer::new(VehiclesService::new(state.clone()))
        .max_decoding_message_size(max_in)
        .max_encoding_message_size(max_out);

    let drain = {
        let (state, mut stopped) = (state.clone(), stopped.clone());
        async move {
            let _ = stopped.wait_for(|s| *s).await;
            drain(&state, &health).await;
        }
    };
    let router = tonic::transport::Server::builder()
        .layer(super::caller_codes::CallerCodesLayer)
        .add_service(health_service)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .add_service(planner)
        .add_service(turning)
        .add_service(maps)
        .add_service(vehicles);
    // Options given to the builder apply only to listeners tonic binds itself; accepted
    // sockets need TCP_NODELAY, or small answers wait on delayed ACKs (40 ms on Linux).
    let incoming = tonic::transport::server::TcpIncoming::from(listener).with_nodelay(Some(true));
    let task = tokio::spawn(async move {
        router
            .serve_with_incoming_shutdown(incoming, drain)
            .await
            .map_err(|e| ServiceError::Transport(e.to_string()))
    });
    Ok(RunningServer {
        addr,
        http_addr,
        state,
        stop,
        task,
    })
}

/// The first stages of shutdown: refuse new work and report NOT_SERVING for the drain delay,
/// then arm the grace timer that cancels whatever is still running. Returning lets the
/// transport close the listener and wait for the calls in flight.
async fn drain(state: &Arc<ServiceState>, health: &tonic_health::server::HealthReporter) {
    state.draining.store(true, Ordering::SeqCst);
    health
        .set_service_status("", ServingStatus::NotServing)
        .await;
    for name in service_names() {
        health
            .set_service_status(name, ServingStatus::NotServing)
            .await;
    }
    tracing::info!(
        in_flight = state.in_flight.len(),
        drain_delay_ms = state.config.drain_delay_ms,
        grace_period_ms = state.config.grace_period_ms,
        "shutting down: health is NOT_SERVING, new calls are refused"
    );
    tokio::time::sleep(Duration::from_millis(state.config.drain_delay_ms)).await;
    let state = state.clone();
    tokio::spawn(async move {
        tokio::time::sleep(Duration::from_millis(state.config.grace_period_ms)).await;
        if !state.in_flight.is_empty() {
            tracing::warn!(
                in_flight = state.in_flight.len(),
                "grace period over: cancelling the plans still running"
            );
        }
        state.aborted.store(true, Ordering::SeqCst);
        state.in_flight.cancel_all();
    });
}

/// Serves `/metrics` and the viewer on `listener` until `shutdown` resolves.
async fn serve_http(
    listener: tokio::net::TcpListener,
    state: Arc<super::state::ServiceState>,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    use axum::routing::get;
    let viewer = super::viewer::routes(state.clone());
    let app = axum::Router::new()
        .route(
            "/metrics",
            get(move || {
                let state = state.clone();
                async move {
                    let body = state.metrics.encode(
                        state.pool.queued(),
                        state.pool.busy(),
                        state.in_flight.len(),
                    );
                    (
                        [(
                            axum::http::header::CONTENT_TYPE,
                            "application/openmetrics-text; version=1.0.0; charset=utf-8",
                        )],
                        body,
                    )
                }
            }),
        )
        .merge(viewer);
    axum::serve(listener, app)
        .with_graceful_shutdown(shutdown)
        .await
}

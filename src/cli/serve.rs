//! `trackplan serve`: the gRPC service on the shipped defaults, or as configured.

use super::{outln, CliError};
use clap::Args;
use std::net::SocketAddr;
use std::path::PathBuf;
use trackplan::service::{self, ServiceConfig};

/// Arguments of `trackplan serve`. Flags override the config file, which overrides the
/// defaults.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// TOML config file (any subset of the settings; unknown keys are refused).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// gRPC listen address [default: 127.0.0.1:50051].
    #[arg(long)]
    pub listen: Option<SocketAddr>,
    /// Directory of maps, served under their file stem [default: maps].
    #[arg(long)]
    pub maps: Option<PathBuf>,
    /// Directory of vehicle profiles (*.toml), served under their file stem.
    #[arg(long)]
    pub vehicles: Option<PathBuf>,
    /// Planning worker threads; 0 is one per core [default: 0].
    #[arg(long)]
    pub workers: Option<usize>,
    /// Plans that may wait for a worker before RESOURCE_EXHAUSTED [default: 16].
    #[arg(long)]
    pub queue: Option<usize>,
    /// HTTP address for the browser viewer (`/`) and Prometheus metrics (`/metrics`), e.g.
    /// 127.0.0.1:9090 [default: off].
    #[arg(long, visible_alias = "metrics-addr")]
    pub http_addr: Option<SocketAddr>,
    /// Largest request message in bytes [default: 67108864].
    #[arg(long)]
    pub max_request_bytes: Option<usize>,
    /// Largest body of an HTTP request to the viewer in bytes [default: 65536].
    #[arg(long)]
    pub max_http_body_bytes: Option<usize>,
    /// Largest search budget a request may ask for, ms [default: 30000].
    #[arg(long)]
    pub max_budget_ms: Option<u64>,
    /// After SIGTERM or Ctrl-C: how long health is NOT_SERVING before the listener closes, ms
    /// [default: 500].
    #[arg(long)]
    pub drain_delay_ms: Option<u64>,
    /// Then how long in-flight plans may run before they are cancelled, ms [default: 10000].
    #[arg(long)]
    pub grace_period_ms: Option<u64>,
    /// Search budget when a request sets none, ms [default: 1000].
    #[arg(long)]
    pub default_budget_ms: Option<u64>,
    /// Time kept back from a call's deadline for the answer to travel, ms [default: 5].
    #[arg(long)]
    pub deadline_margin_ms: Option<u64>,
    /// Largest response message in bytes [default: 67108864].
    #[arg(long)]
    pub max_response_bytes: Option<usize>,
    /// Most extra obstacle points in one plan request [default: 100000].
    #[arg(long)]
    pub max_obstacle_points: Option<usize>,
    /// Inline vehicle profiles whose planners are kept [default: 8].
    #[arg(long)]
    pub inline_vehicle_cache: Option<usize>,
    /// Set-up jobs (inline vehicle builds, fits, puts) that may wait for the set-up worker
    /// before RESOURCE_EXHAUSTED [default: 4].
    #[arg(long)]
    pub setup_queue: Option<usize>,
    /// Most maps served at once [default: 64].
    #[arg(long)]
    pub max_maps: Option<usize>,
    /// Most map cells served at once, over all maps [default: 200000000].
    #[arg(long)]
    pub max_map_cells: Option<u64>,
    /// Most vehicles registered at once, the built-in one included [default: 64].
    #[arg(long)]
    pub max_vehicles: Option<usize>,
    /// How often the maps and vehicles directories are looked at for changes, ms; 0 never
    /// [default: 1000].
    #[arg(long)]
    pub reload_interval_ms: Option<u64>,
    /// Treat unknown map cells as free.
    #[arg(long)]
    pub allow_unknown: bool,
    /// Log format: text or json.
    #[arg(long, default_value = "text", value_parser = ["text", "json"])]
    pub log_format: String,
    /// Announce what is served as one JSON line on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

impl ServeArgs {
    /// The configuration these flags describe.
    pub fn config(&self) -> Result<ServiceConfig, CliError> {
        let mut c = match &self.config {
            Some(path) => ServiceConfig::from_file(path)?,
            None => ServiceConfig::default(),
        };
        c.listen = self.listen.unwrap_or(c.listen);
        c.maps_dir = self.maps.clone().unwrap_or(c.maps_dir);
        c.vehicles_dir = self.vehicles.clone().or(c.vehicles_dir);
        c.workers = self.workers.unwrap_or(c.workers);
        c.queue = self.queue.unwrap_or(c.queue);
        c.http_addr = self.http_addr.or(c.http_addr);
        c.max_request_bytes = self.max_request_bytes.unwrap_or(c.max_request_bytes);
        c.max_http_body_bytes = self.max_http_body_bytes.unwrap_or(c.max_http_body_bytes);
        c.max_budget_ms = self.max_budget_ms.unwrap_or(c.max_budget_ms);
        c.drain_delay_ms = self.drain_delay_ms.unwrap_or(c.drain_delay_ms);
        c.grace_period_ms = self.grace_period_ms.unwrap_or(c.grace_period_ms);
        c.default_budget_ms = self.default_budget_ms.unwrap_or(c.default_budget_ms);
        c.deadline_margin_ms = self.deadline_margin_ms.unwrap_or(c.deadline_margin_ms);
        c.max_response_bytes = self.max_response_bytes.unwrap_or(c.max_response_bytes);
        c.max_obstacle_points = self.max_obstacle_points.unwrap_or(c.max_obstacle_points);
        c.inline_vehicle_cache = self.inline_vehicle_cache.unwrap_or(c.inline_vehicle_cache);
        c.setup_queue = self.setup_queue.unwrap_or(c.setup_queue);
        c.max_maps = self.max_maps.unwrap_or(c.max_maps);
        c.max_map_cells = self.max_map_cells.unwrap_or(c.max_map_cells);
        c.max_vehicles = self.max_vehicles.unwrap_or(c.max_vehicles);
        c.reload_interval_ms = self.reload_interval_ms.unwrap_or(c.reload_interval_ms);
        c.unknown_is_free |= self.allow_unknown;
        c.validate()?;
        Ok(c)
    }
}

fn init_logs(format: &str) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    // Colour only on a terminal: a log file or collector gets plain text.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr);
    if format == "json" {
        builder.json().init();
    } else {
        builder.init();
    }
}

/// Resolves on SIGTERM or Ctrl-C. On Unix both handlers are installed when this is called,
/// not when the future is first polled: a signal that comes while the server announces
/// itself is caught, never the default action.
fn shutdown_signal() -> impl std::future::Future<Output = ()> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let term = signal(SignalKind::terminate()).ok();
        let interrupt = signal(SignalKind::interrupt()).ok();
        async move {
            let wait = |s: Option<tokio::signal::unix::Signal>| async move {
                match s {
                    Some(mut s) => {
                        s.recv().await;
                    }
                    None => std::future::pending::<()>().await,
                }
            };
            tokio::select! {
                _ = wait(term) => {},
                _ = wait(interrupt) => {},
            }
        }
    }
    #[cfg(not(unix))]
    async {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// Runs `trackplan serve` until SIGTERM or Ctrl-C.
pub fn run(args: ServeArgs) -> Result<(), CliError> {
    let config = args.config()?;
    init_logs(&args.log_format);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_name("trackplan-io")
        .build()?;
    runtime.block_on(async move {
        let started = std::time::Instant::now();
        let stop = shutdown_signal();
        let server = service::start(config).await?;
        if args.json {
            announce_json(&server, started.elapsed())?;
        } else {
            announce(&server, started.elapsed())?;
        }
        stop.await;
        server.begin_shutdown();
        server.wait().await?;
        tracing::info!("stopped");
        Ok(())
    })
}

/// Prints what is served as one JSON object: `grpc` and `http` addresses (`http`, `metrics`
/// and `viewer` null without `--http-addr`), `ready_s` (s), `workers`, `queue`, `maps` (id,
/// cells, `resolution_m`, version) and `vehicles` (id, name).
fn announce_json(
    server: &service::RunningServer,
    took: std::time::Duration,
) -> Result<(), CliError> {
    let state = server.state();
    let http = server.http_addr();
    let maps: Vec<serde_json::Value> = state
        .maps()
        .iter()
        .map(|m| {
            let g = m.handle.grid();
            serde_json::json!({
                "id": m.id,
                "width_cells": g.width(),
                "height_cells": g.height(),
                "resolution_m": g.resolution(),
                "version": m.version_hex(),
            })
        })
        .collect();
    let vehicles: Vec<serde_json::Value> = state
        .vehicle_records()
        .iter()
        .map(
            |v| serde_json::json!({"id": v.id, "name": v.vehicle.name(), "kind": v.vehicle.kind()}),
        )
        .collect();
    super::emit_json(&serde_json::json!({
        "version": env!("CARGO_PKG_VERSION"),
        "grpc": server.local_addr().to_string(),
        "http": http.map(|a| a.to_string()),
        "metrics": http.map(trackplan::service::metrics::describe),
        "viewer": http.map(|a| format!("http://{a}/")),
        "ready_s": took.as_secs_f64(),
        "workers": state.pool.workers(),
        "queue": state.pool.queue_capacity(),
        "maps": maps,
        "vehicles": vehicles,
    }))
}

/// Prints what is served and a call to paste.
fn announce(server: &service::RunningServer, took: std::time::Duration) -> Result<(), CliError> {
    let state = server.state();
    let addr = server.local_addr();
    outln!(
        "trackplan {} serving gRPC on {addr} (ready in {:.2} s; {} workers, queue {})",
        env!("CARGO_PKG_VERSION"),
        took.as_secs_f64(),
        state.pool.workers(),
        state.pool.queue_capacity()
    )?;
    for m in state.maps() {
        let g = m.handle.grid();
        outln!(
            "  map {:<12} {} x {} cells at {} m, version {}",
            m.id,
            g.width(),
            g.height(),
            g.resolution(),
            m.version_hex()
        )?;
    }
    for v in state.vehicle_records() {
        outln!(
            "  vehicle {:<8} {} ({})",
            v.id,
            v.vehicle.name(),
            v.vehicle.kind()
        )?;
    }
    if let Some(at) = server.http_addr() {
        outln!("  metrics {}", trackplan::service::metrics::describe(at))?;
        outln!(
            "  viewer  http://{at}/?map={}&start=2,3,1.5708&goal=20,16,0",
            example_map(state)
        )?;
    }
    let example_map = example_map(state);
    outln!("try:")?;
    outln!(
        "  grpcurl -plaintext -d '{{\"map_id\": \"{example_map}\", \"start\": {{\"x\": 2, \"y\": 3, \"yaw\": 1.5708}}, \"goal\": {{\"x\": 20, \"y\": 16}}, \"omit_poses\": true}}' {addr} trackplan.v1.Planner/Plan"
    )?;
    outln!("stop with Ctrl-C (or SIGTERM)")?;
    Ok(())
}

/// The map of the README's example route (the shipped warehouse), or the first served one.
fn example_map(state: &trackplan::service::ServiceState) -> String {
    match state.map("warehouse") {
        Some(m) => m.id.clone(),
        None => state
            .maps()
            .first()
            .map_or_else(|| "MAP".into(), |m| m.id.clone()),
    }
}

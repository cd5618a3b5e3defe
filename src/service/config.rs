//! The service's settings: defaults, an optional TOML file, validation.

use crate::plan::ConfigError;
use serde::{Deserialize, Serialize};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Everything `trackplan serve` can be told. Every field has a default; a TOML file may set
/// any subset (unknown keys are refused), and command-line flags override the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServiceConfig {
    /// gRPC listen address (default 127.0.0.1:50051; port 0 picks a free port).
    pub listen: SocketAddr,
    /// Directory of maps served under their file stem (default `maps`).
    pub maps_dir: PathBuf,
    /// Directory of vehicle profiles (`*.toml`), served under their file stem (default
    /// `vehicles`; unset: only the built-in vehicle, and `Vehicles.Put` is kept in memory).
    pub vehicles_dir: Option<PathBuf>,
    /// Treat unknown map cells as free when loading the maps directory.
    pub unknown_is_free: bool,
    /// Planning worker threads (0: one per core).
    pub workers: usize,
    /// Plans that may wait for a worker; one more is refused with RESOURCE_EXHAUSTED.
    pub queue: usize,
    /// Search budget when a request sets none (ms).
    pub default_budget_ms: u64,
    /// Largest search budget a request may ask for (ms).
    pub max_budget_ms: u64,
    /// Time kept back from a call's deadline for the answer to travel (ms); the planner
    /// gets the deadline minus this (and minus 5 % of what remains).
    pub deadline_margin_ms: u64,
    /// Largest request message (bytes); larger ones are refused before decoding.
    pub max_request_bytes: usize,
    /// Largest response message (bytes).
    pub max_response_bytes: usize,
    /// Largest number of extra obstacle points in one plan request.
    pub max_obstacle_points: usize,
    /// Inline vehicle profiles whose planners are kept.
    pub inline_vehicle_cache: usize,
    /// Set-up jobs (inline vehicle builds, `Fit`, `Maps.Put` and `Vehicles.Put` preparation)
    /// that may wait for the one set-up worker; one more is refused with RESOURCE_EXHAUSTED.
    pub setup_queue: usize,
    /// Most maps served at once; a `Maps.Put` of a new id beyond it is RESOURCE_EXHAUSTED.
    pub max_maps: usize,
    /// Most map cells served at once, over all maps (count; about 5 bytes each once
    /// prepared); a `Maps.Put` beyond it is RESOURCE_EXHAUSTED.
    pub max_map_cells: u64,
    /// Most vehicles registered at once (the built-in one included).
    pub max_vehicles: usize,
    /// How often the maps and vehicles directories are looked at for entries other replicas
    /// (or people) wrote, changed or removed (ms; 0: never).
    pub reload_interval_ms: u64,
    /// After a shutdown signal: how long health reports NOT_SERVING, and new calls are
    /// refused with UNAVAILABLE, before the listener closes (ms), so load balancers notice.
    pub drain_delay_ms: u64,
    /// How long in-flight plans may run after the listener closes before they are cancelled
    /// (ms).
    pub grace_period_ms: u64,
    /// The HTTP listener (off when unset): Prometheus metrics on `/metrics` and the browser
    /// viewer on `/`. The key `metrics_addr` is read as this one.
    #[serde(alias = "metrics_addr")]
    pub http_addr: Option<SocketAddr>,
    /// Largest body of an HTTP request (bytes); a larger one is refused with 413.
    pub max_http_body_bytes: usize,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            listen: SocketAddr::from(([127, 0, 0, 1], 50051)),
            maps_dir: PathBuf::from(crate::map::registry::DEFAULT_MAP_DIR),
            vehicles_dir: Some(PathBuf::from("vehicles")),
            unknown_is_free: false,
            workers: 0,
            queue: 16,
            default_budget_ms: 1000,
            max_budget_ms: 30_000,
            deadline_margin_ms: 5,
            max_request_bytes: 64 << 20,
            max_response_bytes: 64 << 20,
            max_obstacle_points: crate::plan::limits::DEFAULT_MAX_OBSTACLE_POINTS,
            inline_vehicle_cache: 8,
            setup_queue: 4,
            max_maps: 64,
            max_map_cells: 200_000_000,
            max_vehicles: 64,
            reload_interval_ms: 1000,
            drain_delay_ms: 500,
            grace_period_ms: 10_000,
            http_addr: None,
            max_http_body_bytes: 64 << 10,
        }
    }
}

impl ServiceConfig {
    /// Reads a TOML file over the defaults.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let config: Self = toml::from_str(&text).map_err(|e| ConfigError::Parse {
            path: path.display().to_string(),
            message: e
                .to_string()
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" "),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        fn check(
            ok: bool,
            field: &'static str,
            value: impl TryInto<u64>,
            allowed: &'static str,
        ) -> Result<(), ConfigError> {
            if ok {
                Ok(())
            } else {
                Err(ConfigError::Count {
                    field,
                    value: value.try_into().unwrap_or(u64::MAX),
                    allowed,
                })
            }
        }
        check(
            self.workers <= 1024,
            "workers",
            self.workers,
            "0 (one per core) to 1024",
        )?;
        check(self.queue <= 100_000, "queue", self.queue, "0 to 100000")?;
        check(
            (1..=3_600_000).contains(&self.max_budget_ms),
            "max_budget_ms",
            self.max_budget_ms,
            "1 to 3600000 ms",
        )?;
        check(
            self.default_budget_ms >= 1 && self.default_budget_ms <= self.max_budget_ms,
            "default_budget_ms",
            self.default_budget_ms,
            "1 ms to max_budget_ms",
        )?;
        check(
            self.deadline_margin_ms <= 10_000,
            "deadline_margin_ms",
            self.deadline_margin_ms,
            "0 to 10000 ms",
        )?;
        check(
            (1024..=1 << 30).contains(&self.max_request_bytes),
            "max_request_bytes",
            self.max_request_bytes,
            "1 KiB to 1 GiB",
        )?;
        check(
            (1024..=1 << 30).contains(&self.max_response_bytes),
            "max_response_bytes",
            self.max_response_bytes,
            "1 KiB to 1 GiB",
        )?;
        check(
            self.max_obstacle_points <= 10_000_000,
            "max_obstacle_points",
            self.max_obstacle_points,
            "0 to 10000000",
        )?;
        check(
            (1..=1024).contains(&self.inline_vehicle_cache),
            "inline_vehicle_cache",
            self.inline_vehicle_cache,
            "1 to 1024",
        )?;
        check(
            self.setup_queue <= 1024,
            "setup_queue",
            self.setup_queue,
            "0 to 1024",
        )?;
        check(
            (1..=100_000).contains(&self.max_maps),
            "max_maps",
            self.max_maps,
            "1 to 100000",
        )?;
        check(
            (1..=1 << 40).contains(&self.max_map_cells),
            "max_map_cells",
            self.max_map_cells,
            "1 to 2^40",
        )?;
        check(
            (1..=100_000).contains(&self.max_vehicles),
            "max_vehicles",
            self.max_vehicles,
            "1 to 100000",
        )?;
        check(
            self.reload_interval_ms <= 3_600_000,
            "reload_interval_ms",
            self.reload_interval_ms,
            "0 (never) to 3600000 ms",
        )?;
        check(
            self.drain_delay_ms <= 600_000,
            "drain_delay_ms",
            self.drain_delay_ms,
            "0 to 600000 ms",
        )?;
        check(
            (64..=1 << 30).contains(&self.max_http_body_bytes),
            "max_http_body_bytes",
            self.max_http_body_bytes,
            "64 bytes to 1 GiB",
        )?;
        check(
            self.grace_period_ms <= 600_000,
            "grace_period_ms",
            self.grace_period_ms,
            "0 to 600000 ms",
        )?;
        Ok(())
    }

    /// Worker threads to start: `workers`, or one per core.
    pub fn worker_count(&self) -> usize {
        if self.workers > 0 {
            self.workers
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        }
    }

    /// [`Self::default_budget_ms`] as a duration.
    pub fn default_budget(&self) -> Duration {
        Duration::from_millis(self.default_budget_ms)
    }

    /// [`Self::max_budget_ms`] as a duration.
    pub fn max_budget(&self) -> Duration {
        Duration::from_millis(self.max_budget_ms)
    }
}

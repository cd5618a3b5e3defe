//! Prometheus metrics: request counts by method and status code, latency and planning-time
//! histograms, and the worker pool's load, served as text on `/metrics`.
//!
//! **Advanced API**: public for the `trackplan` binary and the service tests.

use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::{exponential_buckets, Histogram};
use prometheus_client::registry::Registry;
use std::net::SocketAddr;
use std::time::Duration;

/// A gRPC method and the status code it answered with.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct CallLabels {
    method: String,
    code: String,
}

/// A gRPC method.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct MethodLabels {
    method: String,
}

fn latency_histogram() -> Histogram {
    // 0.25 ms to about 8 s.
    Histogram::new(exponential_buckets(0.000_25, 2.0, 16))
}

/// The service's metrics.
#[derive(Debug)]
pub struct Metrics {
    registry: Registry,
    calls: Family<CallLabels, Counter>,
    latency: Family<MethodLabels, Histogram, fn() -> Histogram>,
    planning: Histogram,
    queued: Gauge,
    busy: Gauge,
    in_flight: Gauge,
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new()
    }
}

impl Metrics {
    /// Empty metrics, registered.
    pub fn new() -> Self {
        let mut registry = Registry::with_prefix("trackplan");
        let calls = Family::<CallLabels, Counter>::default();
        registry.register(
            "grpc_requests",
            "gRPC calls by method and status code",
            calls.clone(),
        );
        let latency = Family::<MethodLabels, Histogram, fn() -> Histogram>::new_with_constructor(
            latency_histogram,
        );
        registry.register(
            "grpc_request_duration_seconds",
            "Time from receiving a call to answering it (s)",
            latency.clone(),
        );
        let planning = latency_histogram();
        registry.register(
            "planning_duration_seconds",
            "Time a worker spent planning (s)",
            planning.clone(),
        );
        let queued = Gauge::default();
        registry.register("pool_queued", "Plans waiting for a worker", queued.clone());
        let busy = Gauge::default();
        registry.register("pool_busy", "Workers planning now", busy.clone());
        let in_flight = Gauge::default();
        registry.register(
            "plans_in_flight",
            "Plan calls being served",
            in_flight.clone(),
        );
        Self {
            registry,
            calls,
            latency,
            planning,
            queued,
            busy,
            in_flight,
        }
    }

    /// Counts one answered call.
    pub fn record_call(&self, method: &str, code: tonic::Code, elapsed: Duration) {
        self.calls
            .get_or_create(&CallLabels {
                method: method.to_string(),
                code: format!("{code:?}"),
            })
            .inc();
        self.latency
            .get_or_create(&MethodLabels {
                method: method.to_string(),
            })
            .observe(elapsed.as_secs_f64());
    }

    /// Counts one answered call by its outcome, timed from `started`.
    pub(crate) fn record_outcome<T>(
        &self,
        method: &str,
        started: std::time::Instant,
        outcome: &Result<T, tonic::Status>,
    ) {
        let code = outcome
            .as_ref()
            .map_or_else(tonic::Status::code, |_| tonic::Code::Ok);
        self.record_call(method, code, started.elapsed());
    }

    /// Records a worker's planning time.
    pub fn record_planning(&self, elapsed: Duration) {
        self.planning.observe(elapsed.as_secs_f64());
    }

    /// The text exposition, with the pool gauges read now.
    pub fn encode(&self, queued: usize, busy: usize, in_flight: usize) -> String {
        self.queued.set(queued as i64);
        self.busy.set(busy as i64);
        self.in_flight.set(in_flight as i64);
        let mut out = String::new();
        // Writing into a String cannot fail.
        let _ = prometheus_client::encoding::text::encode(&mut out, &self.registry);
        out
    }
}

/// Where a metrics listener is bound.
pub fn describe(addr: SocketAddr) -> String {
    format!("http://{addr}/metrics")
}

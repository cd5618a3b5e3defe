//! The gRPC tests' helpers: a real server on an ephemeral port (on its own runtime, so it
//! outlives each test's runtime), generated clients, and test maps.

use super::maps_dir;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};
use tonic::transport::Channel;
use trackplan::service::proto;
use trackplan::service::proto::planner_client::PlannerClient;
use trackplan::service::{RunningServer, ServiceConfig, ServiceState};

/// A config serving a fresh copy of `maps/` on an ephemeral loopback port (puts are
/// written to the served directory, and the shipped one must stay as shipped).
pub fn config() -> ServiceConfig {
    ServiceConfig {
        listen: SocketAddr::from(([127, 0, 0, 1], 0)),
        maps_dir: maps_copy(),
        vehicles_dir: None,
        drain_delay_ms: 0,
        ..ServiceConfig::default()
    }
}

/// A new directory holding copies of the shipped maps' files.
pub fn maps_copy() -> PathBuf {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "trackplan-maps-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(maps_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e != "md") {
            std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
        }
    }
    dir
}

/// A running server and the runtime it runs on.
pub struct TestServer {
    /// Where it listens.
    pub addr: SocketAddr,
    /// Its shared state.
    pub state: Arc<ServiceState>,
    /// Where the HTTP listener (`/metrics`, the viewer) listens, if enabled.
    pub http_addr: Option<SocketAddr>,
    server: Option<RunningServer>,
    runtime: Option<tokio::runtime::Runtime>,
}

impl TestServer {
    /// Starts a server with `config` and the trap map put under the id `trap`.
    pub fn start(config: ServiceConfig) -> Self {
        // On a thread of its own: tests call this from inside their own runtime.
        let (runtime, server) = std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
                .unwrap();
            let server = runtime.block_on(trackplan::service::start(config)).unwrap();
            (runtime, server)
        })
        .join()
        .unwrap();
        let addr = server.local_addr();
        let http_addr = server.http_addr();
        let state = server.state().clone();
        let handle = trackplan::map::MapHandle::new(trap_grid());
        state.put_map("trap", handle, None).unwrap();
        Self {
            addr,
            http_addr,
            state,
            server: Some(server),
            runtime: Some(runtime),
        }
    }

    /// Starts the shutdown sequence.
    pub fn begin_shutdown(&self) {
        if let Some(s) = &self.server {
            s.begin_shutdown();
        }
    }

    /// Shuts down and waits until the server has stopped; returns how long that took.
    pub fn stop(&mut self) -> Duration {
        let started = Instant::now();
        if let (Some(server), Some(rt)) = (self.server.take(), self.runtime.as_ref()) {
            server.begin_shutdown();
            std::thread::scope(|s| s.spawn(|| rt.block_on(server.wait())).join())
                .unwrap()
                .unwrap();
        }
        started.elapsed()
    }
}

impl Drop for TestServer {
    fn drop(&mut self) {
        self.state.in_flight.cancel_all();
        if let Some(rt) = self.runtime.take() {
            rt.shutdown_background();
        }
    }
}

/// One server with the default config for a whole test binary.
pub fn shared() -> &'static TestServer {
    static S: OnceLock<TestServer> = OnceLock::new();
    S.get_or_init(|| TestServer::start(config()))
}

/// A connected channel.
pub async fn channel(addr: SocketAddr) -> Channel {
    Channel::from_shared(format!("http://{addr}"))
        .unwrap()
        .connect()
        .await
        .unwrap()
}

/// A Planner client.
pub async fn planner(addr: SocketAddr) -> PlannerClient<Channel> {
    PlannerClient::new(channel(addr).await)
}

/// A pose message.
pub fn pose(x: f64, y: f64, yaw: f64) -> proto::Pose2D {
    proto::Pose2D { x, y, yaw }
}

/// The README's example: across the shipped warehouse.
pub fn warehouse_request() -> proto::PlanRequest {
    proto::PlanRequest {
        request_id: "warehouse-example".into(),
        map_id: "warehouse".into(),
        start: Some(pose(2.0, 3.0, std::f64::consts::FRAC_PI_2)),
        goal: Some(pose(20.0, 16.0, 0.0)),
        ..Default::default()
    }
}

/// A request on the trap map that searches for a long time: the goal room is reachable in
/// the 2D relaxation (through a 0.65 m corridor with a right-angle bend, which the 0.6 m
/// inscribed disc passes) but not by the 0.8 m x 0.6 m body, which cannot turn that corner,
/// so the search explores the whole 40 m x 40 m hall before it could give up.
pub fn long_request(budget: Duration) -> proto::PlanRequest {
    proto::PlanRequest {
        request_id: "long".into(),
        map_id: "trap".into(),
        start: Some(pose(5.0, 5.0, 0.0)),
        goal: Some(pose(34.0, 34.0, 0.0)),
        time_budget: Some(prost_types::Duration {
            seconds: budget.as_secs() as i64,
            nanos: budget.subsec_nanos() as i32,
        }),
        ..Default::default()
    }
}

/// The trap map: a 40 m x 40 m walled hall at 0.1 m, and in its top-right corner a solid
/// block with a 6 m x 6 m room carved out, reached by an L-shaped 0.65 m corridor.
pub fn trap_grid() -> trackplan::map::OccupancyGrid {
    use trackplan::map::{Cell, MapLimits, OccupancyGrid};
    let res = 0.1;
    let n = 400;
    let mut g = OccupancyGrid::filled(
        n,
        n,
        res,
        trackplan::geometry::Pose2::default(),
        Cell::Free,
        MapLimits::default(),
    )
    .unwrap();
    let centre = |i: usize| (i as f64 + 0.5) * res;
    let inside = |x: f64, y: f64, x0: f64, y0: f64, x1: f64, y1: f64| {
        x >= x0 && x <= x1 && y >= y0 && y <= y1
    };
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (centre(i), centre(j));
            let border = i == 0 || j == 0 || i == n - 1 || j == n - 1;
            let block = inside(x, y, 25.0, 24.0, 38.0, 38.0);
            let room = inside(x, y, 31.0, 31.0, 37.0, 37.0);
            let corridor = inside(x, y, 24.9, 26.0, 33.3, 26.65);
            let riser = inside(x, y, 32.65, 26.0, 33.3, 31.1);
            if border || (block && !room && !corridor && !riser) {
                g.set(i, j, Cell::Occupied);
            }
        }
    }
    g
}

/// Waits until `f` holds, polling every 10 ms, for at most `limit`.
pub fn wait_until(limit: Duration, mut f: impl FnMut() -> bool) -> bool {
    let started = Instant::now();
    while started.elapsed() < limit {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    f()
}

/// The field names of a status's BadRequest detail.
pub fn bad_fields(status: &tonic::Status) -> Vec<String> {
    use tonic_types::StatusExt;
    status
        .get_details_bad_request()
        .map(|b| b.field_violations.into_iter().map(|v| v.field).collect())
        .unwrap_or_default()
}

/// The reason metadata of a status (set by the server, never by the client library).
pub fn reason(status: &tonic::Status) -> Option<String> {
    trackplan::service::status::reason_of(status)
}

/// An HTTP/1.1 answer: the status code, the headers (names in lower case) and the body.
pub struct HttpAnswer {
    /// The status code.
    pub status: u16,
    /// The headers, names in lower case.
    pub headers: Vec<(String, String)>,
    /// The body.
    pub body: String,
}

impl HttpAnswer {
    /// The body as JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body).unwrap_or_else(|e| panic!("{e}: {}", self.body))
    }

    /// A header's value.
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }
}

/// Sends `method path` with `body` (if any) to `addr` over a fresh connection and reads the
/// whole answer (the server closes the connection after it).
pub async fn http(addr: SocketAddr, method: &str, path: &str, body: Option<&[u8]>) -> HttpAnswer {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    let mut request =
        format!("{method} {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n");
    if let Some(b) = body {
        request += &format!(
            "Content-Type: application/json\r\nContent-Length: {}\r\n",
            b.len()
        );
    }
    request += "\r\n";
    stream.write_all(request.as_bytes()).await.unwrap();
    if let Some(b) = body {
        // A server that refuses a large body may close before reading all of it.
        let _ = stream.write_all(b).await;
    }
    let mut raw = Vec::new();
    let _ = stream.read_to_end(&mut raw).await;
    let text = String::from_utf8(raw).unwrap();
    let (head, body) = text
        .split_once("\r\n\r\n")
        .unwrap_or_else(|| panic!("no HTTP answer: {text:?}"));
    let mut lines = head.lines();
    let status = lines
        .next()
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no status line: {head}"));
    let headers = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(n, v)| (n.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    HttpAnswer {
        status,
        headers,
        body: body.to_string(),
    }
}

//! `trackplan loadtest`: concurrent gRPC clients on loopback against a server (started in
//! this process unless `--addr` names one), with the in-process planning time of the same
//! requests, the transport floor (health calls), an overload phase, deadline overshoot and
//! resident memory over the run.

use super::{emit_json, outln, CliError};
use clap::Args;
use serde_json::json;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tonic::transport::Channel;
use tonic::Code;
use trackplan::service::proto;
use trackplan::service::proto::planner_client::PlannerClient;
use trackplan::service::{self, ServiceConfig};
use trackplan::tools::pairs::{read_pairs, Pair};

/// Arguments of `trackplan loadtest`.
#[derive(Debug, Args)]
pub struct LoadtestArgs {
    /// Maps directory of the server started here [default: maps].
    #[arg(long, default_value = "maps")]
    pub maps: PathBuf,
    /// Map the requests plan on [default: warehouse, with built-in requests].
    #[arg(long, default_value = "warehouse")]
    pub map_id: String,
    /// Start/goal pairs (JSON array of `{"start": [x, y, yaw], "goal": [x, y, yaw]}`) on
    /// `--map-id`; without it, built-in requests across the shipped warehouse.
    #[arg(long)]
    pub pairs: Option<PathBuf>,
    /// Use at most this many pairs.
    #[arg(long)]
    pub count: Option<usize>,
    /// Concurrent clients in the main phase [default: one per planning worker].
    #[arg(long)]
    pub clients: Option<usize>,
    /// Length of the main phase, s [default: 10, or 600 with --soak].
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Length of the overload phase (4x the pool's capacity in clients), s; 0 skips it.
    #[arg(long, default_value_t = 3.0)]
    pub overload_s: f64,
    /// Deadline-overshoot probes: calls whose deadline is shorter than their plan needs.
    #[arg(long, default_value_t = 200)]
    pub deadline_probes: usize,
    /// Soak: a 10-minute main phase (unless --duration-s says otherwise) with half the plans
    /// timed (20 ms profiles); fails unless resident memory after the first tenth stays
    /// within 10 %.
    #[arg(long)]
    pub soak: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Length of a soak's main phase unless `--duration-s` is given (s).
const SOAK_S: f64 = 600.0;

/// Largest resident-memory growth a soak accepts after its first tenth (fraction).
const SOAK_RSS_GROWTH: f64 = 0.10;

fn pose(p: [f64; 3]) -> proto::Pose2D {
    proto::Pose2D {
        x: p[0],
        y: p[1],
        yaw: p[2],
    }
}

/// The request set: the pairs file, or routes across the shipped warehouse.
fn requests(args: &LoadtestArgs) -> Result<Vec<proto::PlanRequest>, CliError> {
    let pairs: Vec<Pair> = match &args.pairs {
        Some(path) => read_pairs(path)?,
        None => {
            use std::f64::consts::{FRAC_PI_2, PI};
            [
                ([2.0, 3.0, FRAC_PI_2], [20.0, 16.0, 0.0]),
                ([2.0, 3.0, FRAC_PI_2], [28.0, 3.0, 0.0]),
                ([15.0, 10.0, 0.0], [6.0, 16.0, PI]),
                ([27.0, 10.0, FRAC_PI_2], [2.0, 3.0, -FRAC_PI_2]),
                ([6.0, 16.0, 0.0], [27.0, 10.0, -FRAC_PI_2]),
            ]
        }
        .into_iter()
        .map(|(start, goal)| Pair { start, goal })
        .collect(),
    };
    let n = args.count.unwrap_or(usize::MAX).min(pairs.len());
    if n == 0 {
        return Err("the pairs file has no pairs".into());
    }
    Ok(pairs
        .into_iter()
        .take(n)
        .enumerate()
        .map(|(i, p)| proto::PlanRequest {
            request_id: format!("load-{i}"),
            map_id: args.map_id.clone(),
            start: Some(pose(p.start)),
            goal: Some(pose(p.goal)),
            omit_poses: false,
            profile_sample_period: (args.soak && i % 2 == 1).then_some(0.02),
            ..Default::default()
        })
        .collect())
}

/// The `q`-quantile (0..1) of sorted values, interpolating between neighbours.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// Resident memory of this process (MiB), from /proc (Linux); NaN elsewhere.
fn rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map_or(f64::NAN, |pages| pages * 4096.0 / (1024.0 * 1024.0))
}

async fn connect(addr: SocketAddr) -> Result<Channel, CliError> {
    Ok(Channel::from_shared(format!("http://{addr}"))?
        .connect()
        .await?)
}

/// One phase's outcome.
#[derive(Debug, Default)]
struct Phase {
    latencies_ms: Vec<f64>,
    codes: std::collections::BTreeMap<String, usize>,
    seconds: f64,
}

impl Phase {
    fn ok(&self) -> usize {
        self.codes.get("Ok").copied().unwrap_or(0)
    }
    fn summary(&self) -> serde_json::Value {
        let lat = sorted(self.latencies_ms.clone());
        json!({
            "calls": lat.len(), "codes": self.codes, "seconds": self.seconds,
            "throughput_per_s": self.ok() as f64 / self.seconds,
            "p50_ms": quantile(&lat, 0.5), "p99_ms": quantile(&lat, 0.99),
        })
    }
}

/// `clients` tasks calling round-robin over `requests` for `seconds`.
async fn run_phase(
    addr: SocketAddr,
    requests: &[proto::PlanRequest],
    clients: usize,
    seconds: f64,
    rss: &mut Vec<(f64, f64)>,
) -> Result<Phase, CliError> {
    let started = Instant::now();
    let end = started + Duration::from_secs_f64(seconds);
    let mut tasks = Vec::with_capacity(clients);
    for c in 0..clients {
        let mut client = PlannerClient::new(connect(addr).await?);
        let requests = requests.to_vec();
        tasks.push(tokio::spawn(async move {
            let mut out = Vec::new();
            let mut i = c;
            while Instant::now() < end {
                let request = requests[i % requests.len()].clone();
                i += 1;
                let t = Instant::now();
                let code = match client.plan(request).await {
                    Ok(_) => Code::Ok,
                    Err(e) => e.code(),
                };
                out.push((t.elapsed().as_secs_f64() * 1e3, code));
            }
            out
        }));
    }
    let sampler = async {
        while Instant::now() < end {
            rss.push((started.elapsed().as_secs_f64(), rss_mib()));
            tokio::time::sleep(Duration::from_millis(500)).await;
        }
    };
    let (results, ()) = tokio::join!(futures_join(tasks), sampler);
    let mut phase = Phase {
        seconds: started.elapsed().as_secs_f64(),
        ..Phase::default()
    };
    for task in results {
        for (ms, code) in task? {
            phase.latencies_ms.push(ms);
            *phase.codes.entry(format!("{code:?}")).or_default() += 1;
        }
    }
    Ok(phase)
}

async fn futures_join<T>(
    tasks: Vec<tokio::task::JoinHandle<T>>,
) -> Vec<Result<T, tokio::task::JoinError>> {
    let mut out = Vec::with_capacity(tasks.len());
    for t in tasks {
        out.push(t.await);
    }
    out
}

/// Serial calls: gRPC latency minus the in-process planning time of the same request.
async fn added_latency(
    addr: SocketAddr,
    server: &service::RunningServer,
    requests: &[proto::PlanRequest],
    rounds: usize,
) -> Result<Latencies, CliError> {
    let state = server.state();
    let record = state
        .vehicle(service::DEFAULT_VEHICLE_ID)
        .ok_or("no default vehicle")?;
    let planner = record.planner(trackplan::model::ModelKind::Fitted).clone();
    let mut client = PlannerClient::new(connect(addr).await?);
    let (mut local_ms, mut added_ms, mut overhead_ms) = (Vec::new(), Vec::new(), Vec::new());
    // The very first call on the fresh server, before anything else has planned.
    let t = Instant::now();
    client.plan(requests[0].clone()).await?;
    let first_ms = t.elapsed().as_secs_f64() * 1e3;
    let mut again_ms = Vec::new();
    // Round 0 warms the goal fields both sides share; it is not recorded.
    for round in 0..=rounds {
        for r in requests {
            let input = service::convert::plan_input(r, &state.config)
                .map_err(|v| format!("request {}: {:?}", r.request_id, v))?;
            let map = state.map(&input.map_id).ok_or("unknown map")?;
            let (p, m, q) = (planner.clone(), map.clone(), input.request.clone());
            let t = Instant::now();
            let local = tokio::task::spawn_blocking(move || p.plan(&m.handle, None, &q)).await?;
            let local_elapsed = t.elapsed().as_secs_f64() * 1e3;
            if local.is_err() {
                continue;
            }
            let t = Instant::now();
            let remote = client.plan(r.clone()).await;
            let remote_elapsed = t.elapsed().as_secs_f64() * 1e3;
            if r.request_id == requests[0].request_id && round > 0 {
                again_ms.push(remote_elapsed);
            }
            if let (Ok(remote), true) = (remote, round > 0) {
                local_ms.push(local_elapsed);
                added_ms.push(remote_elapsed - local_elapsed);
                let server_ms = remote
                    .get_ref()
                    .stats
                    .as_ref()
                    .map_or(0.0, |s| s.planning_ms);
                overhead_ms.push(remote_elapsed - server_ms);
            }
        }
    }
    Ok(Latencies {
        local_ms,
        added_ms,
        overhead_ms,
        first_ms,
        again_ms,
    })
}

/// Serial latencies of the request set (ms).
struct Latencies {
    /// In-process planning time.
    local_ms: Vec<f64>,
    /// gRPC round trip minus the in-process time of the same request.
    added_ms: Vec<f64>,
    /// gRPC round trip minus the server's reported planning time.
    overhead_ms: Vec<f64>,
    /// The first call on the fresh server.
    first_ms: f64,
    /// Later calls of that same request.
    again_ms: Vec<f64>,
}

/// Health-check latencies (ms): the transport's floor.
async fn health_floor(addr: SocketAddr, calls: usize) -> Result<Vec<f64>, CliError> {
    let mut health = tonic_health::pb::health_client::HealthClient::new(connect(addr).await?);
    let mut out = Vec::with_capacity(calls);
    for _ in 0..calls {
        let t = Instant::now();
        health
            .check(tonic_health::pb::HealthCheckRequest {
                service: String::new(),
            })
            .await?;
        out.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(out)
}

/// Calls whose deadline is half their plan's in-process time (10 ms at least): how late (ms) each answer
/// came after the deadline (negative: before).
async fn deadline_overshoot(
    addr: SocketAddr,
    requests: &[proto::PlanRequest],
    local_ms: &[f64],
    probes: usize,
) -> Result<(Vec<f64>, usize), CliError> {
    let mut client = PlannerClient::new(connect(addr).await?);
    let mut late = Vec::with_capacity(probes);
    let mut server_answered = 0;
    for i in 0..probes {
        let r = &requests[i % requests.len()];
        let need = local_ms
            .get(i % local_ms.len().max(1))
            .copied()
            .unwrap_or(10.0);
        let deadline = Duration::from_secs_f64((need / 2.0).clamp(10.0, 500.0) / 1e3);
        let mut request = tonic::Request::new(r.clone());
        request.set_timeout(deadline);
        let t = Instant::now();
        let outcome = client.plan(request).await;
        let took = t.elapsed();
        // A status with a reason came from the server; the client library's own timeout
        // carries none.
        match &outcome {
            Ok(_) => server_answered += 1,
            Err(e) if trackplan::service::status::reason_of(e).is_some() => server_answered += 1,
            Err(_) => {}
        }
        late.push((took.as_secs_f64() - deadline.as_secs_f64()) * 1e3);
    }
    Ok((late, server_answered))
}

/// Runs `trackplan loadtest`.
pub fn run(args: LoadtestArgs) -> Result<(), CliError> {
    let duration_s = args
        .duration_s
        .unwrap_or(if args.soak { SOAK_S } else { 10.0 });
    if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= 3600.0) {
        return Err(format!("--duration-s must be 0 to 3600 s, got {duration_s}").into());
    }
    if !(args.overload_s.is_finite() && (0.0..=3600.0).contains(&args.overload_s)) {
        return Err(format!("--overload-s must be 0 to 3600 s, got {}", args.overload_s).into());
    }
    let requests = requests(&args)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    runtime.block_on(async move {
        let config = ServiceConfig {
            listen: SocketAddr::from(([127, 0, 0, 1], 0)),
            maps_dir: args.maps.clone(),
            ..ServiceConfig::default()
        };
        let spinner = super::progress::spinner("starting the server");
        let server = service::start(config).await?;
        let addr = server.local_addr();
        let workers = server.state().pool.workers();
        let capacity = workers + server.state().pool.queue_capacity();
        let mut rss = Vec::new();

        spinner.set_message("timing each request in process and over gRPC");
        let serial = added_latency(addr, &server, &requests, 3).await?;
        let (local, added, overhead) = (serial.local_ms, serial.added_ms, serial.overhead_ms);
        let (first_ms, again) = (serial.first_ms, sorted(serial.again_ms));
        spinner.set_message("health calls (the transport's floor)");
        let health = sorted(health_floor(addr, 500).await?);
        let clients = args.clients.unwrap_or(workers).max(1);
        spinner.set_message(format!("main phase: {clients} clients for {duration_s} s"));
        let main = run_phase(addr, &requests, clients, duration_s, &mut rss).await?;
        let overload = if args.overload_s > 0.0 {
            let overload_s = args.overload_s;
            spinner.set_message(format!("overload phase: {} clients for {overload_s} s", 4 * capacity));
            Some(run_phase(addr, &requests, 4 * capacity, overload_s, &mut Vec::new()).await?)
        } else {
            None
        };
        spinner.set_message("calls with deadlines shorter than their plans");
        let (late, server_answered) =
            deadline_overshoot(addr, &requests, &local, args.deadline_probes).await?;
        spinner.set_message("shutting the server down");
        server.begin_shutdown();
        server.wait().await?;
        spinner.finish_and_clear();

        let (local, added, late) = (sorted(local), sorted(added), sorted(late));
        let overhead = sorted(overhead);
        let rss_first = rss.first().map_or(f64::NAN, |r| r.1);
        let rss_last = rss.last().map_or(f64::NAN, |r| r.1);
        let unexpected = |p: &Phase, allowed: &[&str]| -> usize {
            p.codes
                .iter()
                .filter(|(c, _)| !allowed.contains(&c.as_str()))
                .map(|(_, n)| n)
                .sum()
        };
        let quartiles = [0.25, 0.5, 0.75].map(|q| {
            let i = ((rss.len().max(1) - 1) as f64 * q) as usize;
            rss.get(i).map_or(f64::NAN, |r| r.1)
        });
        let report = json!({
            "requests": requests.len(), "workers": workers, "queue": capacity - workers,
            "in_process_p50_ms": quantile(&local, 0.5),
            "added_p50_ms": quantile(&added, 0.5), "added_p99_ms": quantile(&added, 0.99),
            "overhead_p50_ms": quantile(&overhead, 0.5), "overhead_p99_ms": quantile(&overhead, 0.99),
            "health_p50_ms": quantile(&health, 0.5),
            "first_call_ms": first_ms, "same_request_later_p50_ms": quantile(&again, 0.5),
            "main": main.summary(), "main_clients": clients,
            "main_unexpected_errors": unexpected(&main, &["Ok"]),
            "overload": overload.as_ref().map(Phase::summary),
            "overload_clients": 4 * capacity,
            "overload_unexpected_errors": overload.as_ref().map(|p| unexpected(p, &["Ok", "ResourceExhausted"])),
            "deadline_overshoot_p50_ms": quantile(&late, 0.5),
            "deadline_overshoot_p99_ms": quantile(&late, 0.99),
            "deadline_answered_by_server": server_answered, "deadline_probes": late.len(),
            "rss_mib_start": rss_first, "rss_mib_end": rss_last,
            "rss_mib_max": rss.iter().map(|r| r.1).fold(f64::NAN, f64::max),
            "rss_mib_quartiles": quartiles,
            "rss_growth_after_first_tenth": rss_growth(&rss),
        });
        if args.json {
            emit_json(&report)?;
        } else {
            print_report(&report)?;
        }
        let growth = rss_growth(&rss);
        if args.soak && (growth.is_nan() || growth > SOAK_RSS_GROWTH) {
            return Err(format!(
                "soak: resident memory grew {:.1} % after the first tenth (limit {:.0} %)",
                100.0 * growth,
                100.0 * SOAK_RSS_GROWTH
            )
            .into());
        }
        Ok(())
    })
}

/// Growth of resident memory from the end of the first tenth of `rss` (time s, MiB) to its
/// largest value after that (fraction).
fn rss_growth(rss: &[(f64, f64)]) -> f64 {
    let Some(&(end, _)) = rss.last() else {
        return f64::NAN;
    };
    let tenth = rss
        .iter()
        .find(|r| r.0 >= 0.1 * end)
        .map_or(f64::NAN, |r| r.1);
    let later = rss
        .iter()
        .filter(|r| r.0 >= 0.1 * end)
        .map(|r| r.1)
        .fold(f64::NAN, f64::max);
    later / tenth - 1.0
}

fn print_report(r: &serde_json::Value) -> Result<(), CliError> {
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    outln!(
        "{} requests, {} workers, queue {}",
        r["requests"],
        r["workers"],
        r["queue"]
    )?;
    outln!(
        "in-process planning p50 {:.2} ms; gRPC round trip minus in-process time p50 {:.3} ms (p99 {:.3})",
        f(&r["in_process_p50_ms"]),
        f(&r["added_p50_ms"]),
        f(&r["added_p99_ms"]),
    )?;
    outln!(
        "round trip minus the server's planning time p50 {:.3} ms (p99 {:.3}); health call p50 {:.3} ms",
        f(&r["overhead_p50_ms"]),
        f(&r["overhead_p99_ms"]),
        f(&r["health_p50_ms"])
    )?;
    outln!(
        "first call on the fresh server {:.2} ms; the same request later p50 {:.2} ms",
        f(&r["first_call_ms"]),
        f(&r["same_request_later_p50_ms"])
    )?;
    let m = &r["main"];
    outln!(
        "main: {} clients, {:.1} s, {} calls, {:.1} plans/s, p50 {:.2} ms, p99 {:.2} ms, codes {}, unexpected errors {}",
        r["main_clients"],
        f(&m["seconds"]),
        m["calls"],
        f(&m["throughput_per_s"]),
        f(&m["p50_ms"]),
        f(&m["p99_ms"]),
        m["codes"],
        r["main_unexpected_errors"]
    )?;
    if !r["overload"].is_null() {
        let o = &r["overload"];
        outln!(
            "overload: {} clients, {} calls, codes {}, unexpected errors {}",
            r["overload_clients"],
            o["calls"],
            o["codes"],
            r["overload_unexpected_errors"]
        )?;
    }
    outln!(
        "deadline overshoot: p50 {:.2} ms, p99 {:.2} ms ({} of {} answered by the server)",
        f(&r["deadline_overshoot_p50_ms"]),
        f(&r["deadline_overshoot_p99_ms"]),
        r["deadline_answered_by_server"],
        r["deadline_probes"]
    )?;
    let q = &r["rss_mib_quartiles"];
    outln!(
        "resident memory over the main phase: {:.1} MiB at the start, {:.1} / {:.1} / {:.1} MiB at 1/4, 1/2, 3/4, {:.1} MiB at the end, {:.1} MiB max",
        f(&r["rss_mib_start"]),
        f(&q[0]),
        f(&q[1]),
        f(&q[2]),
        f(&r["rss_mib_end"]),
        f(&r["rss_mib_max"])
    )?;
    outln!(
        "resident memory growth after the first tenth: {:.1} %",
        100.0 * f(&r["rss_growth_after_first_tenth"])
    )?;
    Ok(())
}

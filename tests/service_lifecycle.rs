//! The service under time pressure: deadlines, cancellation, overload and shutdown, each on
//! its own server with a real listener.

mod support;

use std::time::{Duration, Instant};
use support::service::*;
use tonic::Code;
use tonic_health::pb::health_check_response::ServingStatus;
use tonic_health::pb::health_client::HealthClient;
use tonic_health::pb::HealthCheckRequest;

fn small_pool(workers: usize, queue: usize) -> trackplan::service::ServiceConfig {
    trackplan::service::ServiceConfig {
        workers,
        queue,
        ..config()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_server_answers_deadline_exceeded_before_the_clients_deadline() {
    let server = TestServer::start(small_pool(2, 4));
    let mut client = planner(server.addr).await;
    for deadline_ms in [100u64, 250, 500] {
        let mut request = tonic::Request::new(long_request(Duration::from_secs(20)));
        request.set_timeout(Duration::from_millis(deadline_ms));
        let started = Instant::now();
        let e = client.plan(request).await.unwrap_err();
        let took = started.elapsed();
        assert_eq!(
            e.code(),
            Code::DeadlineExceeded,
            "{deadline_ms} ms: {e:?} after {took:?}"
        );
        // The reason is set by the server: the client library's own timeout carries none.
        let why = reason(&e);
        assert!(
            matches!(why.as_deref(), Some("timeout" | "deadline_exceeded")),
            "{deadline_ms} ms: answered by {why:?} after {took:?}"
        );
        assert!(
            took < Duration::from_millis(deadline_ms),
            "{took:?} for {deadline_ms} ms"
        );
        // The search used most of the time it had.
        assert!(
            took > Duration::from_millis(deadline_ms * 6 / 10),
            "{took:?}"
        );
    }
    assert!(wait_until(Duration::from_secs(2), || server
        .state
        .pool
        .busy()
        == 0));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_goes_away_frees_its_worker() {
    let server = TestServer::start(small_pool(1, 0));
    let addr = server.addr;
    let call = tokio::spawn(async move {
        let mut client = planner(addr).await;
        client.plan(long_request(Duration::from_secs(20))).await
    });
    assert!(wait_until(Duration::from_secs(5), || server
        .state
        .pool
        .busy()
        == 1));
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(
        server.state.pool.busy(),
        1,
        "the long plan should still be running"
    );
    // Dropping the call resets the HTTP/2 stream; the server drops the handler.
    call.abort();
    let freed = Instant::now();
    assert!(
        wait_until(Duration::from_secs(2), || server.state.pool.busy() == 0),
        "the worker is still busy after the client went away"
    );
    assert!(
        freed.elapsed() < Duration::from_millis(500),
        "{:?}",
        freed.elapsed()
    );
    assert!(server.state.in_flight.is_empty());
    // The freed worker serves the next call.
    let mut client = planner(addr).await;
    assert!(client.plan(warehouse_request()).await.is_ok());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_answers_resource_exhausted_at_once() {
    let server = TestServer::start(small_pool(1, 1));
    let addr = server.addr;
    let mut calls = Vec::new();
    for _ in 0..2 {
        calls.push(tokio::spawn(async move {
            let mut client = planner(addr).await;
            client.plan(long_request(Duration::from_millis(1500))).await
        }));
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(wait_until(Duration::from_secs(5), || {
        server.state.pool.busy() == 1 && server.state.pool.queued() == 1
    }));
    let mut client = planner(addr).await;
    let started = Instant::now();
    let e = client.plan(warehouse_request()).await.unwrap_err();
    assert_eq!(e.code(), Code::ResourceExhausted, "{e:?}");
    assert_eq!(reason(&e).as_deref(), Some("overloaded"));
    assert!(
        started.elapsed() < Duration::from_millis(100),
        "{:?}",
        started.elapsed()
    );
    // The accepted ones run to their own budget.
    for call in calls {
        let e = call.await.unwrap().unwrap_err();
        assert_eq!(e.code(), Code::DeadlineExceeded);
        assert_eq!(reason(&e).as_deref(), Some("timeout"));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_turns_health_off_refuses_new_calls_and_cancels_after_the_grace_period() {
    let mut config = small_pool(1, 4);
    config.drain_delay_ms = 600;
    config.grace_period_ms = 300;
    let mut server = TestServer::start(config);
    let addr = server.addr;
    let channel = channel(addr).await;
    let mut health = HealthClient::new(channel.clone());
    let check = HealthCheckRequest {
        service: "trackplan.v1.Planner".into(),
    };
    let serving = health
        .check(check.clone())
        .await
        .unwrap()
        .into_inner()
        .status;
    assert_eq!(serving, ServingStatus::Serving as i32);
    let long = tokio::spawn(async move {
        let mut client = planner(addr).await;
        client.plan(long_request(Duration::from_secs(20))).await
    });
    assert!(wait_until(Duration::from_secs(5), || server
        .state
        .pool
        .busy()
        == 1));

    server.begin_shutdown();
    assert!(wait_until(Duration::from_secs(1), || server
        .state
        .draining
        .load(std::sync::atomic::Ordering::SeqCst)));
    // During the drain delay: NOT_SERVING, and new plans are UNAVAILABLE.
    let status = health.check(check).await.unwrap().into_inner().status;
    assert_eq!(status, ServingStatus::NotServing as i32);
    let mut client = trackplan::service::proto::planner_client::PlannerClient::new(channel);
    let e = client.plan(warehouse_request()).await.unwrap_err();
    assert_eq!(e.code(), Code::Unavailable, "{e:?}");
    assert_eq!(reason(&e).as_deref(), Some("shutting_down"));

    // The long plan is cancelled by the server once the grace period is over.
    let took = server.stop();
    let e = long.await.unwrap().unwrap_err();
    assert_eq!(e.code(), Code::Unavailable, "{e:?}");
    assert!(took < Duration::from_secs(3), "shutdown took {took:?}");
    assert_eq!(server.state.pool.busy(), 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_count_calls_by_method_and_code() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut config = config();
    config.http_addr = Some(std::net::SocketAddr::from(([127, 0, 0, 1], 0)));
    let server = TestServer::start(config);
    let metrics = server.http_addr.expect("metrics enabled");
    let mut client = planner(server.addr).await;
    client.plan(warehouse_request()).await.unwrap();
    client.plan(warehouse_request()).await.unwrap();
    let bad = trackplan::service::proto::PlanRequest {
        map_id: "atlantis".into(),
        ..warehouse_request()
    };
    client.plan(bad).await.unwrap_err();
    // The answer can arrive before the worker has finished its own bookkeeping.
    assert!(wait_until(Duration::from_secs(2), || server
        .state
        .pool
        .busy()
        == 0));
    let mut stream = tokio::net::TcpStream::connect(metrics).await.unwrap();
    stream
        .write_all(b"GET /metrics HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n")
        .await
        .unwrap();
    let mut body = String::new();
    stream.read_to_string(&mut body).await.unwrap();
    assert!(body.starts_with("HTTP/1.1 200"), "{body}");
    let count = |labels: &str| -> f64 {
        body.lines()
            .find(|l| l.starts_with("trackplan_grpc_requests_total{") && l.contains(labels))
            .and_then(|l| l.rsplit(' ').next()?.parse().ok())
            .unwrap_or(0.0)
    };
    assert_eq!(
        count("code=\"Ok\",method=\"Plan\"") + count("method=\"Plan\",code=\"Ok\""),
        2.0,
        "{body}"
    );
    assert_eq!(
        count("code=\"NotFound\",method=\"Plan\"") + count("method=\"Plan\",code=\"NotFound\""),
        1.0,
        "{body}"
    );
    assert!(
        body.contains("trackplan_planning_duration_seconds_count 2"),
        "{body}"
    );
    assert!(body.contains("trackplan_pool_busy 0"), "{body}");
}

#[test]
fn the_shipped_example_config_is_the_defaults_plus_the_http_listener() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/trackplan.toml");
    let parsed = trackplan::service::ServiceConfig::from_file(&path).unwrap();
    let expected = trackplan::service::ServiceConfig {
        http_addr: Some(std::net::SocketAddr::from(([127, 0, 0, 1], 9090))),
        ..trackplan::service::ServiceConfig::default()
    };
    assert_eq!(parsed, expected);
    // The key's name from when the listener served only /metrics still sets it.
    let dir = support::scratch("metrics-addr-key");
    let old = support::write(&dir, "old.toml", "metrics_addr = \"127.0.0.1:9090\"\n");
    let parsed = trackplan::service::ServiceConfig::from_file(&old).unwrap();
    assert_eq!(parsed, expected);
}

//! Hostile requests against a real server: each one's work is bounded by its deadline or
//! refused up front, the worker is idle soon after, and the server's own memory stays flat.

mod support;

use std::time::{Duration, Instant};
use support::service::{planner, shared, warehouse_request};
use tonic::Code;
use trackplan::model::Vehicle;
use trackplan::service::convert::profile_msg;
use trackplan::service::proto;

/// Resident memory of this process (bytes), from `/proc` (0 where there is none).
fn rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map_or(0, |kib| kib * 1024)
}

fn with_timeout<T>(message: T, timeout: Duration) -> tonic::Request<T> {
    let mut r = tonic::Request::new(message);
    r.set_timeout(timeout);
    r
}

fn inline(profile: proto::VehicleProfile) -> Option<proto::VehicleSelector> {
    Some(proto::VehicleSelector {
        vehicle: Some(proto::vehicle_selector::Vehicle::Profile(profile)),
    })
}

/// An acceleration limit that would make the README route last hours is refused with the
/// field named; the slowest accepted limit, sampled every millisecond, would need a million
/// samples and is refused before any is made. Either way the answer comes at once, no worker
/// is busy 1.5 s after the deadline, and resident memory does not grow.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn absurd_vehicle_limits_and_sample_counts_are_refused_and_leave_the_server_idle() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let before = rss_bytes();
    let deadline = Duration::from_secs(3);
    for (accel, code, field) in [
        (
            1e-6,
            Code::InvalidArgument,
            "vehicle.profile.max_sprocket_accel",
        ),
        (
            1e-12,
            Code::InvalidArgument,
            "vehicle.profile.max_sprocket_accel",
        ),
        (0.01, Code::InvalidArgument, "profile_sample_period"),
    ] {
        let request = proto::PlanRequest {
            vehicle: inline(proto::VehicleProfile {
                max_sprocket_accel: accel,
                ..profile_msg(&Vehicle::default())
            }),
            profile_sample_period: Some(0.001),
            ..warehouse_request()
        };
        let sent = Instant::now();
        let e = client
            .plan(with_timeout(request, deadline))
            .await
            .unwrap_err();
        assert_eq!(e.code(), code, "{accel}: {e:?}");
        let details = tonic_types::StatusExt::get_error_details(&e);
        let fields: Vec<_> = details
            .bad_request()
            .map(|b| b.field_violations.iter().map(|v| v.field.clone()).collect())
            .unwrap_or_default();
        assert_eq!(fields, [field], "{accel}");
        assert!(sent.elapsed() < deadline, "{accel}: {:?}", sent.elapsed());
        let idle_by = sent + deadline + Duration::from_millis(1500);
        assert!(
            support::service::wait_until(idle_by.saturating_duration_since(Instant::now()), || {
                server.state.pool.busy() == 0 && server.state.pool.queued() == 0
            }),
            "{accel}: a worker is still busy"
        );
    }
    let grown = rss_bytes().saturating_sub(before);
    assert!(
        grown < 200 << 20,
        "resident memory grew by {} MiB",
        grown >> 20
    );
}

/// A registered vehicle is checked against the same ranges as an inline one.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn vehicles_put_refuses_the_same_absurd_limits() {
    use proto::vehicles_client::VehiclesClient;
    let server = shared();
    let mut vehicles = VehiclesClient::new(support::service::channel(server.addr).await);
    for (profile, field) in [
        (
            proto::VehicleProfile {
                max_sprocket_accel: 1e-12,
                ..profile_msg(&Vehicle::default())
            },
            "profile.max_sprocket_accel",
        ),
        (
            proto::VehicleProfile {
                friction: 1e300,
                ..profile_msg(&Vehicle::default())
            },
            "profile.friction",
        ),
        (
            proto::VehicleProfile {
                name: "n".repeat(1 << 20),
                ..profile_msg(&Vehicle::default())
            },
            "profile.name",
        ),
    ] {
        let e = vehicles
            .put(proto::VehiclesPutRequest {
                vehicle_id: "absurd".into(),
                profile: Some(profile),
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{e:?}");
        let details = tonic_types::StatusExt::get_error_details(&e);
        let fields: Vec<_> = details
            .bad_request()
            .map(|b| b.field_violations.iter().map(|v| v.field.clone()).collect())
            .unwrap_or_default();
        assert_eq!(fields, [field]);
        assert!(e.message().len() < 1024, "{} bytes", e.message().len());
    }
}

/// A client deadline too short to plan in is the client's DEADLINE_EXCEEDED (or, rarely, a
/// plan), never the server's INTERNAL, on Plan and on PlanStream.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tiny_deadlines_are_deadline_exceeded_never_internal() {
    let server = shared();
    let mut client = planner(server.addr).await;
    for ms in 1..=5u64 {
        for _ in 0..10 {
            let timeout = Duration::from_millis(ms);
            match client
                .plan(with_timeout(warehouse_request(), timeout))
                .await
            {
                Ok(_) => {}
                Err(e) => assert_eq!(e.code(), Code::DeadlineExceeded, "{ms} ms: {e:?}"),
            }
            let stream = proto::PlanStreamRequest {
                request: Some(warehouse_request()),
                ..Default::default()
            };
            match client.plan_stream(with_timeout(stream, timeout)).await {
                Err(e) => assert_eq!(e.code(), Code::DeadlineExceeded, "{ms} ms: {e:?}"),
                Ok(s) => {
                    let mut s = s.into_inner();
                    loop {
                        match s.message().await {
                            Ok(Some(_)) => {}
                            Ok(None) => break,
                            Err(e) => {
                                assert_eq!(e.code(), Code::DeadlineExceeded, "{ms} ms: {e:?}");
                                break;
                            }
                        }
                    }
                }
            }
        }
    }
    let metrics = server.state.metrics.encode(0, 0, 0);
    assert!(
        !metrics.contains("code=\"Internal\""),
        "{}",
        metrics
            .lines()
            .filter(|l| l.contains("Internal"))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// Slow stream readers: streams with one pose per chunk whose clients read one message and
/// stop. Chunks are made as the client reads, so each stream holds its plan and a few
/// chunks, not a million messages.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_stream_readers_hold_a_few_chunks_each() {
    let server = shared();
    let mut client = planner(server.addr)
        .await
        .max_decoding_message_size(64 << 20);
    let request = proto::PlanRequest {
        map_id: "yard".into(),
        start: Some(support::service::pose(2.0, 2.0, 0.0)),
        goal: Some(support::service::pose(28.0, 28.0, 0.0)),
        profile_sample_period: Some(0.001),
        ..warehouse_request()
    };
    // One complete read: how big the whole answer is.
    let whole = client.plan(request.clone()).await.unwrap().into_inner();
    let samples = whole.profile.as_ref().unwrap().samples.len();
    let answer_bytes = prost::Message::encoded_len(&whole);
    let before = rss_bytes();
    let mut open = Vec::new();
    for _ in 0..12 {
        // A connection each, as separate robots have: unread streams on one connection
        // would fill its shared flow-control window and stall each other.
        let mut s = planner(server.addr)
            .await
            .plan_stream(proto::PlanStreamRequest {
                request: Some(request.clone()),
                poses_per_chunk: 1,
                progress_interval: Some(prost_types::Duration {
                    seconds: 3600,
                    nanos: 0,
                }),
            })
            .await
            .unwrap()
            .into_inner();
        let first = s.message().await.unwrap().unwrap();
        assert!(matches!(
            first.event,
            Some(proto::plan_stream_response::Event::Result(_))
        ));
        open.push(s);
    }
    tokio::time::sleep(Duration::from_millis(200)).await;
    let grown = rss_bytes().saturating_sub(before);
    eprintln!(
        "{samples} samples, {answer_bytes} bytes per answer; 12 stalled streams: {} MiB",
        grown >> 20
    );
    // Each stalled stream may hold its answer (decoded, about 3x its wire size) and a few
    // chunks; one message per pose, sample and reference would be 60x that.
    assert!(
        grown < 12 * 4 * answer_bytes as u64 + (32 << 20),
        "{} MiB for 12 streams of {answer_bytes} bytes",
        grown >> 20
    );
    drop(open);
}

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
    // Long enough for the slowest accepted profile's planners to be built on a loaded machine.
    let deadline = Duration::from_secs(10);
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
                ..profile_msg(&Vehicle::default().into())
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
                ..profile_msg(&Vehicle::default().into())
            },
            "profile.max_sprocket_accel",
        ),
        (
            proto::VehicleProfile {
                friction: 1e300,
                ..profile_msg(&Vehicle::default().into())
            },
            "profile.friction",
        ),
        (
            proto::VehicleProfile {
                name: "n".repeat(1 << 20),
                ..profile_msg(&Vehicle::default().into())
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
/// plan), never the server's INTERNAL, on Plan and on PlanStream. (tonic's client may give up
/// first: its own timer answers CANCELLED "Timeout expired" without the server's word.)
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tiny_deadlines_are_deadline_exceeded_never_internal() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let expired = |e: &tonic::Status, ms: u64| {
        let by_client = e.code() == Code::Cancelled && e.message() == "Timeout expired";
        // Abandoned calls leave their jobs queued until a worker drops them: a burst of them
        // may fill the queue, which is the documented overload answer.
        let overloaded = e.code() == Code::ResourceExhausted;
        assert!(
            e.code() == Code::DeadlineExceeded || by_client || overloaded,
            "{ms} ms: {e:?}"
        );
    };
    for ms in 1..=5u64 {
        for _ in 0..10 {
            let timeout = Duration::from_millis(ms);
            match client
                .plan(with_timeout(warehouse_request(), timeout))
                .await
            {
                Ok(_) => {}
                Err(e) => expired(&e, ms),
            }
            let stream = proto::PlanStreamRequest {
                request: Some(warehouse_request()),
                ..Default::default()
            };
            match client.plan_stream(with_timeout(stream, timeout)).await {
                Err(e) => expired(&e, ms),
                Ok(s) => {
                    let mut s = s.into_inner();
                    loop {
                        match s.message().await {
                            Ok(Some(_)) => {}
                            Ok(None) => break,
                            Err(e) => {
                                expired(&e, ms);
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
        time_budget: Some(prost_types::Duration {
            seconds: 10,
            nanos: 0,
        }),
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

fn free_grid(width: u32, height: u32) -> proto::OccupancyGrid {
    proto::OccupancyGrid {
        width,
        height,
        resolution: 0.1,
        origin: Some(proto::Point2D { x: 0.0, y: 0.0 }),
        cells: vec![0u8; (width * height) as usize],
        unknown_is_free: false,
        costs: vec![],
        speed_mask: None,
    }
}

fn map_put(id: &str, grid: proto::OccupancyGrid) -> proto::MapsPutRequest {
    proto::MapsPutRequest {
        map_id: id.into(),
        grid: Some(grid),
        if_version: None,
        keepout: None,
    }
}

/// Map count, map cells and vehicle count are quotas: a put beyond one is
/// RESOURCE_EXHAUSTED naming it, an overwrite within them is fine, and ids that would name
/// `.`, `..` or hidden files are refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn puts_beyond_a_quota_are_resource_exhausted_naming_it() {
    use proto::maps_client::MapsClient;
    use proto::vehicles_client::VehiclesClient;
    use support::service::{config, TestServer};
    let probe = TestServer::start(config());
    let loaded = probe.state.maps();
    let cells: u64 = loaded
        .iter()
        .map(|m| m.handle.grid().width() as u64 * m.handle.grid().height() as u64)
        .sum();
    let (maps_now, vehicles_now) = (loaded.len(), probe.state.vehicle_records().len());
    drop(probe);
    let server = TestServer::start(trackplan::service::ServiceConfig {
        max_maps: maps_now + 1,
        max_map_cells: cells + 20_000,
        max_vehicles: vehicles_now + 1,
        ..config()
    });
    let channel = support::service::channel(server.addr).await;
    let mut maps = MapsClient::new(channel.clone());
    maps.put(map_put("a", free_grid(100, 100))).await.unwrap();
    let quota = |e: &tonic::Status| {
        e.metadata()
            .get("trackplan-quota")
            .map(|v| v.to_str().unwrap().to_string())
    };
    let e = maps.put(map_put("b", free_grid(10, 10))).await.unwrap_err();
    assert_eq!(e.code(), Code::ResourceExhausted, "{e:?}");
    assert_eq!(quota(&e).as_deref(), Some("max_maps"), "{e:?}");
    maps.put(map_put("a", free_grid(100, 150))).await.unwrap();
    let e = maps
        .put(map_put("a", free_grid(200, 200)))
        .await
        .unwrap_err();
    assert_eq!(quota(&e).as_deref(), Some("max_map_cells"), "{e:?}");
    for id in [".", "..", ".hidden"] {
        let e = maps.put(map_put(id, free_grid(10, 10))).await.unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{id}: {e:?}");
    }
    let mut vehicles = VehiclesClient::new(channel);
    let put = |id: &str| proto::VehiclesPutRequest {
        vehicle_id: id.into(),
        profile: Some(profile_msg(&Vehicle::default().into())),
    };
    vehicles.put(put("one")).await.unwrap();
    let e = vehicles.put(put("two")).await.unwrap_err();
    assert_eq!(quota(&e).as_deref(), Some("max_vehicles"), "{e:?}");
    vehicles.put(put("one")).await.unwrap();
}

/// Echoed caller text is cut to 128 characters: a 10,000-character id gives a short message
/// that a default grpcio client can receive.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn long_ids_are_cut_in_messages() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let request = proto::PlanRequest {
        map_id: "m".repeat(10_000),
        ..warehouse_request()
    };
    let e = client.plan(request).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(e.message().len() < 600, "{} bytes", e.message().len());
    assert!(e.message().contains('…'), "{}", e.message());
    assert_eq!(
        trackplan::service::status::shown("a\nb\u{1b}[31m"),
        "a\\nb\\u{1b}[31m"
    );
}

/// Set-up work (here inline vehicles never seen before) waits in a bounded queue on its own
/// thread: beyond it calls are refused at once with RESOURCE_EXHAUSTED, and ordinary plans
/// keep their usual latency meanwhile.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn inline_vehicle_builds_are_admitted_through_a_bounded_queue() {
    use support::service::{config, TestServer};
    let server = TestServer::start(trackplan::service::ServiceConfig {
        setup_queue: 1,
        ..config()
    });
    let mut calls = Vec::new();
    for i in 0..6 {
        let addr = server.addr;
        calls.push(tokio::spawn(async move {
            let request = proto::PlanRequest {
                vehicle: inline(proto::VehicleProfile {
                    name: format!("distinct {i}"),
                    weight: 600.0 + i as f64,
                    ..profile_msg(&Vehicle::default().into())
                }),
                ..warehouse_request()
            };
            planner(addr).await.plan(request).await
        }));
    }
    tokio::time::sleep(Duration::from_millis(50)).await;
    let mut client = planner(server.addr).await;
    let sent = Instant::now();
    client.plan(warehouse_request()).await.unwrap();
    let ordinary = sent.elapsed();
    let mut refused = 0;
    for c in calls {
        match c.await.unwrap() {
            Ok(_) => {}
            Err(e) => {
                assert_eq!(e.code(), Code::ResourceExhausted, "{e:?}");
                assert_eq!(
                    support::service::reason(&e).as_deref(),
                    Some("setup_overloaded")
                );
                refused += 1;
            }
        }
    }
    // One builds, one waits, the other four are refused.
    assert!(refused >= 3, "{refused} refused");
    // One build on one core leaves the other to planning (with every build at once, plans
    // took seconds).
    assert!(ordinary < Duration::from_millis(1000), "{ordinary:?}");
}

/// Two servers on one maps directory, as replicas on a shared volume: a put on one is
/// written to the directory before it answers and planned on by the other within 2 s; an
/// overwrite of a shipped map survives a restart, and a map whose files are removed stops
/// being served.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn puts_are_durable_and_replicas_on_one_directory_converge() {
    use proto::maps_client::MapsClient;
    use support::service::{config, maps_copy, TestServer};
    let dir = maps_copy();
    let shared_dir = |_: ()| trackplan::service::ServiceConfig {
        maps_dir: dir.clone(),
        reload_interval_ms: 200,
        ..config()
    };
    let a = TestServer::start(shared_dir(()));
    let b = TestServer::start(shared_dir(()));
    let mut maps_a = MapsClient::new(support::service::channel(a.addr).await);
    let mut grid = free_grid(200, 100);
    for j in 40..60 {
        for i in 90..110 {
            grid.cells[j * 200 + i] = 1;
        }
    }
    let put = maps_a
        .put(map_put("fresh", grid.clone()))
        .await
        .unwrap()
        .into_inner();
    assert!(dir.join("fresh.yaml").is_file() && dir.join("fresh.pgm").is_file());
    let version = put.info.unwrap().version;
    let plan_on = |addr| async move {
        let request = proto::PlanRequest {
            map_id: "fresh".into(),
            start: Some(support::service::pose(2.0, 5.0, 0.0)),
            goal: Some(support::service::pose(18.0, 5.0, 0.0)),
            ..Default::default()
        };
        planner(addr).await.plan(request).await
    };
    let started = Instant::now();
    let seen = loop {
        match plan_on(b.addr).await {
            Ok(r) => break r.into_inner(),
            Err(e) if started.elapsed() < Duration::from_secs(2) => {
                assert_eq!(e.code(), Code::NotFound, "{e:?}");
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
            Err(e) => panic!("not served by the other replica after 2 s: {e:?}"),
        }
    };
    assert_eq!(
        seen.map_version, version,
        "the same content, so the same version"
    );
    // The block in the middle is kept: the path goes round it.
    assert!(seen.stats.unwrap().length > 16.0);

    // Overwrite a shipped map, restart, and it is still the new one.
    maps_a
        .put(map_put("warehouse", free_grid(50, 50)))
        .await
        .unwrap();
    drop((a, b));
    let c = TestServer::start(shared_dir(()));
    let w = c.state.map("warehouse").unwrap();
    assert_eq!(
        (w.handle.grid().width(), w.handle.grid().height()),
        (50, 50)
    );
    assert!(c.state.map("fresh").is_some());
    // Files removed from the directory: no longer served.
    std::fs::remove_file(dir.join("fresh.yaml")).unwrap();
    std::fs::remove_file(dir.join("fresh.pgm")).unwrap();
    assert!(support::service::wait_until(Duration::from_secs(2), || c
        .state
        .map("fresh")
        .is_none()));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A message the server cannot decode (here a string field sent as a number) is the
/// caller's INVALID_ARGUMENT, not INTERNAL, and the server goes on.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn undecodable_messages_are_invalid_argument() {
    #[derive(Clone, PartialEq, prost::Message)]
    struct WrongWireType {
        /// `PlanRequest.request_id` is a string: a varint there does not decode.
        #[prost(uint64, tag = "1")]
        request_id: u64,
    }
    let server = shared();
    let mut grpc = tonic::client::Grpc::new(support::service::channel(server.addr).await);
    grpc.ready().await.unwrap();
    let codec = tonic_prost::ProstCodec::<WrongWireType, proto::PlanResponse>::default();
    let path = tonic::codegen::http::uri::PathAndQuery::from_static("/trackplan.v1.Planner/Plan");
    let e = grpc
        .unary(
            tonic::Request::new(WrongWireType { request_id: 7 }),
            path,
            codec,
        )
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument, "{e:?}");
    let mut client = planner(server.addr).await;
    assert!(client.plan(warehouse_request()).await.is_ok());
}

/// `/metrics` counts the calls of every service, not only the planner's.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_count_every_service() {
    use proto::maps_client::MapsClient;
    use proto::turning_model_client::TurningModelClient;
    let server = shared();
    let channel = support::service::channel(server.addr).await;
    MapsClient::new(channel.clone())
        .list(proto::MapsListRequest::default())
        .await
        .unwrap();
    let e = TurningModelClient::new(channel)
        .solve(proto::TurningModelSolveRequest::default())
        .await;
    let body = server.state.metrics.encode(0, 0, 0);
    assert!(body.contains("method=\"Maps.List\",code=\"Ok\""), "{body}");
    let code = e.map_or_else(|s| format!("{:?}", s.code()), |_| "Ok".to_string());
    assert!(
        body.contains(&format!("method=\"TurningModel.Solve\",code=\"{code}\"")),
        "{body}"
    );
}

/// Reflection serves the error details' types, so reflection clients such as grpcurl print
/// `ErrorInfo` and `BadRequest` as JSON rather than raw bytes.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reflection_serves_the_error_detail_types() {
    use tokio_stream::StreamExt;
    use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
    use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
    use tonic_reflection::pb::v1::server_reflection_response::MessageResponse;
    use tonic_reflection::pb::v1::ServerReflectionRequest;
    let server = shared();
    let mut reflection = ServerReflectionClient::new(support::service::channel(server.addr).await);
    for symbol in ["google.rpc.ErrorInfo", "google.rpc.BadRequest"] {
        let request = ServerReflectionRequest {
            host: String::new(),
            message_request: Some(MessageRequest::FileContainingSymbol(symbol.into())),
        };
        let mut responses = reflection
            .server_reflection_info(tokio_stream::iter(vec![request]))
            .await
            .unwrap()
            .into_inner();
        let response = responses.next().await.unwrap().unwrap();
        assert!(
            matches!(
                response.message_response,
                Some(MessageResponse::FileDescriptorResponse(_))
            ),
            "{symbol}: {response:?}"
        );
    }
}

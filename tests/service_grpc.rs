//! The gRPC service end to end: a real server on an ephemeral port, driven by the generated
//! tonic clients. Answers are checked against the library run in-process and against
//! independent facts (map versions from the files, segment geometry, closed-form limits).

mod support;

use std::time::{Duration, Instant};
use support::service::*;
use support::shipped_path;
use tonic::Code;
use tonic_types::StatusExt;
use trackplan::geometry::{angle_diff, Pose2};
use trackplan::map::{load_map, LoadOptions};
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::PlanRequest;
use trackplan::service::proto;
use trackplan::service::proto::maps_client::MapsClient;
use trackplan::service::proto::turning_model_client::TurningModelClient;
use trackplan::service::proto::vehicles_client::VehiclesClient;

/// The ErrorInfo reason of a status.
fn info_reason(status: &tonic::Status) -> Option<String> {
    status.get_details_error_info().map(|i| i.reason)
}

fn end_pose(s: &proto::Segment) -> Pose2 {
    // Integrated here from the segment's own numbers, independently of the library.
    let p = s.start.unwrap();
    if s.kind == proto::SegmentKind::Pivot as i32 {
        return Pose2::new(p.x, p.y, p.yaw + s.pivot_angle);
    }
    let dir = if s.reverse { -1.0 } else { 1.0 };
    let (k, d) = (s.curvature, dir * s.length);
    if s.curvature_end != s.curvature {
        // A clothoid: midpoint-rule integration of the linear curvature law.
        let n = 20_000;
        let h = s.length / n as f64;
        let sharp = (s.curvature_end - s.curvature) / s.length;
        let (mut x, mut y) = (p.x, p.y);
        for i in 0..n {
            let u = (i as f64 + 0.5) * h;
            let yaw = p.yaw + dir * (s.curvature * u + 0.5 * sharp * u * u);
            x += dir * h * yaw.cos();
            y += dir * h * yaw.sin();
        }
        let yaw = p.yaw + dir * 0.5 * (s.curvature + s.curvature_end) * s.length;
        return Pose2::new(x, y, yaw);
    }
    if k == 0.0 {
        Pose2::new(p.x + d * p.yaw.cos(), p.y + d * p.yaw.sin(), p.yaw)
    } else {
        let yaw = p.yaw + k * d;
        Pose2::new(
            p.x + (yaw.sin() - p.yaw.sin()) / k,
            p.y - (yaw.cos() - p.yaw.cos()) / k,
            yaw,
        )
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_on_a_shipped_map_is_a_joined_path_from_start_to_goal_on_the_files_version() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let r = client.plan(warehouse_request()).await.unwrap().into_inner();
    assert_eq!(r.request_id, "warehouse-example");
    assert_eq!(r.map_id, "warehouse");
    let file = load_map(shipped_path("warehouse.yaml"), &LoadOptions::default()).unwrap();
    assert_eq!(r.map_version, format!("{:016x}", file.version()));
    let model = r.model.clone().unwrap();
    assert_eq!(model.kind, proto::ModelKind::Fitted as i32);
    assert_eq!(model.vehicle_id, "default");
    let c = model.coefficients.unwrap();
    assert!(
        (c.c1 - 1.62).abs() < 0.01 && (c.c3 - 0.617).abs() < 0.01,
        "{c:?}"
    );

    // Segments join up, start at the start, end within the default 0.1 m / 0.1 rad.
    let start = Pose2::new(2.0, 3.0, std::f64::consts::FRAC_PI_2);
    let first = r.segments[0].start.unwrap();
    assert!((first.x - start.x).abs() < 1e-9 && (first.y - start.y).abs() < 1e-9);
    let mut at = start;
    let mut length = 0.0;
    for s in &r.segments {
        let p = s.start.unwrap();
        assert!((p.x - at.x).hypot(p.y - at.y) < 1e-6, "gap before {s:?}");
        assert!(angle_diff(p.yaw, at.yaw).abs() < 1e-6);
        at = end_pose(s);
        length += s.length;
    }
    assert!(
        (at.x - 20.0).hypot(at.y - 16.0) <= 0.1 + 1e-9,
        "ends at {at:?}"
    );
    assert!(angle_diff(at.yaw, 0.0).abs() <= 0.1 + 1e-9);
    let stats = r.stats.unwrap();
    assert!((stats.length - length).abs() < 1e-6);
    // The pipeline's stages in order; with the default 1 s budget every one that ran
    // completed, and the search always runs.
    let names: Vec<&str> = stats.stages.iter().map(|s| s.stage.as_str()).collect();
    assert_eq!(
        names,
        ["prepare", "reuse", "search", "shortcut", "relax", "smooth", "verify"]
    );
    assert_eq!(stats.stages[1].outcome, proto::StageOutcome::Skipped as i32);
    assert_eq!(stats.stages[2].outcome, proto::StageOutcome::Done as i32);
    assert!(stats
        .stages
        .iter()
        .all(|s| s.outcome != proto::StageOutcome::Stopped as i32 && s.ms >= 0.0));
    // Dense poses at most a map cell apart (0.05 m), first at the start.
    assert!(r.poses.len() > 100);
    for w in r.poses.windows(2) {
        assert!((w[1].x - w[0].x).hypot(w[1].y - w[0].y) <= 0.05 + 1e-9);
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_service_answers_what_the_library_answers_in_process() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let remote = client.plan(warehouse_request()).await.unwrap().into_inner();
    let planner = support::plan::new_planner(ModelKind::Fitted);
    let map = support::plan::shipped("warehouse");
    let request = PlanRequest::new(
        Pose2::new(2.0, 3.0, std::f64::consts::FRAC_PI_2),
        Pose2::new(20.0, 16.0, 0.0),
    );
    let local = planner.plan(&map, None, &request).unwrap();
    assert_eq!(remote.segments.len(), local.segments.len());
    for (a, b) in remote.segments.iter().zip(&local.segments) {
        let p = a.start.unwrap();
        assert_eq!((p.x, p.y, p.yaw), (b.start.x, b.start.y, b.start.yaw));
        assert_eq!(a.length, b.travel());
        assert_eq!(a.curvature, b.curvature());
    }
    assert_eq!(remote.poses.len(), local.poses.len());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn concurrent_clients_get_the_answers_serial_ones_get() {
    let server = shared();
    let goals = [
        (20.0, 16.0),
        (28.0, 3.0),
        (6.0, 16.0),
        (27.0, 10.0),
        (15.0, 10.0),
    ];
    let request = |(x, y): (f64, f64)| proto::PlanRequest {
        goal: Some(pose(x, y, 0.0)),
        goal_tolerance: Some(proto::GoalTolerance {
            any_yaw: true,
            ..Default::default()
        }),
        ..warehouse_request()
    };
    let mut client = planner(server.addr).await;
    let mut serial = Vec::new();
    for g in goals {
        serial.push(client.plan(request(g)).await.unwrap().into_inner().segments);
    }
    let mut tasks = Vec::new();
    for round in 0..3 {
        for (i, g) in goals.into_iter().enumerate() {
            let addr = server.addr;
            tasks.push(tokio::spawn(async move {
                let mut c = planner(addr).await;
                (
                    i,
                    round,
                    c.plan(request(g)).await.map(|r| r.into_inner().segments),
                )
            }));
        }
    }
    for t in tasks {
        let (i, round, segments) = t.await.unwrap();
        assert_eq!(segments.unwrap(), serial[i], "goal {i}, round {round}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_stream_reports_then_answers_with_the_poses_plan_returns() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let unary = client.plan(warehouse_request()).await.unwrap().into_inner();
    let mut stream = client
        .plan_stream(proto::PlanStreamRequest {
            request: Some(warehouse_request()),
            poses_per_chunk: 100,
            progress_interval: None,
        })
        .await
        .unwrap()
        .into_inner();
    let mut header = None;
    let mut poses = Vec::new();
    let mut expected = 0;
    while let Some(message) = stream.message().await.unwrap() {
        use proto::plan_stream_response::Event;
        match message.event.unwrap() {
            Event::Progress(p) => assert!(header.is_none() && p.elapsed_ms >= 0.0),
            Event::Result(r) => {
                assert!(r.poses.is_empty());
                expected = message.pose_count as usize;
                header = Some(r);
            }
            Event::Poses(chunk) => {
                assert!(header.is_some());
                assert_eq!(chunk.offset as usize, poses.len());
                assert!(chunk.poses.len() <= 100);
                poses.extend(chunk.poses);
            }
            Event::ProfileSamples(_) | Event::ReferenceSamples(_) | Event::SteeringSamples(_) => {
                panic!("no profile was asked for")
            }
        }
    }
    let header = header.expect("a result");
    assert_eq!(header.segments, unary.segments);
    assert_eq!(poses.len(), expected);
    assert_eq!(poses, unary.poses);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_stream_sends_progress_while_a_long_search_runs() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let mut stream = client
        .plan_stream(proto::PlanStreamRequest {
            request: Some(long_request(Duration::from_millis(600))),
            poses_per_chunk: 0,
            progress_interval: Some(prost_types::Duration {
                seconds: 0,
                nanos: 50_000_000,
            }),
        })
        .await
        .unwrap()
        .into_inner();
    let mut progress = Vec::new();
    let end = loop {
        match stream.message().await {
            Ok(Some(m)) => match m.event.unwrap() {
                proto::plan_stream_response::Event::Progress(p) => progress.push(p),
                other => panic!("the trap has no path, got {other:?}"),
            },
            Ok(None) => panic!("the stream ended without a status"),
            Err(status) => break status,
        }
    };
    assert_eq!(end.code(), Code::DeadlineExceeded, "{end:?}");
    assert_eq!(reason(&end).as_deref(), Some("timeout"));
    assert!(progress.len() >= 5, "{} progress messages", progress.len());
    assert!(progress
        .windows(2)
        .all(|w| w[1].expansions >= w[0].expansions));
    assert!(progress.last().unwrap().expansions > 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_plan_requests_are_invalid_argument_naming_the_field() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let base = warehouse_request;
    let cases: Vec<(&str, proto::PlanRequest)> = vec![
        (
            "start.x",
            proto::PlanRequest {
                start: Some(pose(f64::NAN, 3.0, 0.0)),
                ..base()
            },
        ),
        (
            "goal.yaw",
            proto::PlanRequest {
                goal: Some(pose(20.0, 16.0, f64::INFINITY)),
                ..base()
            },
        ),
        (
            "start.yaw",
            proto::PlanRequest {
                start: Some(pose(2.0, 3.0, 1e300)),
                ..base()
            },
        ),
        (
            "start",
            proto::PlanRequest {
                start: None,
                ..base()
            },
        ),
        ("mode", proto::PlanRequest { mode: 7, ..base() }),
        (
            "model",
            proto::PlanRequest {
                model: -1,
                ..base()
            },
        ),
        (
            "time_budget",
            proto::PlanRequest {
                time_budget: Some(prost_types::Duration {
                    seconds: 0,
                    nanos: 0,
                }),
                ..base()
            },
        ),
        (
            "time_budget",
            proto::PlanRequest {
                time_budget: Some(prost_types::Duration {
                    seconds: -1,
                    nanos: 0,
                }),
                ..base()
            },
        ),
        (
            "time_budget",
            proto::PlanRequest {
                time_budget: Some(prost_types::Duration {
                    seconds: 3600,
                    nanos: 0,
                }),
                ..base()
            },
        ),
        (
            "safety_margin",
            proto::PlanRequest {
                safety_margin: -1.0,
                ..base()
            },
        ),
        (
            "safety_margin",
            proto::PlanRequest {
                safety_margin: f64::NAN,
                ..base()
            },
        ),
        (
            "goal_tolerance.position",
            proto::PlanRequest {
                goal_tolerance: Some(proto::GoalTolerance {
                    position: -0.1,
                    ..Default::default()
                }),
                ..base()
            },
        ),
        (
            "map_id",
            proto::PlanRequest {
                map_id: String::new(),
                ..base()
            },
        ),
        (
            "map_id",
            proto::PlanRequest {
                map_id: "../etc/passwd".into(),
                ..base()
            },
        ),
        (
            "map_version",
            proto::PlanRequest {
                map_version: Some("12".into()),
                ..base()
            },
        ),
        (
            "request_id",
            proto::PlanRequest {
                request_id: "x".repeat(129),
                ..base()
            },
        ),
        (
            "obstacle_points[1]",
            proto::PlanRequest {
                obstacle_points: vec![
                    proto::Point2D { x: 1.0, y: 1.0 },
                    proto::Point2D {
                        x: f64::NAN,
                        y: 1.0,
                    },
                ],
                ..base()
            },
        ),
        (
            "vehicle.profile.gauge",
            proto::PlanRequest {
                vehicle: Some(proto::VehicleSelector {
                    vehicle: Some(proto::vehicle_selector::Vehicle::Profile(
                        proto::VehicleProfile {
                            gauge: -0.5,
                            ..trackplan::service::convert::profile_msg(&Vehicle::default().into())
                        },
                    )),
                }),
                ..base()
            },
        ),
        (
            "vehicle.vehicle_id",
            proto::PlanRequest {
                vehicle: Some(proto::VehicleSelector {
                    vehicle: Some(proto::vehicle_selector::Vehicle::VehicleId("a b".into())),
                }),
                ..base()
            },
        ),
        (
            "profile_sample_period",
            proto::PlanRequest {
                profile_sample_period: Some(0.0),
                ..base()
            },
        ),
        (
            "profile_sample_period",
            proto::PlanRequest {
                profile_sample_period: Some(20.0),
                ..base()
            },
        ),
        (
            "profile_sample_period",
            proto::PlanRequest {
                profile_sample_period: Some(f64::NAN),
                ..base()
            },
        ),
        (
            "goal",
            proto::PlanRequest {
                goal: Some(pose(500.0, 16.0, 0.0)),
                ..base()
            },
        ),
    ];
    for (field, request) in cases {
        let e = client.plan(request).await.expect_err(field);
        assert_eq!(e.code(), Code::InvalidArgument, "{field}: {e:?}");
        assert!(
            bad_fields(&e).iter().any(|f| f == field),
            "{field}: {:?}",
            bad_fields(&e)
        );
        assert!(!e.message().is_empty());
        assert!(info_reason(&e).is_some(), "{field}: no ErrorInfo");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_maps_and_vehicles_are_not_found_and_stale_versions_fail_the_precondition() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let e = client
        .plan(proto::PlanRequest {
            map_id: "atlantis".into(),
            ..warehouse_request()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    assert_eq!(reason(&e).as_deref(), Some("map_not_found"));
    assert_eq!(info_reason(&e).as_deref(), Some("MAP_NOT_FOUND"));

    let e = client
        .plan(proto::PlanRequest {
            vehicle: Some(proto::VehicleSelector {
                vehicle: Some(proto::vehicle_selector::Vehicle::VehicleId("tank".into())),
            }),
            ..warehouse_request()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    assert_eq!(reason(&e).as_deref(), Some("vehicle_not_found"));

    let e = client
        .plan(proto::PlanRequest {
            map_version: Some("0123456789abcdef".into()),
            ..warehouse_request()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    assert_eq!(reason(&e).as_deref(), Some("map_version_mismatch"));

    // The right version plans.
    let file = load_map(shipped_path("warehouse.yaml"), &LoadOptions::default()).unwrap();
    let ok = client
        .plan(proto::PlanRequest {
            map_version: Some(format!("{:016x}", file.version())),
            ..warehouse_request()
        })
        .await;
    assert!(ok.is_ok(), "{ok:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn occupied_ends_fail_the_precondition_and_a_walled_off_goal_has_no_path() {
    let server = shared();
    let mut client = planner(server.addr).await;
    // The trap map's solid block: (30, 28) is inside it.
    let trap = |start: proto::Pose2D, goal: proto::Pose2D| proto::PlanRequest {
        map_id: "trap".into(),
        start: Some(start),
        goal: Some(goal),
        ..Default::default()
    };
    let e = client
        .plan(trap(pose(30.0, 28.0, 0.0), pose(5.0, 5.0, 0.0)))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    assert_eq!(reason(&e).as_deref(), Some("start_occupied"));
    let e = client
        .plan(trap(pose(5.0, 5.0, 0.0), pose(30.0, 28.0, 0.0)))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    assert_eq!(reason(&e).as_deref(), Some("goal_occupied"));
    let e = client
        .plan(trap(pose(-3.0, 5.0, 0.0), pose(5.0, 5.0, 0.0)))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert_eq!(reason(&e).as_deref(), Some("start_outside_map"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn maps_put_versions_a_map_and_plans_in_flight_keep_the_old_one() {
    let server = shared();
    let channel = channel(server.addr).await;
    let mut maps = MapsClient::new(channel.clone());
    let mut client = planner(server.addr).await;
    let grid = |blocked: bool| {
        let mut cells = vec![0u8; 200 * 100];
        if blocked {
            for j in 40..60 {
                for i in 90..110 {
                    cells[j * 200 + i] = 1;
                }
            }
        }
        proto::OccupancyGrid {
            width: 200,
            height: 100,
            resolution: 0.1,
            origin: Some(proto::Point2D { x: -1.0, y: 0.0 }),
            cells,
            unknown_is_free: false,
            costs: vec![],
            speed_mask: None,
        }
    };
    let put = |g: proto::OccupancyGrid, if_version: Option<String>| proto::MapsPutRequest {
        map_id: "scratch".into(),
        grid: Some(g),
        if_version,
        keepout: None,
    };
    let first = maps
        .put(put(grid(false), Some(String::new())))
        .await
        .unwrap()
        .into_inner();
    let v1 = first.info.unwrap().version;
    // Held as a plan holds it.
    let held = server.state.map("scratch").unwrap();
    // "Must not exist" now fails; a put against the right version succeeds.
    let e = maps
        .put(put(grid(true), Some(String::new())))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    let second = maps
        .put(put(grid(true), Some(v1.clone())))
        .await
        .unwrap()
        .into_inner();
    let v2 = second.info.unwrap().version;
    assert_ne!(v1, v2);
    assert_eq!(held.version_hex(), v1);
    assert_eq!(server.state.map("scratch").unwrap().version_hex(), v2);
    // Plans name versions: the old one is refused, the new one plans around the block.
    let request = proto::PlanRequest {
        map_id: "scratch".into(),
        start: Some(pose(1.0, 5.0, 0.0)),
        goal: Some(pose(17.0, 5.0, 0.0)),
        ..Default::default()
    };
    let e = client
        .plan(proto::PlanRequest {
            map_version: Some(v1),
            ..request.clone()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    let r = client
        .plan(proto::PlanRequest {
            map_version: Some(v2.clone()),
            ..request
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(r.map_version, v2);
    // The block spans x in [8, 10] (origin -1), y in [4, 6]: the path leaves that band.
    assert!(r
        .poses
        .iter()
        .all(|p| !(p.x > 8.0 && p.x < 10.0 && p.y > 4.0 && p.y < 6.0)));
    // The cells come back as put.
    let got = maps
        .get(proto::MapsGetRequest {
            map_id: "scratch".into(),
            include_cells: true,
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(got.grid.unwrap().cells, grid(true).cells);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_put_cost_layer_comes_back_from_get_and_from_the_maps_directory() {
    let server = shared();
    let channel = channel(server.addr).await;
    let mut maps = MapsClient::new(channel.clone());
    // A 40 x 20 map with a costly band over columns 10..20 and one occupied cell.
    let mut cells = vec![0u8; 800];
    cells[5] = 1;
    let costs: Vec<u8> = (0..800)
        .map(|k| if (10..20).contains(&(k % 40)) { 60 } else { 0 })
        .collect();
    let grid = proto::OccupancyGrid {
        width: 40,
        height: 20,
        resolution: 0.1,
        origin: Some(proto::Point2D { x: 0.0, y: 0.0 }),
        cells,
        unknown_is_free: false,
        costs: costs.clone(),
        speed_mask: None,
    };
    let put = maps
        .put(proto::MapsPutRequest {
            map_id: "costly".into(),
            grid: Some(grid.clone()),
            if_version: None,
            keepout: None,
        })
        .await
        .unwrap()
        .into_inner();
    let got = maps
        .get(proto::MapsGetRequest {
            map_id: "costly".into(),
            include_cells: true,
        })
        .await
        .unwrap()
        .into_inner()
        .grid
        .unwrap();
    assert_eq!((got.cells, got.costs), (grid.cells, costs.clone()));
    // The durable copy is map_server YAML + image that loads back to the same version.
    let dir = &server.state.config.maps_dir;
    let back = trackplan::map::load_map(dir.join("costly.yaml"), &Default::default()).unwrap();
    assert_eq!(back.costs().unwrap(), &costs[..]);
    assert_eq!(
        format!("{:016x}", back.version()),
        put.info.unwrap().version
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_maps_and_vehicles_are_refused_field_by_field() {
    let server = shared();
    let channel = channel(server.addr).await;
    let mut maps = MapsClient::new(channel.clone());
    let good = proto::OccupancyGrid {
        width: 10,
        height: 10,
        resolution: 0.1,
        origin: None,
        cells: vec![0; 100],
        unknown_is_free: false,
        costs: vec![],
        speed_mask: None,
    };
    let cases = [
        (
            "grid.costs",
            proto::OccupancyGrid {
                costs: vec![1; 99],
                ..good.clone()
            },
        ),
        (
            "grid.costs",
            proto::OccupancyGrid {
                costs: vec![100; 100],
                ..good.clone()
            },
        ),
        (
            "grid.cells",
            proto::OccupancyGrid {
                cells: vec![0; 99],
                ..good.clone()
            },
        ),
        (
            "grid.cells",
            proto::OccupancyGrid {
                cells: vec![7; 100],
                ..good.clone()
            },
        ),
        (
            "grid",
            proto::OccupancyGrid {
                resolution: 0.0,
                ..good.clone()
            },
        ),
        (
            "grid",
            proto::OccupancyGrid {
                resolution: f64::NAN,
                ..good.clone()
            },
        ),
        (
            "grid",
            proto::OccupancyGrid {
                width: 0,
                height: 10,
                cells: vec![],
                ..good.clone()
            },
        ),
        (
            "grid.origin",
            proto::OccupancyGrid {
                origin: Some(proto::Point2D {
                    x: f64::INFINITY,
                    y: 0.0,
                }),
                ..good.clone()
            },
        ),
    ];
    for (field, g) in cases {
        let e = maps
            .put(proto::MapsPutRequest {
                map_id: "bad".into(),
                grid: Some(g),
                if_version: None,
                keepout: None,
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{field}: {e:?}");
        assert!(
            bad_fields(&e).iter().any(|f| f == field),
            "{field}: {:?}",
            bad_fields(&e)
        );
    }
    assert!(server.state.map("bad").is_none());

    let mut vehicles = VehiclesClient::new(channel.clone());
    let profile = trackplan::service::convert::profile_msg(&Vehicle::default().into());
    for (id, p, field) in [
        ("default", profile.clone(), "vehicle_id"),
        (
            "light",
            proto::VehicleProfile {
                friction: 0.0,
                ..profile.clone()
            },
            "profile.friction",
        ),
        (
            "light",
            proto::VehicleProfile {
                axles: 0,
                ..profile.clone()
            },
            "profile.axles",
        ),
        (
            "light",
            proto::VehicleProfile {
                footprint_offset: 0.051,
                ..profile.clone()
            },
            "profile.footprint_offset",
        ),
    ] {
        let e = vehicles
            .put(proto::VehiclesPutRequest {
                vehicle_id: id.into(),
                profile: Some(p),
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{field}: {e:?}");
        assert!(
            bad_fields(&e).iter().any(|f| f == field),
            "{field}: {:?}",
            bad_fields(&e)
        );
    }
    let e = vehicles
        .get(proto::VehiclesGetRequest {
            vehicle_id: "nobody".into(),
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
}

/// Puts `profile` as vehicle `id` on `server`, then plans the README warehouse request with
/// it: the stored entry and the answer.
async fn put_and_plan(
    server: &TestServer,
    id: &str,
    profile: proto::VehicleProfile,
) -> (proto::VehicleEntry, proto::PlanResponse) {
    let mut vehicles = VehiclesClient::new(channel(server.addr).await);
    let put = vehicles
        .put(proto::VehiclesPutRequest {
            vehicle_id: id.into(),
            profile: Some(profile),
        })
        .await
        .unwrap()
        .into_inner()
        .vehicle
        .unwrap();
    let answer = planner(server.addr)
        .await
        .plan(proto::PlanRequest {
            vehicle: Some(proto::VehicleSelector {
                vehicle: Some(proto::vehicle_selector::Vehicle::VehicleId(id.into())),
            }),
            ..warehouse_request()
        })
        .await
        .unwrap()
        .into_inner();
    (put, answer)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_put_vehicle_plans_with_its_own_turning_model() {
    let server = shared();
    // A single-axle track does not skid: its fitted model is the ideal drive (c1 = c3 = 1).
    let profile = proto::VehicleProfile {
        name: "single axle".into(),
        axles: 1,
        contact_length: 0.0001,
        ..trackplan::service::convert::profile_msg(&Vehicle::default().into())
    };
    let (put, r) = put_and_plan(server, "single", profile).await;
    let c = put.coefficients.unwrap();
    assert!(
        (c.c1 - 1.0).abs() < 1e-3 && (c.c3 - 1.0).abs() < 1e-3,
        "{c:?}"
    );
    let listed = VehiclesClient::new(channel(server.addr).await)
        .list(proto::VehiclesListRequest {})
        .await
        .unwrap()
        .into_inner();
    assert!(listed.vehicles.iter().any(|v| v.id == "single"));
    let model = r.model.unwrap();
    assert_eq!(model.vehicle_id, "single");
    // The ideal drive's tightest same-direction arc at the fitted ratio 1/20: (d/2)(21/19).
    let gauge = Vehicle::default().gauge;
    assert!(
        (model.min_turn_radius - 0.5 * gauge * 21.0 / 19.0).abs() < 0.01,
        "{model:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_put_vehicle_keeps_its_footprint_offset_and_plans_with_it() {
    let server = shared();
    let profile = proto::VehicleProfile {
        name: "offset".into(),
        footprint_offset: 0.05,
        ..trackplan::service::convert::profile_msg(&Vehicle::default().into())
    };
    let (put, r) = put_and_plan(server, "offset", profile).await;
    assert_eq!(put.profile.unwrap().footprint_offset, 0.05);
    // The answer is the library's plan for the same vehicle, not the centred one's: the
    // footprint sits 5 cm further forward, so the clearance it keeps differs.
    let local = |offset: f64| {
        let v = Vehicle {
            footprint_offset: offset,
            ..Vehicle::default()
        };
        trackplan::plan::Planner::new(
            &v,
            trackplan::model::ModelKind::Fitted,
            trackplan::plan::PlannerConfig::default(),
        )
        .unwrap()
        .plan(
            &support::plan::shipped("warehouse"),
            None,
            &trackplan::plan::PlanRequest::new(
                trackplan::geometry::Pose2::new(2.0, 3.0, std::f64::consts::FRAC_PI_2),
                trackplan::geometry::Pose2::new(20.0, 16.0, 0.0),
            ),
        )
        .unwrap()
        .stats
    };
    let (offset, centred) = (local(0.05), local(0.0));
    let served = r.stats.unwrap();
    assert!((served.min_clearance - offset.min_clearance).abs() < 1e-9);
    assert!((served.length - offset.length).abs() < 1e-9);
    assert!((offset.min_clearance - centred.min_clearance).abs() > 1e-3);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn turning_model_solve_and_fit_match_the_library_and_refuse_bad_commands() {
    let server = shared();
    let mut client = TurningModelClient::new(channel(server.addr).await);
    let solved = client
        .solve(proto::TurningModelSolveRequest {
            vehicle: None,
            sprockets: Some(proto::SprocketSpeeds {
                left: 5.0,
                right: 10.0,
            }),
        })
        .await
        .unwrap()
        .into_inner();
    let local = trackplan::model::MwdSolver::new(&Vehicle::default())
        .solve(trackplan::model::SprocketSpeeds::new(5.0, 10.0))
        .unwrap();
    assert_eq!(solved.icr_y, Some(local.icr_y()));
    assert_eq!(solved.yaw_rate, local.yaw_rate());
    assert_eq!(solved.wheels.len(), 16);
    // Straight: no ICR, no radius.
    let straight = client
        .solve(proto::TurningModelSolveRequest {
            vehicle: None,
            sprockets: Some(proto::SprocketSpeeds {
                left: 8.0,
                right: 8.0,
            }),
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(straight.icr_y, None);
    assert_eq!(straight.path_radius, None);
    assert_eq!(straight.yaw_rate, 0.0);
    for (left, right, field) in [
        (f64::NAN, 1.0, "sprockets.left"),
        (1.0, 100.0, "sprockets.right"),
        (-21.0, 1.0, "sprockets.left"),
    ] {
        let e = client
            .solve(proto::TurningModelSolveRequest {
                vehicle: None,
                sprockets: Some(proto::SprocketSpeeds { left, right }),
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument);
        assert!(
            bad_fields(&e).iter().any(|f| f == field),
            "{:?}",
            bad_fields(&e)
        );
    }
    let fit = client
        .fit(proto::TurningModelFitRequest::default())
        .await
        .unwrap()
        .into_inner();
    let report =
        trackplan::model::fit(&Vehicle::default(), &trackplan::model::FitGrid::default()).unwrap();
    assert_eq!(fit.points, 190);
    assert_eq!(fit.coefficients.unwrap().c1, report.coefficients.c1);
    let e = client
        .fit(proto::TurningModelFitRequest {
            step: -1.0,
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_request_over_the_size_limit_is_refused_and_the_server_goes_on() {
    let mut config = config();
    config.max_request_bytes = 64 * 1024;
    let server = TestServer::start(config);
    let mut client = planner(server.addr).await;
    let points = (0..10_000)
        .map(|i| proto::Point2D {
            x: 1.0 + i as f64 * 1e-3,
            y: 1.0,
        })
        .collect();
    let started = Instant::now();
    let e = client
        .plan(proto::PlanRequest {
            obstacle_points: points,
            ..warehouse_request()
        })
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::ResourceExhausted, "{e:?}");
    assert!(
        e.message().contains("too large") || e.message().contains("limit"),
        "{e:?}"
    );
    assert!(started.elapsed() < Duration::from_secs(2));
    assert!(client.plan(warehouse_request()).await.is_ok());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn reflection_lists_every_service_and_health_reports_serving() {
    use tokio_stream::StreamExt;
    use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
    use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
    use tonic_reflection::pb::v1::server_reflection_response::MessageResponse;
    use tonic_reflection::pb::v1::ServerReflectionRequest;
    let server = shared();
    let channel = channel(server.addr).await;
    let mut reflection = ServerReflectionClient::new(channel.clone());
    let request = ServerReflectionRequest {
        host: String::new(),
        message_request: Some(MessageRequest::ListServices(String::new())),
    };
    let mut responses = reflection
        .server_reflection_info(tokio_stream::iter(vec![request]))
        .await
        .unwrap()
        .into_inner();
    let response = responses.next().await.unwrap().unwrap();
    let Some(MessageResponse::ListServicesResponse(list)) = response.message_response else {
        panic!("{response:?}");
    };
    let names: Vec<_> = list.service.into_iter().map(|s| s.name).collect();
    for want in [
        "trackplan.v1.Planner",
        "trackplan.v1.TurningModel",
        "trackplan.v1.Maps",
        "trackplan.v1.Vehicles",
        "grpc.health.v1.Health",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
    }
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
    for service in ["", "trackplan.v1.Planner"] {
        let status = health
            .check(tonic_health::pb::HealthCheckRequest {
                service: service.into(),
            })
            .await
            .unwrap()
            .into_inner()
            .status;
        assert_eq!(
            status,
            tonic_health::pb::health_check_response::ServingStatus::Serving as i32
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_sample_period_adds_a_sprocket_profile_and_references_within_the_vehicles_limits() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let request = proto::PlanRequest {
        profile_sample_period: Some(0.02),
        ..warehouse_request()
    };
    let r = client.plan(request.clone()).await.unwrap().into_inner();
    let profile = r.profile.clone().expect("a profile");
    let reference = r.reference.clone().expect("a reference");
    let vehicle = Vehicle::default();
    let length = r.stats.unwrap().length;
    // No faster than the top speed r * w_max allows, and finite.
    let top_speed = vehicle.sprocket_radius * vehicle.max_sprocket_speed;
    assert!(
        profile.duration >= length / top_speed,
        "{} s",
        profile.duration
    );
    assert!(profile.duration < 10.0 * length / top_speed);
    assert!(profile.energy > 0.0);
    let samples = &profile.samples;
    assert!(samples.len() as f64 >= profile.duration / 0.02);
    for (i, s) in samples.iter().enumerate() {
        if i + 1 < samples.len() {
            assert!(
                (s.t - 0.02 * i as f64).abs() < 1e-9,
                "sample {i} at {}",
                s.t
            );
        }
        assert!(s.left.abs() <= vehicle.max_sprocket_speed + 1e-9);
        assert!(s.right.abs() <= vehicle.max_sprocket_speed + 1e-9);
    }
    // Sprocket accelerations between samples within the vehicle's limit (plus rounding).
    for w in samples.windows(2) {
        let dt = w[1].t - w[0].t;
        if dt > 1e-6 {
            let a = ((w[1].left - w[0].left) / dt)
                .abs()
                .max(((w[1].right - w[0].right) / dt).abs());
            assert!(
                a <= vehicle.max_sprocket_accel * 1.05,
                "{a} rad/s² at t = {}",
                w[0].t
            );
        }
    }
    // At rest at both ends: no command at all.
    for s in [&samples[0], samples.last().unwrap()] {
        assert_eq!((s.left, s.right), (0.0, 0.0), "{s:?}");
    }
    // The reference starts at the start and ends at the path's end, at the same instants.
    let refs = &reference.samples;
    assert_eq!(refs.len(), samples.len());
    let p0 = refs[0].pose.unwrap();
    assert!((p0.x - 2.0).abs() < 1e-6 && (p0.y - 3.0).abs() < 1e-6);
    let pn = refs.last().unwrap().pose.unwrap();
    assert!((pn.x - 20.0).hypot(pn.y - 16.0) <= 0.1 + 1e-6, "{pn:?}");
    assert!(refs
        .iter()
        .zip(samples)
        .all(|(a, b)| (a.t - b.t).abs() < 1e-12));
    // The stream carries the same samples in chunks.
    let mut stream = client
        .plan_stream(proto::PlanStreamRequest {
            request: Some(request),
            poses_per_chunk: 500,
            progress_interval: None,
        })
        .await
        .unwrap()
        .into_inner();
    let (mut got_samples, mut got_refs, mut counts) = (Vec::new(), Vec::new(), (0, 0));
    while let Some(m) = stream.message().await.unwrap() {
        use proto::plan_stream_response::Event;
        match m.event.unwrap() {
            Event::Result(h) => {
                assert!(h.profile.unwrap().samples.is_empty());
                counts = (
                    m.profile_sample_count as usize,
                    m.reference_sample_count as usize,
                );
            }
            Event::ProfileSamples(c) => {
                assert_eq!(c.offset as usize, got_samples.len());
                got_samples.extend(c.samples);
            }
            Event::ReferenceSamples(c) => {
                assert_eq!(c.offset as usize, got_refs.len());
                got_refs.extend(c.samples);
            }
            _ => {}
        }
    }
    assert_eq!(counts, (samples.len(), refs.len()));
    assert_eq!(&got_samples, samples);
    assert_eq!(&got_refs, refs);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_moving_start_is_planned_from_its_speed_and_curvature_or_its_sprockets() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let moving = |state: proto::StartState| proto::PlanRequest {
        start_state: Some(state),
        profile_sample_period: Some(0.02),
        ..warehouse_request()
    };
    // From speed and curvature: the path begins on them and the reference at that speed.
    let r = client
        .plan(moving(proto::StartState {
            speed: 0.5,
            curvature: -0.3,
            sprockets: None,
        }))
        .await
        .unwrap()
        .into_inner();
    assert_eq!(r.segments[0].curvature, -0.3);
    assert!(!r.segments[0].reverse);
    let first = r.reference.unwrap().samples[0];
    assert!((first.path_speed - 0.5).abs() < 1e-9, "{first:?}");
    assert!((first.curvature + 0.3).abs() < 1e-9);
    // From sprocket speeds: the motion the fitted model predicts for them.
    let model = trackplan::TurningModel::build(ModelKind::Fitted, &Vehicle::default()).unwrap();
    let tracks = trackplan::SprocketSpeeds::new(8.0, 10.0);
    let expect = trackplan::path::MotionState::from_sprockets(&model, tracks).unwrap();
    let r = client
        .plan(moving(proto::StartState {
            sprockets: Some(proto::SprocketSpeeds {
                left: 8.0,
                right: 10.0,
            }),
            ..Default::default()
        }))
        .await
        .unwrap()
        .into_inner();
    let first = r.reference.unwrap().samples[0];
    assert!((first.path_speed - expect.speed).abs() < 1e-9, "{first:?}");
    assert!((first.curvature - expect.curvature).abs() < 1e-9);
    // The start faces a wall 0.6 m ahead: at 0.9 m/s every way on collides before a stop.
    let e = client
        .plan(moving(proto::StartState {
            speed: 0.9,
            ..Default::default()
        }))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition);
    assert_eq!(reason(&e).as_deref(), Some("cannot_stop"));
    // Asked for, the answer is the stopping path: it brakes from 0.9 m/s at once to rest,
    // short of the wall and of the goal.
    let r = client
        .plan(proto::PlanRequest {
            stop_when_blocked: true,
            ..moving(proto::StartState {
                speed: 0.9,
                ..Default::default()
            })
        })
        .await
        .unwrap()
        .into_inner();
    let stats = r.stats.unwrap();
    assert!(stats.stopping, "{stats:?}");
    let speeds: Vec<f64> = r
        .reference
        .unwrap()
        .samples
        .iter()
        .map(|s| s.path_speed)
        .collect();
    assert!((speeds[0] - 0.9).abs() < 1e-9, "{speeds:?}");
    assert_eq!(speeds.last(), Some(&0.0));
    assert!(speeds.windows(2).all(|w| w[1] <= w[0] + 1e-9), "{speeds:?}");
    assert!(stats.length > 0.0 && stats.length < 1.5, "{stats:?}");
    let end = r.poses.last().unwrap();
    let goal = warehouse_request().goal.unwrap();
    assert!((end.x - goal.x).hypot(end.y - goal.y) > 1.0, "{end:?}");
    let last = r.profile.unwrap().samples.pop().unwrap();
    assert_eq!((last.left, last.right), (0.0, 0.0));
    // A state no vehicle can be in names the field.
    let e = client
        .plan(moving(proto::StartState {
            speed: 30.0,
            ..Default::default()
        }))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert_eq!(bad_fields(&e), ["start_state"]);
    let e = client
        .plan(moving(proto::StartState {
            sprockets: Some(proto::SprocketSpeeds {
                left: f64::NAN,
                right: 1.0,
            }),
            ..Default::default()
        }))
        .await
        .unwrap_err();
    assert_eq!(bad_fields(&e), ["start_state.sprockets"]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_answer_handed_back_as_previous_segments_is_continued_without_a_search() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let first = client.plan(warehouse_request()).await.unwrap().into_inner();
    let stats = first.stats.unwrap();
    assert!(!stats.reused && stats.expansions > 0);
    // From a point 40 % along the first drive, at rest: the rest of the plan, no search.
    let s0 = &first.segments[0];
    let start = s0.start.unwrap();
    let on = trackplan::plan::Segment::transition(
        trackplan::geometry::Pose2::new(start.x, start.y, start.yaw),
        s0.length,
        s0.curvature,
        s0.curvature_end,
        if s0.reverse { -1 } else { 1 },
    )
    .pose_at(0.4 * s0.length);
    let again = proto::PlanRequest {
        start: Some(pose(on.x, on.y, on.yaw)),
        previous_segments: first.segments.clone(),
        ..warehouse_request()
    };
    let r = client.plan(again.clone()).await.unwrap().into_inner();
    let stats = r.stats.unwrap();
    assert!(stats.reused && stats.expansions == 0, "{stats:?}");
    assert_eq!(r.segments.len(), first.segments.len());
    assert!((r.segments[0].length - 0.6 * s0.length).abs() < 1e-9);
    for (a, b) in r.segments[1..].iter().zip(&first.segments[1..]) {
        let (pa, pb) = (a.start.unwrap(), b.start.unwrap());
        assert!((pa.x - pb.x).hypot(pa.y - pb.y) < 1e-6);
        assert_eq!(a.curvature, b.curvature);
    }
    let reuse = stats.stages.iter().find(|s| s.stage == "reuse").unwrap();
    assert_eq!(reuse.outcome, proto::StageOutcome::Done as i32);
    // Malformed previous segments are refused field by field.
    let mut kindless = first.segments.clone();
    kindless[1].kind = 0;
    let mut gap = first.segments.clone();
    gap[2].start.as_mut().unwrap().x += 1.0;
    let mut startless = first.segments.clone();
    startless[0].start = None;
    for (segments, field) in [
        (kindless, "previous_segments[1].kind"),
        (gap, "previous_segments"),
        (startless, "previous_segments[0].start"),
    ] {
        let e = client
            .plan(proto::PlanRequest {
                previous_segments: segments,
                ..again.clone()
            })
            .await
            .unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{field}: {e:?}");
        assert_eq!(bad_fields(&e), [field], "{e:?}");
    }
}

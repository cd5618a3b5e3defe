//! The tricycle through the same gRPC calls as a tracked vehicle: served from the shipped
//! `vehicles/` directory, listed with its kind, planned and timed by `Plan` and `PlanStream`,
//! sent inline with every new field validated by name, refused by the track-only calls, and
//! drawn by the browser viewer.

mod support;

use std::f64::consts::FRAC_PI_2;
use support::service::*;
use tonic::Code;
use trackplan::model::{Tricycle, VehicleProfile};
use trackplan::service::convert::profile_msg;
use trackplan::service::proto;
use trackplan::service::proto::turning_model_client::TurningModelClient;
use trackplan::service::proto::vehicles_client::VehiclesClient;

/// A server on copies of the shipped maps and of the shipped vehicles directory (puts
/// write to the served directory, and the shipped one must stay as shipped).
fn server() -> TestServer {
    let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles");
    let dir = std::env::temp_dir().join(format!("trackplan-vehicles-{}", std::process::id()));
    let dir = dir.join(format!("{:?}", std::thread::current().id()).replace(['(', ')'], ""));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["tracked.toml", "tricycle.toml"] {
        std::fs::copy(shipped.join(name), dir.join(name)).unwrap();
    }
    TestServer::start(trackplan::service::ServiceConfig {
        vehicles_dir: Some(dir),
        http_addr: Some(std::net::SocketAddr::from(([127, 0, 0, 1], 0))),
        ..config()
    })
}

fn by_id(id: &str) -> Option<proto::VehicleSelector> {
    Some(proto::VehicleSelector {
        vehicle: Some(proto::vehicle_selector::Vehicle::VehicleId(id.into())),
    })
}

fn inline(profile: proto::VehicleProfile) -> Option<proto::VehicleSelector> {
    Some(proto::VehicleSelector {
        vehicle: Some(proto::vehicle_selector::Vehicle::Profile(profile)),
    })
}

/// The README route with a budget that leaves room for a loaded test machine.
fn readme_route() -> proto::PlanRequest {
    proto::PlanRequest {
        time_budget: Some(prost_types::Duration {
            seconds: 10,
            nanos: 0,
        }),
        ..warehouse_request()
    }
}

/// The profile the server loaded from the shipped `vehicles/tricycle.toml`.
fn shipped_tricycle() -> Tricycle {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/tricycle.toml");
    match VehicleProfile::from_file(path).unwrap() {
        VehicleProfile::Tricycle(t) => t,
        other => panic!("the shipped tricycle loaded as {:?}", other.kind()),
    }
}

fn tricycle_msg() -> proto::VehicleProfile {
    profile_msg(&VehicleProfile::Tricycle(Tricycle::paper_example()))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_shipped_tricycle_is_listed_with_its_kind_and_fields() {
    let server = server();
    let mut client = VehiclesClient::new(channel(server.addr).await);
    let list = client
        .list(proto::VehiclesListRequest::default())
        .await
        .unwrap()
        .into_inner();
    let entry = list
        .vehicles
        .iter()
        .find(|v| v.id == "tricycle")
        .expect("the shipped tricycle is served");
    let profile = entry.profile.as_ref().unwrap();
    assert_eq!(profile.kind, proto::VehicleKind::Tricycle as i32);
    let t = profile.tricycle.as_ref().unwrap();
    assert_eq!((t.wheel_base, t.mass), (0.73, 19.6));
    assert_eq!(t.motor.as_ref().unwrap().supply_voltage, 36.0);
    assert!(
        entry.coefficients.is_none(),
        "a tricycle has no fitted c1..c4"
    );
    // Its tightest planned arc: 60 degrees of steering, d tan(30°).
    let radius = 0.73 * 30f64.to_radians().tan();
    assert!((entry.min_turn_radius - radius).abs() < 1e-9);
    let tracked = list.vehicles.iter().find(|v| v.id == "tracked").unwrap();
    let kind = tracked.profile.as_ref().unwrap().kind;
    assert_eq!(kind, proto::VehicleKind::Tracked as i32);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_times_a_tricycle_with_its_steering_profile() {
    let server = server();
    let mut client = planner(server.addr).await;
    let answer = client
        .plan(proto::PlanRequest {
            vehicle: by_id("tricycle"),
            profile_sample_period: Some(0.05),
            omit_poses: true,
            ..readme_route()
        })
        .await
        .unwrap()
        .into_inner();
    let model = answer.model.unwrap();
    assert_eq!(model.kind, proto::ModelKind::Kinematic as i32);
    assert!(
        answer.profile.is_none(),
        "no sprocket profile for a tricycle"
    );
    for s in &answer.segments {
        assert!(s.sprockets.is_none());
        let c = s.steering.expect("every segment carries its steering");
        if s.kind == proto::SegmentKind::Pivot as i32 {
            assert_eq!(c.steering_angle, FRAC_PI_2);
        } else {
            assert!((c.steering_angle - (0.73 * s.curvature).atan()).abs() < 1e-9);
        }
    }
    let p = answer.steering_profile.expect("a steering profile");
    let reference = answer.reference.unwrap().samples;
    assert_eq!(p.samples.len(), reference.len());
    assert!(p.peak_steering_rate <= 1.5 * (1.0 + 1e-9));
    assert!(p.peak_drive_speed <= 73.0);
    for (s, r) in p.samples.iter().zip(&reference) {
        // V = r w_s cos(gamma).
        let v = 0.0762 * s.drive_speed * s.steering_angle.cos();
        assert!((v - r.v).abs() < 1e-6, "{s:?} {r:?}");
    }

    // The same answer streamed: the steering samples come in chunks after the result.
    let mut stream = client
        .plan_stream(proto::PlanStreamRequest {
            request: Some(proto::PlanRequest {
                vehicle: by_id("tricycle"),
                profile_sample_period: Some(0.05),
                omit_poses: true,
                ..readme_route()
            }),
            poses_per_chunk: 100,
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    let (mut expected, mut streamed) = (0, Vec::new());
    while let Some(message) = stream.message().await.unwrap() {
        use proto::plan_stream_response::Event;
        match message.event.unwrap() {
            Event::Result(r) => {
                assert!(r.steering_profile.unwrap().samples.is_empty());
                expected = message.steering_sample_count as usize;
            }
            Event::SteeringSamples(chunk) => {
                assert_eq!(chunk.offset as usize, streamed.len());
                streamed.extend(chunk.samples);
            }
            _ => {}
        }
    }
    assert_eq!(streamed.len(), expected);
    assert_eq!(streamed, p.samples);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_inline_tricycle_plans_and_each_bad_field_is_named() {
    let server = shared();
    let mut client = planner(server.addr).await;
    let answer = client
        .plan(proto::PlanRequest {
            vehicle: inline(tricycle_msg()),
            omit_poses: true,
            ..readme_route()
        })
        .await
        .unwrap()
        .into_inner();
    assert!(answer.segments.iter().all(|s| s.steering.is_some()));

    let with = |f: fn(&mut proto::VehicleProfile)| {
        let mut p = tricycle_msg();
        f(&mut p);
        p
    };
    let cases: [(proto::VehicleProfile, &str); 9] = [
        (
            with(|p| p.tricycle.as_mut().unwrap().wheel_base = -1.0),
            "vehicle.profile.tricycle.wheel_base",
        ),
        (
            with(|p| p.tricycle.as_mut().unwrap().max_steering_angle = 2.0),
            "vehicle.profile.tricycle.max_steering_angle",
        ),
        (
            with(|p| p.tricycle.as_mut().unwrap().max_steering_rate = f64::NAN),
            "vehicle.profile.tricycle.max_steering_rate",
        ),
        (
            with(|p| {
                p.tricycle
                    .as_mut()
                    .unwrap()
                    .motor
                    .as_mut()
                    .unwrap()
                    .max_current = 0.0;
            }),
            "vehicle.profile.tricycle.motor.max_current",
        ),
        (
            with(|p| p.tricycle.as_mut().unwrap().motor = None),
            "vehicle.profile.tricycle.motor",
        ),
        (with(|p| p.tricycle = None), "vehicle.profile.tricycle"),
        (
            with(|p| p.footprint_offset = 2.0),
            "vehicle.profile.footprint_offset",
        ),
        (with(|p| p.gauge = 0.5), "vehicle.profile.gauge"),
        (with(|p| p.kind = 7), "vehicle.profile.kind"),
    ];
    for (profile, field) in cases {
        let status = client
            .plan(proto::PlanRequest {
                vehicle: inline(profile),
                ..readme_route()
            })
            .await
            .unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument, "{field}: {status:?}");
        assert_eq!(bad_fields(&status), vec![field.to_string()], "{status:?}");
    }
    // Every range-checked field of the tricycle and its motor, at NaN, is named.
    for range in trackplan::model::TRICYCLE_RANGES
        .iter()
        .map(|r| r.field)
        .chain(trackplan::model::MOTOR_RANGES.iter().map(|r| r.field))
    {
        let mut p = tricycle_msg();
        let t = p.tricycle.as_mut().unwrap();
        let m = t.motor.as_mut().unwrap();
        let slot: &mut f64 = match range {
            "wheel_base" => &mut t.wheel_base,
            "rear_track" => &mut t.rear_track,
            "wheel_radius" => &mut t.wheel_radius,
            "max_steering_angle" => &mut t.max_steering_angle,
            "max_steering_rate" => &mut t.max_steering_rate,
            "max_drive_speed" => &mut t.max_drive_speed,
            "max_drive_accel" => &mut t.max_drive_accel,
            "mass" => &mut t.mass,
            "inertia" => &mut t.inertia,
            "wheel_inertia" => &mut t.wheel_inertia,
            "motor.resistance" => &mut m.resistance,
            "motor.inductance" => &mut m.inductance,
            "motor.back_emf_constant" => &mut m.back_emf_constant,
            "motor.torque_constant" => &mut m.torque_constant,
            "motor.gear_ratio" => &mut m.gear_ratio,
            "motor.supply_voltage" => &mut m.supply_voltage,
            "motor.max_current" => &mut m.max_current,
            "footprint_length" => &mut p.footprint_length,
            "footprint_width" => &mut p.footprint_width,
            "footprint_offset" => &mut p.footprint_offset,
            other => panic!("a new field {other}: name its message field here"),
        };
        *slot = f64::NAN;
        let expected = if range.starts_with("footprint") {
            format!("vehicle.profile.{range}")
        } else {
            format!("vehicle.profile.tricycle.{range}")
        };
        let status = client
            .plan(proto::PlanRequest {
                vehicle: inline(p),
                ..readme_route()
            })
            .await
            .unwrap_err();
        assert_eq!(bad_fields(&status), vec![expected], "{status:?}");
    }
    // A tracked profile carrying tricycle fields is refused too.
    let mut tracked = profile_msg(&trackplan::model::Vehicle::default().into());
    tracked.tricycle = tricycle_msg().tricycle;
    let status = client
        .plan(proto::PlanRequest {
            vehicle: inline(tracked),
            ..readme_route()
        })
        .await
        .unwrap_err();
    assert_eq!(
        bad_fields(&status),
        vec!["vehicle.profile.tricycle".to_string()]
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn track_only_calls_refuse_a_tricycle_and_put_keeps_one() {
    let server = server();
    let mut model = TurningModelClient::new(channel(server.addr).await);
    let status = model
        .solve(proto::TurningModelSolveRequest {
            vehicle: by_id("tricycle"),
            sprockets: Some(proto::SprocketSpeeds {
                left: 5.0,
                right: 10.0,
            }),
        })
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument);
    assert!(status.message().contains("tricycle"), "{status:?}");

    let mut vehicles = VehiclesClient::new(channel(server.addr).await);
    let mut profile = tricycle_msg();
    profile.name = "second".into();
    vehicles
        .put(proto::VehiclesPutRequest {
            vehicle_id: "second-tricycle".into(),
            profile: Some(profile.clone()),
        })
        .await
        .unwrap();
    let got = vehicles
        .get(proto::VehiclesGetRequest {
            vehicle_id: "second-tricycle".into(),
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(got.vehicle.unwrap().profile.unwrap(), profile);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_viewer_draws_a_tricycles_steering_and_drive_against_its_limits() {
    let server = server();
    let at = server.http_addr.expect("the HTTP listener is on");
    let query = "map=warehouse&vehicle=tricycle&start=2,3,1.5708&goal=20,16,0&budget_ms=10000";
    let answer = http(at, "GET", &format!("/api/plan?{query}"), None).await;
    assert_eq!(answer.status, 200, "{}", answer.body);
    let v = answer.json();
    assert_eq!(v["vehicle"]["kind"], "tricycle");
    let stats = &v["stats"];
    assert!(stats["peak_sprocket_speed_rad_s"].is_null(), "{stats}");
    let drive = stats["peak_drive_speed_rad_s"].as_f64().unwrap();
    let rate = stats["peak_steering_rate_rad_s"].as_f64().unwrap();
    let t = shipped_tricycle();
    assert!(drive > 0.0 && drive <= t.max_drive_speed, "{stats}");
    assert!(
        rate > 0.0 && rate <= t.max_steering_rate * (1.0 + 1e-9),
        "{stats}"
    );
    let svg = v["profile_svg"].as_str().expect("a profile picture");
    assert!(svg.contains("steering angle") && svg.contains("drive wheel speed"));
    for limit in [t.max_steering_angle, t.max_drive_speed] {
        assert!(svg.contains(&format!("limit ±{limit:.2}")), "{limit}");
    }
    let title = format!(
        "peak drive {drive:.2} rad/s (limit {:.2})",
        t.max_drive_speed
    );
    assert!(svg.contains(&title), "{title}");
}

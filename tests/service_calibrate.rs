//! `TurningModel.Calibrate` over a real gRPC connection: logs streamed in pieces give the
//! library's answer, the calibrated profile plans inline, and every bad stream gets its status.

mod support;

use std::time::{Duration, Instant};
use support::logs::perturbed_logs;
use support::service::*;
use tokio_stream::StreamExt;
use tonic::Code;
use trackplan::model::calibrate::{calibrate, CalibrationOptions, DrivingLog};
use trackplan::model::Vehicle;
use trackplan::service::proto;
use trackplan::service::proto::turning_model_client::TurningModelClient;

type Message = proto::TurningModelCalibrateRequest;

/// `logs` as stream messages of at most `chunk` samples, each log's first naming it.
fn messages(logs: &[DrivingLog], chunk: usize) -> Vec<Message> {
    let mut out = Vec::new();
    for log in logs {
        for (k, piece) in log.samples.chunks(chunk).enumerate() {
            out.push(Message {
                log: if k == 0 {
                    log.name.clone()
                } else {
                    String::new()
                },
                samples: piece
                    .iter()
                    .map(|s| proto::DrivingLogSample {
                        t: s.t,
                        x: s.x,
                        y: s.y,
                        yaw: s.yaw,
                        wl: s.left,
                        wr: s.right,
                    })
                    .collect(),
                ..Message::default()
            });
        }
    }
    out
}

async fn send(
    messages: Vec<Message>,
) -> Result<proto::TurningModelCalibrateResponse, tonic::Status> {
    let mut client = TurningModelClient::new(channel(shared().addr).await);
    client
        .calibrate(tokio_stream::iter(messages))
        .await
        .map(|r| r.into_inner())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn streamed_logs_calibrate_as_the_library_does_and_the_profile_plans() {
    let logs = perturbed_logs();
    let mut stream = messages(logs, 700);
    stream[0].window = Some(0.3);
    let answer = send(stream).await.unwrap();
    let local = calibrate(&Vehicle::default(), logs, &CalibrationOptions::default()).unwrap();
    let turning = answer.profile.as_ref().unwrap().turning.unwrap();
    assert_eq!(turning.c3, local.turning.c3);
    assert_eq!(turning.icr_offset, local.turning.icr_offset);
    assert_eq!(answer.rows as usize, local.samples.rows);
    assert_eq!(answer.replays.len(), 3);
    assert_eq!(answer.estimates.len(), 5);
    assert!(answer.estimates.iter().all(|e| e.identified));
    let physics = answer.physics.as_ref().unwrap();
    let local_physics = local.physics.as_ref().unwrap();
    assert_eq!(
        physics.com_x.as_ref().unwrap().value,
        local_physics.com_x.value
    );
    assert_eq!(
        physics.friction.as_ref().unwrap().value,
        local_physics.friction.value
    );
    let toml = Vehicle::from_toml_str(&answer.profile_toml).unwrap();
    assert_eq!(toml, local.vehicle);

    // The calibrated profile plans inline, with its measured turning.
    let mut request = warehouse_request();
    request.vehicle = Some(proto::VehicleSelector {
        vehicle: Some(proto::vehicle_selector::Vehicle::Profile(
            answer.profile.clone().unwrap(),
        )),
    });
    let plan = planner(shared().addr)
        .await
        .plan(request.clone())
        .await
        .unwrap()
        .into_inner();
    assert!(!plan.segments.is_empty());
    // A measured table outside the bounds is refused naming the constant.
    let mut bad = answer.profile.unwrap();
    bad.turning.as_mut().unwrap().c3 = 3.0;
    request.vehicle = Some(proto::VehicleSelector {
        vehicle: Some(proto::vehicle_selector::Vehicle::Profile(bad)),
    });
    let e = planner(shared().addr)
        .await
        .plan(request)
        .await
        .unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert_eq!(bad_fields(&e), ["vehicle.profile.turning.c3"]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_bad_stream_gets_a_status_naming_what_is_wrong() {
    let logs = perturbed_logs();
    let good = || messages(&logs[..1], 500);
    let case = |name: &str, edit: &dyn Fn(&mut Vec<Message>)| {
        let mut m = good();
        edit(&mut m);
        (name.to_string(), m)
    };
    let cases = [
        case("samples", &|m| m.clear()),
        case("message[1].samples[0]", &|m| m[1].samples[0].t = 0.0),
        case("message[2].samples[3]", &|m| m[2].samples[3].yaw = f64::NAN),
        case("message[1]", &|m| m[1].window = Some(0.5)),
        case("window", &|m| m[0].window = Some(0.0)),
        case("min_sprocket_speed", &|m| {
            m[0].min_sprocket_speed = Some(f64::INFINITY)
        }),
    ];
    for (field, stream) in cases {
        let e = send(stream).await.unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{field}: {e:?}");
        assert_eq!(bad_fields(&e), [field.as_str()], "{e:?}");
    }
    // Sixty-five logs are one too many.
    let many: Vec<Message> = (0..65)
        .map(|i| Message {
            log: format!("log {i}"),
            ..Message::default()
        })
        .collect();
    let e = send(many).await.unwrap_err();
    assert_eq!(bad_fields(&e), ["message[64].log"]);
    // Three seconds of driving are too little to measure anything.
    let mut short = good();
    short.truncate(1);
    short[0].samples.truncate(300);
    let e = send(short).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert_eq!(reason(&e).as_deref(), Some("calibration_failed"));
    assert!(e.message().contains("drive longer"), "{}", e.message());
    // An unknown vehicle fails at the first message, before any log is needed.
    let mut unknown = good();
    unknown[0].vehicle = Some(proto::VehicleSelector {
        vehicle: Some(proto::vehicle_selector::Vehicle::VehicleId("nope".into())),
    });
    let e = send(unknown).await.unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_stream_ends_at_its_deadline() {
    let mut client = TurningModelClient::new(channel(shared().addr).await);
    // One message, then silence with the stream held open.
    let first = messages(&perturbed_logs()[..1], 100).remove(0);
    let stream = tokio_stream::once(first).chain(tokio_stream::pending());
    let mut request = tonic::Request::new(stream);
    request.set_timeout(Duration::from_secs(2));
    let started = Instant::now();
    let e = client.calibrate(request).await.unwrap_err();
    let took = started.elapsed();
    assert_eq!(e.code(), Code::DeadlineExceeded, "{e:?}");
    assert!(took < Duration::from_secs(10), "{took:?}");
}

//! The service's request conversion driven by random and mutated protobuf messages: every
//! input decodes to an error or converts to a request the library's own validation accepts
//! (one set of limits) or to a list of field violations, never a panic. `PROPTEST_CASES=1000000 cargo test --release --test
//! fuzz_service` runs a longer campaign.

use proptest::prelude::*;
use prost::Message;
use trackplan::service::convert::plan_input;
use trackplan::service::proto;
use trackplan::service::ServiceConfig;

/// A valid request with every optional part set, to mutate.
fn seed() -> Vec<u8> {
    let pose = |x, y, yaw| Some(proto::Pose2D { x, y, yaw });
    proto::PlanRequest {
        request_id: "seed".into(),
        map_id: "warehouse".into(),
        map_version: Some("006de8a56a471b74".into()),
        start: pose(2.0, 3.0, std::f64::consts::FRAC_PI_2),
        goal: pose(20.0, 16.0, 0.0),
        goal_tolerance: Some(proto::GoalTolerance {
            position: 0.2,
            yaw: 0.2,
            any_yaw: false,
        }),
        vehicle: Some(proto::VehicleSelector {
            vehicle: Some(proto::vehicle_selector::Vehicle::Profile(
                trackplan::service::convert::profile_msg(
                    &trackplan::model::Vehicle::default().into(),
                ),
            )),
        }),
        time_budget: Some(prost_types::Duration {
            seconds: 1,
            nanos: 5,
        }),
        obstacle_points: vec![proto::Point2D { x: 5.0, y: 5.0 }; 3],
        safety_margin: 0.1,
        profile_sample_period: Some(0.02),
        ..Default::default()
    }
    .encode_to_vec()
}

fn convert(bytes: &[u8]) {
    let config = ServiceConfig::default();
    if let Ok(message) = proto::PlanRequest::decode(bytes) {
        match plan_input(&message, &config) {
            // One set of limits: what the service accepts, the library accepts.
            Ok(input) => {
                if let Err(e) = input.request.validate() {
                    panic!("the service accepted what the library refuses: {e}");
                }
            }
            Err(violations) => assert!(!violations.is_empty()),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        convert(&bytes);
    }

    #[test]
    fn mutated_requests_never_panic(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 1..8),
    ) {
        let mut bytes = seed();
        for (at, value, op) in edits {
            if bytes.is_empty() {
                break;
            }
            let i = at % bytes.len();
            match op {
                0 => bytes[i] = value,
                1 => bytes.insert(i, value),
                _ => {
                    bytes.remove(i);
                }
            }
        }
        convert(&bytes);
    }

    #[test]
    fn structured_requests_never_panic(
        x in prop_oneof![any::<f64>(), -1e8f64..1e8],
        yaw in prop_oneof![any::<f64>(), -1e5f64..1e5],
        margin in any::<f64>(),
        period in proptest::option::of(any::<f64>()),
        seconds in any::<i64>(),
        nanos in any::<i32>(),
        id in "[ -~\\n\\u{1b}]{0,200}",
        mode in any::<i32>(),
    ) {
        let mut m = proto::PlanRequest::decode(seed().as_slice()).unwrap();
        m.start = Some(proto::Pose2D { x, y: 1.0, yaw });
        m.safety_margin = margin;
        m.profile_sample_period = period;
        m.time_budget = Some(prost_types::Duration { seconds, nanos });
        m.map_id = id.clone();
        m.request_id = id;
        m.mode = mode;
        convert(&m.encode_to_vec());
    }
}

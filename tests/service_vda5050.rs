//! The gRPC plan's optional VDA 5050 order: asked for, it is a valid order of the plan on
//! the served map, made by the library's exporter; not asked for, it is absent, and asking
//! for it adds no profile the caller did not ask for.

mod support;

use support::service::*;
use trackplan::service::proto;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_asked_with_its_order_carries_a_valid_vda5050_order_of_that_plan() {
    let mut client = planner(shared().addr).await;
    let plain = client.plan(warehouse_request()).await.unwrap().into_inner();
    assert!(plain.vda5050_order_json.is_empty());
    let asked = proto::PlanRequest {
        vda5050_order: true,
        ..warehouse_request()
    };
    let answer = client.plan(asked).await.unwrap().into_inner();
    assert!(answer.profile.is_none() && answer.reference.is_none());
    let order: serde_json::Value = serde_json::from_str(&answer.vda5050_order_json).unwrap();
    if let Some(validator) = support::data::vda5050_validator() {
        let errors: Vec<String> = validator
            .iter_errors(&order)
            .map(|e| format!("{e} at {}", e.instance_path()))
            .collect();
        assert!(errors.is_empty(), "{errors:#?}");
    }
    assert_eq!(order["version"], "2.1.0");
    assert_eq!(order["orderId"], "warehouse-example");
    // One edge per drive, each with its NURBS, length and the timed plan's peak speed.
    let drives: Vec<&proto::Segment> = answer
        .segments
        .iter()
        .filter(|s| s.kind != proto::SegmentKind::Pivot as i32)
        .collect();
    let edges = order["edges"].as_array().unwrap();
    assert_eq!(edges.len(), drives.len());
    let nodes = order["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), edges.len() + 1);
    for (edge, drive) in edges.iter().zip(&drives) {
        assert!((edge["length"].as_f64().unwrap() - drive.length).abs() < 1e-9);
        let speed = edge["maxSpeed"]
            .as_f64()
            .expect("maxSpeed from the timed plan");
        assert!(speed > 0.0 && speed <= 1.0 + 1e-9, "{speed} m/s");
        assert!(
            edge["trajectory"]["controlPoints"]
                .as_array()
                .unwrap()
                .len()
                >= 2
        );
    }
    for node in nodes {
        assert_eq!(node["nodePosition"]["mapId"], "warehouse");
    }
    // The order starts at the plan's start and ends at its end.
    let first = &nodes[0]["nodePosition"];
    assert!((first["x"].as_f64().unwrap() - 2.0).abs() < 1e-9);
    assert!((first["y"].as_f64().unwrap() - 3.0).abs() < 1e-9);
    let last = &nodes[nodes.len() - 1]["nodePosition"];
    assert!((last["x"].as_f64().unwrap() - 20.0).abs() < 0.1);
    assert!((last["y"].as_f64().unwrap() - 16.0).abs() < 0.1);
    // The same plan as without the order: the order's timing does not change the geometry.
    assert_eq!(answer.stats.unwrap().length, plain.stats.unwrap().length);
}

//! The Nav2 benchmark start/goal poses were published with >= 0.5 m clearance at cell
//! (col, row) = (x, y) / 0.05, rows from the bottom: our distance transform must agree, and
//! the default footprint must be free there at the published heading.

mod data_common;

use trackplan::geometry::Pose2;
use trackplan::map::{load_map, CollisionChecker, Footprint, LoadOptions, MapHandle};
use trackplan::model::Vehicle;

#[test]
fn nav2_benchmark_poses_are_free_with_the_published_clearance() {
    let Some(dir) = data_common::bench_data("nav2") else {
        return;
    };
    for density in ["10", "15", "20"] {
        let grid = load_map(
            dir.join(format!("100by100_{density}.yaml")),
            &LoadOptions::default(),
        )
        .unwrap();
        let map = MapHandle::new(grid);
        let c = CollisionChecker::new(
            map.clone(),
            Footprint::from_vehicle(&Vehicle::default()).unwrap(),
        );
        let text = std::fs::read_to_string(dir.join(format!("pairs_{density}.json"))).unwrap();
        let pairs: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
        assert_eq!(pairs.len(), 100);
        let mut lowest = f64::INFINITY;
        for pair in &pairs {
            for key in ["start", "goal"] {
                let v: Vec<f64> = pair[key]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                let pose = Pose2::new(v[0], v[1], v[2]);
                assert!(c.pose_free(pose), "{density}: {key} {pose:?} collides");
                let (col, row) = (
                    (v[0] / 0.05).round() as usize,
                    (v[1] / 0.05).round() as usize,
                );
                lowest = lowest.min(map.clearance().distance(col, row).unwrap());
            }
        }
        assert!(lowest >= 0.5 - 1e-5, "{density}: {lowest}");
    }
}

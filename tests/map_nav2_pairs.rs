//! The Nav2 benchmark start/goal poses were published with >= 0.5 m clearance at cell
//! (col, row) = (x, y) / 0.05, rows from the bottom: our distance transform must agree, and
//! the default footprint must be free there at the published heading.

mod support;

use support::{data, default_checker};

#[test]
fn nav2_benchmark_poses_are_free_with_the_published_clearance() {
    let Some(sets) = data::nav2_all() else {
        return;
    };
    for set in &sets {
        let density = set.density;
        let c = default_checker(&set.map);
        assert_eq!(set.pairs.len(), 100);
        let mut lowest = f64::INFINITY;
        for &(start, goal) in &set.pairs {
            for (key, pose) in [("start", start), ("goal", goal)] {
                assert!(c.pose_free(pose), "{density}: {key} {pose:?} collides");
                let (col, row) = (
                    (pose.x / 0.05).round() as usize,
                    (pose.y / 0.05).round() as usize,
                );
                lowest = lowest.min(set.map.clearance().distance(col, row).unwrap());
            }
        }
        assert!(lowest >= 0.5 - 1e-5, "{density}: {lowest}");
    }
}

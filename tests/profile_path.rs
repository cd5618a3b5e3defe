//! The planner's segments as a neutral path: the same geometry, segment by segment.

mod support;

use std::f64::consts::FRAC_PI_2;
use support::plan::{planner, shipped};
use trackplan::geometry::{angle_diff, Pose2};
use trackplan::path::{Direction, Shape};
use trackplan::plan::segment::to_path;
use trackplan::plan::{PlanMode, PlanRequest};

#[test]
fn converted_plans_start_every_segment_where_the_planner_does() {
    let map = shipped("warehouse");
    let planner = planner();
    for mode in [PlanMode::Tracked, PlanMode::Reverse] {
        let mut req =
            PlanRequest::new(Pose2::new(2.0, 3.0, FRAC_PI_2), Pose2::new(20.0, 16.0, 0.0))
                .with_mode(mode);
        req.time_budget = std::time::Duration::from_secs(20);
        let plan = planner.plan(&map, None, &req).unwrap();
        let path = to_path(&plan.segments).unwrap();
        assert_eq!(path.segments().len(), plan.segments.len());
        for (seg, placed) in plan.segments.iter().zip(path.segments()) {
            let (a, b) = (seg.start, placed.start);
            assert!(a.position().distance(b.position()) < 1e-6, "{mode:?}");
            assert!(angle_diff(a.yaw, b.yaw).abs() < 1e-6);
            match placed.shape {
                Shape::Pivot { angle } => assert!((angle - seg.heading_change()).abs() < 1e-12),
                Shape::Drive {
                    length,
                    curvature,
                    direction,
                    ..
                } => {
                    assert_eq!(length, seg.length());
                    assert_eq!(curvature, seg.curvature());
                    let expected = if seg.direction() > 0 {
                        Direction::Forward
                    } else {
                        Direction::Reverse
                    };
                    assert_eq!(direction, expected);
                }
            }
        }
        assert!((path.length() - plan.stats.length).abs() < 1e-6);
    }
}

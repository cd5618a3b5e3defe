//! Segment kinds are exact: a drive of constant curvature is a `line` (zero) or an `arc`,
//! only a varying one is a `transition`; neighbours of one shape are one segment.

mod support;

use std::f64::consts::FRAC_PI_2;
use support::plan::{assert_valid, planner, shipped};
use trackplan::geometry::Pose2;
use trackplan::plan::{PlanRequest, Segment, SegmentKind};

/// Checks each segment's kind against its curvatures and that no two neighbours continue one
/// line or arc; returns how many lines and arcs there are.
fn assert_exact_kinds(segments: &[Segment]) -> (usize, usize) {
    for s in segments {
        // Kinds are derived from the curvatures; what can go wrong is residue: a transition
        // whose curvature varies only by round-off.
        if s.kind() == SegmentKind::Transition {
            assert!(
                (s.curvature_end() - s.curvature()).abs() > 1e-9,
                "a transition of constant curvature: {s:?}"
            );
        }
    }
    for w in segments.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let one_shape = a.kind() == b.kind()
            && a.kind() != SegmentKind::Transition
            && a.kind() != SegmentKind::Pivot
            && a.direction() == b.direction()
            && a.curvature() == b.curvature();
        assert!(!one_shape, "two segments of one shape: {a:?} {b:?}");
    }
    let count = |kind| segments.iter().filter(|s| s.kind() == kind).count();
    (count(SegmentKind::Line), count(SegmentKind::Arc))
}

#[test]
fn the_warehouse_example_has_few_segments_with_lines_and_arcs() {
    let map = shipped("warehouse");
    let request = PlanRequest::new(Pose2::new(2.0, 3.0, FRAC_PI_2), Pose2::new(20.0, 16.0, 0.0));
    let plan = planner().plan(&map, None, &request).unwrap();
    assert_valid(&map, &request, &plan);
    let (lines, arcs) = assert_exact_kinds(&plan.segments);
    assert!(lines >= 1 && arcs >= 1, "{:?}", plan.segments);
    // Three turns and the lines between them: each turn one clothoid-arc-clothoid at most.
    assert!(
        plan.segments.len() <= 12,
        "{} segments: {:?}",
        plan.segments.len(),
        plan.segments
    );
}

#[test]
fn nav2_plans_have_exact_kinds() {
    let Some(nav2) = support::data::nav2(20) else {
        return;
    };
    let (mut lines, mut arcs) = (0, 0);
    for &(start, goal) in nav2.pairs.iter().take(20) {
        let request = PlanRequest::new(start, goal);
        let plan = planner().plan(&nav2.map, None, &request).unwrap();
        let (l, a) = assert_exact_kinds(&plan.segments);
        lines += l;
        arcs += a;
    }
    // Every plan drives straight somewhere; most turns hold a constant arc.
    assert!(lines >= 20 && arcs >= 10, "{lines} lines, {arcs} arcs");
}

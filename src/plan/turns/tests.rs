//! Turn fitting on hand-made runs: shapes, symmetry, ends at rest and the goal slack.

use super::*;
use crate::plan::request::{Costs, GoalTolerance};
use std::f64::consts::FRAC_PI_2;

const LIMITS: SmoothLimits = SmoothLimits {
    max_curvature: 2.0,
    window_per_curvature: 0.8,
};

/// Segments from `start` of `(length, curvature)` pieces, lines and arcs.
fn path(start: Pose2, pieces: &[(f64, f64)]) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for &(length, kappa) in pieces {
        let from = out.last().map_or(start, Segment::end);
        out.push(Segment::drive(from, length, kappa, 1));
    }
    out
}

fn fitted(segs: &[Segment], goal: Option<GoalSlack>) -> Vec<Segment> {
    let checker = crate::plan::fixtures::open_checker();
    let costs = Costs::default();
    let model = CostModel::new(&costs, &checker);
    fit_turns(segs.to_vec(), &checker, &model, LIMITS, goal, None)
}

/// Every joint continues the pose and the curvature of the piece before.
fn assert_continuous(segs: &[Segment]) {
    for w in segs.windows(2) {
        let (a, b) = (w[0].end(), w[1].start);
        assert!((a.x - b.x).hypot(a.y - b.y) < 1e-9 && (a.yaw - b.yaw).abs() < 1e-9);
        assert!(
            (w[0].curvature_end() - w[1].curvature()).abs() < 1e-9,
            "curvature step between {:?} and {:?}",
            w[0],
            w[1]
        );
    }
}

fn same_pose(a: Pose2, b: Pose2, tol: f64) -> bool {
    (a.x - b.x).hypot(a.y - b.y) < tol && crate::geometry::angle_diff(a.yaw, b.yaw).abs() < tol
}

#[test]
fn a_staircase_turn_between_lines_becomes_one_clothoid_arc_clothoid() {
    // A quarter turn left as three arcs with curvature steps (0.3 + 0.9702 + 0.3 rad).
    let stairs = [
        (5.0, 0.0),
        (0.5, 0.6),
        (0.8085, 1.2),
        (0.5, 0.6),
        (5.0, 0.0),
    ];
    let old = path(Pose2::new(3.0, 3.0, 0.0), &stairs);
    let new = fitted(&old, None);
    let kinds: Vec<_> = new.iter().map(Segment::kind).collect();
    use crate::plan::SegmentKind::{Arc, Line, Transition};
    assert!(
        kinds == [Line, Transition, Arc, Transition, Line]
            || kinds == [Line, Transition, Transition, Line],
        "{new:?}"
    );
    assert_continuous(&new);
    // The same start, the same end: the lines absorb where the turn begins and ends.
    assert!(same_pose(new[0].start, old[0].start, 1e-12));
    assert!(same_pose(
        new[new.len() - 1].end(),
        old[old.len() - 1].end(),
        1e-6
    ));
    // The clothoids are symmetric, within the curvature cap and the sharpness ladder.
    let (into, out) = (new[1], new[new.len() - 2]);
    assert!((into.length() - out.length()).abs() < 1e-9);
    assert!(into.curvature_end() > 0.0 && into.curvature_end() <= LIMITS.max_curvature);
    let top = 1.0 / LIMITS.window_per_curvature;
    let ratio = into.sharpness() / top;
    assert!(
        [0.25, 0.5, 1.0, 2.0, 4.0, 8.0]
            .iter()
            .any(|r| (ratio - r).abs() < 1e-9),
        "sharpness {} is not on the ladder",
        into.sharpness()
    );
}

#[test]
fn a_mirrored_turn_is_fitted_mirrored() {
    let stairs = [
        (5.0, 0.0),
        (0.5, 0.6),
        (0.8085, 1.2),
        (0.5, 0.6),
        (5.0, 0.0),
    ];
    let left = fitted(&path(Pose2::new(3.0, 3.0, 0.0), &stairs), None);
    let mirrored: Vec<(f64, f64)> = stairs.iter().map(|&(l, k)| (l, -k)).collect();
    let right = fitted(&path(Pose2::new(3.0, 17.0, 0.0), &mirrored), None);
    assert_eq!(left.len(), right.len());
    for (l, r) in left.iter().zip(&right) {
        assert!((l.length() - r.length()).abs() < 1e-9, "{l:?} vs {r:?}");
        assert!((l.curvature() + r.curvature()).abs() < 1e-9);
        assert!((l.curvature_end() + r.curvature_end()).abs() < 1e-9);
        // Mirrored about y = 10.
        assert!(
            (l.start.x - r.start.x).abs() < 1e-9 && (l.start.y + r.start.y - 20.0).abs() < 1e-9
        );
    }
}

#[test]
fn a_turn_from_rest_becomes_two_pieces_onto_the_line() {
    // At rest heading north, three arcs turning right a quarter turn, then a line east.
    let old = path(
        Pose2::new(3.0, 3.0, FRAC_PI_2),
        &[(0.5, -1.2), (0.6, -0.8), (0.818, -0.6), (5.0, 0.0)],
    );
    let new = fitted(&old, None);
    assert_eq!(new.len(), 3, "{new:?}");
    assert_continuous(&new);
    assert!(same_pose(new[0].start, old[0].start, 1e-12));
    assert!(same_pose(new[2].end(), old[3].end(), 1e-6));
    // Tighter first, then out to the line.
    assert!(new[0].curvature() <= new[0].curvature_end() && new[0].curvature_end() < 0.0);
    assert_eq!(new[1].curvature_end(), 0.0);
    assert_eq!(new[2].kind(), crate::plan::SegmentKind::Line);
}

#[test]
fn a_wiggle_at_the_goal_becomes_the_line_when_the_goal_slack_allows() {
    // A line, then an S that ends 2 cm to the side at the same heading: at rest there.
    let old = path(
        Pose2::new(3.0, 3.0, 0.0),
        &[(5.0, 0.0), (0.5, 0.08), (0.25, -0.08), (0.25, -0.08)],
    );
    let end = old[3].end();
    let offset = end.y - 3.0;
    assert!(offset.abs() > 0.015 && offset.abs() < 0.025, "{offset}");
    // Without goal slack the end is fixed and the S stays.
    assert_eq!(fitted(&old, None).len(), 4);
    let tolerance = GoalTolerance {
        position: 0.1,
        yaw: Some(0.1),
    };
    let slack = GoalSlack::new(end, tolerance);
    let new = fitted(&old, Some(slack));
    assert_eq!(new.len(), 1, "{new:?}");
    let e = new[0].end();
    assert!((e.x - end.x).hypot(e.y - end.y) <= GOAL_SLACK * tolerance.position);
    assert!((e.y - 3.0).abs() < 1e-12 && e.yaw == 0.0);
    // A goal farther off the line than the slack keeps the S.
    let far = GoalSlack {
        position: 0.5 * offset.abs(),
        ..slack
    };
    assert_eq!(fitted(&old, Some(far)).len(), 4);
}

/// Segments from `start` of `(length, curvature)` pieces driven in `direction`.
fn path_in(start: Pose2, pieces: &[(f64, f64)], direction: i8) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for &(length, kappa) in pieces {
        let from = out.last().map_or(start, Segment::end);
        out.push(Segment::drive(from, length, kappa, direction));
    }
    out
}

#[test]
fn a_reversed_staircase_turn_is_fitted_like_the_forward_one() {
    // The same staircase driven backwards: the fit lands on the same end pose, continuous,
    // and its pieces have the forward fit's lengths (reversing mirrors the motion, not the
    // shapes' lengths or curvatures).
    let stairs = [
        (5.0, 0.0),
        (0.5, 0.6),
        (0.8085, 1.2),
        (0.5, 0.6),
        (5.0, 0.0),
    ];
    let start = Pose2::new(17.0, 10.0, 0.0);
    let old = path_in(start, &stairs, -1);
    let new = fitted(&old, None);
    assert!(new.len() < old.len() + 1 && new.len() >= 4, "{new:?}");
    assert!(new.iter().all(|s| s.direction() == -1));
    assert_continuous(&new);
    assert!(same_pose(
        new[new.len() - 1].end(),
        old[old.len() - 1].end(),
        1e-6
    ));
    let forward = fitted(&path_in(Pose2::new(3.0, 3.0, 0.0), &stairs, 1), None);
    assert_eq!(forward.len(), new.len());
    for (f, r) in forward.iter().zip(&new) {
        assert!((f.length() - r.length()).abs() < 1e-9, "{f:?} vs {r:?}");
        assert!((f.curvature() - r.curvature()).abs() < 1e-9);
    }
}

/// Continuous `(length, curvature, curvature_end)` pieces from `start`.
fn pieces(start: Pose2, pieces: &[(f64, f64, f64)]) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for &(length, k0, k1) in pieces {
        let from = out.last().map_or(start, Segment::end);
        out.push(Segment::transition(from, length, k0, k1, 1));
    }
    out
}

#[test]
fn turns_around_short_lines_stay_joined_and_continuous() {
    // Two continuous two-level left turns (0.69 rad each) with `gap` m of straight between
    // them: the first turn's fit shortens the straight, often below a line that bounds a
    // turn; the path stays continuous in pose and curvature and ends where it did.
    let turn = [
        (0.4, 0.0, 0.6),
        (0.3, 0.6, 0.6),
        (0.3, 0.6, 1.2),
        (0.2, 1.2, 1.2),
        (0.5, 1.2, 0.0),
    ];
    for gap in (0..30).map(|k| 0.1 + 0.02 * k as f64) {
        let mut spec = vec![(5.0, 0.0, 0.0)];
        spec.extend(turn);
        spec.push((gap, 0.0, 0.0));
        spec.extend(turn);
        spec.push((5.0, 0.0, 0.0));
        let old = pieces(Pose2::new(3.0, 3.0, 0.0), &spec);
        let new = fitted(&old, None);
        assert_continuous(&new);
        assert!(same_pose(new[0].start, old[0].start, 1e-12));
        assert!(
            same_pose(new[new.len() - 1].end(), old[old.len() - 1].end(), 1e-6),
            "gap {gap}"
        );
        let turned: f64 = new.iter().map(Segment::heading_change).sum();
        let was: f64 = old.iter().map(Segment::heading_change).sum();
        assert!((turned - was).abs() < 1e-9, "gap {gap}");
        assert!(new.len() < old.len(), "gap {gap}: nothing fitted");
    }
}

//! Analytic shots: obstacle-free curves between two poses, as planner segments.
//!
//! Forward mode uses Dubins curves, reverse mode Reeds–Shepp, tracked mode Reeds–Shepp plus
//! pivot–straight–pivot paths (turn in place to face the target, drive, turn in place to the
//! final heading; also backing up), the natural shortcut of a tracked vehicle. All use the
//! turning model's minimum radius. Callers collision-check and cost them.
//!
//! **Advanced API**: public for the benchmarks; [`crate::Planner`] tries these shots itself.

use super::analytic::{dubins_all, reeds_shepp_all, AnalyticPath};
use super::cost::{geometric_cost, Arrival};
use super::request::{Costs, PlanMode};
use super::segment::{Segment, NEGLIGIBLE};
use crate::geometry::{angle_diff, Pose2};

/// Candidate segment lists from `from` to `to`, cheapest first under `costs`. `yaw_free`
/// ignores `to.yaw` (the shot ends facing wherever its last piece points).
pub fn candidates(
    from: Pose2,
    to: Pose2,
    radius: f64,
    mode: PlanMode,
    costs: &Costs,
    yaw_free: bool,
) -> Vec<(f64, Vec<Segment>)> {
    let mut out: Vec<(f64, Vec<Segment>)> = Vec::new();
    let dist = from.position().distance(to.position());
    let target = if yaw_free && dist > 1e-9 {
        // Arrive heading along the bearing: a straight line when already facing the goal.
        let bearing = (to.y - from.y).atan2(to.x - from.x);
        let facing = angle_diff(bearing, from.yaw).abs() <= std::f64::consts::FRAC_PI_2
            || !mode.allows_reverse();
        Pose2::new(
            to.x,
            to.y,
            if facing {
                bearing
            } else {
                bearing + std::f64::consts::PI
            },
        )
    } else {
        to
    };
    let curves: Vec<AnalyticPath> = match mode {
        PlanMode::Forward => dubins_all(from, target, radius)
            .into_iter()
            .flatten()
            .collect(),
        PlanMode::Reverse | PlanMode::Tracked => reeds_shepp_all(from, target, radius),
    };
    for c in curves {
        let segs: Vec<Segment> = c
            .segments_with_start(from)
            .map(|(start, s)| Segment::new(start, s.shape(radius)))
            .collect();
        out.push((geometric_cost(&segs, costs, Arrival::REST), segs));
    }
    if mode == PlanMode::Tracked {
        for backwards in [false, true] {
            if let Some(segs) = pivot_straight_pivot(from, to, backwards, yaw_free) {
                out.push((geometric_cost(&segs, costs, Arrival::REST), segs));
            }
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Pivot to face `to` (or to face away when `backwards`), drive straight, pivot to `to.yaw`.
fn pivot_straight_pivot(
    from: Pose2,
    to: Pose2,
    backwards: bool,
    yaw_free: bool,
) -> Option<Vec<Segment>> {
    let dist = from.position().distance(to.position());
    let mut segs = Vec::with_capacity(3);
    let mut pose = from;
    if dist > 1e-9 {
        let bearing = (to.y - from.y).atan2(to.x - from.x);
        let heading = if backwards {
            bearing + std::f64::consts::PI
        } else {
            bearing
        };
        let turn = angle_diff(heading, pose.yaw);
        if turn.abs() > NEGLIGIBLE {
            let p = Segment::pivot(pose, turn);
            pose = p.end();
            segs.push(p);
        }
        let drive = Segment::drive(pose, dist, 0.0, if backwards { -1 } else { 1 });
        pose = drive.end();
        segs.push(drive);
    } else if backwards {
        return None;
    }
    if !yaw_free {
        let turn = angle_diff(to.yaw, pose.yaw);
        if turn.abs() > NEGLIGIBLE {
            segs.push(Segment::pivot(pose, turn));
        }
    }
    Some(segs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn every_candidate_ends_at_the_target() {
        let from = Pose2::new(1.0, 2.0, 0.3);
        let to = Pose2::new(-2.0, 4.0, -2.0);
        for mode in PlanMode::ALL {
            let c = candidates(from, to, 0.45, mode, &Costs::default(), false);
            assert!(!c.is_empty());
            for (_, segs) in &c {
                let end = segs.last().unwrap().end();
                assert!(end.position().distance(to.position()) < 1e-9, "{mode}");
                assert!(angle_diff(end.yaw, to.yaw).abs() < 1e-9);
                if mode != PlanMode::Tracked {
                    assert!(segs.iter().all(|s| !s.is_pivot()));
                }
                if mode == PlanMode::Forward {
                    assert!(segs.iter().all(|s| s.direction() == 1));
                }
            }
            assert!(c.windows(2).all(|w| w[0].0 <= w[1].0));
        }
    }

    #[test]
    fn pivot_shot_is_turn_drive_turn() {
        let from = Pose2::new(0.0, 0.0, 0.0);
        let to = Pose2::new(0.0, 3.0, PI);
        let segs = pivot_straight_pivot(from, to, false, false).unwrap();
        assert_eq!(segs.len(), 3);
        assert!((segs[0].heading_change() - PI / 2.0).abs() < 1e-12);
        assert!((segs[1].length() - 3.0).abs() < 1e-12);
        assert!((segs[2].heading_change() - PI / 2.0).abs() < 1e-12);
        let costs = Costs::default();
        let want = 3.0 + costs.pivot_per_radian * PI;
        assert!((geometric_cost(&segs, &costs, Arrival::REST) - want).abs() < 1e-12);
    }

    #[test]
    fn straight_ahead_is_one_line() {
        let c = candidates(
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(5.0, 0.0, 0.0),
            0.45,
            PlanMode::Tracked,
            &Costs::default(),
            false,
        );
        let (cost, segs) = &c[0];
        assert_eq!(segs.len(), 1);
        assert!((cost - 5.0).abs() < 1e-9);
    }
}

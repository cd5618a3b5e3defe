//! Joint relaxation, between shortcutting and smoothing.
//!
//! Shortcutting keeps poses the search passed through as the joints between its shots, at
//! the lattice's headings (5° bins). A shot between two fixed poses often needs an S-bend
//! (left then right) where a joint turned slightly would let the path bend one way only.
//! Each joint in turn is given the heading, among a few offsets from its own, whose two
//! shots (from the previous joint, on to the next) cost least under the one cost model
//! (turn changes included); a joint moves only when both shots are collision free and the
//! pair costs less than what it replaces, so the path's cost never rises. Joints keep their
//! positions, which the search found free.

use super::budget::past;
use super::cost::Arrival;
use super::postprocess::{best_shot, junction, ShotContext};
use super::segment::{merge, Segment};
use crate::geometry::Pose2;
use std::collections::HashSet;

/// Heading offsets tried at a joint (rad): [`crate::plan::Tuning::relax_turns`].
const TURNS: [f64; 8] = crate::plan::tuning::TUNING.relax_turns;

/// Passes over the joints: [`crate::plan::Tuning::relax_passes`].
const PASSES: usize = crate::plan::tuning::TUNING.relax_passes;

/// `segments` with their joints relaxed (see the module docs). A joint is a segment start
/// equal, bit for bit, to one of `anchors` (the poses of the search's own chain, where every
/// shot starts and ends). Stops at the context's deadline, keeping the moves made by then;
/// the flag says whether the passes completed.
pub(crate) fn relax_joints(
    segments: Vec<Segment>,
    anchors: &[Pose2],
    ctx: &ShotContext<'_>,
) -> (Vec<Segment>, bool) {
    let late = || past(ctx.deadline);
    let mut pieces = split_at_anchors(&segments, anchors);
    if pieces.len() < 2 {
        return (segments, true);
    }
    let mut complete = true;
    'passes: for _ in 0..PASSES {
        let mut moved = false;
        // How the path arrives at the start of pieces[m - 1].
        let mut before = ctx.arrival;
        for m in 1..pieces.len() {
            if late() {
                complete = false;
                break 'passes;
            }
            if let Some((a, b)) = relax_one(&pieces, m, before, ctx, &late) {
                pieces[m - 1] = a;
                pieces[m] = b;
                moved = true;
            }
            before = before.after(&pieces[m - 1]);
        }
        if !moved {
            break;
        }
    }
    (merge(&pieces.concat()), complete && !late())
}

/// The cheaper pair of shots through joint `m` (the start of `pieces[m]`) turned, if one is
/// found before `late` (shots between far joints take long swept checks).
fn relax_one(
    pieces: &[Vec<Segment>],
    m: usize,
    before: Arrival,
    ctx: &ShotContext<'_>,
    late: &dyn Fn() -> bool,
) -> Option<(Vec<Segment>, Vec<Segment>)> {
    let model = ctx.model;
    let costs = model.costs();
    let from = pieces[m - 1].first()?.start;
    let joint = pieces[m].first()?.start;
    let to = pieces[m].last()?.end();
    let rest: Vec<Segment> = pieces[m + 1..].iter().flatten().copied().collect();
    let old: Vec<Segment> = pieces[m - 1].iter().chain(&pieces[m]).copied().collect();
    let old_cost = model.path(&old, before) + junction(&rest, before.after(&old), costs);
    let mut best: Option<(f64, Vec<Segment>, Vec<Segment>)> = None;
    for turn in TURNS {
        if late() {
            break;
        }
        let via = Pose2::new(joint.x, joint.y, joint.yaw + turn);
        let bound = best.as_ref().map_or(old_cost - 1e-6, |b| b.0);
        let Some((first_cost, first)) = best_shot(from, via, before, |_| 0.0, bound, ctx) else {
            continue;
        };
        let after_first = before.after(&first);
        let owed = |a: Arrival| junction(&rest, a, costs);
        let Some((second_cost, second)) =
            best_shot(via, to, after_first, owed, bound - first_cost, ctx)
        else {
            continue;
        };
        best = Some((first_cost + second_cost, first, second));
    }
    best.map(|(_, a, b)| (a, b))
}

/// `segments` cut before every segment whose start is one of `anchors`.
fn split_at_anchors(segments: &[Segment], anchors: &[Pose2]) -> Vec<Vec<Segment>> {
    let key = |p: &Pose2| [p.x.to_bits(), p.y.to_bits(), p.yaw.to_bits()];
    let anchors: HashSet<[u64; 3]> = anchors.iter().map(key).collect();
    let mut pieces: Vec<Vec<Segment>> = Vec::new();
    for (k, s) in segments.iter().enumerate() {
        if k == 0 || anchors.contains(&key(&s.start)) {
            pieces.push(Vec::new());
        }
        if let Some(p) = pieces.last_mut() {
            p.push(*s);
        }
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::cost::CostModel;
    use crate::plan::measures::sign_changes;
    use crate::plan::request::{Costs, PlanMode};
    use crate::plan::shots::candidates;

    #[test]
    fn a_joint_at_a_lattice_heading_is_turned_so_the_path_bends_one_way() {
        // An open 20 m map. The path runs from (2, 2) heading 0 through a joint at (8, 3)
        // that still has heading 0 to (14, 5) heading 0.4: each shot is the cheapest there
        // is between its fixed ends, the first is an S-bend (a left turn and a right turn
        // back, to reach the sideways joint at the same heading).
        let checker = crate::plan::fixtures::open_checker();
        let costs = Costs::default();
        let model = CostModel::new(&costs, &checker);
        let ctx = ShotContext {
            arrival: Arrival::REST,
            checker: &checker,
            radius: 0.45,
            mode: PlanMode::Forward,
            model: &model,
            deadline: None,
        };
        let (a, joint, b) = (
            Pose2::new(2.0, 2.0, 0.0),
            Pose2::new(8.0, 3.0, 0.0),
            Pose2::new(14.0, 5.0, 0.4),
        );
        let shot = |from, to| {
            let (_, segs) = candidates(from, to, 0.45, PlanMode::Forward, &costs, false)
                .into_iter()
                .next()
                .unwrap();
            segs
        };
        let mut first = shot(a, joint);
        let mut second = shot(joint, b);
        // The joint is the exact start of the second shot, as a search pose would be.
        second[0].start = joint;
        first.append(&mut second);
        let path = merge(&first);
        assert!(sign_changes(&path) >= 1, "{path:?}");
        let cost = |segs: &[Segment]| model.path(segs, Arrival::REST);
        let (relaxed, complete) = relax_joints(path.clone(), &[a, joint, b], &ctx);
        assert!(complete);
        // Cheaper, one way only, from the same start to the same end, collision free.
        assert!(cost(&relaxed) < cost(&path) - 0.1, "{relaxed:?}");
        assert_eq!(sign_changes(&relaxed), 0, "{relaxed:?}");
        assert_eq!(relaxed[0].start, a);
        let end = relaxed.last().unwrap().end();
        assert!(end.position().distance(b.position()) < 1e-9);
        assert!(crate::geometry::angle_diff(end.yaw, b.yaw).abs() < 1e-9);
        assert!(relaxed
            .iter()
            .all(|s| checker.motion_free(s.start, &s.shape)));
        // Without anchors there is no joint to move.
        assert_eq!(relax_joints(path.clone(), &[], &ctx), (path, true));
    }
}

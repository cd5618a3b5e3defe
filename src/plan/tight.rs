//! Fallback motions for tight spots: where the lattice's primitives cannot move.
//!
//! A pose is *tight* when its footprint grown by the checker's sweep step (2.5 cm by default)
//! collides: there the normal swept check (which rejects motions within half a step, 1.25 cm,
//! of an obstacle) and the 0.286 m primitives are too coarse. MovingAI starts at cell centres
//! beside a wall are often within a fraction of a millimetre of it, and every primitive from
//! them collides.
//!
//! The search (see [`super::hybrid`]) gives the fine treatment to a tight start, to fine
//! states, and to tight states that no primitive leaves (deferred: such a dead end gets a
//! zero-length `Refine` move onto the fine lattice, costed like a primitive, so it is
//! refined only if the search gets to it; the refining pass treats every dead end and every
//! tight state): its primitives are checked with the
//! exact fine sweep ([`super::fine_sweep`]), and it gets finer motions: straights and arcs of
//! a quarter and half a primitive (tightest curvature both ways), pivots of two and four fine
//! bins, and the widest pivot each way that sweeps free (bisected to a fine bin). States those
//! motions reach live on a fine lattice (cells a quarter of the lattice cell, four times the
//! heading bins, keys in their own namespace) for at most `MAX_FINE_DEPTH` fine motions in a
//! row; a primitive carries the search back onto the ordinary lattice.
//!
//! On the goal side, [`goal_targets`] adds stand-in shot targets inside the goal tolerance
//! with more room than a tight goal, so an analytic shot need not arrive exactly aligned
//! 5 mm from two walls.

use super::budget::past;
use super::primitives::PrimitiveSet;
use super::request::PlanMode;
use super::segment::Segment;
use crate::geometry::{fast_floor, Point2, Pose2};
use crate::map::CollisionChecker;
use std::f64::consts::{PI, TAU};
use std::time::Instant;

/// Fine lattice cells per lattice cell side, and fine heading bins per lattice bin:
/// [`crate::plan::Tuning::fine_refine`].
const REFINE: f64 = crate::plan::tuning::TUNING.fine_refine;

/// The fine lattice and the fine motions of one request.
#[derive(Debug, Clone)]
pub(crate) struct FineMoves {
    origin: Point2,
    cell: f64,
    yaw_bins: usize,
    /// (signed curvature 1/m, signed length m) of the fine drives.
    drives: Vec<(f64, f64)>,
    /// Fixed small pivots (rad, signed).
    pivots: Vec<f64>,
    /// Whether the largest free pivot each way is added.
    widest_pivot: bool,
}

impl FineMoves {
    /// Fine motions for `primitives` in `mode`, on a lattice `REFINE` times finer than
    /// `cell` (m) x `yaw_bins`, anchored at `origin`, over a map `extent` (m) across.
    pub(crate) fn new(
        primitives: &PrimitiveSet,
        mode: PlanMode,
        origin: Point2,
        cell: f64,
        yaw_bins: usize,
        extent: f64,
    ) -> Self {
        // Keys hold 21 bits per axis: coarsen the fine cell on huge maps rather than alias.
        let fine_cell = (cell / REFINE).max(extent / f64::from(1u32 << 21));
        let fine_bins = yaw_bins * REFINE as usize;
        let directions: &[f64] = if mode.allows_reverse() {
            &[1.0, -1.0]
        } else {
            &[1.0]
        };
        let k = primitives.max_curvature;
        let mut drives = Vec::new();
        for &dir in directions {
            for length in [0.25 * primitives.step, 0.5 * primitives.step] {
                for curvature in [0.0, k, -k] {
                    drives.push((curvature, dir * length));
                }
            }
        }
        let bin = TAU / fine_bins as f64;
        let pivots = if mode.allows_pivot() {
            vec![bin * 2.0, -bin * 2.0, bin * 4.0, -bin * 4.0]
        } else {
            Vec::new()
        };
        Self {
            origin,
            cell: fine_cell,
            yaw_bins: fine_bins,
            drives,
            pivots,
            widest_pivot: mode.allows_pivot(),
        }
    }

    /// True when `pose` is tight (see the module docs).
    pub(crate) fn is_tight(checker: &CollisionChecker, pose: Pose2) -> bool {
        !checker.pose_free_with_margin(pose, checker.sweep_step())
    }

    /// The fine-lattice key of `pose`: its own namespace (top bit set), so fine states never
    /// merge with lattice states.
    pub(crate) fn key(&self, pose: Pose2) -> u64 {
        let ix = fast_floor((pose.x - self.origin.x) / self.cell) as i64;
        let iy = fast_floor((pose.y - self.origin.y) / self.cell) as i64;
        let bins = self.yaw_bins as i64;
        let iyaw =
            ((crate::geometry::positive_angle(pose.yaw) / TAU * bins as f64).round() as i64) % bins;
        (1u64 << 63)
            | ((ix as u64 & 0x1f_ffff) << 42)
            | ((iy as u64 & 0x1f_ffff) << 21)
            | (iyaw as u64 & 0x1f_ffff)
    }

    /// Appends every fine motion from `from` that stays on the map and sweeps free by the
    /// exact fine check, until `deadline` (fine checks of tight motions take long).
    pub(crate) fn moves(
        &self,
        checker: &CollisionChecker,
        from: Pose2,
        deadline: Option<Instant>,
        out: &mut Vec<Segment>,
    ) {
        for &(curvature, length) in &self.drives {
            if past(deadline) {
                return;
            }
            let seg = Segment::drive(from, length.abs(), curvature, length.signum() as i8);
            if checker.in_bounds(seg.end().position())
                && checker.motion_free_fine(seg.start, &seg.shape)
            {
                out.push(seg);
            }
        }
        for &delta in &self.pivots {
            if past(deadline) {
                return;
            }
            let seg = Segment::pivot(from, delta);
            if checker.motion_free_fine(seg.start, &seg.shape) {
                out.push(seg);
            }
        }
        if self.widest_pivot {
            for sign in [1.0, -1.0] {
                if past(deadline) {
                    return;
                }
                let widest = self.widest_pivot(checker, from, sign);
                if widest > 4.5 * TAU / self.yaw_bins as f64 {
                    out.push(Segment::pivot(from, sign * widest));
                }
            }
        }
    }

    /// The largest pivot angle (rad, up to a half turn) in sense `sign` that sweeps free,
    /// bisected to a fine heading bin; 0 when none.
    fn widest_pivot(&self, checker: &CollisionChecker, from: Pose2, sign: f64) -> f64 {
        let free = |a: f64| {
            let seg = Segment::pivot(from, sign * a);
            checker.pose_free(seg.end()) && checker.motion_free_fine(seg.start, &seg.shape)
        };
        if free(PI) {
            return PI;
        }
        let bin = TAU / self.yaw_bins as f64;
        let (mut lo, mut hi) = (0.0, PI);
        while hi - lo > bin {
            let mid = 0.5 * (lo + hi);
            if free(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// Where shots may end for a goal, and what follows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GoalTarget {
    /// The pose a shot aims at.
    pub pose: Pose2,
    /// The checked segment from `pose` to the goal, for targets that are not inside the
    /// tolerance.
    pub then: Option<Segment>,
}

/// Longest straight slide into a tight goal that [`goal_targets`] considers (m):
/// [`crate::plan::Tuning::max_goal_slide`].
const MAX_SLIDE: f64 = crate::plan::tuning::TUNING.max_goal_slide;

/// Where shots may end for `goal` (with `tolerance`): the goal itself first, then, when the
/// goal is tight, up to three poses inside the tolerance with the most room (a shot to a pose
/// 5 mm from two walls must arrive exactly aligned; one a few centimetres out need not), and
/// the nearest pose with room straight ahead of and behind the goal from which a checked
/// straight slides into it (a pocket along a wall is entered that way).
pub(crate) fn goal_targets(
    checker: &CollisionChecker,
    goal: Pose2,
    tolerance: super::request::GoalTolerance,
    deadline: Option<Instant>,
) -> Vec<GoalTarget> {
    let at = |pose| GoalTarget { pose, then: None };
    let mut out = vec![at(goal)];
    if !FineMoves::is_tight(checker, goal) {
        return out;
    }
    let room = |p: Pose2| {
        [
            0.05,
            0.035,
            checker.sweep_step(),
            0.5 * checker.sweep_step(),
        ]
        .into_iter()
        .find(|&m| checker.pose_free_with_margin(p, m))
    };
    let yaws: Vec<f64> = match tolerance.yaw {
        Some(y) => vec![0.0, 0.5 * y, -0.5 * y],
        None => vec![0.0],
    };
    let mut found: Vec<(f64, f64, Pose2)> = Vec::new();
    for r in [0.5, 0.8] {
        for k in 0..8 {
            let a = k as f64 * TAU / 8.0;
            for &dy in &yaws {
                let p = Pose2::new(
                    goal.x + r * tolerance.position * a.cos(),
                    goal.y + r * tolerance.position * a.sin(),
                    crate::geometry::wrap_angle(goal.yaw + dy),
                );
                if let Some(m) = room(p) {
                    found.push((m, r + dy.abs(), p));
                }
            }
        }
    }
    // Most room first, then nearest the goal.
    found.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)));
    out.extend(found.into_iter().take(3).map(|(_, _, p)| at(p)));
    out.extend(
        [1.0, -1.0]
            .into_iter()
            .filter(|_| !past(deadline))
            .filter_map(|side| slide(checker, goal, side)),
    );
    out
}

/// The nearest pose on the goal's heading line (ahead when `side > 0`, behind otherwise),
/// 5 cm steps up to [`MAX_SLIDE`], that is not tight and from which the straight to the
/// goal sweeps free by the fine check.
fn slide(checker: &CollisionChecker, goal: Pose2, side: f64) -> Option<GoalTarget> {
    let step = 0.05;
    let mut d = step;
    while d <= MAX_SLIDE {
        let pose = super::segment::advance(goal, 0.0, side * d);
        if !checker.pose_free(pose) {
            return None;
        }
        if !FineMoves::is_tight(checker, pose) {
            let seg = Segment::drive(pose, d, 0.0, if side > 0.0 { -1 } else { 1 });
            return checker
                .motion_free_fine(seg.start, &seg.shape)
                .then_some(GoalTarget {
                    pose,
                    then: Some(seg),
                });
        }
        d += step;
    }
    None
}

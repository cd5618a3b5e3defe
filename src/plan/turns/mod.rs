//! Turn fitting: after smoothing, each turn of a run between two lines becomes one
//! clothoid-arc-clothoid, and a turn that starts or ends the run two pieces.
//!
//! The smoother averages the search's curvature steps, so a lattice turn made of several arcs
//! comes out as a staircase of short clothoids at several curvature levels. A driver (and a
//! tracking controller) wants the turn as a person would draw it: into the turn at a steady
//! sharpness, one arc, and out again. A *turn* here is a stretch of a run without a line
//! (a drive of zero curvature at least [`MIN_LINE`] long), with its heading change `D`; its
//! replacement is one of:
//!
//! - between two lines, `C(k) A(k) C(k)`: clothoids of length `L = k / sigma` from and back
//!   to zero and an arc of curvature `k` and length `D / k - L` between them (no arc when
//!   `k^2 = D sigma`). The heading change is `D` by construction; the start slides along the
//!   line before so the end lands on the line after, which then starts where the turn ends.
//!   Each `k` of a grid is a candidate.
//! - at the start of a run (the vehicle at rest, so curvature may start anywhere): a piece
//!   from `k0` to `k1` (an arc when equal; `|k0| >= |k1|`) then a clothoid of sharpness
//!   `sigma` to zero, landing on the line after. For each `k1` the lengths give the heading
//!   change and the `k0` that land on the line are the roots of the lateral miss.
//! - at the end of a run, the mirror from the line before to the run's end pose. At the
//!   path's end the end may instead land within [`GOAL_SLACK`] of the goal tolerance, and the
//!   line alone (to the goal's foot on it) is a candidate too.
//!
//! `sigma` runs from a quarter of the sharpness of the smoother's widest window (whose ramps
//! are drivable at top speed) to eight times it, softest first; the first sharpness with a
//! kept candidate gives the fit, its cheapest candidate. A candidate is kept when it is within
//! the curvature cap, has no piece shorter than [`super::smooth::MIN_PIECE`] (less 10 % for
//! round-off), joins the path in pose and curvature, adds no
//! curvature sign change, is collision free (the fine swept check), keeps every clearance
//! sample within [`CLEARANCE_GIVE`] of the stretch's least, and costs at most [`COST_SLACK`]
//! more under the one cost model. Costs compare the *cores*: the turn and the line pieces
//! where old and new differ (outside them both follow the same lines). Turns already as short
//! as their fit without a curvature step, turns near no net turn or a half turn (whose start
//! cannot slide to fix the end), stretches that follow a clothoid rather than a line and runs
//! without a line stay as the smoother left them.

use super::budget::past;
use super::cost::{geometric_cost, Arrival, CostModel, Priced};
use super::measures::{self, sign_changes};
use super::postprocess::junction;
use super::segment::Segment;
use super::smooth::{SmoothLimits, MIN_PIECE};
use crate::geometry::Pose2;
use crate::map::CollisionChecker;
use std::time::Instant;

mod shapes;
use shapes::TurnShape;
#[cfg(test)]
mod tests;

/// What a fitted turn's core may cost more: [`crate::plan::Tuning::turn_cost_slack`].
const COST_SLACK: f64 = crate::plan::tuning::TUNING.turn_cost_slack;

/// Shortest line (m) that bounds a turn.
const MIN_LINE: f64 = 2.0 * MIN_PIECE;

/// Curvature candidates per turn between lines, and scanned for roots at the ends of a run.
const GRID: usize = 16;

/// Steps of the scan for a second curvature at the ends of a run (for every fourth curvature
/// of the grid).
const SCAN: usize = 8;

/// Heading changes (rad) below this are not turns to fit.
const MIN_TURN: f64 = 1e-6;

/// How far (m) a fitted turn's clearance samples may fall below the stretch's least:
/// [`crate::plan::Tuning::turn_clearance_give`].
const CLEARANCE_GIVE: f64 = crate::plan::tuning::TUNING.turn_clearance_give;

/// Turns between lines whose end moves less than this (m) per metre the start slides along
/// the line before (`|sin D|`: near no net turn or a half turn) are left alone.
const MIN_SLIDE_GAIN: f64 = 0.1;

/// The share of the goal tolerance a fitted last turn may use:
/// [`crate::plan::Tuning::goal_slack`].
pub(crate) const GOAL_SLACK: f64 = crate::plan::tuning::TUNING.goal_slack;

/// Where the path's end may land (the goal, within a share of its tolerance).
#[derive(Debug, Clone, Copy)]
pub(crate) struct GoalSlack {
    /// The goal pose.
    pub goal: Pose2,
    /// Largest distance of the end from the goal (m).
    pub position: f64,
    /// Largest heading error at the end (rad); `None` accepts any heading.
    pub yaw: Option<f64>,
}

impl GoalSlack {
    /// The slack [`GOAL_SLACK`] of `tolerance` gives about `goal`.
    pub(crate) fn new(goal: Pose2, tolerance: super::request::GoalTolerance) -> Self {
        Self {
            goal,
            position: GOAL_SLACK * tolerance.position,
            yaw: tolerance.yaw.map(|y| GOAL_SLACK * y),
        }
    }

    /// True when `end` is within the slack of the goal.
    fn holds(&self, end: Pose2) -> bool {
        let (g, e) = (self.goal, end);
        (e.x - g.x).hypot(e.y - g.y) <= self.position
            && self
                .yaw
                .is_none_or(|y| crate::geometry::angle_diff(e.yaw, g.yaw).abs() <= y)
    }
}

/// Where a turn sits in its run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
    /// Between a line before (index) and a line after (index).
    Between(usize, usize),
    /// From the run's start (at rest) to the line after.
    First(usize),
    /// From the line before to the run's end (at rest).
    Last(usize),
}

/// Fits the turns of `segments` (see the module docs), stopping at `deadline` with the turns
/// fitted by then.
pub(crate) fn fit_turns(
    mut segments: Vec<Segment>,
    checker: &CollisionChecker,
    model: &CostModel<'_>,
    limits: SmoothLimits,
    goal: Option<GoalSlack>,
    deadline: Option<Instant>,
) -> Vec<Segment> {
    let line = |s: &Segment| {
        !s.is_pivot() && s.curvature() == 0.0 && s.curvature_end() == 0.0 && s.length() >= MIN_LINE
    };
    let mut i = 0;
    while i < segments.len() {
        if past(deadline) {
            break;
        }
        if segments[i].is_pivot() || line(&segments[i]) {
            i += 1;
            continue;
        }
        // The stretch [i, j) of drives in one direction without a line.
        let direction = segments[i].direction();
        let same_run = |s: &Segment| !s.is_pivot() && s.direction() == direction;
        let mut j = i;
        while j < segments.len() && same_run(&segments[j]) && !line(&segments[j]) {
            j += 1;
        }
        // A stretch follows a line of its run or starts the run (at rest); one that follows
        // another drive (a fitted turn's clothoid before a line too short to bound it) stays.
        if i > 0 && same_run(&segments[i - 1]) && !line(&segments[i - 1]) {
            i = j;
            continue;
        }
        let before = (i > 0 && same_run(&segments[i - 1])).then(|| i - 1);
        let after = (j < segments.len() && same_run(&segments[j])).then_some(j);
        // A stretch already as short as its fit, without a curvature step, stays.
        let span = before.unwrap_or(i)..j + usize::from(after.is_some());
        let stepped = measures::max_curvature_jump(&segments[span]) > 1e-9;
        let longer = |n: usize| j - i > n || stepped;
        let place = match (before, after) {
            (Some(a), Some(b)) if longer(3) => Some(Place::Between(a, b)),
            (None, Some(b)) if longer(2) => Some(Place::First(b)),
            (Some(a), None) if longer(2) => Some(Place::Last(a)),
            _ => None,
        };
        let fit = place.and_then(|place| {
            let fitter = Fitter {
                segments: &segments,
                checker,
                model,
                limits,
                goal: goal.filter(|_| j == segments.len()),
                deadline,
            };
            fitter.best(place, i, j)
        });
        match fit {
            Some((from, to, new)) => {
                let n = new.len();
                let lands_on_line = new.last().is_some_and(line);
                segments.splice(from..to, new);
                rechain(&mut segments, from + n);
                // Continue at the line the fitted turn lands on (the next turn's line
                // before), or after it.
                i = from + n - usize::from(lands_on_line);
                debug_assert!(i > from || n == 1 && lands_on_line);
            }
            None => i = j,
        }
    }
    segments
}

/// Starts every segment from `k` on exactly where the one before ends.
fn rechain(segments: &mut [Segment], k: usize) {
    for m in k.max(1)..segments.len() {
        segments[m].start = segments[m - 1].end();
    }
}

/// What evaluating a fit needs.
struct Fitter<'a> {
    segments: &'a [Segment],
    checker: &'a CollisionChecker,
    model: &'a CostModel<'a>,
    limits: SmoothLimits,
    /// Where the end may land, when the stretch ends the path.
    goal: Option<GoalSlack>,
    deadline: Option<Instant>,
}

/// What a stretch's candidates are measured against.
struct Against<'s> {
    /// The stretch replaced (between its lines).
    stretch: &'s [Segment],
    /// The path after the replaced range.
    rest: &'s [Segment],
    /// How the path arrives where the stretch's cores start.
    arrival: Arrival,
    /// The stretch's clearance term (m).
    clearance: f64,
    /// The least clearance sample a fit may have (m).
    floor: f64,
    /// Curvature sign changes of the replaced range.
    signs: usize,
    /// Where the replaced range ends.
    end: Pose2,
}

/// A screened candidate.
struct Ranked {
    /// A lower bound of its change of the path's cost (m).
    lower: f64,
    /// The cost of the old core it replaces (m).
    old_cost: f64,
    /// The penalties owed after its core (m).
    after: f64,
    fit: Fit,
}

/// What choosing among candidates gave.
enum Chosen {
    Fit(Vec<Segment>),
    None,
    OutOfTime,
}

/// One candidate: the segments that replace the stretch and its lines, and the parts where
/// old and new differ. Outside the two *cores* both follow the same lines, so comparing the
/// cores compares the paths.
struct Fit {
    window: Vec<Segment>,
    /// The new path's part that differs: the turn and the line pieces it adds.
    new_core: Vec<Segment>,
    /// The line pieces the old path has and the new one drops: before and after the stretch.
    old_lines: [Option<Segment>; 2],
}

impl Fitter<'_> {
    /// The sharpness ladder (1/m²), softest first: a quarter and a half of the widest
    /// window's, that, then steeper.
    fn ladder(&self) -> [f64; 6] {
        let top = 1.0 / self.limits.window_per_curvature.max(1e-9);
        [0.25 * top, 0.5 * top, top, 2.0 * top, 4.0 * top, 8.0 * top]
    }

    /// The steepest sharpness a fitted piece may have (1/m²): the ladder's last.
    fn steepest(&self) -> f64 {
        8.0 / self.limits.window_per_curvature.max(1e-9)
    }

    /// The best fit of the stretch `[i, j)` at `place`: the range it replaces and its
    /// segments, or `None` when no candidate is kept.
    fn best(&self, place: Place, i: usize, j: usize) -> Option<(usize, usize, Vec<Segment>)> {
        let (from, to) = match place {
            Place::Between(a, b) => (a, b + 1),
            Place::First(b) => (i, b + 1),
            Place::Last(a) => (a, j),
        };
        let old = &self.segments[from..to];
        let stretch = &self.segments[i..j];
        let turn: f64 = stretch.iter().map(Segment::heading_change).sum();
        let direction = stretch[0].direction();
        // Curvature sign that turns by `turn` in this direction.
        let sign = (turn * f64::from(direction)).signum();
        let magnitude = turn.abs();
        let ends_path = matches!(place, Place::Last(_)) && self.goal.is_some();
        if magnitude < MIN_TURN && !ends_path {
            return None;
        }
        // The stretch's clearance term, and the floor a fit's clearance samples must keep.
        let (mut clearance, mut least) = (0.0, self.model.costs().inflation_radius);
        for s in stretch {
            let (c, l) = self.model.clearance_cost_and_least(s);
            clearance += c;
            least = least.min(l);
        }
        let against = Against {
            stretch,
            rest: &self.segments[to..],
            // Both cores start where the path has arrived so (lines do not change it).
            arrival: Arrival::REST.after(&self.segments[..i]),
            clearance,
            floor: least - CLEARANCE_GIVE,
            signs: sign_changes(old),
            end: old.last().map_or(old[0].start, Segment::end),
        };
        for sigma in self.ladder() {
            if past(self.deadline) {
                return None;
            }
            let shape = TurnShape {
                turn: magnitude,
                sign,
                sigma,
                direction,
            };
            let fits = match place {
                Place::Between(..) => self.between(old, shape),
                Place::First(_) => self.first(old, shape),
                Place::Last(_) => self.last(old, shape),
            };
            let mut ranked: Vec<Ranked> = fits
                .into_iter()
                .filter_map(|f| self.screen(&against, f))
                .collect();
            ranked.sort_by(|x, y| x.lower.total_cmp(&y.lower));
            match self.choose(&against, ranked) {
                Chosen::Fit(segs) => return Some((from, to, segs)),
                Chosen::OutOfTime => return None,
                Chosen::None => {}
            }
        }
        None
    }

    /// `f` with the bounds it must beat, unless its shape, its end or its cost without
    /// the clearance term already rules it out.
    fn screen(&self, against: &Against<'_>, f: Fit) -> Option<Ranked> {
        let costs = self.model.costs();
        let end = against.end;
        let lands = f.window.last().is_some_and(|s| {
            let e = s.end();
            let exact = (e.x - end.x).hypot(e.y - end.y) < 1e-6
                && crate::geometry::angle_diff(e.yaw, end.yaw).abs() < 1e-8;
            exact || self.goal.is_some_and(|g| g.holds(e))
        });
        let cap = self.limits.max_curvature * (1.0 + 1e-9);
        let shaped = f.window.iter().all(|s| {
            s.length() >= MIN_PIECE * 0.9 && s.curvature().abs().max(s.curvature_end().abs()) <= cap
        });
        // Every piece starts where the one before ends, at its curvature (the first may start
        // at any curvature only at the run's start, where the vehicle is at rest).
        let joined = f.window.windows(2).all(|w| {
            let (e, b) = (w[0].end(), w[1].start);
            (e.x - b.x).hypot(e.y - b.y) < 1e-9
                && crate::geometry::angle_diff(e.yaw, b.yaw).abs() < 1e-9
                && (w[0].curvature_end() - w[1].curvature()).abs() < 1e-9
        });
        if !lands || !shaped || !joined || sign_changes(&f.window) > against.signs {
            return None;
        }
        // The old core: the dropped line pieces around the stretch.
        let mut old_core: Vec<Segment> = f.old_lines[0].into_iter().collect();
        old_core.extend_from_slice(against.stretch);
        old_core.extend(f.old_lines[1]);
        let dropped: f64 = f
            .old_lines
            .iter()
            .flatten()
            .map(|s| self.model.clearance_cost(s))
            .sum();
        let old_cost = geometric_cost(&old_core, costs, against.arrival)
            + against.clearance
            + dropped
            + junction(against.rest, against.arrival.after(&old_core), costs);
        let after = junction(against.rest, against.arrival.after(&f.new_core), costs);
        // Without the clearance term the new core can only cost less.
        let lower = geometric_cost(&f.new_core, costs, against.arrival) + after;
        (lower <= old_cost * (1.0 + COST_SLACK)).then_some(Ranked {
            lower: lower - old_cost,
            old_cost,
            after,
            fit: f,
        })
    }

    /// The candidate of `ranked` (in order of their lower bounds) whose cost changes least,
    /// collision free and within the slack and the clearance floor.
    fn choose(&self, against: &Against<'_>, ranked: Vec<Ranked>) -> Chosen {
        // The kept candidate: (its cost change, its segments).
        let mut kept: Option<(f64, Vec<Segment>)> = None;
        for r in ranked {
            if kept.as_ref().is_some_and(|k| r.lower >= k.0) {
                break;
            }
            if past(self.deadline) {
                return Chosen::OutOfTime;
            }
            let core = &r.fit.new_core;
            if !core
                .iter()
                .all(|s| self.checker.motion_free(s.start, &s.shape))
            {
                continue;
            }
            let cap = kept
                .as_ref()
                .map_or(r.old_cost * (1.0 + COST_SLACK), |k| r.old_cost + k.0);
            let priced =
                self.model
                    .path_within(core, against.arrival, against.floor, cap - r.after);
            let Priced::Cost(c) = priced else {
                continue;
            };
            // The fine sweep only for a candidate that would be kept.
            if core
                .iter()
                .all(|s| self.checker.motion_free_fine(s.start, &s.shape))
            {
                kept = Some((c + r.after - r.old_cost, r.fit.window));
            }
        }
        kept.map_or(Chosen::None, |(_, segs)| Chosen::Fit(segs))
    }
}

//! The hybrid-A* problem: continuous poses, a (x, y, yaw) lattice as the closed set,
//! turning-model primitives as moves, and analytic shots to finish. At tight spots (see
//! [`super::tight`]) states move to a finer lattice with finer motions and exact fine sweeps;
//! the refining pass (`refine`) checks every move the normal sweep rejects finely.

use super::analytic::CurveDistanceTable;
use super::budget::past;
use super::cost::{geometric_cost, Arrival, CostModel, Priced};
use super::obstacle_heuristic::LazyDistance;
use super::primitives::PrimitiveSet;
use super::request::{Costs, PlanMode, PlanRequest};
use super::search::{SearchProblem, Stop};
use super::segment::Segment;
use super::shots::candidates;
use super::tight::{goal_targets, FineMoves, GoalTarget};
use crate::geometry::{angle_diff, fast_floor, positive_angle, Point2, Pose2};
use crate::map::{CollisionChecker, SweepStart};
use std::f64::consts::TAU;
use std::sync::atomic::Ordering;
use std::time::Instant;

/// A search state: the pose and how the path arrives there (direction and turn, which the
/// next move's cusp and turn-change costs depend on; not part of the lattice key).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct State {
    /// Continuous pose.
    pub pose: Pose2,
    /// Last driving direction and turn sign.
    pub arrival: Arrival,
    /// 0 on the lattice; otherwise on the fine lattice, 1 plus the number of fine motions
    /// that led here (a tight start is 1). Fine motions stop at [`MAX_FINE_DEPTH`].
    pub fine: u8,
}

/// Most fine motions in a row: [`crate::plan::Tuning::max_fine_depth`].
pub(crate) const MAX_FINE_DEPTH: u8 = crate::plan::tuning::TUNING.max_fine_depth;

/// How a state was reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Move {
    /// The lattice primitive with this index.
    Primitive(u16),
    /// The fine motion with this index in the problem's list of generated fine motions.
    Fine(u32),
    /// No motion: the same pose moved onto the fine lattice, so it gets the fine treatment
    /// when (and only if) the search gets to it.
    Refine,
}

/// See [`crate::plan::Tuning::shot_floor_slack`] (m).
const SHOT_FLOOR_SLACK: f64 = crate::plan::tuning::TUNING.shot_floor_slack;

/// See [`crate::plan::Tuning::shot_cost_slack`] (m).
const SHOT_COST_SLACK: f64 = crate::plan::tuning::TUNING.shot_cost_slack;

/// Cost of [`Move::Refine`] (m): [`crate::plan::Tuning::refine_cost`].
const REFINE_COST: f64 = crate::plan::tuning::TUNING.refine_cost;

/// Everything one search needs; borrowed from the planner for one request.
pub(crate) struct HybridProblem<'a> {
    pub(crate) checker: &'a CollisionChecker,
    pub(crate) primitives: &'a PrimitiveSet,
    pub(crate) curve_table: Option<&'a CurveDistanceTable>,
    pub(crate) distance: &'a mut LazyDistance,
    pub(crate) request: &'a PlanRequest,
    pub(crate) radius: f64,
    pub(crate) origin: Point2,
    pub(crate) cell: f64,
    pub(crate) yaw_bins: usize,
    pub(crate) analytic_interval: usize,
    pub(crate) analytic_near: f64,
    pub(crate) heuristic_weight: f64,
    /// When the search stops (the plan's budget less the result's reserve).
    pub(crate) deadline: Option<Instant>,
    /// The finishing segments found by `try_finish`.
    pub(crate) tail: Vec<Segment>,
    /// Analytic shots tried (for statistics).
    pub(crate) shots: usize,
    /// The fine lattice and motions for tight spots.
    pub(crate) fine: &'a FineMoves,
    /// Every fine motion the search generated, indexed by [`Move::Fine`].
    pub(crate) fine_moves: Vec<Segment>,
    /// The refining pass: every move the normal sweep rejects is checked finely.
    pub(crate) refine: bool,
    /// The goal pose is tight, so shots to it are checked finely.
    pub(crate) goal_tight: bool,
    /// Where shots end: the goal, then poses inside the tolerance with more room when the
    /// goal is tight.
    pub(crate) targets: Vec<GoalTarget>,
    /// Expansions of earlier passes, counted against the budget.
    pub(crate) spent: usize,
    /// Scratch list of fine motions (no allocation per expansion).
    scratch: Vec<Segment>,
    /// Scratch list of the primitives an expansion skipped unchecked.
    skipped: Vec<Segment>,
}

impl<'a> HybridProblem<'a> {
    /// The problem for one request; `fine` describes its fine lattice.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        checker: &'a CollisionChecker,
        primitives: &'a PrimitiveSet,
        curve_table: Option<&'a CurveDistanceTable>,
        distance: &'a mut LazyDistance,
        request: &'a PlanRequest,
        fine: &'a FineMoves,
        config: &super::request::PlannerConfig,
        radius: f64,
        deadline: Option<Instant>,
    ) -> Self {
        let goal_tight =
            request.tolerance.yaw.is_none() || FineMoves::is_tight(checker, request.goal);
        Self {
            checker,
            primitives,
            curve_table,
            distance,
            request,
            radius,
            origin: checker.map().grid().origin(),
            cell: config.cell,
            yaw_bins: config.yaw_bins,
            analytic_interval: config.analytic_interval,
            analytic_near: config.analytic_near,
            heuristic_weight: config.heuristic_weight,
            deadline,
            tail: Vec::new(),
            shots: 0,
            fine,
            fine_moves: Vec::new(),
            refine: false,
            goal_tight,
            targets: goal_targets(checker, request.goal, request.tolerance, deadline),
            spent: 0,
            scratch: Vec::new(),
            skipped: Vec::new(),
        }
    }

    /// The start state (on the fine lattice when the start is tight).
    pub(crate) fn start(&self) -> State {
        State {
            pose: self.request.start,
            arrival: start_arrival(self.request),
            fine: u8::from(FineMoves::is_tight(self.checker, self.request.start)),
        }
    }

    /// The segment that `action` drives from `from` (`None` for [`Move::Refine`]).
    pub(crate) fn step(&self, from: Pose2, action: Move) -> Option<Segment> {
        match action {
            Move::Refine => None,
            _ => Some(self.segment(from, action)),
        }
    }

    /// The segment of a primitive or fine motion from `from`.
    fn segment(&self, from: Pose2, action: Move) -> Segment {
        match action {
            Move::Refine => unreachable!("Refine moves nothing"),
            Move::Primitive(i) => {
                let p = self.primitives.primitives[i as usize];
                if p.is_pivot() {
                    Segment::pivot(from, p.pivot)
                } else {
                    Segment::drive(from, p.length, p.curvature, p.direction)
                }
            }
            Move::Fine(i) => self.fine_moves[i as usize],
        }
    }

    /// Starts a new pass: the refining one when `refine`.
    pub(crate) fn next_pass(&mut self, refine: bool, expansions: usize) {
        self.refine = refine;
        self.spent += expansions;
        self.fine_moves.clear();
        self.tail.clear();
    }

    /// The swept check from `start` (the segment's start), fine when `careful`.
    fn free(&self, start: &SweepStart, seg: &Segment, careful: bool) -> bool {
        let shape = seg.shape;
        if careful {
            self.checker.motion_free_fine(seg.start, &shape)
        } else {
            self.checker.motion_free_from(start, &shape)
        }
    }

    /// Cost of the lattice move `seg` after arriving as `arrival`
    /// ([`CostModel::lattice_move`]).
    fn step_cost(&self, arrival: Arrival, seg: &Segment) -> f64 {
        self.cost_model().lattice_move(seg, arrival)
    }

    fn cost_model(&self) -> CostModel<'_> {
        CostModel::new(&self.request.costs, self.checker)
    }

    /// Appends the free primitive moves from `s` that the search can use (see
    /// [`SearchProblem::successors`]); `careful` checks rejected ones finely. Returns whether
    /// any primitive is free, used or not: a state is stuck only when none is.
    fn push_primitives(
        &mut self,
        s: &State,
        careful: bool,
        useless: &dyn Fn(u64, f64) -> bool,
        out: &mut Vec<(State, Move, f64)>,
    ) -> bool {
        let mut skipped = std::mem::take(&mut self.skipped);
        skipped.clear();
        let mut any_free = false;
        let from = SweepStart::new(s.pose);
        for i in 0..self.primitives.primitives.len() {
            let seg = self.segment(s.pose, Move::Primitive(i as u16));
            // `seg.end()`, with the start's trigonometry computed once per expansion.
            let end = seg.shape.pose_from(from.drive_start(), seg.shape.extent());
            if !seg.is_pivot() && !self.checker.in_bounds(end.position()) {
                continue;
            }
            // Primitives lead back to the lattice (keeping tight poses on the fine lattice, a
            // search hugging a wall would crawl along it).
            let next = State {
                pose: end,
                arrival: s.arrival.after(std::slice::from_ref(&seg)),
                fine: 0,
            };
            // The map-free cost is a lower bound of the move's cost (map terms add >= 0).
            let lower = self.cost_model().lattice_move_lower(&seg, s.arrival);
            if useless(self.key(&next), lower) {
                skipped.push(seg);
                continue;
            }
            if !self.free(&from, &seg, careful) {
                continue;
            }
            any_free = true;
            let cost = self.cost_model().lattice_move_above(&seg, lower);
            out.push((next, Move::Primitive(i as u16), cost));
        }
        any_free = any_free || skipped.iter().any(|seg| self.free(&from, seg, careful));
        self.skipped = skipped;
        any_free
    }

    /// Appends the free fine motions from `s`; the states they reach are fine.
    fn push_fine(&mut self, s: &State, out: &mut Vec<(State, Move, f64)>) {
        let mut moves = std::mem::take(&mut self.scratch);
        moves.clear();
        self.fine
            .moves(self.checker, s.pose, self.deadline, &mut moves);
        for seg in &moves {
            let next = State {
                pose: seg.end(),
                arrival: s.arrival.after(std::slice::from_ref(seg)),
                fine: s.fine + 1,
            };
            let cost = self.step_cost(s.arrival, seg);
            out.push((next, Move::Fine(self.fine_moves.len() as u32), cost));
            self.fine_moves.push(*seg);
        }
        self.scratch = moves;
    }

    fn costs(&self) -> &Costs {
        &self.request.costs
    }

    fn yaw_free(&self) -> bool {
        self.request.tolerance.yaw.is_none()
    }

    /// Obstacle-free lower-bound-like cost from `pose` to the goal (m).
    fn curve_heuristic(&self, pose: Pose2) -> f64 {
        let goal = self.request.goal;
        let euclid = pose.position().distance(goal.position());
        if self.yaw_free() {
            return euclid;
        }
        // Inside the table's extent its lookup; beyond it the straight line is nearly as good
        // and 40x cheaper than an exact curve length.
        let curve = self
            .curve_table
            .and_then(|t| t.lookup_inside(pose, goal))
            .unwrap_or(euclid);
        if self.request.mode != PlanMode::Tracked {
            return curve;
        }
        // Pivoting lets a tracked vehicle beat the curve: the cheaper of the two. The turn
        // is at least the heading change itself (headings form a metric), so when that alone
        // cannot beat the curve the bearing's atan2 is not needed.
        let pivot = self.costs().pivot_per_radian;
        if euclid + pivot * angle_diff(goal.yaw, pose.yaw).abs() >= curve {
            return curve;
        }
        let turn = if euclid > 1e-9 {
            let bearing = (goal.y - pose.y).atan2(goal.x - pose.x);
            let fwd = angle_diff(bearing, pose.yaw).abs() + angle_diff(goal.yaw, bearing).abs();
            let back = angle_diff(bearing + std::f64::consts::PI, pose.yaw).abs()
                + angle_diff(goal.yaw, bearing + std::f64::consts::PI).abs();
            fwd.min(back)
        } else {
            angle_diff(goal.yaw, pose.yaw).abs()
        };
        curve.min(euclid + pivot * turn)
    }

    /// The clearance (m) a shot from `from` to `to` keeps when it needs no cost bound:
    /// half the inflation radius, or less where either end has less room.
    fn shot_clearance_floor(&self, from: Pose2, to: Pose2) -> f64 {
        let c = self.costs();
        if c.clearance_weight <= 0.0 {
            return 0.0;
        }
        let ends = self
            .checker
            .clearance_estimate(from)
            .0
            .min(self.checker.clearance_estimate(to).0);
        (0.5 * c.inflation_radius).min(ends - SHOT_FLOOR_SLACK)
    }

    /// True when every segment of a shot is free; false once the deadline has passed (a long
    /// shot's swept checks take a while).
    fn shot_allowed(&self, segs: &[Segment], careful: bool) -> bool {
        segs.iter()
            .all(|s| !past(self.deadline) && self.free(&SweepStart::new(s.start), s, careful))
    }
}

impl SearchProblem for HybridProblem<'_> {
    type State = State;
    type Action = Move;

    fn key(&self, s: &State) -> u64 {
        if s.fine > 0 {
            return self.fine.key(s.pose);
        }
        let ix = fast_floor((s.pose.x - self.origin.x) / self.cell) as i64;
        let iy = fast_floor((s.pose.y - self.origin.y) / self.cell) as i64;
        let bins = self.yaw_bins as i64;
        let iyaw = ((positive_angle(s.pose.yaw) / TAU * bins as f64).round() as i64) % bins;
        ((ix as u64 & 0x1f_ffff) << 42) | ((iy as u64 & 0x1f_ffff) << 21) | (iyaw as u64)
    }

    fn heuristic(&mut self, s: &State) -> f64 {
        let planar = self.distance.distance(s.pose.position());
        if !planar.is_finite() {
            return f64::INFINITY;
        }
        planar.max(self.curve_heuristic(s.pose))
    }

    fn successors(
        &mut self,
        s: &State,
        useless: &dyn Fn(u64, f64) -> bool,
        out: &mut Vec<(State, Move, f64)>,
    ) {
        // Ordinary states: primitives by the normal sweep. Fine states and the refining pass
        // check what it rejects finely; a state nothing leaves gets the fine treatment too.
        // Fine motions where nothing else leaves, or from tight fine states (and from every
        // tight state in the refining pass), a bounded number in a row.
        let careful = s.fine > 0 || self.refine;
        let stuck = !self.push_primitives(s, careful, useless, out);
        let tight = (careful || stuck) && FineMoves::is_tight(self.checker, s.pose);
        if stuck && !careful {
            // A tight lattice state nothing leaves: refine it later, when the search gets to
            // it (most dead ends never matter, and the fine treatment costs ~30 fine checks).
            if tight {
                let refined = State { fine: 1, ..*s };
                out.push((refined, Move::Refine, REFINE_COST));
            }
            return;
        }
        if s.fine < MAX_FINE_DEPTH && (tight || stuck) {
            self.push_fine(s, out);
        }
    }

    fn is_goal(&self, s: &State) -> bool {
        let tol = self.request.tolerance;
        let goal = self.request.goal;
        s.pose.position().distance(goal.position()) <= tol.position
            && tol
                .yaw
                .is_none_or(|y| angle_diff(goal.yaw, s.pose.yaw).abs() <= y)
    }

    fn try_finish(&mut self, s: &State, h: f64, expansion: usize) -> bool {
        // Every expansion near the goal; farther away at an interval growing with the
        // distance (one per `analytic_near` metres of heuristic), capped at `analytic_interval`.
        let near = h <= self.analytic_near;
        let interval = ((h / self.analytic_near) as usize).clamp(1, self.analytic_interval.max(1));
        if !(near || expansion.is_multiple_of(interval)) {
            return false;
        }
        self.shots += 1;
        for (k, &GoalTarget { pose: target, then }) in self.targets.iter().enumerate() {
            // The stand-in targets have room: only a tight state needs the fine sweep there.
            let careful = s.fine > 0 || self.refine || (k == 0 && self.goal_tight);
            let cands = candidates(
                s.pose,
                target,
                self.radius,
                self.request.mode,
                self.costs(),
                self.yaw_free(),
            );
            // Re-cost with the direction we arrive in; try the cheapest few (fewer for the
            // stand-in targets of a tight goal).
            let mut costed: Vec<(f64, Vec<Segment>)> = cands
                .into_iter()
                .map(|(_, segs)| (geometric_cost(&segs, self.costs(), s.arrival), segs))
                .collect();
            costed.sort_by(|a, b| a.0.total_cmp(&b.0));
            let tries = match (near, k) {
                (true, 0) => 6,
                (false, 0) | (true, _) => 3,
                (false, _) => 1,
            };
            // Of the free ones, the cheapest under the full cost model (clearance included)
            // that either keeps its distance (half the inflation radius, or what its ends
            // have; Nav2's `analytic_expansion_max_cost`) or costs no more than the search's
            // own suboptimality bound on the heuristic. The first keeps shots from cutting
            // corners the search would pay to round; the second lets through a shot that
            // must pass a tight door the 2D route passes too.
            let model = self.cost_model();
            let floor = self.shot_clearance_floor(s.pose, target);
            let bound = self.heuristic_weight * h + SHOT_COST_SLACK;
            let mut best: Option<(f64, Vec<Segment>)> = None;
            for (lower, segs) in costed.into_iter().take(tries) {
                // The map-free cost is a lower bound: nothing later can beat the best.
                let cap = best.as_ref().map_or(f64::INFINITY, |b| b.0);
                if lower >= cap || past(self.deadline) {
                    break;
                }
                // Collision first: it stops at the first hit, and most shots far from the
                // goal hit something; pricing stops once a shot cannot win.
                if !self.shot_allowed(&segs, careful) {
                    continue;
                }
                let cost = match model.path_within(&segs, s.arrival, floor, cap) {
                    Priced::Cost(cost) => cost,
                    Priced::BelowFloor if lower <= bound => {
                        match model.path_within(&segs, s.arrival, f64::NEG_INFINITY, cap.min(bound))
                        {
                            Priced::Cost(cost) => cost,
                            _ => continue,
                        }
                    }
                    _ => continue,
                };
                // The heuristic ignores the cost layer: a shot that ends the search may not
                // buy its way over cost the search could go around unless it keeps within
                // the bound (Nav2's `analytic_expansion_max_cost` for costs).
                if cost > bound && model.layer_cost(&segs) > 0.0 {
                    continue;
                }
                if cost < cap {
                    best = Some((cost, segs));
                }
            }
            if let Some((_, segs)) = best {
                self.tail = segs;
                self.tail.extend(then);
                return true;
            }
        }
        false
    }

    fn should_stop(&mut self, expansions: usize) -> Option<Stop> {
        if let Some(flag) = &self.request.cancel {
            if flag.load(Ordering::Relaxed) {
                return Some(Stop::Cancelled);
            }
        }
        if expansions.is_multiple_of(64) {
            if let Some(progress) = &self.request.progress {
                progress.store((self.spent + expansions) as u64, Ordering::Relaxed);
            }
        }
        // The clock is read at every expansion: one costs microseconds (collision checks,
        // shots) and a read tens of nanoseconds, so the budget overruns by one expansion at most.
        if self.spent + expansions >= self.request.max_expansions || past(self.deadline) {
            return Some(Stop::Budget);
        }
        None
    }
}

/// How a search from `request.start` arrives there: at rest, or still moving along its start
/// state after a lead-in.
pub(crate) fn start_arrival(request: &PlanRequest) -> Arrival {
    match request.start_state.direction() {
        Some(d) => Arrival::moving(d.sign() as i8, request.start_state.curvature),
        None => Arrival::REST,
    }
}

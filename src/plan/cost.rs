//! The one cost model: every motion the planner weighs (search moves, analytic shots,
//! shortcuts, smoothing) is priced here, in metres of forward driving.
//!
//! A drive of length `L` costs `L` (times `reverse_multiplier` in reverse), plus
//! `bending_weight * integral of kappa² ds`, plus the clearance cost
//! `integral of clearance_penalty(c(s)) ds`, where `c(s)` is the footprint's clearance
//! (estimated by [`CollisionChecker::clearance_estimate`] at the body pose, side slip
//! included) sampled at the midpoints of pieces at most [`CLEARANCE_STEP`] long, plus the
//! cost layer's `integral of map_cost_weight * cost(s) / 100 ds`, where `cost(s)` (0..=99) is
//! the map's cost ([`crate::map::OccupancyGrid::cost_at`]) at the body pose's reference point,
//! sampled at the same midpoints (maps without a cost layer add nothing). A pivot costs
//! `pivot_per_radian` per radian, every switch between forward and reverse
//! `cusp_penalty`, and every change of turn direction (the sign of the drives' curvature as
//! [`crate::plan::measures::sign_changes`] reads it, and of pivots, which would otherwise
//! dodge the penalty) `turn_change_penalty`. [`geometric_cost`] is the same without the map
//! (no clearance or cost-layer term), for ordering candidates before any collision check. The weights are
//! [`Costs`] (documented defaults, validated by [`Costs::validate`]).
//!
//! **What the search minimises.** Hybrid A* expands by `f = g + w h` with `w` the planner's
//! `heuristic_weight` (1.2 by default), `g` the sum of [`CostModel::lattice_move`] over the
//! moves (the one exception to pricing every motion alike: lattice moves owe no turn
//! change) plus the analytic tail priced by [`CostModel::path_within`], and `h` the larger of the
//! 2D obstacle-aware distance (its cells priced with the clearance estimate taken at the
//! footprint's half length) and the obstacle-free Dubins / Reeds-Shepp distance. The curve
//! distance is a lower bound on the remaining length; the 2D part is not quite one (an
//! 8-connected distance between coarse cell centres can exceed the straight distance by up
//! to 8 %, and the clearance pricing is an estimate), so `h` is not admissible and the search
//! has no formal suboptimality bound (with an admissible `h` it would be `w`). The cost
//! layer only adds cost (>= 0 per metre) and `h` ignores it, so whatever bound `h` is on the
//! cost without the layer it stays on the cost with it: the layer never makes `h`
//! overestimate. Measured
//! instead: paths are 1.02-1.03 x the any-angle 2D reference length on the Nav2 benchmark
//! (`docs/benchmarks.md`).

use super::request::Costs;
use super::segment::Segment;
use crate::geometry::DriveStart;
use crate::map::CollisionChecker;

/// Curvatures closer to zero than this (1/m) have no turn direction: for the turn-change
/// penalty and for [`crate::plan::measures::sign_changes`]
/// ([`crate::plan::Tuning::sign_deadband`]).
pub const SIGN_DEADBAND: f64 = crate::plan::tuning::TUNING.sign_deadband;

/// Longest piece of a drive priced at one clearance sample (m):
/// [`crate::plan::Tuning::clearance_step`].
pub const CLEARANCE_STEP: f64 = crate::plan::tuning::TUNING.clearance_step;

/// `before` with no turn owed: how lattice moves are priced.
fn no_turn(before: Arrival) -> Arrival {
    Arrival {
        turn: 0,
        pivot: 0,
        ..before
    }
}

/// How a path arrives at the motion being priced: what the costs of direction and turn
/// changes depend on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Arrival {
    /// Last driving direction: +1 forward, -1 reverse, 0 before any driving.
    pub direction: i8,
    /// Last turn direction (a drive's curvature beyond [`SIGN_DEADBAND`], or a pivot between
    /// drives): +1 left, -1 right, 0 none yet.
    pub turn: i8,
    /// Direction of the pivot since the last drive (+1 counterclockwise, -1, or 0): it counts
    /// as a turn once driving resumes, so pivots at the start and the goal, where the vehicle
    /// is at rest anyway, owe no turn change, and a pivot in the middle cannot dodge one.
    pub pivot: i8,
    /// True before the first motion of a path the vehicle enters moving (the search after a
    /// lead-in): a pivot there makes it stop, which costs `cusp_penalty` like a direction
    /// switch does, so the search drives on where it can.
    pub moving: bool,
}

impl Arrival {
    /// At rest, before any driving or turning.
    pub const REST: Arrival = Arrival {
        direction: 0,
        turn: 0,
        pivot: 0,
        moving: false,
    };

    /// Entering in `direction` (+1 forward, -1 reverse) on `curvature` (1/m), still moving.
    pub fn moving(direction: i8, curvature: f64) -> Arrival {
        let turn = if curvature.abs() >= SIGN_DEADBAND {
            if curvature > 0.0 {
                1
            } else {
                -1
            }
        } else {
            0
        };
        Arrival {
            direction,
            turn,
            pivot: 0,
            moving: true,
        }
    }

    /// How the path arrives after driving `segs` from here.
    pub fn after(self, segs: &[Segment]) -> Arrival {
        self.through(segs, usize::MAX).1
    }

    /// Turn changes along `segs` from here, counting until `drives_with_turn` drives that
    /// have a turn direction are passed, and the arrival after them.
    fn through(self, segs: &[Segment], drives_with_turn: usize) -> (usize, Arrival) {
        let mut at = self;
        let mut changes = 0;
        let mut seen = 0;
        let mut turn_to = |at: &mut Arrival, sign: i8| {
            if at.turn != 0 && sign != at.turn {
                changes += 1;
            }
            at.turn = sign;
        };
        for s in segs {
            if seen >= drives_with_turn {
                break;
            }
            at.moving = false;
            if s.is_pivot() {
                if s.length() >= SIGN_DEADBAND {
                    at.pivot = if s.heading_change() > 0.0 { 1 } else { -1 };
                }
                continue;
            }
            // Driving resumes: a pivot since the last drive turned the vehicle, unless it
            // was at rest before it (the start).
            let pivot = at.pivot;
            if pivot != 0 && at.direction != 0 {
                turn_to(&mut at, pivot);
            }
            at.pivot = 0;
            let mut signed = false;
            for k in [s.curvature(), s.curvature_end()] {
                if k.abs() >= SIGN_DEADBAND {
                    turn_to(&mut at, if k > 0.0 { 1 } else { -1 });
                    signed = true;
                }
            }
            seen += usize::from(signed);
            at.direction = s.direction();
        }
        (changes, at)
    }

    /// Turn changes along `segs` from here.
    pub fn turn_changes(self, segs: &[Segment]) -> usize {
        self.through(segs, usize::MAX).0
    }

    /// Turn changes from here up to and including the first drive of `rest` with a turn
    /// direction: what arriving as `self` adds where `rest` begins (after that drive the
    /// count no longer depends on how the path arrived).
    pub fn changes_into(self, rest: &[Segment]) -> usize {
        self.through(rest, 1).0
    }
}

/// Prices motions on one map for one request.
#[derive(Debug, Clone, Copy)]
pub struct CostModel<'a> {
    costs: &'a Costs,
    checker: &'a CollisionChecker,
}

impl<'a> CostModel<'a> {
    /// The model for `costs` with clearances from `checker`.
    pub fn new(costs: &'a Costs, checker: &'a CollisionChecker) -> Self {
        Self { costs, checker }
    }

    /// The request's cost weights.
    pub fn costs(&self) -> &Costs {
        self.costs
    }

    /// Extra cost per metre (m/m) of driving with footprint clearance `clearance` (m): the
    /// inflation shape of [`Costs::clearance_weight`].
    pub fn clearance_penalty(&self, clearance: f64) -> f64 {
        clearance_penalty(self.costs, clearance)
    }

    /// The cost of a search lattice move `seg` after arriving as `before`: the segment's
    /// cost, except that a lattice move owes no turn change. The lattice's own left-right
    /// alternations are what shortcutting replaces, and charging them would put the cost far
    /// above the 2D heuristic (blind to turn changes), so the search would widen for no fewer
    /// sign changes in the answer. Analytic shots, shortcuts and smoothing pay them.
    pub fn lattice_move(&self, seg: &Segment, before: Arrival) -> f64 {
        self.lattice_move_above(seg, self.lattice_move_lower(seg, before))
    }

    /// A lower bound of [`CostModel::lattice_move`] (m) without the map: the same move priced
    /// by [`geometric_cost`], which the map terms (each >= 0) only add to.
    pub fn lattice_move_lower(&self, seg: &Segment, before: Arrival) -> f64 {
        geometric_cost(std::slice::from_ref(seg), self.costs, no_turn(before))
    }

    /// [`CostModel::lattice_move`] of `seg` given its [`CostModel::lattice_move_lower`],
    /// `lower` (m): the map terms added to it.
    pub fn lattice_move_above(&self, seg: &Segment, lower: f64) -> f64 {
        lower + self.clearance_cost(seg)
    }

    /// Cost of `segs` (m) after arriving as `before`.
    pub fn path(&self, segs: &[Segment], before: Arrival) -> f64 {
        geometric_cost(segs, self.costs, before)
            + segs.iter().map(|s| self.clearance_cost(s)).sum::<f64>()
    }

    /// [`CostModel::path`] if no clearance sample is below `floor` (m) and the cost stays
    /// within `cap` (m); pricing stops at the first sample that decides otherwise.
    pub fn path_within(&self, segs: &[Segment], before: Arrival, floor: f64, cap: f64) -> Priced {
        let mut total = geometric_cost(segs, self.costs, before);
        if total > cap {
            return Priced::OverCap;
        }
        for s in segs {
            match self.clearance_term(s, floor, cap - total) {
                Priced::Cost(c) => total += c,
                other => return other,
            }
        }
        Priced::Cost(total)
    }

    /// The map terms of one segment (m): clearance and cost layer; 0 for pivots and when
    /// both are disabled.
    pub fn clearance_cost(&self, seg: &Segment) -> f64 {
        match self.clearance_term(seg, f64::NEG_INFINITY, f64::INFINITY) {
            Priced::Cost(c) => c,
            _ => 0.0,
        }
    }

    /// The cost layer's term alone over `segs` (m): 0 on maps without a cost layer.
    pub fn layer_cost(&self, segs: &[Segment]) -> f64 {
        let grid = self.checker.map().grid();
        let layer = self.costs.map_cost_weight / 100.0;
        if layer <= 0.0 || grid.costs().is_none() {
            return 0.0;
        }
        let mut total = 0.0;
        for seg in segs.iter().filter(|s| !s.is_pivot()) {
            let n = (seg.length() / CLEARANCE_STEP).ceil().max(1.0);
            let piece = seg.length() / n;
            let mut k = 0.0;
            while k < n {
                let pose = self
                    .checker
                    .footprint_pose(seg.start, &seg.shape, (k + 0.5) * piece);
                total += layer * f64::from(grid.cost_at(pose.position())) * piece;
                k += 1.0;
            }
        }
        total
    }

    /// The map terms of one segment (m) and its least clearance sample (m, capped at the
    /// inflation radius; infinite when the clearance term is disabled or `seg` is a pivot).
    pub fn clearance_cost_and_least(&self, seg: &Segment) -> (f64, f64) {
        let (mut total, mut least) = (0.0, f64::INFINITY);
        self.samples(seg, |c, per_metre, piece| {
            total += per_metre * piece;
            least = least.min(c);
            true
        });
        (total, least)
    }

    /// The map terms, unless a sample's clearance is below `floor` (m) or the terms pass
    /// `cap` (m).
    fn clearance_term(&self, seg: &Segment, floor: f64, cap: f64) -> Priced {
        let mut total = 0.0;
        let mut verdict = None;
        self.samples(seg, |c, per_metre, piece| {
            if c < floor {
                verdict = Some(Priced::BelowFloor);
                return false;
            }
            total += per_metre * piece;
            if total > cap {
                verdict = Some(Priced::OverCap);
                return false;
            }
            true
        });
        verdict.unwrap_or(Priced::Cost(total))
    }

    /// Visits the map samples of `seg`, every [`CLEARANCE_STEP`] or less: each sample's
    /// clearance estimate (m, capped at the inflation radius; infinite when the clearance
    /// term is disabled), the extra cost per metre there (m/m: the clearance penalty plus the
    /// cost layer's) and the length it stands for (m), until `visit` says stop. None for
    /// pivots or when both map terms are disabled.
    fn samples(&self, seg: &Segment, mut visit: impl FnMut(f64, f64, f64) -> bool) {
        let clearance_on = self.costs.clearance_weight > 0.0;
        let grid = self.checker.map().grid();
        let layer = self.costs.map_cost_weight / 100.0;
        let layer_on = layer > 0.0 && grid.costs().is_some();
        if seg.is_pivot() || !(clearance_on || layer_on) {
            return;
        }
        let shape = seg.shape;
        let n = (seg.length() / CLEARANCE_STEP).ceil().max(1.0);
        let piece = seg.length() / n;
        let radius = self.costs.inflation_radius;
        let start = DriveStart::new(seg.start);
        let mut k = 0.0;
        while k < n {
            let (pose, trig) =
                self.checker
                    .footprint_pose_trig_from(&start, &shape, (k + 0.5) * piece, 1.0);
            let c = if clearance_on {
                self.checker
                    .clearance_estimate_trig_within(pose, trig, radius)
                    .0
            } else {
                f64::INFINITY
            };
            let mut per_metre = self.clearance_penalty(c);
            if layer_on {
                per_metre += layer * f64::from(grid.cost_at(pose.position()));
            }
            if !visit(c, per_metre, piece) {
                return;
            }
            k += 1.0;
        }
    }
}

/// What [`CostModel::path_within`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Priced {
    /// The full cost (m).
    Cost(f64),
    /// A clearance sample is below the floor.
    BelowFloor,
    /// The cost passes the cap.
    OverCap,
}

/// Extra cost per metre (m/m) at footprint clearance `clearance` (m) under `costs`: zero at
/// and beyond `inflation_radius`, `clearance_weight` at contact, exponential in between
/// (linear when `clearance_decay` is 0).
pub fn clearance_penalty(costs: &Costs, clearance: f64) -> f64 {
    let r = costs.inflation_radius;
    if costs.clearance_weight <= 0.0 || clearance >= r {
        return 0.0;
    }
    let c = clearance.max(0.0);
    let d = costs.clearance_decay;
    let shape = if d * r < 1e-9 {
        1.0 - c / r
    } else {
        ((-d * c).exp() - (-d * r).exp()) / (1.0 - (-d * r).exp())
    };
    costs.clearance_weight * shape
}

/// `integral of kappa² ds` over a drive whose curvature runs linearly from `k0` to `k1`
/// (1/m) over `length` (m).
pub fn bending(k0: f64, k1: f64, length: f64) -> f64 {
    length * (k0 * k0 + k0 * k1 + k1 * k1) / 3.0
}

/// Cost of `segs` (m) without the clearance term, after arriving as `before`.
pub fn geometric_cost(segs: &[Segment], costs: &Costs, before: Arrival) -> f64 {
    let mut total = costs.turn_change_penalty * before.turn_changes(segs) as f64;
    let mut direction = before.direction;
    let mut moving = before.moving;
    for s in segs {
        if s.is_pivot() {
            total += costs.pivot_per_radian * s.length();
            if moving {
                total += costs.cusp_penalty;
            }
            moving = false;
            continue;
        }
        moving = false;
        total += if s.direction() < 0 {
            costs.reverse_multiplier * s.length()
        } else {
            s.length()
        };
        total += costs.bending_weight * bending(s.curvature(), s.curvature_end(), s.length());
        if direction != 0 && s.direction() != direction {
            total += costs.cusp_penalty;
        }
        direction = s.direction();
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;

    #[test]
    fn penalty_has_the_inflation_shape() {
        let c = Costs::default();
        assert!((clearance_penalty(&c, 0.0) - c.clearance_weight).abs() < 1e-12);
        assert_eq!(clearance_penalty(&c, c.inflation_radius), 0.0);
        assert_eq!(clearance_penalty(&c, 5.0), 0.0);
        let mut last = f64::INFINITY;
        for k in 0..60 {
            let p = clearance_penalty(&c, k as f64 * 0.01);
            assert!(p <= last);
            last = p;
        }
        let linear = Costs {
            clearance_decay: 0.0,
            ..c
        };
        let half = 0.5 * c.inflation_radius;
        assert!((clearance_penalty(&linear, half) - 0.5 * c.clearance_weight).abs() < 1e-12);
    }

    #[test]
    fn bending_is_the_integral_of_the_squared_ramp() {
        // Midpoint rule on a fine grid as the reference.
        let (k0, k1, l) = (-0.7, 2.1, 1.3);
        let n = 100_000;
        let num: f64 = (0..n)
            .map(|i| {
                let k = k0 + (k1 - k0) * (i as f64 + 0.5) / n as f64;
                k * k * l / n as f64
            })
            .sum();
        assert!((bending(k0, k1, l) - num).abs() < 1e-8);
    }

    #[test]
    fn geometric_cost_adds_reverse_cusps_pivots_and_bending() {
        let c = Costs::default();
        let a = Segment::drive(Pose2::default(), 2.0, 0.5, 1);
        let b = Segment::pivot(a.end(), 1.0);
        let d = Segment::drive(b.end(), 1.0, 0.0, -1);
        let want = 2.0
            + c.bending_weight * 0.25 * 2.0
            + c.pivot_per_radian
            + c.reverse_multiplier
            + c.cusp_penalty;
        assert!((geometric_cost(&[a, b, d], &c, Arrival::REST) - want).abs() < 1e-12);
        // Arriving in reverse owes a cusp at the start.
        let reversing = Arrival {
            direction: -1,
            ..Arrival::REST
        };
        let cost = geometric_cost(&[a, b, d], &c, reversing);
        assert!((cost - want - c.cusp_penalty).abs() < 1e-12);
    }

    #[test]
    fn turn_changes_are_counted_across_straights_and_from_the_arrival() {
        let c = Costs::default();
        let left = Segment::drive(Pose2::default(), 1.0, 0.5, 1);
        let straight = Segment::drive(left.end(), 1.0, 0.0, 1);
        let right = Segment::drive(straight.end(), 1.0, -0.5, 1);
        let s_bend = [left, straight, right];
        let plain: f64 = 3.0 + 2.0 * c.bending_weight * 0.25;
        let cost = geometric_cost(&s_bend, &c, Arrival::REST);
        assert!((cost - plain - c.turn_change_penalty).abs() < 1e-12);
        // Arriving from a right turn adds one more change; from a left turn none.
        let from = |turn| Arrival {
            direction: 1,
            turn,
            ..Arrival::REST
        };
        let cost = geometric_cost(&s_bend, &c, from(-1));
        assert!((cost - plain - 2.0 * c.turn_change_penalty).abs() < 1e-12);
        let cost = geometric_cost(&s_bend, &c, from(1));
        assert!((cost - plain - c.turn_change_penalty).abs() < 1e-12);
        assert_eq!(Arrival::REST.after(&s_bend), from(-1));
        assert_eq!(from(1).after(&[straight]), from(1));
        // A pivot between drives turns like an arc (one right between two lefts: two
        // changes); one at the start or the end, at rest anyway, owes nothing.
        let pivot = |at: Pose2| Segment::pivot(at, -1.0);
        let p = pivot(left.end());
        let after_p = Segment::drive(p.end(), 1.0, 0.5, 1);
        let plain = 2.0 + 2.0 * c.bending_weight * 0.25 + c.pivot_per_radian;
        let cost = geometric_cost(&[left, p, after_p], &c, Arrival::REST);
        assert!((cost - plain - 2.0 * c.turn_change_penalty).abs() < 1e-12);
        let pending = Arrival {
            pivot: -1,
            ..from(1)
        };
        assert_eq!(Arrival::REST.after(&[left, p]), pending);
        let plain = 1.0 + c.bending_weight * 0.25 + c.pivot_per_radian;
        let cost = geometric_cost(&[left, p], &c, Arrival::REST);
        assert!((cost - plain).abs() < 1e-12);
        let start = pivot(Pose2::default());
        let cost = geometric_cost(
            &[start, Segment::drive(start.end(), 1.0, 0.5, 1)],
            &c,
            Arrival::REST,
        );
        assert!((cost - plain).abs() < 1e-12);
        // Where a rest of the path begins: the pending pivot and the first turn count.
        assert_eq!(pending.changes_into(&[straight, after_p, right]), 2);
        assert_eq!(from(1).changes_into(&[straight, after_p, right]), 0);
    }

    #[test]
    fn a_pivot_or_cusp_before_the_first_motion_of_a_moving_start_costs_a_stop() {
        let c = Costs::default();
        let at = Pose2::default();
        let pivot = Segment::pivot(at, 0.5);
        let line = Segment::drive(at, 1.0, 0.0, 1);
        let back = Segment::drive(at, 1.0, 0.0, -1);
        let moving = Arrival::moving(1, 0.0);
        // A pivot first: its angle and a stop.
        let rest = geometric_cost(&[pivot], &c, Arrival::REST);
        assert!((rest - 0.5 * c.pivot_per_radian).abs() < 1e-12);
        let cost = geometric_cost(&[pivot], &c, moving);
        assert!((cost - rest - c.cusp_penalty).abs() < 1e-12);
        // Backing up first: the reverse metre and the direction switch.
        let cost = geometric_cost(&[back], &c, moving);
        assert!((cost - c.reverse_multiplier - c.cusp_penalty).abs() < 1e-12);
        // Driving on first, then a pivot: no stop owed for the start.
        let cost = geometric_cost(&[line, pivot], &c, moving);
        assert!((cost - 1.0 - 0.5 * c.pivot_per_radian).abs() < 1e-12);
        assert!(!moving.after(&[line]).moving);
    }
}

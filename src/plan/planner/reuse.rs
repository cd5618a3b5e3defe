//! Continuing the previous plan: a replan toward the same goal from a state on the plan the
//! vehicle follows keeps the rest of that plan when it still serves, without a search.
//!
//! The rest is the previous plan from the point nearest the start (within 1 cm and 0.01 rad
//! of it, on a drive), placed again from the start itself, so the answer begins exactly
//! where the vehicle is. It serves when, on the current map and points, every segment passes
//! the fine swept check of the footprint grown by the safety margin (the check a searched
//! plan's verify stage makes), it ends within the goal tolerance, the mode allows every
//! motion in it, and, in motion, it begins on the start's curvature and direction and its
//! first run (up to a pivot or cusp) is long enough to stop on by the lead-in's braking
//! bound (`plan/lead_in.rs`). A moving start within [`ON_CURVATURE`] of the plan's curvature
//! there has the rest begin on its own curvature (a state read from sampled references is
//! that close, not exact); the checks above make the rest valid whatever that changes.
//! Costs are not re-evaluated: the rest of a plan the search
//! chose is taken as still the one to drive.

use super::Planner;
use crate::geometry::{angle_diff, Pose2};
use crate::map::CollisionChecker;
use crate::plan::budget::past;
use crate::plan::lead_in::gain_bounds;
use crate::plan::request::PlanRequest;
use crate::plan::segment::Segment;
use crate::plan::tuning::TUNING;
use std::time::Instant;

/// How far the start may lie from the previous plan (m) and turn from it (rad).
const ON_PLAN: (f64, f64) = (0.01, 0.01);

/// How far a moving start's curvature may be from the plan's there (1/m): a state read from
/// sampled references, not evaluated on the plan itself, differs by about this much.
const ON_CURVATURE: f64 = 1e-3;

/// The longest rest worth checking, in map diagonals (the path of a plan the search finds is
/// a few at most).
const MAX_REST_MAPS: f64 = 10.0;

/// Samples per drive segment when finding the nearest point (then refined).
const LOCATE_SAMPLES: usize = 32;

impl Planner {
    /// The rest of `previous` from the request's start, placed from the start, when it
    /// still serves (see the module notes); `None` otherwise, and when `deadline` passes
    /// first (checked per segment).
    pub(super) fn reusable_rest(
        &self,
        checker: &CollisionChecker,
        request: &PlanRequest,
        previous: &[Segment],
        deadline: Option<Instant>,
    ) -> Option<Vec<Segment>> {
        let (k, s) = locate(previous, request.start, deadline)?;
        let seg = previous[k];
        let state = request.start_state;
        let mut from = seg.curvature_at(s);
        if let Some(direction) = state.direction() {
            let same_way = direction.sign() as i8 == seg.direction();
            if !same_way || (from - state.curvature).abs() > ON_CURVATURE {
                return None;
            }
            // The profile starts on the vehicle's own curvature.
            from = state.curvature;
        }
        let mut shapes = Vec::with_capacity(previous.len() - k);
        let left = seg.length() - s;
        if left > crate::plan::segment::NEGLIGIBLE {
            let cut =
                Segment::transition(seg.start, left, from, seg.curvature_end(), seg.direction());
            shapes.push((cut.shape, seg.command));
        }
        shapes.extend(previous[k + 1..].iter().map(|p| (p.shape, p.command)));
        let mut rest = Vec::with_capacity(shapes.len());
        let mut at = request.start;
        for (shape, command) in shapes {
            let mut next = Segment::new(at, shape);
            next.command = command;
            at = next.end();
            rest.push(next);
        }
        let (w, h) = checker.map().grid().extent();
        if !self.drivable_from(&mut rest, request, w.hypot(h)) {
            return None;
        }
        let end = rest.last().map_or(request.start, Segment::end);
        let tolerance = request.tolerance;
        let at_goal = end.position().distance(request.goal.position()) <= tolerance.position
            && tolerance
                .yaw
                .is_none_or(|y| angle_diff(request.goal.yaw, end.yaw).abs() <= y);
        let allowed = rest.iter().all(|r| {
            (!r.is_pivot() || request.mode.allows_pivot())
                && (r.is_pivot() || r.direction() > 0 || request.mode.allows_reverse())
        });
        if rest.is_empty() || !at_goal || !allowed || !self.can_stop_on(&rest, request) {
            return None;
        }
        rest.iter()
            .all(|r| !past(deadline) && checker.motion_free_fine(r.start, &r.shape))
            .then_some(rest)
    }

    /// True when `rest` is a plan this vehicle can drive from the request's start: a moving
    /// start continues on its first segment, in its direction, on its curvature (within
    /// [`ON_CURVATURE`], which the segment is then made to start on); no curvature passes the
    /// turning model's tightest; and it is no longer than [`MAX_REST_MAPS`] map diagonals in
    /// all, no pivot turning more than once around, so checking it is bounded work.
    fn drivable_from(&self, rest: &mut [Segment], request: &PlanRequest, diagonal: f64) -> bool {
        let Some(first) = rest.first_mut() else {
            return false;
        };
        if let Some(direction) = request.start_state.direction() {
            let k = request.start_state.curvature;
            if first.is_pivot()
                || first.direction() != direction.sign() as i8
                || (first.curvature() - k).abs() > ON_CURVATURE
            {
                return false;
            }
            let command = first.command;
            *first = Segment::transition(
                first.start,
                first.length(),
                k,
                first.curvature_end(),
                first.direction(),
            );
            first.command = command;
            // The new first segment ends a little elsewhere: place the rest after it again.
            let mut at = rest[0].end();
            for r in rest.iter_mut().skip(1) {
                r.start = at;
                at = r.end();
            }
        }
        let tightest = 1.0 / self.min_radius() * (1.0 + 1e-6) + 1e-9;
        let total: f64 = rest.iter().map(Segment::travel).sum();
        rest.iter().all(|r| {
            r.curvature().abs() <= tightest
                && r.curvature_end().abs() <= tightest
                && (!r.is_pivot() || r.length() <= std::f64::consts::TAU)
        }) && total <= MAX_REST_MAPS * diagonal
    }

    /// True when the vehicle, in the request's start state, can brake to rest on the first
    /// run of `rest` (its drives up to a pivot or a change of direction) by the lead-in's
    /// bound: `v0² / (2 A / G)` plus the lead-in slack, `A` the lead-in's share of the
    /// sprocket acceleration limit, `G` the largest sprocket speed per unit speed on it.
    fn can_stop_on(&self, rest: &[Segment], request: &PlanRequest) -> bool {
        let state = request.start_state;
        if !state.is_moving() {
            return true;
        }
        let direction = rest[0].direction();
        let run: Vec<&Segment> = rest
            .iter()
            .take_while(|r| !r.is_pivot() && r.direction() == direction)
            .collect();
        // A run that is the whole plan ends at the goal at rest, which stops it as well.
        let mut gain: f64 = 0.0;
        for r in &run {
            match gain_bounds(&self.model, r.curvature(), r.curvature_end(), state.speed) {
                Ok((most, _)) => gain = gain.max(most),
                Err(_) => return false,
            }
        }
        let decel = TUNING.lead_in_share * self.max_wheel_accel / gain;
        let length: f64 = run.iter().map(|r| r.length()).sum();
        gain > 0.0 && length >= state.speed * state.speed / (2.0 * decel) + TUNING.lead_in_slack
    }
}

/// The drive segment of `previous` and the distance along it (m) nearest `start`, when that
/// point is within [`ON_PLAN`] of it; `None` too when `deadline` passes first.
fn locate(previous: &[Segment], start: Pose2, deadline: Option<Instant>) -> Option<(usize, f64)> {
    let distance = |seg: &Segment, s: f64| seg.pose_at(s).position().distance(start.position());
    let mut best: Option<(usize, f64, f64)> = None;
    for (k, seg) in previous.iter().enumerate() {
        if past(deadline) {
            return None;
        }
        if seg.is_pivot() {
            continue;
        }
        let length = seg.length();
        let step = length / LOCATE_SAMPLES as f64;
        let (mut s, mut d) = (0.0, distance(seg, 0.0));
        for i in 1..=LOCATE_SAMPLES {
            let x = i as f64 * step;
            let dx = distance(seg, x);
            if dx < d {
                (s, d) = (x, dx);
            }
        }
        // Golden-section search around the best sample.
        let (mut lo, mut hi) = ((s - step).max(0.0), (s + step).min(length));
        let ratio = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..40 {
            let a = hi - ratio * (hi - lo);
            let b = lo + ratio * (hi - lo);
            if distance(seg, a) < distance(seg, b) {
                hi = b;
            } else {
                lo = a;
            }
        }
        let x = 0.5 * (lo + hi);
        let (s, d) = if distance(seg, x) < d {
            (x, distance(seg, x))
        } else {
            (s, d)
        };
        if best.is_none_or(|(_, _, bd)| d < bd) {
            best = Some((k, s, d));
        }
    }
    let (k, s, d) = best?;
    let on = previous[k].pose_at(s);
    (d <= ON_PLAN.0 && angle_diff(on.yaw, start.yaw).abs() <= ON_PLAN.1).then_some((k, s))
}

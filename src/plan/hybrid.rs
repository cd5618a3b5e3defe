//! The hybrid-A* problem: continuous poses, a (x, y, yaw) lattice as the closed set,
//! turning-model primitives as moves, and analytic shots to finish.

use super::analytic::CurveDistanceTable;
use super::obstacle_heuristic::LazyDistance;
use super::primitives::PrimitiveSet;
use super::request::{Costs, PlanMode, PlanRequest};
use super::search::{SearchProblem, Stop};
use super::segment::{advance, Segment};
use super::shots::{candidates, cost_of};
use crate::geometry::{angle_diff, fast_floor, wrap_angle, Point2, Pose2};
use crate::map::CollisionChecker;
use std::f64::consts::TAU;
use std::sync::atomic::Ordering;
use std::time::Instant;

/// A search state: the pose and the last driving direction (0 before any driving).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Continuous pose.
    pub pose: Pose2,
    /// Last driving direction, +1, -1 or 0.
    pub direction: i8,
}

/// Everything one search needs; borrowed from the planner for one request.
pub struct HybridProblem<'a> {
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
    pub(crate) started: Instant,
    /// The finishing segments found by `try_finish`.
    pub(crate) tail: Vec<Segment>,
    /// Analytic shots tried (for statistics).
    pub(crate) shots: usize,
}

impl HybridProblem<'_> {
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
        // Pivoting lets a tracked vehicle beat the curve: the cheaper of the two.
        let pivot = self.costs().pivot_per_radian;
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

    fn shot_allowed(&self, segs: &[Segment]) -> bool {
        segs.iter().all(|s| self.checker.motion_free(&s.motion()))
    }

    fn clearance_cost(&self, end: Pose2, length: f64) -> f64 {
        let c = self.costs();
        if c.clearance_weight <= 0.0 {
            return 0.0;
        }
        let clearance = self.checker.pose_clearance(end);
        length * c.clearance_weight * (1.0 - clearance / c.clearance_range).max(0.0)
    }
}

impl SearchProblem for HybridProblem<'_> {
    type State = State;
    type Action = u16;

    fn key(&self, s: &State) -> u64 {
        let ix = fast_floor((s.pose.x - self.origin.x) / self.cell) as i64;
        let iy = fast_floor((s.pose.y - self.origin.y) / self.cell) as i64;
        let bins = self.yaw_bins as i64;
        let iyaw = ((s.pose.yaw.rem_euclid(TAU) / TAU * bins as f64).round() as i64) % bins;
        ((ix as u64 & 0x1f_ffff) << 42) | ((iy as u64 & 0x1f_ffff) << 21) | (iyaw as u64)
    }

    fn heuristic(&mut self, s: &State) -> f64 {
        let planar = self.distance.distance(s.pose.position());
        if !planar.is_finite() {
            return f64::INFINITY;
        }
        planar.max(self.curve_heuristic(s.pose))
    }

    fn successors(&mut self, s: &State, out: &mut Vec<(State, u16, f64)>) {
        let costs = *self.costs();
        for (i, p) in self.primitives.primitives.iter().enumerate() {
            if p.is_pivot() {
                if !self.checker.pivot_free(s.pose, p.pivot) {
                    continue;
                }
                let pose = Pose2::new(s.pose.x, s.pose.y, wrap_angle(s.pose.yaw + p.pivot));
                let cost = costs.pivot_per_radian * p.pivot.abs();
                out.push((
                    State {
                        pose,
                        direction: s.direction,
                    },
                    i as u16,
                    cost,
                ));
                continue;
            }
            let signed = f64::from(p.direction) * p.length;
            let end = advance(s.pose, p.curvature, signed);
            if !self.checker.in_bounds(end.position())
                || !self.checker.arc_free(s.pose, p.curvature, signed)
            {
                continue;
            }
            let mut cost = if p.direction < 0 {
                costs.reverse_multiplier * p.length
            } else {
                p.length
            };
            if s.direction != 0 && s.direction != p.direction {
                cost += costs.cusp_penalty;
            }
            cost += self.clearance_cost(end, p.length);
            out.push((
                State {
                    pose: end,
                    direction: p.direction,
                },
                i as u16,
                cost,
            ));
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
        if !(near || expansion % interval == 0) {
            return false;
        }
        self.shots += 1;

        let cands = candidates(
            s.pose,
            self.request.goal,
            self.radius,
            self.request.mode,
            self.costs(),
            self.yaw_free(),
        );
        // Re-cost with the direction we arrive in; try the cheapest few.
        let mut costed: Vec<(f64, Vec<Segment>)> = cands
            .into_iter()
            .map(|(_, segs)| (cost_of(&segs, self.costs(), s.direction), segs))
            .collect();
        costed.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, segs) in costed.into_iter().take(if near { 6 } else { 3 }) {
            if self.shot_allowed(&segs) {
                self.tail = segs;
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
        if expansions % 64 == 0 {
            if let Some(progress) = &self.request.progress {
                progress.store(expansions as u64, Ordering::Relaxed);
            }
        }
        if expansions >= self.request.max_expansions
            || (expansions % 64 == 0 && self.started.elapsed() > self.request.time_budget)
        {
            return Some(Stop::Budget);
        }
        None
    }
}

//! Plans that begin in motion: which lead-ins are free, and which the search starts from.

use super::passes::Searched;
use super::{aim_search, Planner};
use crate::geometry::Pose2;
use crate::map::{CollisionChecker, MapHandle};
use crate::path::MotionState;
use crate::plan::budget::Budget;
use crate::plan::error::{PlanError, RequestError};
use crate::plan::lead_in::{candidates, LeadIn};
use crate::plan::obstacle_heuristic::LazyDistance;
use crate::plan::postprocess::assign_commands;
use crate::plan::request::PlanRequest;
use crate::plan::segment::Segment;
use crate::plan::tuning::TUNING;

/// Spacing of the poses that measure how far a blocked lead-in stays free (m).
const FREE_STEP: f64 = 0.02;

impl Planner {
    /// Refuses a start state the wheels cannot drive: a curvature and speed whose wheel
    /// speeds (by the turning model's inverse) pass their limit. Rest always passes.
    pub fn check_start_state(&self, state: MotionState) -> Result<(), RequestError> {
        if !state.is_moving() {
            return Ok(());
        }
        let drivable = self
            .model
            .command(state.curvature, state.speed)
            .is_ok_and(|c| c.max_wheel_speed() <= self.model.max_wheel_speed() * (1.0 + 1e-9));
        if drivable {
            return Ok(());
        }
        Err(RequestError::StartState {
            speed: state.speed,
            curvature: state.curvature,
            reason: "the wheels cannot drive that curvature at that speed",
        })
    }

    /// The lead-ins from the request's moving start that the real footprint can drive, in
    /// the candidates' order, with their sprocket commands; `CannotStop` when none is free.
    pub(super) fn free_lead_ins(
        &self,
        exact: &CollisionChecker,
        request: &PlanRequest,
    ) -> Result<Vec<LeadIn>, PlanError> {
        let state = request.start_state;
        self.check_start_state(state)?;
        let internal = |e: crate::model::ModelError| PlanError::Internal(e.into());
        let all = candidates(&self.model, self.max_wheel_accel, request.start, state)
            .map_err(internal)?;
        let (free, blocked): (Vec<LeadIn>, Vec<LeadIn>) = all.into_iter().partition(|l| {
            l.segments
                .iter()
                .all(|s| exact.motion_free(s.start, &s.shape))
        });
        if free.is_empty() {
            let stopping_distance = blocked
                .iter()
                .map(LeadIn::length)
                .fold(f64::INFINITY, f64::min);
            let (best, free_distance) = blocked
                .into_iter()
                .map(|l| {
                    let d = free_length(exact, &l.segments);
                    (l, d)
                })
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map_or((Vec::new(), 0.0), |(l, d)| (l.segments, d));
            // The stopping path ends where the vehicle could stop, without the slack the
            // search's start is given.
            let mut stopping = best;
            if let Some(last) = stopping.last_mut() {
                let length = last.length() - TUNING.lead_in_slack;
                if length > TUNING.min_piece {
                    *last = Segment::transition(
                        last.start,
                        length,
                        last.curvature(),
                        last.curvature_end(),
                        last.direction(),
                    );
                }
            }
            assign_commands(&mut stopping, &self.model).map_err(internal)?;
            return Err(PlanError::CannotStop {
                speed: state.speed,
                stopping_distance,
                free_distance,
                stopping,
            });
        }
        free.into_iter()
            .map(|mut l| {
                assign_commands(&mut l.segments, &self.model).map_err(internal)?;
                Ok(l)
            })
            .collect()
    }

    /// Orders `leads` by their length plus the 2D goal distance from their end (m), cheapest
    /// first: the field is what the search's heuristic reads.
    pub(super) fn rank_lead_ins(
        &self,
        map: &MapHandle,
        distance: &mut LazyDistance,
        leads: &mut [LeadIn],
        budget: &Budget,
    ) {
        let mut keyed: Vec<(f64, usize)> = leads
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let end = l.end().position();
                distance.begin(map, end, budget.deadline());
                (l.length() + distance.distance(end), i)
            })
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let order: Vec<LeadIn> = keyed.iter().map(|&(_, i)| leads[i].clone()).collect();
        leads.clone_from_slice(&order);
    }
}

/// What a search after a lead-in gives: its outcome, the lead-in it started after (`None` at
/// rest) and the request it searched.
type AfterLeadIn = (Result<Searched, PlanError>, Option<LeadIn>, PlanRequest);

impl Planner {
    /// Searches from the end of each lead-in in `leads` (ranked), the next only when the
    /// search proves there is no path from the one before; from `request.start` when there
    /// are none (a start at rest).
    pub(super) fn search_after_lead_ins(
        &self,
        map: &MapHandle,
        checker: &CollisionChecker,
        distance: &mut LazyDistance,
        request: &PlanRequest,
        leads: Vec<LeadIn>,
        budget: &Budget,
    ) -> AfterLeadIn {
        let mut attempts: Vec<Option<LeadIn>> = if leads.is_empty() {
            vec![None]
        } else {
            leads.into_iter().map(Some).collect()
        };
        attempts.reverse();
        loop {
            let attempt = attempts.pop().flatten();
            let next = match &attempt {
                Some(l) => request.clone().starting_at(
                    l.end(),
                    MotionState {
                        speed: request.start_state.speed,
                        curvature: l.target,
                    },
                ),
                None => request.clone(),
            };
            let deadline = aim_search(map, distance, &next, budget);
            let searched = self.search(checker, distance, &next, budget, deadline);
            let proven = matches!(searched, Err(PlanError::NoValidPath { .. }));
            if !proven || attempts.is_empty() {
                return (searched, attempt, next);
            }
        }
    }
}

/// How far along `segments` (m) the footprint stays free, in steps of [`FREE_STEP`].
fn free_length(checker: &CollisionChecker, segments: &[Segment]) -> f64 {
    let mut travelled = 0.0;
    for s in segments {
        let length = s.length();
        let steps = (length / FREE_STEP).ceil().max(1.0) as usize;
        for k in 1..=steps {
            let at = length * k as f64 / steps as f64;
            let pose: Pose2 = s.shape.pose_at(s.start, at);
            if !checker.pose_free(pose) {
                return travelled + length * (k - 1) as f64 / steps as f64;
            }
        }
        travelled += length;
    }
    travelled
}

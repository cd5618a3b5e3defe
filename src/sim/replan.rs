//! Closed loop with replanning: disc obstacles that appear while the robot drives, and new
//! plans from the state the robot will be in when they arrive.
//!
//! At `rate_hz` the simulation checks whether the rest of the trajectory it follows passes
//! through an obstacle seen so far (the reference's footprint against every disc, every
//! 5 cm of travel), or ends short of the goal (a stopping path). If it does, it asks the replanner for a plan from the trajectory's state
//! at `now + latency`, where `latency` is the longest planning time measured so far (at least
//! [`ReplanConfig::min_latency`]), and measures how long the replanner takes. A plan that
//! took longer than the latency it was made for is late and dropped (the next check asks
//! again with the longer latency); one in time is spliced in at its instant: from then on the
//! controller tracks the new trajectory from its `t = 0`. The replanner is the caller's (the
//! command line plans with the same planner and profile as the first plan), so this module
//! needs nothing of `plan`.

use super::metrics::Recorder;
use super::{bad, build_plant, controller_for, measure, Noise, SimConfig, SimError, SimReport};
use crate::geometry::{Point2, Pose2};
use crate::map::{CollisionChecker, Footprint};
use crate::model::Vehicle;
use crate::path::MotionState;
use crate::profile::Trajectory;
use serde::Serialize;
use std::time::Instant;

/// A disc obstacle that appears at time `at` (s) and stays.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AppearingDisc {
    /// When it appears (s of simulated time).
    pub at: f64,
    /// Its centre (m, world frame).
    pub centre: Point2,
    /// Its radius (m, > 0).
    pub radius: f64,
}

/// Points on the outline of each disc, at most 5 cm apart, and its centre (m, world frame):
/// how a planner that avoids sensor points sees the discs.
pub fn outline_points(discs: &[AppearingDisc]) -> Vec<Point2> {
    let mut out = Vec::new();
    for d in discs {
        let n = ((std::f64::consts::TAU * d.radius / 0.05).ceil() as usize).max(8);
        out.push(d.centre);
        out.extend((0..n).map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            Point2::new(
                d.centre.x + d.radius * a.cos(),
                d.centre.y + d.radius * a.sin(),
            )
        }));
    }
    out
}

/// What the simulation asks its replanner: a plan from `pose` in `motion`, avoiding `discs`.
#[derive(Debug, Clone, Copy)]
pub struct ReplanQuery<'a> {
    /// Where the robot will be, on its current path, with the path heading.
    pub pose: Pose2,
    /// How it will move there.
    pub motion: MotionState,
    /// The obstacles seen so far.
    pub discs: &'a [AppearingDisc],
}

/// Replanning settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplanConfig {
    /// How often the trajectory is checked against the obstacles seen (Hz, > 0).
    pub rate_hz: f64,
    /// The obstacles and when they appear.
    pub discs: Vec<AppearingDisc>,
    /// The least latency a replan is made for (s, > 0).
    pub min_latency: f64,
    /// The goal, and how close to it the robot must come to rest to have reached it (m).
    pub goal: (Point2, f64),
}

/// What replanning did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplanReport {
    /// Replans asked for.
    pub replans: usize,
    /// Of which spliced in.
    pub spliced: usize,
    /// Of which too late for the latency they were made for, or failed.
    pub dropped: usize,
    /// Longest replan (ms, wall clock).
    pub replan_ms_max: f64,
    /// The robot's lowest speed in the 3 s after the first obstacle appears (m/s), when one
    /// appears while the simulation runs.
    pub min_speed_after_obstacle_mps: Option<f64>,
    /// True when the robot comes to rest within the goal's distance of the goal.
    pub reached_goal: bool,
    /// False when the footprint ever met a disc after it appeared.
    pub clear_of_obstacles: bool,
    /// The first replanner error, if any.
    pub first_error: Option<String>,
}

/// Spacing of the poses that check a trajectory against the discs (m of travel at the
/// vehicle's top speed, s otherwise).
const CHECK_STEP: f64 = 0.05;

/// True when the footprint at `pose` meets a disc.
fn meets(pose: Pose2, footprint: &Footprint, discs: &[AppearingDisc]) -> bool {
    discs
        .iter()
        .any(|d| footprint.distance_to(pose, d.centre) <= d.radius)
}

/// True when the reference footprint along `trajectory` from `from` (s) meets a disc.
fn blocked(
    trajectory: &Trajectory,
    from: f64,
    footprint: &Footprint,
    discs: &[AppearingDisc],
) -> bool {
    let mut t = from.max(0.0);
    loop {
        let r = trajectory.reference(t);
        if meets(r.pose, footprint, discs) {
            return true;
        }
        if t >= trajectory.duration() {
            return false;
        }
        // A step of CHECK_STEP at the speed there, at least a millisecond.
        let speed = r.v.abs().max(0.05);
        t = (t + (CHECK_STEP / speed).clamp(1e-3, 0.5)).min(trajectory.duration());
    }
}

impl ReplanConfig {
    /// Checks every field, naming the first bad one.
    fn validate(&self) -> Result<(), SimError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 1000.0) {
            return bad("replan_hz", self.rate_hz, "must be in (0, 1000] Hz");
        }
        if !(self.min_latency.is_finite() && self.min_latency > 0.0) {
            return bad("min_latency", self.min_latency, "must be positive (s)");
        }
        for d in &self.discs {
            let timed = d.at.is_finite() && d.at >= 0.0;
            let sized = d.radius.is_finite() && d.radius > 0.0;
            if !(timed && sized && d.centre.x.is_finite() && d.centre.y.is_finite()) {
                return bad(
                    "obstacle",
                    d.radius,
                    "needs a time >= 0 s, a finite centre and a radius > 0 m",
                );
            }
        }
        Ok(())
    }
}

/// The trajectory being followed, the replan waiting to be spliced in, and what replanning
/// did so far.
struct Follower<'a> {
    replan: &'a ReplanConfig,
    footprint: Footprint,
    trajectory: Trajectory,
    /// Simulated time of the trajectory's `t = 0` (s).
    t0: f64,
    pending: Option<(f64, Trajectory)>,
    latency: f64,
    next_check: f64,
    report: ReplanReport,
}

impl Follower<'_> {
    /// Splices the pending plan in when its instant has come; true when it did.
    fn splice(&mut self, t: f64) -> bool {
        match self.pending.take() {
            Some((at, next)) if t + 1e-9 >= at => {
                (self.trajectory, self.t0) = (next, at);
                self.report.spliced += 1;
                true
            }
            other => {
                self.pending = other;
                false
            }
        }
    }

    /// At the check rate: replans when the trajectory meets a disc in `seen` or ends short of
    /// the goal.
    fn check(
        &mut self,
        t: f64,
        seen: &[AppearingDisc],
        replanner: &mut dyn FnMut(&ReplanQuery) -> Result<Trajectory, String>,
    ) {
        if t + 1e-9 < self.next_check {
            return;
        }
        self.next_check += 1.0 / self.replan.rate_hz;
        let at = t + self.latency;
        let (goal, reach) = self.replan.goal;
        // A trajectory that ends short of the goal is a stopping path: plan on from it.
        let short = self.trajectory.path().end().position().distance(goal) > reach;
        if self.pending.is_some()
            || seen.is_empty()
            || !(short || blocked(&self.trajectory, at - self.t0, &self.footprint, seen))
        {
            return;
        }
        let state = self.trajectory.state_at(at - self.t0);
        let query = ReplanQuery {
            pose: state.pose,
            motion: state.motion,
            discs: seen,
        };
        let began = Instant::now();
        let answer = replanner(&query);
        let took = began.elapsed().as_secs_f64();
        let report = &mut self.report;
        report.replans += 1;
        report.replan_ms_max = report.replan_ms_max.max(1e3 * took);
        match answer {
            Ok(next) if took <= self.latency => self.pending = Some((at, next)),
            Ok(_) => {
                report.dropped += 1;
                self.latency = 1.5 * took;
            }
            Err(e) => {
                report.dropped += 1;
                report.first_error.get_or_insert(e);
            }
        }
    }
}

/// Runs the controller along `first` on the plant of `vehicle` (as [`super::simulate`]),
/// replanning through `replanner` when an obstacle of `replan` blocks the way.
pub fn simulate_replanning(
    first: Trajectory,
    vehicle: &Vehicle,
    collision: Option<&CollisionChecker>,
    config: &SimConfig,
    replan: &ReplanConfig,
    replanner: &mut dyn FnMut(&ReplanQuery) -> Result<Trajectory, String>,
) -> Result<(SimReport, ReplanReport), SimError> {
    config.validate()?;
    replan.validate()?;
    let mut controller = controller_for(&first, vehicle, config)?;
    let p = &config.perturbations;
    let start = p.start_pose(first.reference(0.0).pose);
    let sprockets = first.sprockets(0.0)?;
    let mut plant = build_plant(vehicle, p, config.sprocket_lag, start, sprockets);
    let mut noise = Noise::new(config.seed);
    let mut rec = Recorder::new(&first, collision, config.record);
    let mut follow = Follower {
        replan,
        footprint: Footprint::from_vehicle(vehicle)?,
        trajectory: first,
        t0: 0.0,
        pending: None,
        latency: replan.min_latency,
        next_check: 0.0,
        report: ReplanReport {
            replans: 0,
            spliced: 0,
            dropped: 0,
            replan_ms_max: 0.0,
            min_speed_after_obstacle_mps: None,
            reached_goal: false,
            clear_of_obstacles: true,
            first_error: None,
        },
    };
    let first_seen = replan
        .discs
        .iter()
        .map(|d| d.at)
        .fold(f64::INFINITY, f64::min);
    let mut previous = plant.state;
    let mut seen: Vec<AppearingDisc> = Vec::new();
    for k in 0usize.. {
        let t = k as f64 * config.dt;
        if t > follow.t0 + follow.trajectory.duration() + config.settle + 1e-9 {
            break;
        }
        if follow.splice(t) {
            rec.follow(&follow.trajectory);
        }
        // The discs seen so far, collected again only when one more has appeared.
        if replan.discs.iter().filter(|d| d.at <= t).count() != seen.len() {
            seen = replan.discs.iter().copied().filter(|d| d.at <= t).collect();
        }
        follow.check(t, &seen, replanner);
        let r = follow.trajectory.reference(t - follow.t0);
        let s = plant.state;
        let cmd = controller.step(&r, measure(&s, p.noise, &mut noise), config.dt)?;
        rec.record(t, &r, &s, cmd.sprockets, cmd.saturated);
        let report = &mut follow.report;
        if meets(Pose2::new(s.x, s.y, s.yaw), &follow.footprint, &seen) {
            report.clear_of_obstacles = false;
        }
        if k > 0 && (first_seen..=first_seen + 3.0).contains(&t) {
            let speed = (s.x - previous.x).hypot(s.y - previous.y) / config.dt;
            let low = report
                .min_speed_after_obstacle_mps
                .map_or(speed, |m| m.min(speed));
            report.min_speed_after_obstacle_mps = Some(low);
        }
        previous = s;
        plant.step(cmd.sprockets, config.dt);
    }
    let rest = plant.state;
    let mut report = follow.report;
    report.reached_goal = Point2::new(rest.x, rest.y).distance(replan.goal.0) <= replan.goal.1;
    Ok((rec.finish(plant.failures), report))
}

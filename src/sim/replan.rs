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
use super::{build_plant, Noise, SimConfig, SimError, SimReport};
use crate::control::Controller;
use crate::geometry::{Point2, Pose2};
use crate::map::CollisionChecker;
use crate::model::Vehicle;
use crate::path::MotionState;
use crate::profile::Trajectory;
use serde::Serialize;
use std::sync::Arc;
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

/// Smallest distance (m) from `p` to the footprint rectangle `length` x `width` centred at
/// `pose` (0 inside).
fn rectangle_distance(pose: Pose2, length: f64, width: f64, p: Point2) -> f64 {
    let (dx, dy) = (p.x - pose.x, p.y - pose.y);
    let (c, s) = (pose.yaw.cos(), pose.yaw.sin());
    let (bx, by) = (c * dx + s * dy, -s * dx + c * dy);
    let ox = (bx.abs() - 0.5 * length).max(0.0);
    let oy = (by.abs() - 0.5 * width).max(0.0);
    ox.hypot(oy)
}

/// True when the footprint at `pose` meets a disc.
fn meets(pose: Pose2, footprint: (f64, f64), discs: &[AppearingDisc]) -> bool {
    discs
        .iter()
        .any(|d| rectangle_distance(pose, footprint.0, footprint.1, d.centre) <= d.radius)
}

/// True when the reference footprint along `trajectory` from `from` (s) meets a disc.
fn blocked(
    trajectory: &Trajectory,
    from: f64,
    footprint: (f64, f64),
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
    let bad = |field, value: f64, reason| SimError::InvalidConfig {
        field,
        value,
        reason,
    };
    if !(replan.rate_hz.is_finite() && replan.rate_hz > 0.0 && replan.rate_hz <= 1000.0) {
        return Err(bad("replan_hz", replan.rate_hz, "must be in (0, 1000] Hz"));
    }
    if !(replan.min_latency.is_finite() && replan.min_latency > 0.0) {
        return Err(bad(
            "min_latency",
            replan.min_latency,
            "must be positive (s)",
        ));
    }
    for d in &replan.discs {
        let timed = d.at.is_finite() && d.at >= 0.0;
        let sized = d.radius.is_finite() && d.radius > 0.0;
        if !(timed && sized && d.centre.x.is_finite() && d.centre.y.is_finite()) {
            return Err(bad(
                "obstacle",
                d.radius,
                "needs a time >= 0 s, a finite centre and a radius > 0 m",
            ));
        }
    }
    let footprint = (vehicle.footprint_length, vehicle.footprint_width);
    let mut controller = Controller::new(
        Arc::new(first.model().clone()),
        config.gains,
        config.variant,
        vehicle.max_sprocket_speed,
    )?;
    let p = &config.perturbations;
    let mut plant = build_plant(
        vehicle,
        p,
        config.sprocket_lag,
        p.start_pose(first.path().start()),
    );
    let mut noise = Noise::new(config.seed);
    let mut rec = Recorder::new(&first, collision, config.record);
    let mut report = ReplanReport {
        replans: 0,
        spliced: 0,
        dropped: 0,
        replan_ms_max: 0.0,
        min_speed_after_obstacle_mps: None,
        reached_goal: false,
        clear_of_obstacles: true,
        first_error: None,
    };
    let first_seen = replan
        .discs
        .iter()
        .map(|d| d.at)
        .fold(f64::INFINITY, f64::min);
    let (mut trajectory, mut t0) = (first, 0.0);
    let mut pending: Option<(f64, Trajectory)> = None;
    let mut latency = replan.min_latency;
    let period = 1.0 / replan.rate_hz;
    let mut next_check = 0.0;
    let mut end = trajectory.duration() + config.settle;
    let mut previous = plant.state;
    let mut k = 0usize;
    loop {
        let t = k as f64 * config.dt;
        if t > end + 1e-9 {
            break;
        }
        if pending.as_ref().is_some_and(|(at, _)| t + 1e-9 >= *at) {
            if let Some((at, next)) = pending.take() {
                (trajectory, t0) = (next, at);
                rec.follow(&trajectory);
                end = t0 + trajectory.duration() + config.settle;
                report.spliced += 1;
            }
        }
        let seen: Vec<AppearingDisc> = replan.discs.iter().copied().filter(|d| d.at <= t).collect();
        if t + 1e-9 >= next_check {
            next_check += period;
            let at = t + latency;
            // A trajectory that ends short of the goal is a stopping path: plan on from it.
            let short = trajectory.path().end().position().distance(replan.goal.0) > replan.goal.1;
            if pending.is_none()
                && !seen.is_empty()
                && (short || blocked(&trajectory, at - t0, footprint, &seen))
            {
                let state = trajectory.state_at(at - t0);
                let query = ReplanQuery {
                    pose: state.pose,
                    motion: state.motion,
                    discs: &seen,
                };
                let began = Instant::now();
                let answer = replanner(&query);
                let took = began.elapsed().as_secs_f64();
                report.replans += 1;
                report.replan_ms_max = report.replan_ms_max.max(1e3 * took);
                match answer {
                    Ok(next) if took <= latency => pending = Some((at, next)),
                    Ok(_) => {
                        report.dropped += 1;
                        latency = 1.5 * took;
                    }
                    Err(e) => {
                        report.dropped += 1;
                        report.first_error.get_or_insert(e);
                    }
                }
            }
        }
        let r = trajectory.reference(t - t0);
        let s = plant.state;
        let measured = Pose2::new(
            s.x + p.noise * noise.gaussian(),
            s.y + p.noise * noise.gaussian(),
            s.yaw + p.noise * noise.gaussian(),
        );
        let cmd = controller.step(&r, measured, config.dt)?;
        rec.record(t, &r, &s, cmd.sprockets, cmd.saturated);
        if meets(Pose2::new(s.x, s.y, s.yaw), footprint, &seen) {
            report.clear_of_obstacles = false;
        }
        if k > 0 && t >= first_seen && t <= first_seen + 3.0 {
            let speed = (s.x - previous.x).hypot(s.y - previous.y) / config.dt;
            let low = report
                .min_speed_after_obstacle_mps
                .map_or(speed, |m| m.min(speed));
            report.min_speed_after_obstacle_mps = Some(low);
        }
        previous = s;
        plant.step(cmd.sprockets, config.dt);
        k += 1;
    }
    let rest = plant.state;
    report.reached_goal = Point2::new(rest.x, rest.y).distance(replan.goal.0) <= replan.goal.1;
    Ok((rec.finish(plant.failures), report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_distance_is_zero_inside_and_euclidean_outside() {
        let pose = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        // Body x is world +y: the 0.8 m side runs along y.
        assert_eq!(
            rectangle_distance(pose, 0.8, 0.6, Point2::new(1.0, 2.3)),
            0.0
        );
        assert!((rectangle_distance(pose, 0.8, 0.6, Point2::new(1.0, 3.0)) - 0.6).abs() < 1e-12);
        assert!((rectangle_distance(pose, 0.8, 0.6, Point2::new(2.0, 2.0)) - 0.7).abs() < 1e-12);
        // Off a corner: (0.3, 0.4) beyond it is 0.5 away.
        let corner = Point2::new(1.0 + 0.3 + 0.3, 2.0 + 0.4 + 0.4);
        assert!((rectangle_distance(pose, 0.8, 0.6, corner) - 0.5).abs() < 1e-12);
    }
}

//! A safety monitor for the closed loop: it watches how much of the path's clearance the
//! tracking error uses, slows the reference down when the error grows, and stops the robot
//! and has it replanned from where it is when the error passes a limit.
//!
//! Every control step the monitor compares two lengths:
//! - the *displacement* `e = |p - p_r| + R_c |theta - theta_r|` of the measured pose from
//!   the reference pose, with `R_c` the footprint's circumscribed radius: no point of the
//!   footprint is farther than `e` from where it is on the reference, so the robot is free
//!   wherever the reference footprint grown by `e` is;
//! - the *room* at the reference pose: a lower bound of the footprint's clearance there
//!   ([`CollisionChecker::pose_clearance`]), read up to [`MonitorConfig::clearance_cap`] and
//!   taken as at least [`MonitorConfig::min_room`], so that where a path passes close to an
//!   obstacle (its ends, a door) measurement noise alone does not stop the robot.
//!
//! The share `u = e / room` is taken at the reference poses of the last
//! [`MonitorConfig::lag_window`] of reference time as well, and the smallest counts: a robot
//! behind its reference on the path is still where the plan has room for it (the adaptive
//! controller runs the geometric centre behind the reference on purpose, tracking the
//! estimated ICR instead).
//!
//! With that `u`: up to [`MonitorConfig::slow_share`] the reference runs at its
//! planned pace; beyond it the reference's time runs slower (time scaling `d tau / dt = s`,
//! `s` falling linearly to [`MonitorConfig::min_scale`] at [`MonitorConfig::stop_share`], and
//! changing at most [`MonitorConfig::scale_rate`] per second, so speeds and accelerations scale
//! with it); at [`MonitorConfig::stop_share`] the reference brakes to rest on its path at
//! [`MonitorConfig::stop_decel`], and once the robot is at rest it is replanned from its
//! measured pose (at most [`MonitorConfig::max_replans`] times). Slowing helps because the
//! tracking errors a model mismatch causes grow with speed; the stop bounds what slowing
//! cannot.
//!
//! Before the robot moves, the monitor also checks where it is: when the measured pose is
//! displaced from the trajectory's start (at rest) by more than
//! [`MonitorConfig::rejoin_displacement`], the trajectory is replanned from the measured pose
//! first (a *re-join*), rather than left to the controller, which can only correct a lateral
//! offset while the reference drives and overshoots it when the trajectory starts with a
//! pivot at the sprocket limit.

use super::metrics::Recorder;
use super::{bad, build_plant, controller_for, measure, Noise, SimConfig, SimError, SimReport};
use crate::geometry::{angle_diff, Pose2};
use crate::map::CollisionChecker;
use crate::model::Vehicle;
use crate::profile::{Reference, Trajectory};

/// Monitor settings (see the module docs). Defaults: slow from 40 % of the room, stop at
/// 80 %, down to a quarter of the planned pace at 0.5 per second, stops at 0.4 m/s², room
/// read up to 1 m and taken as at least 0.1 m, at most 5 replans, lag window 0.5 s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorConfig {
    /// Share of the room the displacement may use before the reference slows
    /// (dimensionless, `0 < slow_share < stop_share`).
    pub slow_share: f64,
    /// Share at which the robot stops and is replanned (dimensionless, `<= 1`).
    pub stop_share: f64,
    /// Slowest time scale while slowed (dimensionless, `0 < min_scale <= 1`).
    pub min_scale: f64,
    /// Largest change of the time scale per second while slowing or recovering (1/s, > 0).
    pub scale_rate: f64,
    /// Path deceleration of a stop (m/s², > 0).
    pub stop_decel: f64,
    /// Room is read up to this far (m, > 0): a displacement this small is never a worry.
    pub clearance_cap: f64,
    /// Room is taken as at least this (m, >= 0, below `clearance_cap`).
    pub min_room: f64,
    /// Most replans after stops (count).
    pub max_replans: usize,
    /// Displacement from the trajectory's start beyond which the robot is replanned from its
    /// measured pose before it moves (m, > 0; infinite turns the re-join off). Above the
    /// displacement pose noise gives (about 0.02 m at 0.01 m and 0.01 rad).
    pub rejoin_displacement: f64,
    /// How far back along the reference (s of reference time, finite, >= 0) the displacement
    /// may be measured from, sampled every [`LAG_SAMPLE`]: lagging on the path is not
    /// leaving it.
    pub lag_window: f64,
}

/// Spacing of the reference poses the lag window is sampled at (s of reference time).
pub const LAG_SAMPLE: f64 = 0.05;

impl Default for MonitorConfig {
    fn default() -> Self {
        Self {
            slow_share: 0.4,
            stop_share: 0.8,
            min_scale: 0.25,
            scale_rate: 0.5,
            stop_decel: 0.4,
            clearance_cap: 1.0,
            min_room: 0.1,
            max_replans: 5,
            rejoin_displacement: 0.05,
            lag_window: 0.5,
        }
    }
}

impl MonitorConfig {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.slow_share > 0.0 && self.slow_share < self.stop_share) {
            return bad("slow_share", self.slow_share, "must be in (0, stop_share)");
        }
        if self.stop_share > 1.0 {
            return bad("stop_share", self.stop_share, "must be at most 1");
        }
        if !(self.min_scale > 0.0 && self.min_scale <= 1.0) {
            return bad("min_scale", self.min_scale, "must be in (0, 1]");
        }
        for (field, value) in [
            ("scale_rate", self.scale_rate),
            ("stop_decel", self.stop_decel),
            ("clearance_cap", self.clearance_cap),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return bad(field, value, "must be finite and positive");
            }
        }
        if self.rejoin_displacement.is_nan() || self.rejoin_displacement <= 0.0 {
            return bad(
                "rejoin_displacement",
                self.rejoin_displacement,
                "must be positive (infinite turns the re-join off)",
            );
        }
        if !(self.lag_window.is_finite() && self.lag_window >= 0.0) {
            return bad(
                "lag_window",
                self.lag_window,
                "must be finite and non-negative",
            );
        }
        if !(self.min_room >= 0.0 && self.min_room < self.clearance_cap) {
            return bad("min_room", self.min_room, "must be in [0, clearance_cap)");
        }
        Ok(())
    }
}

/// What the monitor did in one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MonitorReport {
    /// Times the reference began to slow down (count).
    pub slowdowns: usize,
    /// Times the robot was stopped (count).
    pub stops: usize,
    /// Replans after stops that gave a trajectory (count).
    pub replans: usize,
    /// True when the robot started displaced and was replanned from its pose before moving.
    pub rejoined: bool,
    /// Share of the run's steps with the reference slowed or stopped (dimensionless).
    pub slowed_fraction: f64,
    /// Why the robot stayed stopped, when it did: the replanner's error, or the replan limit.
    pub gave_up: Option<String>,
}

/// A trajectory from the robot's measured pose, at rest, to the goal; `None` when the pose is
/// already at the goal (the robot then stays where it is, arrived).
pub type RestReplanner<'a> = dyn FnMut(Pose2) -> Result<Option<Trajectory>, String> + 'a;

/// Where the monitor is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// Following, perhaps slowed.
    Tracking,
    /// Braking the reference to rest.
    Stopping,
    /// At rest for good (no replan).
    Parked,
}

/// Sprocket speed (rad/s) under which the robot counts as at rest for a replan.
const AT_REST: f64 = 0.05;

/// Longest wait (s) for the robot to come to rest once the reference has: the replan
/// starts from where it is then.
const REST_WAIT: f64 = 2.0;

/// The longest run simulated (s), whatever the replans: a bound on the work.
const MAX_SIMULATED_S: f64 = 3600.0;

/// `r` with its time running at `scale` (changing at `rate` per second): speeds scale by
/// `scale`, accelerations by `scale²` plus `rate` times the speed.
fn scaled(r: Reference, scale: f64, rate: f64) -> Reference {
    Reference {
        v: scale * r.v,
        w: scale * r.w,
        dv: scale * scale * r.dv + rate * r.v,
        dw: scale * scale * r.dw + rate * r.w,
        ..r
    }
}

/// The monitor's state over one run: its mode, the reference's time scale and what it did.
struct Monitor<'a> {
    config: &'a MonitorConfig,
    /// Circumscribed radius of the footprint (m).
    radius: f64,
    mode: Mode,
    /// Time scale `s` of the reference (dimensionless) and its rate of change (1/s).
    scale: f64,
    rate: f64,
    /// True from a slowdown's start until the scale is back at 1.
    slowed: bool,
    /// Time at rest stopped, waiting to replan (s).
    waited: f64,
    /// Steps taken and steps slowed or stopped (counts).
    steps: usize,
    slowed_steps: usize,
    report: MonitorReport,
}

impl<'a> Monitor<'a> {
    fn new(config: &'a MonitorConfig, radius: f64) -> Self {
        Self {
            config,
            radius,
            mode: Mode::Tracking,
            scale: 1.0,
            rate: 0.0,
            slowed: false,
            waited: 0.0,
            steps: 0,
            slowed_steps: 0,
            report: MonitorReport::default(),
        }
    }

    /// The share of the room at the reference `r` that the displacement of `seen` uses.
    fn used(&self, checker: &CollisionChecker, r: &Reference, seen: Pose2) -> f64 {
        let displacement = seen.position().distance(r.pose.position())
            + self.radius * angle_diff(r.pose.yaw, seen.yaw).abs();
        let room = checker
            .pose_clearance(r.pose)
            .0
            .clamp(self.config.min_room, self.config.clearance_cap);
        if room > 0.0 {
            displacement / room
        } else {
            f64::INFINITY
        }
    }

    /// The smallest share over the reference `r` at `tau` on `followed` and the poses of the
    /// lag window behind it.
    fn lagged_use(
        &self,
        checker: &CollisionChecker,
        followed: &Trajectory,
        tau: f64,
        r: &Reference,
        seen: Pose2,
    ) -> f64 {
        let samples = (self.config.lag_window.min(tau) / LAG_SAMPLE).ceil() as usize;
        (1..=samples)
            .map(|k| (tau - k as f64 * LAG_SAMPLE).max(0.0))
            .map(|back| self.used(checker, &followed.reference(back), seen))
            .fold(self.used(checker, r, seen), f64::min)
    }

    /// One step's decision from the share `used`, whether the reference moves, and its
    /// planned path speed there (m/s): the time scale for the next step, or a stop.
    fn decide(&mut self, used: f64, moving: bool, pace: f64, dt: f64) {
        let c = self.config;
        let before = self.scale;
        match self.mode {
            Mode::Tracking if used >= c.stop_share && moving => {
                self.mode = Mode::Stopping;
                self.report.stops += 1;
            }
            Mode::Tracking => {
                let over = (used - c.slow_share) / (c.stop_share - c.slow_share);
                let target = 1.0 - (1.0 - c.min_scale) * over.clamp(0.0, 1.0);
                if target < 1.0 && !self.slowed {
                    self.report.slowdowns += 1;
                    self.slowed = true;
                }
                let step = c.scale_rate * dt;
                self.scale = target.clamp(self.scale - step, self.scale + step);
                if self.scale >= 1.0 {
                    self.slowed = false;
                }
            }
            Mode::Stopping | Mode::Parked => {
                self.scale = (self.scale - c.stop_decel / pace.abs().max(0.05) * dt).max(0.0);
            }
        }
        self.rate = (self.scale - before) / dt;
        self.steps += 1;
        self.slowed_steps += usize::from(self.scale < 1.0);
    }

    /// True when a stopped robot is to be replanned: the reference at rest, and the robot
    /// too or [`REST_WAIT`] later.
    fn replan_due(&mut self, at_rest: bool, dt: f64) -> bool {
        if !(self.mode == Mode::Stopping && self.scale == 0.0) {
            return false;
        }
        self.waited += dt;
        let due = at_rest || self.waited >= REST_WAIT;
        if due {
            self.waited = 0.0;
        }
        due
    }

    /// Asks `replanner` from `seen` unless the replan limit is reached; the new trajectory
    /// to follow, or `None` with the robot parked.
    fn replan(&mut self, replanner: &mut RestReplanner, seen: Pose2) -> Option<Trajectory> {
        if self.report.replans >= self.config.max_replans {
            self.report.gave_up = Some(format!("{} replans made", self.report.replans));
            self.mode = Mode::Parked;
            return None;
        }
        match replanner(seen) {
            Ok(None) => {
                self.mode = Mode::Parked;
                None
            }
            Ok(Some(next)) => {
                self.report.replans += 1;
                (self.scale, self.rate, self.mode, self.slowed) = (1.0, 0.0, Mode::Tracking, false);
                Some(next)
            }
            Err(e) => {
                self.report.gave_up = Some(e);
                self.mode = Mode::Parked;
                None
            }
        }
    }

    /// The trajectory replanned from `seen` when the robot, at rest before it starts, is
    /// displaced from `trajectory`'s start beyond the limit; `None` to follow `trajectory`
    /// (also when the replanner fails: the controller then closes the gap).
    fn rejoin(
        &mut self,
        trajectory: &Trajectory,
        seen: Pose2,
        replanner: &mut RestReplanner,
    ) -> Option<Trajectory> {
        let start = trajectory.reference(0.0);
        let at_rest = start.v == 0.0 && start.w == 0.0;
        let displacement = seen.position().distance(start.pose.position())
            + self.radius * angle_diff(start.pose.yaw, seen.yaw).abs();
        if !at_rest || displacement <= self.config.rejoin_displacement {
            return None;
        }
        let next = replanner(seen).ok()??;
        self.report.rejoined = true;
        Some(next)
    }

    fn finish(mut self) -> MonitorReport {
        self.report.slowed_fraction = self.slowed_steps as f64 / self.steps.max(1) as f64;
        self.report
    }
}

/// [`super::simulate`] with the safety monitor: the robot's footprint checked against
/// `checker`, stops replanned by `replanner`. Gives the run's figures (against the last
/// trajectory followed) and what the monitor did.
pub fn simulate_monitored(
    trajectory: &Trajectory,
    vehicle: &Vehicle,
    checker: &CollisionChecker,
    config: &SimConfig,
    monitor: &MonitorConfig,
    replanner: &mut RestReplanner,
) -> Result<(SimReport, MonitorReport), SimError> {
    config.validate()?;
    monitor.validate()?;
    let dt = config.dt;
    let mut controller = controller_for(trajectory, vehicle, config)?;
    let p = &config.perturbations;
    let start = p.start_pose(trajectory.reference(0.0).pose);
    let sprockets = trajectory.sprockets(0.0)?;
    let mut plant = build_plant(vehicle, p, config.sprocket_lag, start, sprockets);
    let mut noise = Noise::new(config.seed);
    let mut rec = Recorder::new(trajectory, Some(checker), config.record);
    let mut watch = Monitor::new(monitor, checker.footprint().circumscribed_radius());
    let mut followed = trajectory.clone();
    // The first step's measurement, drawn ahead (the noise source is cloned, so the run's
    // draws are the same with and without a re-join).
    let seen = measure(&plant.state, p.noise, &mut noise.clone());
    if let Some(next) = watch.rejoin(&followed, seen, replanner) {
        rec.follow(&next);
        followed = next;
    }
    let (mut tau, mut settled) = (0.0_f64, 0.0);
    let max_steps = (MAX_SIMULATED_S / dt).ceil() as usize;
    for step in 0..=max_steps {
        let t = step as f64 * dt;
        let planned = followed.reference(tau);
        let r = scaled(planned, watch.scale, watch.rate);
        let s = plant.state;
        let seen = measure(&s, p.noise, &mut noise);
        let moving = r.v != 0.0 || r.w != 0.0;
        let used = watch.lagged_use(checker, &followed, tau, &r, seen);
        watch.decide(used, moving, planned.v, dt);
        let cmd = controller.step(&r, seen, dt)?;
        rec.record(t, &r, &s, cmd.sprockets, cmd.saturated);
        let at_rest = s.left.abs().max(s.right.abs()) < AT_REST;
        if watch.replan_due(at_rest, dt) {
            if let Some(next) = watch.replan(replanner, seen) {
                rec.follow(&next);
                followed = next;
                // A new trajectory clears the integrals, not what was learned about the robot.
                controller.reset();
                tau = 0.0;
            }
        }
        tau = (tau + watch.scale * dt).min(followed.duration());
        if tau >= followed.duration() || watch.mode == Mode::Parked {
            settled += dt;
            if settled > config.settle {
                break;
            }
        } else {
            settled = 0.0;
        }
        plant.step(cmd.sprockets, dt);
    }
    Ok((rec.finish(plant.failures), watch.finish()))
}

//! What a simulation reports.
//!
//! - Cross-track error: distance from the simulated geometric centre to the planned path
//!   (its poses every 1 cm), searched within 1.5 m of travel around the reference's position
//!   along the path, so a loop of the path passing nearby does not count as "on the path".
//! - Heading error: `|theta_r - theta|` against the reference (which includes side slip).
//! - Final errors: against the path's end pose, at the end of the settle time.
//! - Saturation: the fraction of control steps whose sprocket command was scaled down.
//! - Collisions: the exact footprint check at every step (steps are at most 1 cm and 0.04 rad
//!   apart at the vehicle's limits, less than the footprint's cell-level resolution).

use super::plant::PlantState;
use crate::geometry::{angle_diff, Point2, Pose2};
use crate::map::CollisionChecker;
use crate::model::SprocketSpeeds;
use crate::path::PathSample;
use crate::profile::{Reference, Trajectory};
use serde::Serialize;

/// Search window for the nearest path point, in travel either side of the reference (m).
const WINDOW: f64 = 1.5;

/// One recorded step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimSample {
    /// Time (s).
    pub t: f64,
    /// Simulated geometric-centre pose (m, rad).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad).
    pub yaw: f64,
    /// Reference x (m).
    pub x_ref: f64,
    /// Reference y (m).
    pub y_ref: f64,
    /// Reference heading (rad).
    pub yaw_ref: f64,
    /// Actual left sprocket speed (rad/s).
    pub wl: f64,
    /// Actual right sprocket speed (rad/s).
    pub wr: f64,
    /// Commanded left sprocket speed (rad/s).
    pub cmd_l: f64,
    /// Commanded right sprocket speed (rad/s).
    pub cmd_r: f64,
    /// Distance to the planned path (m).
    pub cross_track: f64,
}

/// Summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimReport {
    /// Largest cross-track error (m).
    pub max_cross_track_m: f64,
    /// RMS cross-track error over all steps (m).
    pub rms_cross_track_m: f64,
    /// Largest cross-track error after the first 3 s (m).
    pub max_cross_track_after_3s_m: f64,
    /// Largest heading error against the reference (rad).
    pub max_heading_error_rad: f64,
    /// RMS heading error (rad).
    pub rms_heading_error_rad: f64,
    /// Distance from the final pose to the path's end (m).
    pub final_position_error_m: f64,
    /// Heading difference from the path's end (rad).
    pub final_heading_error_rad: f64,
    /// Fraction of steps with a saturated command.
    pub saturated_fraction: f64,
    /// True if every simulated footprint was free; `None` without a map.
    pub collision_free: Option<bool>,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Physics solves that failed (then the previous twist was held); 0 in every test.
    pub physics_failures: usize,
    /// Every step, if recording was asked for.
    #[serde(skip)]
    pub samples: Vec<SimSample>,
}

/// Accumulates a run.
pub(crate) struct Recorder<'a> {
    path: Vec<PathSample>,
    goal: Pose2,
    collision: Option<&'a CollisionChecker>,
    record: bool,
    samples: Vec<SimSample>,
    steps: usize,
    saturated: usize,
    sum_cross2: f64,
    sum_heading2: f64,
    max_cross: f64,
    max_cross_late: f64,
    max_heading: f64,
    collided: bool,
    last: (f64, PlantState),
}

impl<'a> Recorder<'a> {
    pub(crate) fn new(
        trajectory: &Trajectory,
        collision: Option<&'a CollisionChecker>,
        record: bool,
    ) -> Self {
        Self {
            path: trajectory.path().sample(0.01, 0.01),
            goal: trajectory.path().end(),
            collision,
            record,
            samples: Vec::new(),
            steps: 0,
            saturated: 0,
            sum_cross2: 0.0,
            sum_heading2: 0.0,
            max_cross: 0.0,
            max_cross_late: 0.0,
            max_heading: 0.0,
            collided: false,
            last: (0.0, PlantState::default()),
        }
    }

    /// Distance from `p` to the path near `travelled` (m along the path).
    /// Measures against `trajectory` from now on (a replan spliced in): its path for the
    /// cross-track error, its end for the final errors.
    pub(crate) fn follow(&mut self, trajectory: &Trajectory) {
        self.path = trajectory.path().sample(0.01, 0.01);
        self.goal = trajectory.path().end();
    }

    fn cross_track(&self, p: Point2, travelled: f64) -> f64 {
        let lo = self
            .path
            .partition_point(|s| s.travelled < travelled - WINDOW);
        let hi = self
            .path
            .partition_point(|s| s.travelled <= travelled + WINDOW);
        let lo = lo.min(self.path.len() - 1);
        self.path[lo..hi.max(lo + 1).min(self.path.len())]
            .iter()
            .map(|s| s.pose.position().distance(p))
            .fold(f64::INFINITY, f64::min)
    }

    pub(crate) fn record(
        &mut self,
        t: f64,
        r: &Reference,
        s: &PlantState,
        cmd: SprocketSpeeds,
        saturated: bool,
    ) {
        let pose = Pose2::new(s.x, s.y, s.yaw);
        let cross = self.cross_track(pose.position(), r.travelled);
        let heading = angle_diff(r.pose.yaw, s.yaw).abs();
        self.steps += 1;
        self.saturated += usize::from(saturated);
        self.sum_cross2 += cross * cross;
        self.sum_heading2 += heading * heading;
        self.max_cross = self.max_cross.max(cross);
        if t > 3.0 {
            self.max_cross_late = self.max_cross_late.max(cross);
        }
        self.max_heading = self.max_heading.max(heading);
        if let Some(c) = self.collision {
            if !self.collided && !c.pose_free(pose) {
                self.collided = true;
            }
        }
        self.last = (t, *s);
        if self.record {
            self.samples.push(SimSample {
                t,
                x: s.x,
                y: s.y,
                yaw: s.yaw,
                x_ref: r.pose.x,
                y_ref: r.pose.y,
                yaw_ref: r.pose.yaw,
                wl: s.left,
                wr: s.right,
                cmd_l: cmd.left,
                cmd_r: cmd.right,
                cross_track: cross,
            });
        }
    }

    pub(crate) fn finish(self, physics_failures: usize) -> SimReport {
        let n = self.steps.max(1) as f64;
        let (t, s) = self.last;
        SimReport {
            max_cross_track_m: self.max_cross,
            rms_cross_track_m: (self.sum_cross2 / n).sqrt(),
            max_cross_track_after_3s_m: self.max_cross_late,
            max_heading_error_rad: self.max_heading,
            rms_heading_error_rad: (self.sum_heading2 / n).sqrt(),
            final_position_error_m: Point2::new(s.x, s.y).distance(self.goal.position()),
            final_heading_error_rad: angle_diff(self.goal.yaw, s.yaw).abs(),
            saturated_fraction: self.saturated as f64 / n,
            collision_free: self.collision.map(|_| !self.collided),
            simulated_s: t,
            physics_failures,
            samples: self.samples,
        }
    }
}

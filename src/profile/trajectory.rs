//! The timed path, evaluated in closed form at any time.
//!
//! Between two TOPP grid points the path acceleration `a` is constant, so at `tau` into an
//! interval the arc length is `s_i + v_i tau + a tau² / 2` and the speed `v_i + a tau`; the
//! followed curvature is linear in `s` there. Pivots follow a trapezoidal yaw rate.
//!
//! The reference body heading is the path tangent corrected by the turning model's side-slip
//! angle at that curvature and speed, `yaw = psi + alpha` (MWD paper eq. 11: `alpha =
//! atan(R_x / R_y)`; fitted `alpha = c4 (w_r - w_l)²`, eq. 27). With body velocity
//! `(v_x, v_y)` the path speed is `|v|`, so the body forward speed is `v = dir |v| cos(alpha)`
//! and, since the tangent is `psi = yaw - alpha`, the yaw rate is
//! `w = dir kappa |v| + d(alpha)/dt`.
//!
//! `d(alpha)/dt` jumps wherever the time-optimal acceleration switches (`alpha` grows with
//! `v²`, so `d(alpha)/dt = 2 alpha a / v`), and following a jump in yaw rate would need a jump
//! in sprocket speed. The reference therefore uses the moving average of `alpha` over
//! `2 h = 1 s`, `alpha_bar(t) = (1/2h) int_{t-h}^{t+h} alpha`, whose derivative
//! `(alpha(t + h) - alpha(t - h)) / 2h` is bounded: the typical jump at the tightest arcs
//! (0.1 rad/s of yaw rate, 1.6 rad/s of sprocket difference) is spread over enough time to
//! fit mostly within the 10 % acceleration reserve, and the tangent still turns by exactly the
//! right total; the lag costs a few millimetres of lateral offset. The average is faded in
//! and out over `h` from each end of a drive by a smoothstep, so at rest (start, end, cusps,
//! pivots) the slip and its rate are zero: the reference heading is the planned pose and the
//! commands are exactly zero there, and they grow without a jump. A trajectory that starts in
//! motion already has its slip: there the average is not faded in, and the slip before `t = 0`
//! is taken as the first grid point's. `alpha` is computed once
//! per TOPP grid point and interpolated linearly in time (with its running integral), so a
//! reference costs a few binary searches.

use super::body_to_sprockets;
use super::stop::CHECK_EVERY;
use super::timing::{DriveRun, Piece, PivotRun};
use super::{ProfileError, Stop};
use crate::geometry::{wrap_angle, Pose2};
use crate::model::{ModelError, SprocketSpeeds, TurningModel};
use crate::path::{Direction, MotionState, Path};
use serde::Serialize;
use std::sync::Arc;

/// Path speeds below this (m/s) are rest in [`Trajectory::state_at`].
const STANDSTILL: f64 = 1e-6;

/// Half-width `h` of the side-slip moving average (s).
const SLIP_WINDOW: f64 = 0.5;

/// What a tracking controller needs at one instant (docs/profile-control.md: `x_r, y_r,
/// theta_r, v_r, w_r` and, for a dynamic layer, `v_r'`, `w_r'`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reference {
    /// Time from the trajectory start (s).
    pub t: f64,
    /// Reference body pose: position on the path (m) and body heading `theta_r` (rad).
    pub pose: Pose2,
    /// Body forward speed `v_r` (m/s, negative backing up).
    pub v: f64,
    /// Yaw rate `w_r` (rad/s, CCW positive).
    pub w: f64,
    /// `dv_r/dt` (m/s²).
    pub dv: f64,
    /// `dw_r/dt` (rad/s²).
    pub dw: f64,
    /// Signed curvature followed (1/m); 0 on a pivot.
    pub curvature: f64,
    /// Direction of travel; `None` on a pivot.
    pub direction: Option<Direction>,
    /// Index of the path segment.
    pub segment: usize,
    /// Distance travelled along the path from its start (m).
    pub travelled: f64,
    /// Side-slip angle between path tangent and reference heading (rad): the model's steady
    /// `alpha`, averaged over 1 s and faded to zero at rest (see the module notes).
    pub side_slip: f64,
}

/// The vehicle on its trajectory at one instant ([`Trajectory::state_at`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrajectoryState {
    /// Time from the trajectory start (s).
    pub t: f64,
    /// Pose on the path, with the path heading (m, m, rad).
    pub pose: Pose2,
    /// Signed speed along the path (m/s) and the curvature followed (1/m; 0 at rest).
    pub motion: MotionState,
    /// Index of the path segment.
    pub segment: usize,
    /// Distance travelled along the path from its start (m).
    pub travelled: f64,
}

/// Path kinematics at one instant, before side slip.
#[derive(Debug, Clone, Copy)]
struct Kinematics {
    pose: Pose2,
    speed: f64,
    accel: f64,
    kappa: f64,
    direction: Option<Direction>,
    segment: usize,
    travelled: f64,
    yaw_rate: f64,
    yaw_accel: f64,
}

/// A path with its time law.
#[derive(Debug, Clone)]
pub struct Trajectory {
    path: Path,
    pieces: Vec<Piece>,
    /// Start time of each piece (s).
    starts: Vec<f64>,
    /// Distance travelled before each piece (m).
    travelled: Vec<f64>,
    duration: f64,
    model: Arc<TurningModel>,
    slip: SlipTable,
}

/// Steady side slip `alpha(t)` over the whole trajectory: piecewise linear in time through
/// the TOPP grid points (zero at rest and on pivots), with its running integral.
#[derive(Debug, Clone, Default)]
struct SlipTable {
    /// Strictly increasing times (s).
    t: Vec<f64>,
    /// `alpha` at those times (rad).
    alpha: Vec<f64>,
    /// `int_0^t alpha` (rad s).
    integral: Vec<f64>,
}

impl SlipTable {
    fn build(pieces: &[Piece], starts: &[f64]) -> Self {
        let mut table = SlipTable::default();
        let mut push = |t: f64, a: f64| {
            if let Some(&last) = table.t.last() {
                if t <= last + 1e-12 {
                    return;
                }
                let n = table.t.len();
                let area = 0.5 * (table.alpha[n - 1] + a) * (t - last);
                table.integral.push(table.integral[n - 1] + area);
            } else {
                table.integral.push(0.0);
            }
            table.t.push(t);
            table.alpha.push(a);
        };
        for (piece, &t0) in pieces.iter().zip(starts) {
            match piece {
                Piece::Drive(run) => {
                    for (t, a) in run.t.iter().zip(&run.slip) {
                        push(t0 + t, *a);
                    }
                }
                Piece::Pivot(_) | Piece::Steer(_) => {
                    push(t0, 0.0);
                    push(t0 + piece.duration(), 0.0);
                }
            }
        }
        table
    }

    /// `(alpha, d alpha / dt, int_0^t alpha)` at `t`; before the table its first value (the
    /// slip the vehicle already has when the trajectory starts in motion, else zero), after
    /// it its last.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        if n < 2 {
            return (0.0, 0.0, 0.0);
        }
        if t <= self.t[0] {
            let a = self.alpha[0];
            return (a, 0.0, a * (t - self.t[0]));
        }
        if t >= self.t[n - 1] {
            let a = self.alpha[n - 1];
            return (a, 0.0, self.integral[n - 1] + a * (t - self.t[n - 1]));
        }
        let i = self.t.partition_point(|&x| x <= t) - 1;
        let dt = self.t[i + 1] - self.t[i];
        let slope = (self.alpha[i + 1] - self.alpha[i]) / dt;
        let tau = t - self.t[i];
        let a = self.alpha[i] + slope * tau;
        (a, slope, self.integral[i] + 0.5 * (self.alpha[i] + a) * tau)
    }
}

impl Trajectory {
    pub(crate) fn new(path: Path, pieces: Vec<Piece>, model: Arc<TurningModel>) -> Self {
        let (mut t, mut s) = (0.0, 0.0);
        let (mut starts, mut travelled) = (Vec::new(), Vec::new());
        for p in &pieces {
            starts.push(t);
            travelled.push(s);
            t += p.duration();
            if let Piece::Drive(r) = p {
                s += r.s.last().copied().unwrap_or(0.0);
            }
        }
        let slip = SlipTable::build(&pieces, &starts);
        Self {
            path,
            pieces,
            starts,
            travelled,
            duration: t,
            model,
            slip,
        }
    }

    /// Total time (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The path timed.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The turning model inverted.
    pub fn model(&self) -> &TurningModel {
        &self.model
    }

    /// Number of stops inside the path (cusps and pivots), excluding start and end.
    pub fn stops(&self) -> usize {
        // A tricycle's wheel turning at rest stands where a stop already is.
        self.pieces
            .iter()
            .filter(|p| !matches!(p, Piece::Steer(_)))
            .count()
            .saturating_sub(1)
    }

    /// The reference at time `t` (s), clamped to `[0, duration]`.
    pub fn reference(&self, t: f64) -> Reference {
        let t = t.clamp(0.0, self.duration);
        let k = self.kinematics(t);
        let (a0, d_alpha, dd_alpha) = self.side_slip(t);
        let dir = k.direction.map_or(0.0, Direction::sign);
        let cos = a0.cos();
        // At a piece's ends the vehicle stands (unless the trajectory starts in motion): no
        // speed and no yaw rate, not round-off.
        let i = self.starts.partition_point(|&s| s <= t).saturating_sub(1);
        let entered_moving =
            t <= self.starts[i] && matches!(&self.pieces[i], Piece::Drive(run) if run.u[0] > 0.0);
        let moving = (t > self.starts[i] && t < self.starts[i] + self.pieces[i].duration())
            || entered_moving;
        let (v, w) = if moving {
            (dir * k.speed * cos, k.yaw_rate + d_alpha)
        } else {
            (0.0, 0.0)
        };
        Reference {
            t,
            pose: Pose2::new(k.pose.x, k.pose.y, wrap_angle(k.pose.yaw + a0)),
            v,
            w,
            dv: dir * k.accel * cos,
            dw: k.yaw_accel + dd_alpha,
            curvature: k.kappa,
            direction: k.direction,
            segment: k.segment,
            travelled: k.travelled,
            side_slip: a0,
        }
    }

    /// Where the vehicle is and how it moves along the path at `t` (s, clamped to
    /// `[0, duration]`): what a replan from this trajectory at `t` starts from (see
    /// [`crate::plan::PlanRequest::start_state`]). The pose is on the path with the path
    /// heading (the body heading less the side slip).
    pub fn state_at(&self, t: f64) -> TrajectoryState {
        let t = t.clamp(0.0, self.duration);
        let k = self.kinematics(t);
        let dir = k.direction.map_or(0.0, Direction::sign);
        // Round-off at the end of a braking law is rest, not motion.
        let moving = k.speed > STANDSTILL;
        TrajectoryState {
            t,
            pose: k.pose,
            motion: MotionState {
                speed: if moving { dir * k.speed } else { 0.0 },
                curvature: if moving { k.kappa } else { 0.0 },
            },
            segment: k.segment,
            travelled: k.travelled,
        }
    }

    /// Feed-forward sprocket speeds at `t`: the inverse turning model of the reference's
    /// `(v, w)` (rad/s). Errors only if the model's numerical inverse fails.
    pub fn sprockets(&self, t: f64) -> Result<SprocketSpeeds, ModelError> {
        let r = self.reference(t);
        self.sprockets_of(&r)
    }

    /// Per piece, the largest feed-forward sprocket speed (rad/s) and the largest change of
    /// one between instants `step` (s) apart, per second (rad/s²), sampled from each piece's
    /// start; `(0, 0)` for a pivot, whose time law is exact. What [`crate::Profiler`] checks
    /// the side slip's rate against. Stops with an error at `stop`'s deadline or cancel flag
    /// (checked every few hundred instants).
    pub(crate) fn feed_forward_peaks(
        &self,
        step: f64,
        stop: &Stop,
    ) -> Result<Vec<(f64, f64)>, ProfileError> {
        self.pieces
            .iter()
            .zip(&self.starts)
            // Indexed as the timed pieces are: steering at rest is not one.
            .filter(|(piece, _)| !matches!(piece, Piece::Steer(_)))
            .map(|(piece, &t0)| {
                if !matches!(piece, Piece::Drive(_)) {
                    return Ok((0.0, 0.0));
                }
                let t1 = t0 + piece.duration();
                let n = ((t1 - t0) / step).ceil().max(1.0) as usize;
                let (mut speed, mut accel) = (0.0_f64, 0.0_f64);
                let mut prev: Option<(f64, SprocketSpeeds)> = None;
                for k in 0..=n {
                    if k % CHECK_EVERY == CHECK_EVERY - 1 {
                        stop.check("timing")?;
                    }
                    let t = (t0 + k as f64 * step).min(t1);
                    let Ok(s) = self.sprockets(t) else {
                        continue;
                    };
                    speed = speed.max(s.max_abs());
                    if let Some((tp, p)) = prev.filter(|(tp, _)| t - tp > 1e-9) {
                        let change = (s.left - p.left).abs().max((s.right - p.right).abs());
                        accel = accel.max(change / (t - tp));
                    }
                    prev = Some((t, s));
                }
                Ok((speed, accel))
            })
            .collect()
    }

    /// A tricycle's front wheel at `t` (s, clamped to `[0, duration]`): `(steering angle
    /// gamma (rad), steering rate (rad/s))`; `None` for a vehicle that does not steer. On a
    /// drive `gamma = atan(d kappa)` and its rate `d kappa' v / (1 + d² kappa²)`; on a pivot
    /// the wheel stands across the body; at rest between pieces it turns at the rate limit.
    pub fn steering(&self, t: f64) -> Option<(f64, f64)> {
        let (d, _) = self.model.steering_limit()?;
        let t = t.clamp(0.0, self.duration);
        let i = self.starts.partition_point(|&s| s <= t).saturating_sub(1);
        let tau = t - self.starts[i];
        Some(match &self.pieces[i] {
            Piece::Drive(run) => {
                let n = run.t.len();
                let j = run.t.partition_point(|&x| x <= tau).clamp(1, n - 1) - 1;
                let k = self.drive_kinematics(run, tau, 0.0);
                let dkappa = (run.kappa[j + 1] - run.kappa[j]) / (run.s[j + 1] - run.s[j]);
                let g = 1.0 + (d * k.kappa).powi(2);
                ((d * k.kappa).atan(), d * dkappa * k.speed / g)
            }
            Piece::Pivot(_) => (super::steer::PIVOT_STEERING, 0.0),
            Piece::Steer(s) => s.state(tau),
        })
    }

    /// Feed-forward sprocket speeds for a reference already evaluated (rad/s).
    pub fn sprockets_of(&self, r: &Reference) -> Result<SprocketSpeeds, ModelError> {
        body_to_sprockets(&self.model, r.v, r.w)
    }

    /// References every `period` seconds from 0, plus the end.
    pub fn sample(&self, period: f64) -> Vec<Reference> {
        sample_times(self.duration, period)
            .map(|t| self.reference(t))
            .collect()
    }

    /// The side slip the reference turns by at `t` and its first two time derivatives
    /// `(alpha_bar, d alpha_bar / dt, d² alpha_bar / dt²)`: the steady slip averaged over
    /// `t +- h` ([`SLIP_WINDOW`]), faded in and out over `h` from each end of the drive
    /// with a smoothstep `beta`, so at a rest instant (start, end, cusps, pivots) the slip,
    /// its rate and so the yaw-rate command are zero and the reference heading is the
    /// planned pose, with no jump in the commands as the drive starts.
    fn side_slip(&self, t: f64) -> (f64, f64, f64) {
        let i = self.starts.partition_point(|&s| s <= t).saturating_sub(1);
        if !matches!(self.pieces[i], Piece::Drive(_)) {
            return (0.0, 0.0, 0.0);
        }
        let (t0, t1) = (self.starts[i], self.starts[i] + self.pieces[i].duration());
        // A trajectory entered in motion already has its slip: no fade in at its start.
        let entered_moving =
            t0 <= 0.0 && matches!(&self.pieces[i], Piece::Drive(run) if run.u[0] > 0.0);
        if t >= t1 || (t <= t0 && !entered_moving) {
            return (0.0, 0.0, 0.0);
        }
        let h = SLIP_WINDOW;
        let (ahead, behind) = (self.slip.at(t + h), self.slip.at(t - h));
        let average = (ahead.2 - behind.2) / (2.0 * h);
        let rate = (ahead.0 - behind.0) / (2.0 * h);
        let rate_dot = (ahead.1 - behind.1) / (2.0 * h);
        // beta = s((t - t0) / h) s((t1 - t) / h) with s(x) = 3x² - 2x³ on [0, 1].
        let step = |x: f64| {
            let x = x.clamp(0.0, 1.0);
            (x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x), 6.0 - 12.0 * x)
        };
        let (s0, d0, dd0) = if entered_moving {
            (1.0, 0.0, 0.0)
        } else {
            step((t - t0) / h)
        };
        let (s1, d1, dd1) = step((t1 - t) / h);
        let inside = |x: f64| (0.0..1.0).contains(&x);
        let (d0, dd0) = if inside((t - t0) / h) && !entered_moving {
            (d0 / h, dd0 / (h * h))
        } else {
            (0.0, 0.0)
        };
        let (d1, dd1) = if inside((t1 - t) / h) {
            (-d1 / h, dd1 / (h * h))
        } else {
            (0.0, 0.0)
        };
        let beta = s0 * s1;
        let beta_dot = d0 * s1 + s0 * d1;
        let beta_ddot = dd0 * s1 + 2.0 * d0 * d1 + s0 * dd1;
        (
            beta * average,
            beta_dot * average + beta * rate,
            beta_ddot * average + 2.0 * beta_dot * rate + beta * rate_dot,
        )
    }

    fn kinematics(&self, t: f64) -> Kinematics {
        let i = self.starts.partition_point(|&s| s <= t).saturating_sub(1);
        let tau = t - self.starts[i];
        match &self.pieces[i] {
            Piece::Drive(run) => self.drive_kinematics(run, tau, self.travelled[i]),
            Piece::Pivot(p) => self.pivot_kinematics(p, tau, self.travelled[i]),
            Piece::Steer(s) => self.rest_at(s.segment, self.travelled[i]),
        }
    }

    fn drive_kinematics(&self, run: &DriveRun, tau: f64, before: f64) -> Kinematics {
        let n = run.t.len();
        let i = run.t.partition_point(|&x| x <= tau).clamp(1, n - 1) - 1;
        let ds = run.s[i + 1] - run.s[i];
        let (v0, v1) = (run.u[i].sqrt(), run.u[i + 1].sqrt());
        let a = (run.u[i + 1] - run.u[i]) / (2.0 * ds);
        let dt = (tau - run.t[i]).clamp(0.0, run.t[i + 1] - run.t[i]);
        let speed = (v0 + a * dt).clamp(v0.min(v1), v0.max(v1));
        let s = (run.s[i] + v0 * dt + 0.5 * a * dt * dt).clamp(run.s[i], run.s[i + 1]);
        let dkappa = (run.kappa[i + 1] - run.kappa[i]) / ds;
        let kappa = run.kappa[i] + dkappa * (s - run.s[i]);
        let j = run
            .offsets
            .partition_point(|&o| o <= s)
            .clamp(1, run.offsets.len())
            - 1;
        let segment = run.segments[j];
        let seg = &self.path.segments()[segment];
        let pose = seg.pose_at((s - run.offsets[j]).min(seg.shape.extent()));
        let dir = run.direction.sign();
        Kinematics {
            pose,
            speed,
            accel: a,
            kappa,
            direction: Some(run.direction),
            segment,
            travelled: before + s,
            yaw_rate: dir * kappa * speed,
            yaw_accel: dir * (dkappa * speed * speed + kappa * a),
        }
    }

    /// Standing at the start of path segment `segment`.
    fn rest_at(&self, segment: usize, before: f64) -> Kinematics {
        Kinematics {
            pose: self.path.segments()[segment].start,
            speed: 0.0,
            accel: 0.0,
            kappa: 0.0,
            direction: None,
            segment,
            travelled: before,
            yaw_rate: 0.0,
            yaw_accel: 0.0,
        }
    }

    fn pivot_kinematics(&self, p: &PivotRun, tau: f64, before: f64) -> Kinematics {
        let (turned, rate, rate_dot) = p.state(tau);
        let sign = p.angle.signum();
        let start = self.path.segments()[p.segment].start;
        Kinematics {
            pose: Pose2::new(start.x, start.y, wrap_angle(start.yaw + sign * turned)),
            speed: 0.0,
            accel: 0.0,
            kappa: 0.0,
            direction: None,
            segment: p.segment,
            travelled: before,
            yaw_rate: sign * rate,
            yaw_accel: sign * rate_dot,
        }
    }
}

/// `0, period, 2 period, ...` below `duration`, then `duration` itself.
pub(crate) fn sample_times(duration: f64, period: f64) -> impl Iterator<Item = f64> {
    let n = (duration / period).floor() as usize;
    let last_is_grid = (n as f64 * period - duration).abs() <= 1e-9;
    (0..=n)
        .map(move |k| k as f64 * period)
        .chain((!last_is_grid).then_some(duration))
}

//! A tricycle's steering: the rate bound timing keeps, the turns of the wheel at rest
//! between pieces, and the sampled profile (steering angle and rate, drive-wheel speed,
//! torque, power and energy).
//!
//! With the steering angle `gamma` and the reference's body speed `v` and yaw rate `w`, the
//! front wheel rolls at `V_s = v cos(gamma) + w d sin(gamma)` (the second paper's eqs. 1-2
//! solved for `V_s`; exact on a drive and on a pivot), so `w_s = V_s / r`. The drive torque
//! is what changes the kinetic energy `m v² / 2 + I w² / 2` (with `I` about the rear-axle
//! midpoint, which takes the centre of mass's offset in) at the wheel's speed, divided through
//! by `V_s` so it stays finite at rest: the force along the wheel is
//! `F = m v' cos(gamma) + (I / d) w' sin(gamma)`, and `tau = r F + I_w w_s'`. The paper
//! neglects wheel-ground friction and so does the torque: it is the inertial load only.
//! Energy counts only what the motor delivers (positive power), by the trapezoidal rule.

use super::stop::{Stop, CHECK_EVERY};
use super::timing::Piece;
use super::trajectory::{sample_times, Trajectory};
use super::ProfileError;
use crate::model::Tricycle;
use crate::path::MotionState;
use serde::Serialize;

/// A tricycle's steering limit as timing uses it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Steering {
    /// Wheel base `d` (m): `gamma = atan(d kappa)`.
    pub wheel_base: f64,
    /// Steering rate limit after the reserve (rad/s).
    pub rate: f64,
}

impl Steering {
    /// The steering angle that drives `kappa` (1/m).
    pub(crate) fn angle(&self, kappa: f64) -> f64 {
        (self.wheel_base * kappa).atan()
    }

    /// The largest `|d gamma / d s|` (rad/m) over an interval of length `ds` (m) whose
    /// curvature runs linearly from `k0` to `k1`: `d |k1 - k0| / ds / (1 + d² kappa_min²)`,
    /// with `kappa_min` the smallest `|kappa|` on the interval.
    pub(crate) fn interval_rate(&self, k0: f64, k1: f64, ds: f64) -> f64 {
        let least = if k0.signum() != k1.signum() {
            0.0
        } else {
            k0.abs().min(k1.abs())
        };
        let d = self.wheel_base;
        d * (k1 - k0).abs() / ds / (1.0 + d * d * least * least)
    }
}

/// The steering angle a pivot is made at (rad): the wheel across the body, pushing CCW for a
/// forward drive speed ([`crate::model::tricycle::TricycleKinematics::pivot`]).
pub(crate) const PIVOT_STEERING: f64 = std::f64::consts::FRAC_PI_2;

/// A tricycle turning its front wheel at rest, at the steering rate limit, before the piece
/// that starts at path segment `segment` (a drive from rest or a pivot).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SteerRun {
    /// The path segment the vehicle stands at the start of.
    pub segment: usize,
    /// Steering angle at the start and at the end (rad).
    pub from: f64,
    /// See `from`.
    pub to: f64,
    /// `|to - from| / rate` (s).
    pub duration: f64,
}

impl SteerRun {
    /// `(steering angle, steering rate)` at `tau` (s) into the turn.
    pub(crate) fn state(&self, tau: f64) -> (f64, f64) {
        if self.duration <= 0.0 {
            return (self.to, 0.0);
        }
        let rate = (self.to - self.from) / self.duration;
        let tau = tau.clamp(0.0, self.duration);
        let moving = tau > 0.0 && tau < self.duration;
        (self.from + rate * tau, if moving { rate } else { 0.0 })
    }
}

/// The front wheel's steering angle between pieces, for a vehicle that steers: a piece that
/// needs another angle than the wheel has gets a [`SteerRun`] at rest before it.
pub(crate) struct SteerState {
    steering: Option<Steering>,
    /// The angle the wheel stands at (rad): at first the one the start's curvature needs.
    angle: f64,
    /// Steering pieces pushed so far.
    pub(crate) inserted: usize,
}

impl SteerState {
    pub(crate) fn new(steering: Option<Steering>, start: MotionState) -> Self {
        let angle = steering.map_or(0.0, |s| s.angle(start.curvature));
        Self {
            steering,
            angle,
            inserted: 0,
        }
    }

    /// Turns the wheel to the angle a drive starting at `segment` on curvature `kappa`
    /// needs, unless it is entered in motion (then the wheel is already there).
    pub(crate) fn before(
        &mut self,
        segment: usize,
        kappa: f64,
        moving: bool,
        pieces: &mut Vec<Piece>,
    ) {
        if let (Some(s), false) = (self.steering, moving) {
            self.turn_to(segment, s.angle(kappa), pieces);
        }
    }

    /// The wheel as a drive leaves it, ending on curvature `kappa`.
    pub(crate) fn after(&mut self, kappa: f64) {
        if let Some(s) = self.steering {
            self.angle = s.angle(kappa);
        }
    }

    /// Turns the wheel to `angle` (rad) at rest at the start of `segment`, if it is not there.
    pub(crate) fn turn_to(&mut self, segment: usize, angle: f64, pieces: &mut Vec<Piece>) {
        let Some(s) = self.steering else {
            return;
        };
        let turn = (angle - self.angle).abs();
        if turn > 1e-9 {
            pieces.push(Piece::Steer(SteerRun {
                segment,
                from: self.angle,
                to: angle,
                duration: turn / s.rate,
            }));
            self.inserted += 1;
        }
        self.angle = angle;
    }
}

/// One sample of the steering profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteerSample {
    /// Time (s).
    pub t: f64,
    /// Steering angle `gamma` (rad, left positive).
    pub steering_angle: f64,
    /// Steering rate `dgamma/dt` (rad/s).
    pub steering_rate: f64,
    /// Front (drive) wheel speed `w_s` (rad/s, forward positive).
    pub drive_speed: f64,
    /// Drive-wheel torque (N m, positive drives forward).
    pub drive_torque: f64,
    /// Mechanical power at the drive wheel, `tau w_s` (W).
    pub power: f64,
}

/// A tricycle's steering and drive over a whole trajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteerProfile {
    /// Samples at the requested period from 0, plus the final instant.
    pub samples: Vec<SteerSample>,
    /// Trajectory duration (s).
    pub duration: f64,
    /// Energy the drive delivers (J): the integral of positive power.
    pub energy: f64,
    /// Largest `|w_s|` over the samples (rad/s).
    pub peak_drive_speed: f64,
    /// Largest `|dgamma/dt|` over the samples (rad/s).
    pub peak_steering_rate: f64,
}

impl SteerProfile {
    /// Samples `trajectory` (of `tricycle`'s turning model) every `period` seconds, stopping
    /// at `stop` (checked every few hundred samples).
    pub(crate) fn sampled(
        trajectory: &Trajectory,
        tricycle: &Tricycle,
        period: f64,
        stop: &Stop,
    ) -> Result<Self, ProfileError> {
        let (d, r) = (tricycle.wheel_base, tricycle.wheel_radius);
        let mut samples = Vec::new();
        for (i, t) in sample_times(trajectory.duration(), period).enumerate() {
            if i % CHECK_EVERY == 0 {
                stop.check("sampling")?;
            }
            let reference = trajectory.reference(t);
            let (gamma, rate) = trajectory.steering(t).ok_or(ProfileError::NotSteered)?;
            let (sin, cos) = gamma.sin_cos();
            let (v, w) = (reference.v, reference.w);
            let drive = (v * cos + w * d * sin) / r;
            // d/dt of V_s = v cos + w d sin, with gamma' = rate.
            let drive_rate = (reference.dv * cos - v * sin * rate
                + d * (reference.dw * sin + w * cos * rate))
                / r;
            let force =
                tricycle.mass * reference.dv * cos + tricycle.inertia / d * reference.dw * sin;
            let torque = r * force + tricycle.wheel_inertia * drive_rate;
            samples.push(SteerSample {
                t,
                steering_angle: gamma,
                steering_rate: rate,
                drive_speed: drive,
                drive_torque: torque,
                power: torque * drive,
            });
        }
        let energy = samples
            .windows(2)
            .map(|w| 0.5 * (w[0].power.max(0.0) + w[1].power.max(0.0)) * (w[1].t - w[0].t))
            .sum();
        let peak = |f: fn(&SteerSample) -> f64| samples.iter().map(f).fold(0.0, f64::max);
        Ok(Self {
            peak_drive_speed: peak(|x| x.drive_speed.abs()),
            peak_steering_rate: peak(|x| x.steering_rate.abs()),
            samples,
            duration: trajectory.duration(),
            energy,
        })
    }
}

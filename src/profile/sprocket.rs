//! The sampled sprocket-speed profile: speeds, torques, power and energy.
//!
//! Torque comes from the MWD physics (docs/model.md): at the sample's sprocket speeds the
//! steady solution gives each wheel's ground force `f_i` on the vehicle; a sprocket drives its
//! track with `tau = r sum_side f_x` (the ground pushes the vehicle forward exactly as hard as
//! the track pushes the ground back). The steady model has no inertia, so the force to
//! accelerate the body is added: `m dv/dt / 2` per track and `± I_z (dw/dt) / d` for yaw
//! (`I_z = m (L² + W²) / 12`, the footprint as a uniform box: the vehicle profile has no
//! inertia field). Power is `tau_l w_l + tau_r w_r`; energy counts only what the drives
//! deliver (positive power per sprocket, no regeneration), by the trapezoidal rule.
//! In steady motion the sprocket power equals the friction dissipation `sum mu N_i |s_i|`
//! (tested), which is the physics' energy balance.
//!
//! **Advanced API**: a [`SprocketProfile`] comes from [`crate::Profiler::sprocket_profile`]; the
//! module is public for the force helper its tests check.

use super::stop::{Stop, CHECK_EVERY};
use super::trajectory::{sample_times, Trajectory};
use super::ProfileError;
use crate::model::{ModelError, MwdSolver, PhysicsError, SprocketSpeeds, TurningModel, Vehicle};
use serde::Serialize;

/// One sample of the sprocket profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SprocketSample {
    /// Time (s).
    pub t: f64,
    /// Left sprocket speed `w_l` (rad/s).
    pub wl: f64,
    /// Right sprocket speed `w_r` (rad/s).
    pub wr: f64,
    /// Left sprocket torque (N m, positive drives the track forward).
    pub torque_l: f64,
    /// Right sprocket torque (N m).
    pub torque_r: f64,
    /// Mechanical power at both sprockets, `tau_l w_l + tau_r w_r` (W).
    pub power: f64,
    /// False where the motion leaves the fitted model's valid domain (counter-rotating
    /// tracks, or a slow/fast ratio below the fit grid's 1/20).
    pub fitted_domain: bool,
}

/// Sprocket speeds, torques and energy over a whole trajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SprocketProfile {
    /// Samples at the requested period from 0, plus the final instant.
    pub samples: Vec<SprocketSample>,
    /// Trajectory duration (s).
    pub duration: f64,
    /// Energy the drives deliver (J): the integral of positive power per sprocket.
    pub energy: f64,
    /// Largest `|w|` over the samples (rad/s).
    pub peak_sprocket_speed: f64,
    /// Samples outside the fitted model's domain.
    pub outside_fitted_domain: usize,
}

impl SprocketProfile {
    /// Samples `trajectory` every `period` seconds (`period > 0`, checked by the profiler's
    /// config) with torques from the MWD physics of `vehicle`. Errors if the model's inverse
    /// or the physics fails on a sample.
    pub fn new(
        trajectory: &Trajectory,
        vehicle: &Vehicle,
        period: f64,
    ) -> Result<Self, ProfileError> {
        Self::sampled(trajectory, vehicle, period, &Stop::default())
    }

    /// [`Self::new`], stopping at `stop` (checked every few hundred samples).
    pub(crate) fn sampled(
        trajectory: &Trajectory,
        vehicle: &Vehicle,
        period: f64,
        stop: &Stop,
    ) -> Result<Self, ProfileError> {
        let solver = MwdSolver::new(vehicle);
        let mass = vehicle.mass();
        let inertia =
            mass * (vehicle.footprint_length.powi(2) + vehicle.footprint_width.powi(2)) / 12.0;
        let min_ratio = fitted_min_ratio(trajectory.model());
        let mut samples = Vec::new();
        for (i, t) in sample_times(trajectory.duration(), period).enumerate() {
            if i % CHECK_EVERY == 0 {
                stop.check("sampling")?;
            }
            let r = trajectory.reference(t);
            let s = trajectory.sprockets_of(&r)?;
            let (fl, fr) = track_forces(&solver, s).map_err(ModelError::from)?;
            let drive = 0.5 * mass * r.dv;
            let turn = inertia * r.dw / vehicle.gauge;
            let torque_l = vehicle.sprocket_radius * (fl + drive - turn);
            let torque_r = vehicle.sprocket_radius * (fr + drive + turn);
            samples.push(SprocketSample {
                t,
                wl: s.left,
                wr: s.right,
                torque_l,
                torque_r,
                power: torque_l * s.left + torque_r * s.right,
                fitted_domain: in_fitted_domain(s, min_ratio),
            });
        }
        let energy = samples
            .windows(2)
            .map(|w| {
                let p = |x: &SprocketSample| {
                    (x.torque_l * x.wl).max(0.0) + (x.torque_r * x.wr).max(0.0)
                };
                0.5 * (p(&w[0]) + p(&w[1])) * (w[1].t - w[0].t)
            })
            .sum();
        let peak = samples
            .iter()
            .map(|x| x.wl.abs().max(x.wr.abs()))
            .fold(0.0, f64::max);
        let outside = samples.iter().filter(|x| !x.fitted_domain).count();
        Ok(Self {
            samples,
            duration: trajectory.duration(),
            energy,
            peak_sprocket_speed: peak,
            outside_fitted_domain: outside,
        })
    }
}

/// Sum of the ground forces along body x on each track `(left, right)` (N) in the steady turn
/// the physics solves for `s` ([`crate::model::SteadyTurn::track_forces`]).
pub fn track_forces(solver: &MwdSolver, s: SprocketSpeeds) -> Result<(f64, f64), PhysicsError> {
    Ok(solver.solve(s)?.track_forces())
}

/// The fitted model's slow/fast ratio floor: its own when it is the fitted model, else the
/// default fit grid's 1/20.
fn fitted_min_ratio(model: &TurningModel) -> f64 {
    match model {
        TurningModel::Fitted(m) => m.min_speed_ratio,
        _ => {
            let g = crate::model::FitGrid::default();
            g.min_speed / g.max_speed
        }
    }
}

/// True when both tracks turn the same way with slow/fast ratio at least `min_ratio` (or
/// the vehicle is at rest).
fn in_fitted_domain(s: SprocketSpeeds, min_ratio: f64) -> bool {
    let fast = s.max_abs();
    if fast == 0.0 {
        return true;
    }
    let slow = if s.left.abs() <= s.right.abs() {
        s.left
    } else {
        s.right
    };
    let fast_signed = if s.left.abs() <= s.right.abs() {
        s.right
    } else {
        s.left
    };
    slow / fast_signed >= min_ratio - 1e-9
}

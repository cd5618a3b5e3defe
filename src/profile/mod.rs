//! Timing a path for a tracked vehicle or a tricycle: time-optimal speed, sprocket-speed (or
//! steering and drive) profiles with torques and energy, and tracking references evaluable at
//! any time.
//!
//! - [`Profiler`] with [`ProfileConfig`]: the entry point, a [`Trajectory`] or an
//!   [`ActuatorProfile`] for a [`Path`]; failures are [`ProfileError`].
//! - [`topp`]: the reachability-based time-optimal parameterisation (TOPP-RA).
//! - `timing.rs`: runs between stops, curvature steps, the sprocket constraints, pivots.
//! - `trajectory.rs`: the timed path; [`Trajectory::reference`] at any `t`.
//! - [`sprocket`]: sampled sprocket speeds, torques, power and energy.
//! - [`steer`]: a tricycle's sampled steering angle and rate, drive speed, torque and power.
//! - [`Stop`]: the deadline and cancel flag that bound the work of timing one path; with
//!   [`ProfileConfig::max_samples`] they keep a request's time and memory bounded whatever the
//!   vehicle's limits make the duration.
//! - [`zones`]: the map's speed limits along a path ([`SpeedZones`]).
//! - `command.rs`: body `(v, w)` to sprocket speeds through the inverse turning model
//!   ([`body_to_sprockets`]).
//!
//! Depends on `model`, `map` (speed zones) and `path`, never on `plan`.

pub(crate) mod command;
pub mod sprocket;
pub mod steer;
mod stop;
pub(crate) mod timing;
pub mod topp;
pub(crate) mod trajectory;
pub mod zones;

pub use command::{body_to_sprockets, saturate};
pub use sprocket::{SprocketProfile, SprocketSample};
pub use steer::{SteerProfile, SteerSample};
pub use stop::Stop;
pub use trajectory::{Reference, Trajectory, TrajectoryState};
pub use zones::SpeedZones;

use crate::model::{ModelError, TurningModel, Vehicle, VehicleProfile};
use crate::path::{MotionState, Path};
use serde::Serialize;
use std::sync::Arc;
use thiserror::Error;
use timing::Limits;

/// Shortest sample period the command line and the service accept (s).
pub const MIN_SAMPLE_PERIOD: f64 = 0.001;

/// Longest sample period the command line and the service accept (s).
pub const MAX_SAMPLE_PERIOD: f64 = 10.0;

/// The default largest number of samples in one sampled profile or reference (count): at the
/// default 20 ms period that is 33 minutes of driving, at the shortest period the service
/// takes (1 ms) 100 s.
pub const DEFAULT_MAX_SAMPLES: usize = 100_000;

/// Longest spacing (s) at which the feed-forward is checked against the limits.
const FEED_FORWARD_STEP: f64 = 0.01;

/// Relative excess of a limit the feed-forward check lets pass: rounding, not motion.
const FEED_FORWARD_TOLERANCE: f64 = 1e-6;

/// The margin (relative) a run whose feed-forward passed a limit is scaled below it by.
const FEED_FORWARD_MARGIN: f64 = 2e-3;

/// Timing passes at most: the first, and re-timings of runs whose feed-forward passed a limit.
const FEED_FORWARD_PASSES: usize = 4;

/// Profile settings. Defaults: 10 % reserve, no lateral limit, 2 cm grid, 0.2 m curvature
/// averaging window, 20 ms samples, at most [`DEFAULT_MAX_SAMPLES`] samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileConfig {
    /// Fraction of sprocket speed and acceleration left for the tracking controller
    /// (dimensionless, `0 <= reserve < 1`).
    pub reserve: f64,
    /// Largest lateral acceleration `|kappa| v²` (m/s²), if limited.
    pub lateral_accel: Option<f64>,
    /// Largest TOPP grid spacing (m, > 0).
    pub grid_step: f64,
    /// Window over which the planned curvature is averaged into what the tracks follow (m,
    /// > 0): a step becomes a ramp of this length (see `timing.rs`).
    pub curvature_window: f64,
    /// Sample period of [`SprocketProfile`] and sampled references (s, > 0).
    pub sample_period: f64,
    /// Largest number of samples a sampled profile or reference may have (count, >= 2): a
    /// trajectory longer than `max_samples * sample_period` is refused with
    /// [`ProfileError::TooManySamples`] before any sample is computed.
    pub max_samples: usize,
}

impl Default for ProfileConfig {
    fn default() -> Self {
        Self {
            reserve: 0.1,
            lateral_accel: None,
            grid_step: 0.02,
            curvature_window: 0.2,
            sample_period: 0.02,
            max_samples: DEFAULT_MAX_SAMPLES,
        }
    }
}

impl ProfileConfig {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), ProfileError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| {
            Err(ProfileError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        if !(self.reserve.is_finite() && (0.0..1.0).contains(&self.reserve)) {
            return bad("reserve", self.reserve, "must be in [0, 1)");
        }
        if let Some(a) = self.lateral_accel {
            if !(a.is_finite() && a > 0.0) {
                return bad("lateral_accel", a, "must be finite and positive (m/s²)");
            }
        }
        for (field, value, unit) in [
            (
                "grid_step",
                self.grid_step,
                "must be finite and positive (m)",
            ),
            (
                "curvature_window",
                self.curvature_window,
                "must be finite and positive (m)",
            ),
            (
                "sample_period",
                self.sample_period,
                "must be finite and positive (s)",
            ),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return bad(field, value, unit);
            }
        }
        if self.max_samples < 2 {
            return bad("max_samples", self.max_samples as f64, "must be at least 2");
        }
        Ok(())
    }
}

/// Why a profile could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProfileError {
    /// A config field is out of range.
    #[error("profile config `{field}` = {value} {reason}")]
    InvalidConfig {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What a valid value looks like.
        reason: &'static str,
    },
    /// The turning model cannot drive a shape of the path (e.g. an arc tighter than its
    /// arc limit: that needs a pivot).
    #[error("the turning model cannot drive the path: {0}")]
    Model(#[from] ModelError),
    /// The vehicle's limits leave no motion (zero speed or acceleration).
    #[error("vehicle limit `{field}` = {value} leaves no motion")]
    NoMotion {
        /// The vehicle field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// Sampling the trajectory at the requested period would take more samples than allowed.
    #[error(
        "the trajectory lasts {duration:.3} s: sampled every {period} s that is {samples} \
         samples, more than the {limit} allowed (use a period of at least {:.3e} s)",
        duration / (*limit as f64 - 1.0)
    )]
    TooManySamples {
        /// Trajectory duration (s).
        duration: f64,
        /// The requested sample period (s).
        period: f64,
        /// Samples that period needs (count).
        samples: f64,
        /// [`ProfileConfig::max_samples`] (count).
        limit: usize,
    },
    /// The deadline passed while timing.
    #[error("the deadline passed while {stage} the path")]
    DeadlineReached {
        /// What was running: `timing` or `sampling`.
        stage: &'static str,
    },
    /// The cancel flag was set while timing.
    #[error("cancelled while {stage} the path")]
    Cancelled {
        /// What was running: `timing` or `sampling`.
        stage: &'static str,
    },
    /// The start state does not continue the path (see [`Profiler::trajectory_from`]).
    #[error("cannot start at {speed} m/s on curvature {curvature} 1/m: {reason}")]
    Start {
        /// Signed start speed (m/s).
        speed: f64,
        /// Start curvature (1/m).
        curvature: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The first run is too short to stop on from the start speed within the sprocket
    /// limits (less the reserve).
    #[error(
        "cannot stop from {speed:.3} m/s within the first run's {length:.3} m at the sprocket \
         limits"
    )]
    CannotStop {
        /// Start speed (m/s).
        speed: f64,
        /// Length of the first run (m).
        length: f64,
    },
    /// A steering profile asked of a trajectory whose vehicle does not steer.
    #[error("the trajectory's turning model does not steer")]
    NotSteered,
    /// The time-optimal speed is zero somewhere inside a run (should not happen).
    #[error("the speed profile stalls {at:.4} m into a run")]
    Stalled {
        /// Run-local arc length (m).
        at: f64,
    },
}

/// The sampled actuator profile of a trajectory: sprocket speeds for a tracked vehicle,
/// steering and drive for a tricycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ActuatorProfile {
    /// A tracked vehicle's sprockets.
    Sprockets(SprocketProfile),
    /// A tricycle's steering and drive wheel.
    Steering(SteerProfile),
}

impl ActuatorProfile {
    /// Trajectory duration (s).
    pub fn duration(&self) -> f64 {
        match self {
            ActuatorProfile::Sprockets(p) => p.duration,
            ActuatorProfile::Steering(p) => p.duration,
        }
    }

    /// Energy the drives deliver (J).
    pub fn energy(&self) -> f64 {
        match self {
            ActuatorProfile::Sprockets(p) => p.energy,
            ActuatorProfile::Steering(p) => p.energy,
        }
    }

    /// The largest wheel speed over the samples (rad/s): a sprocket or the drive wheel.
    pub fn peak_wheel_speed(&self) -> f64 {
        match self {
            ActuatorProfile::Sprockets(p) => p.peak_sprocket_speed,
            ActuatorProfile::Steering(p) => p.peak_drive_speed,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            ActuatorProfile::Sprockets(p) => p.samples.len(),
            ActuatorProfile::Steering(p) => p.samples.len(),
        }
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The sprocket profile, for a tracked vehicle.
    pub fn sprockets(&self) -> Option<&SprocketProfile> {
        match self {
            ActuatorProfile::Sprockets(p) => Some(p),
            ActuatorProfile::Steering(_) => None,
        }
    }

    /// The steering profile, for a tricycle.
    pub fn steering(&self) -> Option<&SteerProfile> {
        match self {
            ActuatorProfile::Steering(p) => Some(p),
            ActuatorProfile::Sprockets(_) => None,
        }
    }
}

/// Times paths for one vehicle and turning model.
#[derive(Debug, Clone)]
pub struct Profiler {
    model: Arc<TurningModel>,
    vehicle: VehicleProfile,
    config: ProfileConfig,
}

impl Profiler {
    /// A profiler for the tracked `vehicle` driven through `model`; validates `config`.
    pub fn new(
        model: Arc<TurningModel>,
        vehicle: &Vehicle,
        config: ProfileConfig,
    ) -> Result<Self, ProfileError> {
        Self::for_profile(model, &VehicleProfile::Tracked(vehicle.clone()), config)
    }

    /// A profiler for a vehicle of either kind driven through `model` (built for it, e.g.
    /// by [`TurningModel::for_profile`]); validates `config`.
    pub fn for_profile(
        model: Arc<TurningModel>,
        vehicle: &VehicleProfile,
        config: ProfileConfig,
    ) -> Result<Self, ProfileError> {
        config.validate()?;
        let (speed, accel) = match vehicle {
            VehicleProfile::Tracked(v) => (
                ("max_sprocket_speed", v.max_sprocket_speed),
                ("max_sprocket_accel", v.max_sprocket_accel),
            ),
            VehicleProfile::Tricycle(v) => (
                ("max_drive_speed", v.max_drive_speed),
                ("max_drive_accel", v.max_drive_accel),
            ),
        };
        for (field, value) in [speed, accel] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ProfileError::NoMotion { field, value });
            }
        }
        Ok(Self {
            model,
            vehicle: vehicle.clone(),
            config,
        })
    }

    /// The settings.
    pub fn config(&self) -> &ProfileConfig {
        &self.config
    }

    /// The vehicle's top speed (m/s): the path speed on a straight line with both sprockets
    /// at `max_sprocket_speed`, before the reserve (what percent speed limits are of).
    pub fn top_speed(&self) -> f64 {
        match &self.vehicle {
            VehicleProfile::Tracked(v) => {
                let w = v.max_sprocket_speed;
                self.model
                    .forward(crate::model::SprocketSpeeds::new(w, w))
                    .map_or(0.0, |m| m.speed())
            }
            VehicleProfile::Tricycle(v) => v.max_speed(),
        }
    }

    /// The turning model the profile inverts.
    pub fn model(&self) -> &Arc<TurningModel> {
        &self.model
    }

    /// The time-optimal trajectory along `path`: rest at start, end, cusps and pivots.
    pub fn trajectory(&self, path: &Path) -> Result<Trajectory, ProfileError> {
        self.trajectory_until(path, &Stop::default())
    }

    /// [`Self::trajectory`], stopping with an error at `stop`'s deadline or cancel flag
    /// (checked between runs of the path).
    pub fn trajectory_until(&self, path: &Path, stop: &Stop) -> Result<Trajectory, ProfileError> {
        self.trajectory_from(path, MotionState::REST, stop)
    }

    /// The time-optimal trajectory along `path` entered in motion: at `start.speed` (m/s,
    /// signed) on `start.curvature` (1/m) at `t = 0`, then as [`Self::trajectory_until`]. The
    /// path must begin with a drive in the start's direction at the start's curvature, long
    /// enough to stop on within the sprocket limits less the reserve
    /// ([`ProfileError::Start`], [`ProfileError::CannotStop`] otherwise); a start faster
    /// than the reserve allows brakes at the limit until it is within it.
    pub fn trajectory_from(
        &self,
        path: &Path,
        start: MotionState,
        stop: &Stop,
    ) -> Result<Trajectory, ProfileError> {
        self.trajectory_in(path, start, None, stop)
    }

    /// [`Self::trajectory_from`] within the speed limits of `zones` (a map's speed mask): the
    /// path speed stays at or below the limit of every cell the footprint touches, a pivot's
    /// corners likewise (see [`zones`]). A start already above a zone's limit brakes at the
    /// acceleration limit until within it.
    pub fn trajectory_in(
        &self,
        path: &Path,
        start: MotionState,
        zones: Option<&SpeedZones>,
        stop: &Stop,
    ) -> Result<Trajectory, ProfileError> {
        self.time_law(path, start, zones, stop, false)
    }

    /// [`Self::trajectory_in`] for a trajectory that is to be sampled: one that needs more
    /// than [`ProfileConfig::max_samples`] samples is refused
    /// ([`ProfileError::TooManySamples`]) as soon as the first timing pass shows it (the
    /// feed-forward's re-timings only lengthen it), before the feed-forward is checked.
    pub fn trajectory_to_sample(
        &self,
        path: &Path,
        start: MotionState,
        zones: Option<&SpeedZones>,
        stop: &Stop,
    ) -> Result<Trajectory, ProfileError> {
        self.time_law(path, start, zones, stop, true)
    }

    fn time_law(
        &self,
        path: &Path,
        start: MotionState,
        zones: Option<&SpeedZones>,
        stop: &Stop,
        to_sample: bool,
    ) -> Result<Trajectory, ProfileError> {
        let caps = match zones {
            Some(z) => z.caps(path, stop)?,
            None => zones::PathCaps::default(),
        };
        let keep = 1.0 - self.config.reserve;
        let limits = Limits {
            sprocket_speed: keep * self.vehicle.max_wheel_speed(),
            sprocket_accel: keep * self.vehicle.max_wheel_accel(),
            lateral_accel: self.config.lateral_accel,
            curvature_window: self.config.curvature_window,
            grid_step: self.config.grid_step,
            steering: self
                .model
                .steering_limit()
                .map(|(wheel_base, rate)| steer::Steering {
                    wheel_base,
                    rate: keep * rate,
                }),
        };
        // The feed-forward adds the side slip's rate to the time law's commands; a run where
        // that passes a limit is timed again within limits scaled down by the excess.
        let step = self.config.sample_period.min(FEED_FORWARD_STEP);
        let mut scales: Vec<(f64, f64)> = Vec::new();
        let mut pass = 0;
        loop {
            let bounds = timing::Bounds {
                limits: &limits,
                scales: &scales,
                caps: &caps,
            };
            let pieces = timing::time_path(path, &self.model, &bounds, stop, start)?;
            let trajectory = Trajectory::new(path.clone(), pieces, self.model.clone());
            pass += 1;
            if to_sample && pass == 1 {
                self.check_samples(&trajectory)?;
            }
            // No side slip, no feed-forward to check.
            if pass == FEED_FORWARD_PASSES || !self.model.may_slip() {
                return Ok(trajectory);
            }
            let peaks = trajectory.feed_forward_peaks(step, stop)?;
            scales.resize(peaks.len(), (1.0, 1.0));
            // A start faster than the reserve allows may stay above it while it brakes.
            let entry = start.speed.abs()
                * self
                    .model
                    .inverse(start.curvature, 1.0)
                    .map_or(0.0, |s| s.max_abs());
            let mut again = false;
            for (i, (&(speed, accel), scale)) in peaks.iter().zip(scales.iter_mut()).enumerate() {
                let speed_limit = if i == 0 {
                    limits.sprocket_speed.max(entry)
                } else {
                    limits.sprocket_speed
                };
                if speed > speed_limit * (1.0 + FEED_FORWARD_TOLERANCE) {
                    scale.0 *= (speed_limit / speed) * (1.0 - FEED_FORWARD_MARGIN);
                    again = true;
                }
                if accel > limits.sprocket_accel * (1.0 + FEED_FORWARD_TOLERANCE) {
                    scale.1 *= (limits.sprocket_accel / accel) * (1.0 - FEED_FORWARD_MARGIN);
                    again = true;
                }
            }
            if !again {
                return Ok(trajectory);
            }
            stop.check("timing")?;
        }
    }

    /// The sprocket-speed profile of `trajectory`, sampled every `sample_period`, with torques
    /// and power from the MWD physics of this profiler's vehicle.
    pub fn sprocket_profile(
        &self,
        trajectory: &Trajectory,
    ) -> Result<SprocketProfile, ProfileError> {
        self.sprocket_profile_until(trajectory, &Stop::default())
    }

    /// [`Self::sprocket_profile`], refusing more than [`ProfileConfig::max_samples`] samples up
    /// front and stopping at `stop` (checked every few hundred samples).
    pub fn sprocket_profile_until(
        &self,
        trajectory: &Trajectory,
        stop: &Stop,
    ) -> Result<SprocketProfile, ProfileError> {
        self.check_samples(trajectory)?;
        match &self.vehicle {
            VehicleProfile::Tracked(v) => {
                SprocketProfile::sampled(trajectory, v, self.config.sample_period, stop)
            }
            VehicleProfile::Tricycle(_) => Err(ProfileError::Model(ModelError::WrongCommand {
                model: self.model.kind(),
                takes: "a steering angle and drive-wheel speed",
                given: "sprocket speeds",
            })),
        }
    }

    /// The actuator profile of `trajectory` for this profiler's vehicle, sampled every
    /// `sample_period`: [`Self::sprocket_profile_until`] for a tracked vehicle, the steering
    /// profile for a tricycle; the same sample limit and stop.
    pub fn actuator_profile_until(
        &self,
        trajectory: &Trajectory,
        stop: &Stop,
    ) -> Result<ActuatorProfile, ProfileError> {
        match &self.vehicle {
            VehicleProfile::Tracked(_) => self
                .sprocket_profile_until(trajectory, stop)
                .map(ActuatorProfile::Sprockets),
            VehicleProfile::Tricycle(t) => {
                self.check_samples(trajectory)?;
                SteerProfile::sampled(trajectory, t, self.config.sample_period, stop)
                    .map(ActuatorProfile::Steering)
            }
        }
    }

    /// The vehicle profile.
    pub fn vehicle(&self) -> &VehicleProfile {
        &self.vehicle
    }

    /// The trajectory's references every [`ProfileConfig::sample_period`] from 0, plus the
    /// end; the same sample limit and stop as [`Self::sprocket_profile_until`].
    pub fn references(
        &self,
        trajectory: &Trajectory,
        stop: &Stop,
    ) -> Result<Vec<Reference>, ProfileError> {
        self.check_samples(trajectory)?;
        let mut out = Vec::new();
        for (i, t) in
            trajectory::sample_times(trajectory.duration(), self.config.sample_period).enumerate()
        {
            if i % stop::CHECK_EVERY == 0 {
                stop.check("sampling")?;
            }
            out.push(trajectory.reference(t));
        }
        Ok(out)
    }

    /// Refuses a trajectory that needs more than `max_samples` samples at the period.
    fn check_samples(&self, trajectory: &Trajectory) -> Result<(), ProfileError> {
        let (duration, period) = (trajectory.duration(), self.config.sample_period);
        let samples = (duration / period).floor() + 2.0;
        if samples > self.config.max_samples as f64 {
            return Err(ProfileError::TooManySamples {
                duration,
                period,
                samples,
                limit: self.config.max_samples,
            });
        }
        Ok(())
    }
}

//! Calibration from driving logs: the fitted turning model's constants measured on the robot.
//!
//! From logged poses and sprocket speeds (docs/model.md, "Calibration from driving logs"):
//! 1. each sample's body twist `(v_x, v_y, w_z)` is the slope of a local straight-line fit of
//!    `x`, `y` and the unwrapped `yaw` over a centred time window, rotated into the body
//!    frame, and its sprocket speeds are the window's mean;
//! 2. samples with both tracks turning the same way within the fitted ratios are arcs,
//!    counter-rotating ones with little net speed are pivots, the rest are skipped;
//! 3. three robust (Huber) linear fits give, in turn, `c3` from `w_z = c3 r (w_r - w_l) / d`
//!    (arcs), `c3 c1` and `c3 c2` from `v_x = c3 c1 r (w_l + w_r) / 2 + c3 c2 r |w_r - w_l| / d`
//!    (arcs), and `c4` and the ICR offset `x_0` from `v_y = -v_x c4 v|v| - x_0 w_z` with the
//!    twist of step 3's first fits (arcs and pivots);
//! 4. a constant whose standard error exceeds its tolerance was not excited by the logs: it
//!    keeps the base profile's value and the fit is redone without it (`c1` and `c2` count
//!    as determined only with `c3`, since the speed fit measures their products with it).
//!
//! Beside the constants, the physics is fitted too: the friction coefficient, the load centre
//! and the track contact length with which the MWD model with uneven axle loads reproduces
//! the twists
//! (`physics.rs`).
//!
//! The result reproduces the logs by dead reckoning (reported per log beside the base
//! model's), which is the test that matters for planning: the planner's arcs are what the
//! robot then drives.

mod fits;
mod log;
mod observe;
mod physics;
mod robust;

pub use log::{DrivingLog, LogError, LogSample, LOG_COLUMNS, MAX_LINE_BYTES, MAX_LOG_ROWS};

use super::fitted::FittedModel;
use super::kind::ModelError;
use super::measured::MeasuredTurning;
use super::motion::{BodyMotion, SprocketSpeeds};
use super::vehicle::{Vehicle, VehicleError, MAX_NAME_CHARS};
use fits::{replay, residuals, Fits};
use observe::observe;
pub use physics::{PhysicsFit, MAX_SAMPLES as MAX_PHYSICS_SAMPLES};
use serde::Serialize;
use thiserror::Error;

/// The most logs one calibration takes.
pub const MAX_LOGS: usize = 64;

/// Usable samples (arcs and pivots) a calibration needs at the least.
pub const MIN_USABLE_SAMPLES: usize = 50;

/// Driving time (s) the usable samples must cover at the least: a few turns.
pub const MIN_USABLE_TIME: f64 = 10.0;

/// How the logs are read.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CalibrationOptions {
    /// Width of the centred window the twist is estimated over (s, > 0): wide enough to
    /// average pose noise (30 poses at 100 Hz by default), short against the second or two a
    /// change of turn takes at the sprocket acceleration limit.
    pub window: f64,
    /// Samples whose faster sprocket turns slower than this are skipped (rad/s, >= 0): at a
    /// crawl pose noise swamps the motion.
    pub min_sprocket_speed: f64,
}

impl CalibrationOptions {
    /// Checks both options; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), OptionError> {
        if !(self.window.is_finite() && self.window > 0.0 && self.window <= 10.0) {
            return Err(OptionError {
                option: "window",
                message: format!("must be within (0, 10] s, got {}", self.window),
            });
        }
        if !(self.min_sprocket_speed.is_finite() && self.min_sprocket_speed >= 0.0) {
            return Err(OptionError {
                option: "min_sprocket_speed",
                message: format!(
                    "must be finite and >= 0 rad/s, got {}",
                    self.min_sprocket_speed
                ),
            });
        }
        Ok(())
    }
}

/// A calibration option out of range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{option} {message}")]
pub struct OptionError {
    /// The option (`window` or `min_sprocket_speed`).
    pub option: &'static str,
    /// What is wrong with it.
    pub message: String,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            window: 0.3,
            min_sprocket_speed: 1.0,
        }
    }
}

/// One constant: the value the logs give, the base profile's, and whether the logs excited it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The name (`c1`, `c2`, `c3`, `c4`, `icr_offset`).
    pub name: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// The value written to the profile: the logs' where identified, else the base value.
    pub value: f64,
    /// The base profile's value.
    pub base: f64,
    /// The fit's standard error (same unit); `None` when the logs do not excite it at all.
    pub std_error: Option<f64>,
    /// The largest standard error at which it counts as identified.
    pub tolerance: f64,
    /// True when the logs determine it to within `tolerance`.
    pub identified: bool,
}

/// Root-mean-square differences between a model's twist and the logs' (over the samples used).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct TwistResiduals {
    /// Forward speed (m/s).
    pub forward_speed: f64,
    /// Lateral speed (m/s).
    pub lateral_speed: f64,
    /// Yaw rate (rad/s).
    pub yaw_rate: f64,
}

/// How well a model replays one log by dead reckoning from its first pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Replay {
    /// The log's name.
    pub log: String,
    /// Its duration (s).
    pub duration: f64,
    /// The distance its pose travelled (m).
    pub distance: f64,
    /// Final position error of the base model (m).
    pub base_position_error: f64,
    /// Final position error of the calibrated model (m).
    pub position_error: f64,
    /// Final heading error of the base model (rad).
    pub base_heading_error: f64,
    /// Final heading error of the calibrated model (rad).
    pub heading_error: f64,
}

/// How the samples were used.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SampleUse {
    /// Rows in all logs.
    pub rows: usize,
    /// Arc samples (tracks the same way).
    pub arcs: usize,
    /// Pivot samples.
    pub pivots: usize,
    /// Samples skipped: too slow, at a log's ends or a gap, or between arcs and pivots.
    pub skipped: usize,
    /// Samples the robust fits gave less than full weight (outliers).
    pub downweighted: usize,
    /// Driving time the used samples cover (s).
    pub seconds: f64,
    /// The fastest forward speed among them (m/s, as the calibrated model gives it for their
    /// sprocket speeds): beyond it the model is extrapolated.
    pub max_speed: f64,
    /// The tightest arc among them (pivots aside), `|w_z / v_x|` of the calibrated model
    /// (1/m).
    pub max_curvature: f64,
}

/// A calibration's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// The base profile with the measured `[turning]` table.
    pub vehicle: Vehicle,
    /// The constants written.
    pub turning: MeasuredTurning,
    /// Each constant in detail, in the order c1, c2, c3, c4, icr_offset.
    pub estimates: Vec<Estimate>,
    /// The pivot yaw gain the pivots show (dimensionless), for comparison with `c3`: the
    /// profile has one gain for both; `None` without pivots.
    pub pivot_yaw_gain: Option<f64>,
    /// Sample counts.
    pub samples: SampleUse,
    /// The base model's twist residuals.
    pub base_residuals: TwistResiduals,
    /// The calibrated model's.
    pub residuals: TwistResiduals,
    /// Dead-reckoning replays, one per log.
    pub replays: Vec<Replay>,
    /// The friction, load centre and track contact length with which the profile's MWD
    /// physics (with uneven axle loads) reproduces the logs; `None` when the physics does not solve for them. The
    /// profile's physics is kept as it was: it has no load-centre field.
    pub physics: Option<PhysicsFit>,
    /// The options used.
    pub options: CalibrationOptions,
}

/// Why a calibration failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrateError {
    /// A log is malformed.
    #[error(transparent)]
    Log(#[from] LogError),
    /// No logs, or more than [`MAX_LOGS`].
    #[error("calibration takes 1 to {MAX_LOGS} logs, got {0}")]
    LogCount(usize),
    /// An option out of range.
    #[error(transparent)]
    Options(#[from] OptionError),
    /// Too few samples where the robot moved fast enough to measure.
    #[error("the logs have {usable} usable samples covering {seconds:.1} s (of {rows} rows; {MIN_USABLE_SAMPLES} samples and {MIN_USABLE_TIME} s needed): drive longer, with the faster sprocket above {min_speed} rad/s")]
    TooLittleData {
        /// Arcs and pivots found.
        usable: usize,
        /// The driving time they cover (s).
        seconds: f64,
        /// Rows in all logs.
        rows: usize,
        /// The speed threshold (rad/s).
        min_speed: f64,
    },
    /// No constant was determined to its tolerance.
    #[error("the logs determine none of the turning constants ({0}); log longer drives with turns of several radii, or check the pose for noise and jumps")]
    NothingIdentified(String),
    /// The fitted constants are outside what any skid-steer robot has.
    #[error("the logs give an implausible model ({0}); check the columns' units (m, rad, rad/s) and that wl/wr are the left/right sprockets")]
    Implausible(VehicleError),
    /// The base profile's model could not be built.
    #[error("base profile: {0}")]
    Base(#[from] ModelError),
}

/// Standard-error tolerances of c1, c2 (m), c3, c4 (rad/(rad/s)²) and icr_offset (m).
const TOLERANCE: [f64; 5] = [0.03, 0.03, 0.01, 2e-5, 0.01];
const NAMES: [&str; 5] = ["c1", "c2", "c3", "c4", "icr_offset"];
const UNITS: [&str; 5] = ["", "m", "", "rad per (rad/s)^2", "m"];

/// One sample's estimated twist and sprocket speeds.
#[derive(Debug, Clone, Copy)]
struct Observation {
    twist: BodyMotion,
    sprockets: SprocketSpeeds,
    pivot: bool,
    /// The time it stands for (s): half the span to its neighbours.
    duration: f64,
}

/// Calibrates `base` (its geometry, limits and physics are kept) from `logs`.
pub fn calibrate(
    base: &Vehicle,
    logs: &[DrivingLog],
    options: &CalibrationOptions,
) -> Result<Calibration, CalibrateError> {
    if logs.is_empty() || logs.len() > MAX_LOGS {
        return Err(CalibrateError::LogCount(logs.len()));
    }
    options.validate()?;
    let rows: usize = logs.iter().map(|l| l.samples.len()).sum();
    if rows > MAX_LOG_ROWS {
        return Err(LogError::TooManyRows.into());
    }
    let model0 = FittedModel::for_vehicle(base)?;
    let mut observations = Vec::new();
    let mut per_window = Vec::new();
    for log in logs {
        let (obs, mean_window) = observe(log, options, model0.min_speed_ratio);
        observations.extend(obs);
        per_window.push(mean_window);
    }
    let arcs = observations.iter().filter(|o| !o.pivot).count();
    let pivots = observations.len() - arcs;
    let seconds: f64 = observations.iter().map(|o| o.duration).sum();
    if observations.len() < MIN_USABLE_SAMPLES || seconds < MIN_USABLE_TIME {
        return Err(CalibrateError::TooLittleData {
            usable: observations.len(),
            seconds,
            rows,
            min_speed: options.min_sprocket_speed,
        });
    }
    // Overlapping windows share their rows: the standard errors count each window once.
    let correlation = per_window.iter().cloned().fold(1.0, f64::max);
    let fits = Fits::run(&model0, &observations, correlation);
    let estimates = fits.estimates(&model0);
    if !estimates.iter().any(|e| e.identified) {
        return Err(CalibrateError::NothingIdentified(undetermined(&estimates)));
    }
    let turning = MeasuredTurning {
        c1: estimates[0].value,
        c2: estimates[1].value,
        c3: estimates[2].value,
        c4: estimates[3].value,
        icr_offset: estimates[4].value,
    };
    turning
        .validate(base.gauge, base.contact_length)
        .map_err(CalibrateError::Implausible)?;
    let mut vehicle = base.clone();
    vehicle.turning = Some(turning);
    vehicle.name = calibrated_name(&base.name);
    let model = FittedModel::measured(&vehicle, &turning);
    let coverage = coverage(&model, &observations);
    let replays = logs
        .iter()
        .map(|l| replay(l, &model0, &model, options.window))
        .collect();
    Ok(Calibration {
        vehicle,
        turning,
        estimates,
        pivot_yaw_gain: fits.pivot_gain,
        samples: SampleUse {
            rows,
            arcs,
            pivots,
            skipped: rows - observations.len(),
            downweighted: fits.downweighted,
            seconds,
            max_speed: coverage.0,
            max_curvature: coverage.1,
        },
        base_residuals: residuals(&model0, &observations),
        residuals: residuals(&model, &observations),
        replays,
        physics: physics::explain(base, &observations, correlation),
        options: *options,
    })
}

/// Why each constant is undetermined, in words.
fn undetermined(estimates: &[Estimate]) -> String {
    estimates
        .iter()
        .map(|e| match e.std_error {
            Some(se) if se <= e.tolerance => format!("{} +-{se:.1e} but needs c3", e.name),
            Some(se) => format!("{} +-{se:.1e} > {:.0e}", e.name, e.tolerance),
            None => format!("{} not excited", e.name),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The fastest forward speed and the tightest arc (pivots aside) that `model` gives the
/// observations' sprocket speeds: noise-free, unlike the twists estimated from the poses.
fn coverage(model: &FittedModel, observations: &[Observation]) -> (f64, f64) {
    observations
        .iter()
        .map(|o| (o.pivot, model.motion(o.sprockets)))
        .fold((0.0f64, 0.0f64), |(v, k), (pivot, m)| {
            let curvature = match pivot {
                false => (m.yaw_rate / m.forward_speed).abs(),
                true => 0.0,
            };
            (v.max(m.forward_speed.abs()), k.max(curvature))
        })
}

fn calibrated_name(base: &str) -> String {
    let suffix = " (calibrated)";
    let keep = MAX_NAME_CHARS - suffix.chars().count();
    let mut name: String = base.chars().take(keep).collect();
    name.push_str(suffix);
    name
}

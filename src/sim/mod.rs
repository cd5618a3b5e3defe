//! Closed-loop (and open-loop) simulation of a timed path on the MWD physics.
//!
//! - `plant.rs` ([`Plant`]): the vehicle: steady MWD twist for the current sprocket speeds
//!   (with uneven axle loads), first-order sprocket lag under the acceleration limit, RK4.
//! - `perturb.rs` ([`Perturbations`]): centre of mass, friction, sprocket radius, start
//!   offset, measurement noise.
//! - `metrics.rs` ([`SimReport`]): cross-track and heading errors, final pose error,
//!   saturation, collisions.
//! - `monitor.rs` ([`simulate_monitored`]): a safety monitor that slows the reference when
//!   the tracking error uses up the path's clearance, and stops and replans past a limit.
//! - `replan.rs` ([`simulate_replanning`]): obstacles that appear while the robot drives and
//!   replans spliced in from the state it will be in, through a replanner the caller gives.
//! - `tricycle.rs` ([`simulate_tricycle`]): the front-steer tricycle's closed loop, with its
//!   reduced dynamics, steering servo and hub motor.
//!
//! The controller runs at the simulation rate (default 100 Hz, one RK4 step per period).
//! After the trajectory ends the final reference is held for `settle` seconds (default 2 s),
//! so the final pose error is where the vehicle comes to rest. Depends on `model`, `path`,
//! `profile`, `control` and `map`, never on `plan`.

pub(crate) mod metrics;
pub(crate) mod monitor;
pub(crate) mod perturb;
pub(crate) mod plant;
pub(crate) mod replan;
pub(crate) mod tricycle;

pub use crate::model::LoadedMwd;
pub use metrics::{SimReport, SimSample};
pub use monitor::{simulate_monitored, MonitorConfig, MonitorReport, RestReplanner};
pub use perturb::{Noise, PerturbError, Perturbations};
pub use plant::{Actuator, Plant, PlantState};
pub use replan::{
    outline_points, simulate_replanning, AppearingDisc, ReplanConfig, ReplanQuery, ReplanReport,
};
pub use tricycle::{
    check_tricycle_config, simulate_tricycle, steer_command, TricyclePlant, TricycleState,
    DRIVE_LOOP_TIME, STEERING_LAG, STEER_BLEND_SPEED,
};

use crate::control::{ControlError, Controller, Gains, Variant};
use crate::geometry::Pose2;
use crate::map::CollisionChecker;
use crate::model::{ModelError, Vehicle};
use crate::profile::Trajectory;
use metrics::Recorder;
use std::sync::Arc;
use thiserror::Error;

/// Simulation settings. Defaults: 100 Hz, 50 ms sprocket lag, 2 s settle, the full
/// controller with default gains, no perturbation, seed 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Step and control period (s, `0 < dt <= 0.01`: at least 100 Hz).
    pub dt: f64,
    /// Sprocket first-order lag (s, > 0).
    pub sprocket_lag: f64,
    /// Time the final reference is held after the trajectory ends (s, >= 0).
    pub settle: f64,
    /// Controller gains.
    pub gains: Gains,
    /// Controller variant.
    pub variant: Variant,
    /// What differs from the planned vehicle.
    pub perturbations: Perturbations,
    /// Noise seed.
    pub seed: u64,
    /// Keep every step in the report (for CSV output).
    pub record: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.01,
            sprocket_lag: 0.05,
            settle: 2.0,
            gains: Gains::default(),
            variant: Variant::default(),
            perturbations: Perturbations::default(),
            seed: 0,
            record: false,
        }
    }
}

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A config field is out of range.
    #[error("simulation config `{field}` = {value} {reason}")]
    InvalidConfig {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What a valid value looks like.
        reason: &'static str,
    },
    /// A perturbation is out of range.
    #[error(transparent)]
    Perturb(#[from] PerturbError),
    /// The controller could not be built.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The turning model failed on a command.
    #[error("the turning model failed on a control command: {0}")]
    Model(#[from] ModelError),
    /// The vehicle's footprint is unusable (only for a profile built field by field).
    #[error(transparent)]
    Footprint(#[from] crate::map::FootprintError),
}

/// The error for a setting `field` of `value` that breaks `reason`.
pub(crate) fn bad(field: &'static str, value: f64, reason: &'static str) -> Result<(), SimError> {
    Err(SimError::InvalidConfig {
        field,
        value,
        reason,
    })
}

impl SimConfig {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.dt > 0.0 && self.dt <= 0.01) {
            return bad("dt", self.dt, "must be in (0, 0.01] s (at least 100 Hz)");
        }
        if !(self.sprocket_lag.is_finite() && self.sprocket_lag > 0.0) {
            return bad("sprocket_lag", self.sprocket_lag, "must be positive (s)");
        }
        if !(self.settle.is_finite() && self.settle >= 0.0) {
            return bad("settle", self.settle, "must be finite and >= 0 (s)");
        }
        self.perturbations.validate()?;
        Ok(())
    }
}

/// The simulated vehicle for `vehicle` under `p` at `start`, its sprockets turning at
/// `sprockets` (rad/s; zero at rest, the trajectory's first command when it starts moving).
fn build_plant(
    vehicle: &Vehicle,
    p: &Perturbations,
    lag: f64,
    start: Pose2,
    sprockets: crate::model::SprocketSpeeds,
) -> Plant {
    let mut real = vehicle.clone();
    real.friction *= p.friction_scale;
    real.sprocket_radius *= p.radius_scale;
    let actuator = Actuator {
        lag,
        accel: vehicle.max_sprocket_accel,
        speed: vehicle.max_sprocket_speed,
    };
    let state = PlantState {
        x: start.x,
        y: start.y,
        yaw: start.yaw,
        left: sprockets.left,
        right: sprockets.right,
    };
    Plant::new(LoadedMwd::new(&real, p.com_x, p.com_y), actuator, state)
}

/// The pose the controller sees: the plant's, with seeded Gaussian noise of `level` (m and
/// rad) on each coordinate.
fn measure(s: &PlantState, level: f64, noise: &mut Noise) -> Pose2 {
    Pose2::new(
        s.x + level * noise.gaussian(),
        s.y + level * noise.gaussian(),
        s.yaw + level * noise.gaussian(),
    )
}

/// The controller `config` asks for, on `trajectory`'s turning model and `vehicle`'s sprocket
/// limit.
fn controller_for(
    trajectory: &Trajectory,
    vehicle: &Vehicle,
    config: &SimConfig,
) -> Result<Controller, SimError> {
    Ok(Controller::new(
        Arc::new(trajectory.model().clone()),
        config.gains,
        config.variant,
        vehicle.max_sprocket_speed,
    )?)
}

/// Runs the backstepping controller along `trajectory` on the MWD plant of `vehicle`
/// (perturbed as configured), checking the footprint on `collision` at every step if given.
pub fn simulate(
    trajectory: &Trajectory,
    vehicle: &Vehicle,
    collision: Option<&CollisionChecker>,
    config: &SimConfig,
) -> Result<SimReport, SimError> {
    config.validate()?;
    let mut controller = controller_for(trajectory, vehicle, config)?;
    let p = &config.perturbations;
    // The reference's first pose has the side slip a moving start already has.
    let start = p.start_pose(trajectory.reference(0.0).pose);
    let sprockets = trajectory.sprockets(0.0)?;
    let mut plant = build_plant(vehicle, p, config.sprocket_lag, start, sprockets);
    let mut noise = Noise::new(config.seed);
    let mut rec = Recorder::new(trajectory, collision, config.record);
    let steps = ((trajectory.duration() + config.settle) / config.dt).ceil() as usize;
    for k in 0..=steps {
        let t = k as f64 * config.dt;
        let r = trajectory.reference(t);
        let s = plant.state;
        let cmd = controller.step(&r, measure(&s, p.noise, &mut noise), config.dt)?;
        rec.record(t, &r, &s, cmd.sprockets, cmd.saturated);
        if k < steps {
            plant.step(cmd.sprockets, config.dt);
        }
    }
    Ok(rec.finish(plant.failures))
}

/// Replays the trajectory's feed-forward sprocket profile on the unperturbed plant with no
/// controller, sampled every `period` seconds and held in between (as a drive would receive
/// it), integrated at `dt`; returns where the vehicle comes to rest.
pub fn replay_open_loop(
    trajectory: &Trajectory,
    vehicle: &Vehicle,
    period: f64,
    dt: f64,
) -> Result<SimReport, SimError> {
    let config = SimConfig {
        dt,
        ..SimConfig::default()
    };
    simulate_open_loop(trajectory, vehicle, None, &config, period)
}

/// [`replay_open_loop`] on the plant of `vehicle` under `config`'s perturbations (the
/// start offset, centre of mass, friction and radius; no controller, so no noise and no
/// saturation), checked against `collision` when given: what the profile alone drives.
pub fn simulate_open_loop(
    trajectory: &Trajectory,
    vehicle: &Vehicle,
    collision: Option<&CollisionChecker>,
    config: &SimConfig,
    period: f64,
) -> Result<SimReport, SimError> {
    config.validate()?;
    let dt = config.dt;
    if !(period.is_finite() && period >= dt) {
        bad("period", period, "must be at least dt (s)")?;
    }
    let p = &config.perturbations;
    let start = p.start_pose(trajectory.reference(0.0).pose);
    let mut plant = build_plant(
        vehicle,
        p,
        config.sprocket_lag,
        start,
        trajectory.sprockets(0.0)?,
    );
    let mut rec = Recorder::new(trajectory, collision, config.record);
    let steps = ((trajectory.duration() + config.settle) / dt).ceil() as usize;
    let mut held = trajectory.sprockets(0.0)?;
    let mut next_sample = 0.0;
    for k in 0..=steps {
        let t = k as f64 * dt;
        if t + 1e-9 >= next_sample {
            held = trajectory.sprockets(next_sample.min(trajectory.duration()))?;
            next_sample += period;
        }
        let r = trajectory.reference(t);
        let s = plant.state;
        rec.record(t, &r, &s, held, false);
        if k < steps {
            plant.step(held, dt);
        }
    }
    Ok(rec.finish(plant.failures))
}

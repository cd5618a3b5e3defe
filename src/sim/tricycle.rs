//! Closed loop for the front-steer tricycle: the same backstepping law as for tracks, its
//! body command `(v, w)` turned into a steering angle and a drive-wheel speed by the
//! tricycle's inverse kinematics, on a plant with the second paper's reduced dynamics, a
//! rate-limited steering servo and the brushless hub motor driven by voltage under a current
//! limit.
//!
//! **Plant.** The front wheel rolls without slip and the rear wheels do not slide sideways,
//! so the motion is `v = V_s cos(gamma)`, `w = V_s sin(gamma) / d` (eqs. 1-2) and one speed
//! `V_s` carries the whole kinetic energy `M(gamma) V_s² / 2`, with
//! `M = (m + 2 I_w / r²) cos² gamma + (I / d²) sin² gamma + I_w / r²` (the body about the
//! rear-axle midpoint, both rear wheels rolling at `v`, the front one at `V_s`). The power
//! balance `tau w_s = d/dt (M V_s² / 2)` gives `M V_s' = tau / r - M'(gamma) gamma' V_s² / 2`;
//! straight ahead this is the paper's `(m + 2 I_w / R_w²) v' = tau / R_w` (plus the front
//! wheel's own inertia), and like the paper it has no wheel-ground friction. The hub motor is
//! `L_a di/dt = V_a - R_a i - K_b N w_s`, `tau = N K_t i`, integrated exactly over each 1 ms
//! substep with `w_s` held, the current clamped at the drive's limit and `V_a` at the supply.
//! The steering servo follows its command as a first-order lag of [`STEERING_LAG`] s, no
//! faster than the rate limit.
//!
//! **Drive loop.** The wheel-speed command becomes a voltage through a PI loop with the
//! back-EMF fed forward, `V_a = K_b N w* + K_p e + K_i int e`. With the current's fast
//! dynamics neglected (`L_a / R_a` is milliseconds) the wheel obeys
//! `J w_s' = (N K_t / R_a)(V_a - K_b N w_s)`, `J = M r²`, so `K_p` places the loop's time
//! constant at [`DRIVE_LOOP_TIME`]: `K_p = J R_a / (N K_t T) - K_b N`, and `K_i = K_p / (4 T)`
//! removes the steady error a load leaves without ringing.
//!
//! **Inverse kinematics of the command.** `(v, w)` asks for `gamma = atan(w d / v)`; near
//! rest that angle is ill-conditioned (a millimetre-per-second correction could swing the
//! wheel across), so below [`STEER_BLEND_SPEED`] it is blended toward the reference's own
//! steering angle (the right angle on a pivot, the next piece's angle while the wheel turns
//! at rest). The drive speed is the command projected on the chosen angle,
//! `V_s = v cos(gamma) + w d sin(gamma)`: the exact inverse when `gamma` is the kinematic
//! one, the least-squares one otherwise. The angle is clamped to the steering limit and the
//! wheel speed to the drive limit (then the step counts as saturated).

use super::metrics::Recorder;
use super::{Noise, SimConfig, SimError, SimReport};
use crate::control::Controller;
use crate::geometry::Pose2;
use crate::map::CollisionChecker;
use crate::model::{SprocketSpeeds, SteerCommand, Tricycle};
use crate::profile::Trajectory;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

/// The steering servo's first-order lag (s): chosen, the paper gives none.
pub const STEERING_LAG: f64 = 0.05;

/// The drive speed loop's closed-loop time constant (s): chosen, a fifth of the 0.25 s the
/// shipped tricycle's acceleration limit takes to reach 1.8 rad/s of wheel speed.
pub const DRIVE_LOOP_TIME: f64 = 0.05;

/// Below this commanded speed (m/s) the steering blends toward the reference's angle.
pub const STEER_BLEND_SPEED: f64 = 0.05;

/// The electrical substep (s).
const SUBSTEP: f64 = 0.001;

/// The tricycle's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TricycleState {
    /// Pose of the rear-axle midpoint (m, m, rad).
    pub pose: Pose2,
    /// Front wheel's rolling speed `V_s` (m/s).
    pub wheel_speed: f64,
    /// Steering angle `gamma` (rad).
    pub steering_angle: f64,
    /// Armature current `i_a` (A).
    pub current: f64,
}

/// The tricycle plant and its drive loop.
#[derive(Debug, Clone)]
pub struct TricyclePlant {
    vehicle: Tricycle,
    /// The state.
    pub state: TricycleState,
    integral: f64,
    k_p: f64,
    k_i: f64,
}

impl TricyclePlant {
    /// The plant of `vehicle` standing at `pose` with the wheel at `steering_angle` (rad).
    pub fn new(vehicle: &Tricycle, pose: Pose2, steering_angle: f64) -> Self {
        let m = &vehicle.motor;
        let j = Self::effective_mass(vehicle, 0.0) * vehicle.wheel_radius.powi(2);
        let k_p = (j * m.resistance / (m.gear_ratio * m.torque_constant * DRIVE_LOOP_TIME)
            - m.back_emf_constant * m.gear_ratio)
            .max(0.0);
        Self {
            vehicle: vehicle.clone(),
            state: TricycleState {
                pose,
                wheel_speed: 0.0,
                steering_angle,
                current: 0.0,
            },
            integral: 0.0,
            k_p,
            k_i: k_p / (4.0 * DRIVE_LOOP_TIME),
        }
    }

    /// `M(gamma)` (kg): the mass the front wheel's rolling speed carries.
    fn effective_mass(v: &Tricycle, gamma: f64) -> f64 {
        let (sin, cos) = gamma.sin_cos();
        let r2 = v.wheel_radius * v.wheel_radius;
        (v.mass + 2.0 * v.wheel_inertia / r2) * cos * cos
            + v.inertia / (v.wheel_base * v.wheel_base) * sin * sin
            + v.wheel_inertia / r2
    }

    /// Advances `dt` (s) with the steering commanded to `command.steering_angle` and the drive
    /// wheel to `command.drive_speed`.
    pub fn step(&mut self, command: SteerCommand, dt: f64) {
        let v = &self.vehicle;
        let m = v.motor;
        let n = ((dt / SUBSTEP).ceil() as usize).max(1);
        let h = dt / n as f64;
        for _ in 0..n {
            let s = &mut self.state;
            // Steering servo: first-order lag, rate-limited.
            let rate = ((command.steering_angle - s.steering_angle) / STEERING_LAG)
                .clamp(-v.max_steering_rate, v.max_steering_rate);
            let gamma_next =
                (s.steering_angle + rate * h).clamp(-v.max_steering_angle, v.max_steering_angle);
            // Drive loop: PI on the wheel speed with the back-EMF fed forward.
            let w_s = s.wheel_speed / v.wheel_radius;
            let error = command.drive_speed - w_s;
            let emf = m.back_emf_constant * m.gear_ratio;
            let volts = (emf * command.drive_speed + self.k_p * error + self.k_i * self.integral)
                .clamp(-m.supply_voltage, m.supply_voltage);
            // Anti-windup: integrate only while the voltage is not at the supply.
            if volts.abs() < m.supply_voltage {
                self.integral += error * h;
            }
            // Armature: exact for the substep with the wheel speed held.
            let steady = (volts - emf * w_s) / m.resistance;
            let decay = (-h * m.resistance / m.inductance).exp();
            s.current =
                (steady + (s.current - steady) * decay).clamp(-m.max_current, m.max_current);
            let torque = m.gear_ratio * m.torque_constant * s.current;
            // M V_s' = tau / r - M'(gamma) gamma' V_s² / 2.
            let mass = Self::effective_mass(v, s.steering_angle);
            let dm = (Self::effective_mass(v, gamma_next) - mass) / h;
            let accel = (torque / v.wheel_radius - 0.5 * dm * s.wheel_speed * s.wheel_speed) / mass;
            let speed_next = s.wheel_speed + accel * h;
            // Pose by the midpoint rule over the substep.
            let gamma_mid = 0.5 * (s.steering_angle + gamma_next);
            let speed_mid = 0.5 * (s.wheel_speed + speed_next);
            let forward = speed_mid * gamma_mid.cos();
            let yaw_rate = speed_mid * gamma_mid.sin() / v.wheel_base;
            let yaw_mid = s.pose.yaw + 0.5 * yaw_rate * h;
            s.pose = Pose2::new(
                s.pose.x + forward * yaw_mid.cos() * h,
                s.pose.y + forward * yaw_mid.sin() * h,
                s.pose.yaw + yaw_rate * h,
            );
            s.steering_angle = gamma_next;
            s.wheel_speed = speed_next;
        }
    }
}

/// The steering and drive command for body command `(v, w)` (m/s, rad/s), with the
/// reference steering at `reference_angle` (rad), within the tricycle's limits, and whether
/// it had to be clamped.
pub fn steer_command(
    vehicle: &Tricycle,
    v: f64,
    w: f64,
    reference_angle: f64,
) -> (SteerCommand, bool) {
    let d = vehicle.wheel_base;
    // The kinematic angle's share: 0 at rest, 1 from the blend speed up.
    let share = (v.abs() / STEER_BLEND_SPEED).min(1.0);
    let mut kinematic = if v == 0.0 { 0.0 } else { (w * d / v).atan() };
    // atan's branch jumps by pi where v changes sign, and the wheel turned by pi and driven
    // the other way makes the same motion: take the branch nearer the reference's wheel, so
    // a pivot's small along-track corrections do not swing the wheel across.
    if kinematic - reference_angle > FRAC_PI_2 {
        kinematic -= PI;
    } else if reference_angle - kinematic > FRAC_PI_2 {
        kinematic += PI;
    }
    let mut gamma = share * kinematic + (1.0 - share) * reference_angle;
    let mut clamped = false;
    if gamma.abs() > vehicle.max_steering_angle {
        gamma = gamma.clamp(-vehicle.max_steering_angle, vehicle.max_steering_angle);
        clamped = true;
    }
    let mut drive = (v * gamma.cos() + w * d * gamma.sin()) / vehicle.wheel_radius;
    if drive.abs() > vehicle.max_drive_speed {
        drive = drive.clamp(-vehicle.max_drive_speed, vehicle.max_drive_speed);
        clamped = true;
    }
    (
        SteerCommand {
            steering_angle: gamma,
            drive_speed: drive,
        },
        clamped,
    )
}

/// Checks `config` for a tricycle: valid, and without the perturbations that describe
/// tracks (centre of mass, friction, sprocket radius); a tricycle takes the start offset and
/// measurement noise.
pub fn check_tricycle_config(config: &SimConfig) -> Result<(), SimError> {
    config.validate()?;
    let p = &config.perturbations;
    for (field, value, nominal) in [
        ("com", p.com_x.hypot(p.com_y), 0.0),
        ("friction", p.friction_scale, 1.0),
        ("radius", p.radius_scale, 1.0),
    ] {
        if value != nominal {
            return Err(SimError::InvalidConfig {
                field,
                value,
                reason: "is a tracked vehicle's perturbation; a tricycle takes start= and noise=",
            });
        }
    }
    Ok(())
}

/// Runs the backstepping controller along `trajectory` (timed for `vehicle`'s turning model)
/// on the tricycle plant, checking the footprint on `collision` at every step if given. The
/// start offset and measurement noise of `config.perturbations` apply; the other
/// perturbations describe tracks and are refused.
pub fn simulate_tricycle(
    trajectory: &Trajectory,
    vehicle: &Tricycle,
    collision: Option<&CollisionChecker>,
    config: &SimConfig,
) -> Result<SimReport, SimError> {
    check_tricycle_config(config)?;
    let p = &config.perturbations;
    let mut controller = Controller::new(
        Arc::new(trajectory.model().clone()),
        config.gains,
        config.variant,
        vehicle.max_drive_speed,
    )?;
    let start = p.start_pose(trajectory.reference(0.0).pose);
    let gamma0 = trajectory.steering(0.0).map_or(0.0, |(g, _)| g);
    let mut plant = TricyclePlant::new(vehicle, start, gamma0);
    let mut noise = Noise::new(config.seed);
    let mut rec = Recorder::new(trajectory, collision, config.record);
    let steps = ((trajectory.duration() + config.settle) / config.dt).ceil() as usize;
    for k in 0..=steps {
        let t = k as f64 * config.dt;
        let r = trajectory.reference(t);
        let s = plant.state;
        let level = p.noise;
        let measured = Pose2::new(
            s.pose.x + level * noise.gaussian(),
            s.pose.y + level * noise.gaussian(),
            s.pose.yaw + level * noise.gaussian(),
        );
        let (v, w, _) = controller.body_command(&r, measured, config.dt);
        let reference_angle = trajectory.steering(t).map_or(0.0, |(g, _)| g);
        let (command, clamped) = steer_command(vehicle, v, w, reference_angle);
        let recorded = super::PlantState {
            x: s.pose.x,
            y: s.pose.y,
            yaw: s.pose.yaw,
            left: 0.0,
            right: 0.0,
        };
        rec.record(t, &r, &recorded, SprocketSpeeds::default(), clamped);
        if k < steps {
            plant.step(command, config.dt);
        }
    }
    Ok(rec.finish(0))
}

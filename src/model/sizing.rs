//! Drive sizing: the tractive force, wheel torque and power a vehicle needs to roll, climb and
//! accelerate, the road-load calculation motor and battery selection start from, and for a
//! tracked vehicle the extra a steady turn costs, from the MWD physics.
//!
//! Road load at speed `v` on a grade `theta` (SI throughout):
//! - rolling resistance `F_rr = C_rr m g`;
//! - acceleration force `F_a = m a`;
//! - grade force `F_g = m g sin(theta)`;
//! - aerodynamic drag `F_d = 0.5 rho A c_d v^2`;
//! - total `F = F_rr + F_a + F_g + F_d`, wheel torque `T = F r`, and the torque and power
//!   `P = F v` of three cases: cruising (`F_rr + F_d`), climbing (`F_rr + F_d + F_g`) and
//!   accelerating on the level (`F_rr + F_d + F_a`).
//!
//! The rolling term is `C_rr m g` as commonly stated, not `C_rr m g cos(theta)`: it is the
//! level-ground figure, and on a 14 degree grade the difference is 3 %. `g` is standard
//! gravity, 9.80665 m/s^2.

use super::physics::{MwdSolver, PhysicsError};
use super::tricycle_profile::{HubMotor, Tricycle};
use super::turning::{ModelError, TurningModel};
use super::vehicle::{Vehicle, GRAVITY};
use super::SprocketSpeeds;
use thiserror::Error;

/// What the road-load calculation takes (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SizingInputs {
    /// Vehicle mass `m` (kg, > 0).
    pub mass: f64,
    /// Rolling-resistance coefficient `C_rr` (dimensionless, >= 0).
    pub rolling_coefficient: f64,
    /// Grade to climb `theta` (rad, 0 to pi/2).
    pub grade: f64,
    /// Frontal area `A` (m^2, >= 0).
    pub frontal_area: f64,
    /// Drag coefficient `c_d` (dimensionless, >= 0).
    pub drag_coefficient: f64,
    /// Air density `rho` (kg/m^3, >= 0).
    pub air_density: f64,
    /// Driven wheel (or sprocket) radius `r` (m, > 0).
    pub wheel_radius: f64,
    /// Acceleration to size for `a` (m/s^2, >= 0).
    pub acceleration: f64,
    /// Speed to size for `v` (m/s, >= 0).
    pub speed: f64,
}

/// Air density at sea level in the ISA standard atmosphere (kg/m^3).
pub const STANDARD_AIR_DENSITY: f64 = 1.225;

impl SizingInputs {
    /// The environment of the three-wheel robot's sizing example (20 kg, rolling coefficient
    /// 0.03, the SAE 14 degree grade, 1 m^2 frontal area, drag coefficient 0.75, a 6 inch
    /// wheel, 0.556 m/s^2 and 5.56 m/s) in standard air.
    pub fn three_wheel_example() -> Self {
        Self {
            mass: 20.0,
            rolling_coefficient: 0.03,
            grade: 14f64.to_radians(),
            frontal_area: 1.0,
            drag_coefficient: 0.75,
            air_density: STANDARD_AIR_DENSITY,
            wheel_radius: 0.5 * 6.0 * 0.0254,
            acceleration: 0.556,
            speed: 5.56,
        }
    }

    /// The example's environment (rolling coefficient, grade, frontal area, drag, air) for
    /// `vehicle`: its mass and sprocket radius, sized for its top track speed and the linear
    /// acceleration its sprocket limit gives.
    pub fn for_vehicle(vehicle: &Vehicle) -> Self {
        Self {
            mass: vehicle.mass(),
            wheel_radius: vehicle.sprocket_radius,
            acceleration: vehicle.max_sprocket_accel * vehicle.sprocket_radius,
            speed: vehicle.max_track_speed(),
            ..Self::three_wheel_example()
        }
    }

    /// The three-wheel robot's environment with the vehicle quantities of the tricycle
    /// `vehicle`: its mass, drive-wheel radius, top speed `r max_drive_speed` and the
    /// acceleration its drive limit gives, `r max_drive_accel`.
    pub fn for_tricycle(vehicle: &Tricycle) -> Self {
        Self {
            mass: vehicle.mass,
            wheel_radius: vehicle.wheel_radius,
            acceleration: vehicle.max_drive_accel * vehicle.wheel_radius,
            speed: vehicle.max_speed(),
            ..Self::three_wheel_example()
        }
    }

    /// Refuses non-finite or out-of-range inputs, naming the first.
    pub fn validate(&self) -> Result<(), SizingError> {
        let checks: [(&'static str, f64, bool, &'static str); 9] = [
            ("mass", self.mass, self.mass > 0.0, "must be > 0 kg"),
            (
                "rolling_coefficient",
                self.rolling_coefficient,
                self.rolling_coefficient >= 0.0,
                "must be >= 0",
            ),
            (
                "grade",
                self.grade,
                (0.0..=std::f64::consts::FRAC_PI_2).contains(&self.grade),
                "must be within 0 to pi/2 rad",
            ),
            (
                "frontal_area",
                self.frontal_area,
                self.frontal_area >= 0.0,
                "must be >= 0 m^2",
            ),
            (
                "drag_coefficient",
                self.drag_coefficient,
                self.drag_coefficient >= 0.0,
                "must be >= 0",
            ),
            (
                "air_density",
                self.air_density,
                self.air_density >= 0.0,
                "must be >= 0 kg/m^3",
            ),
            (
                "wheel_radius",
                self.wheel_radius,
                self.wheel_radius > 0.0,
                "must be > 0 m",
            ),
            (
                "acceleration",
                self.acceleration,
                self.acceleration >= 0.0,
                "must be >= 0 m/s^2",
            ),
            ("speed", self.speed, self.speed >= 0.0, "must be >= 0 m/s"),
        ];
        for (field, value, ok, reason) in checks {
            if !(value.is_finite() && ok) {
                return Err(SizingError::Input {
                    field,
                    value,
                    reason,
                });
            }
        }
        Ok(())
    }
}

/// One sizing case: the force the wheels must deliver, their torque and the power.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveCase {
    /// Tractive force (N).
    pub force: f64,
    /// Wheel torque `F r` (N m), all driven wheels together.
    pub torque: f64,
    /// Power `F v` at the sizing speed (W).
    pub power: f64,
}

/// The road-load figures of [`size`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizing {
    /// Rolling resistance `C_rr m g` (N).
    pub rolling_resistance: f64,
    /// Acceleration force `m a` (N).
    pub acceleration_force: f64,
    /// Grade force `m g sin(theta)` (N).
    pub grade_force: f64,
    /// Aerodynamic drag `0.5 rho A c_d v^2` (N).
    pub drag: f64,
    /// All four together (N).
    pub total_force: f64,
    /// Wheel torque for the total force (N m).
    pub total_torque: f64,
    /// Wheel speed at the sizing speed, `v / r` (rad/s).
    pub wheel_speed: f64,
    /// Cruising on the level: rolling resistance and drag.
    pub cruise: DriveCase,
    /// Climbing the grade at speed: rolling resistance, drag and grade force.
    pub grade_climb: DriveCase,
    /// Accelerating on the level at speed: rolling resistance, drag and acceleration force.
    pub accelerating: DriveCase,
}

/// Why sizing failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SizingError {
    /// An input is out of range.
    #[error("{field} = {value}: {reason}")]
    Input {
        /// The input's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// The turning model has no sprocket speeds for the turn.
    #[error("no sprocket speeds for the turn: {0}")]
    Model(#[from] ModelError),
    /// The physics found no steady turn.
    #[error("no steady turn: {0}")]
    Physics(#[from] PhysicsError),
}

/// The road load of `inputs` (see the module docs for the formulas).
pub fn size(inputs: &SizingInputs) -> Result<Sizing, SizingError> {
    inputs.validate()?;
    let i = inputs;
    let weight = i.mass * GRAVITY;
    let rolling_resistance = i.rolling_coefficient * weight;
    let acceleration_force = i.mass * i.acceleration;
    let grade_force = weight * i.grade.sin();
    let drag = 0.5 * i.air_density * i.frontal_area * i.drag_coefficient * i.speed * i.speed;
    let case = |force: f64| DriveCase {
        force,
        torque: force * i.wheel_radius,
        power: force * i.speed,
    };
    let total_force = rolling_resistance + acceleration_force + grade_force + drag;
    Ok(Sizing {
        rolling_resistance,
        acceleration_force,
        grade_force,
        drag,
        total_force,
        total_torque: total_force * i.wheel_radius,
        wheel_speed: i.speed / i.wheel_radius,
        cruise: case(rolling_resistance + drag),
        grade_climb: case(rolling_resistance + drag + grade_force),
        accelerating: case(rolling_resistance + drag + acceleration_force),
    })
}

/// What a steady turn costs a tracked vehicle, from the MWD friction forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurningResistance {
    /// Path radius of the turn (m, > 0; left turn).
    pub radius: f64,
    /// Path speed of the turn (m/s): the one asked for, or less where the sprocket limit
    /// allows no more at that radius.
    pub speed: f64,
    /// The sprocket speeds that drive it (rad/s), from the turning model's inverse.
    pub sprockets: SprocketSpeeds,
    /// Ground force along body x on the left and right track (N): what each sprocket must
    /// push with in the steady turn.
    pub track_forces: (f64, f64),
    /// Sprocket torques `r F` (N m), left and right.
    pub sprocket_torques: (f64, f64),
    /// The moment the tracks' forces make about the centre, `(F_r - F_l) d / 2` (N m): the
    /// ground's resistance to turning they overcome.
    pub turning_moment: f64,
    /// Mechanical power the sprockets deliver, `T_l w_l + T_r w_r` (W): the friction
    /// dissipated in the turn.
    pub power: f64,
}

/// The steady left turn of path radius `radius` (m) at path speed `speed` (m/s) of `vehicle`,
/// driven at the sprocket speeds `model` gives for it and costed by the MWD physics.
pub fn turning_resistance(
    vehicle: &Vehicle,
    model: &TurningModel,
    radius: f64,
    speed: f64,
) -> Result<TurningResistance, SizingError> {
    let bad = |field, value, reason| SizingError::Input {
        field,
        value,
        reason,
    };
    if !(radius.is_finite() && radius > 0.0) {
        return Err(bad("turn_radius", radius, "must be > 0 m"));
    }
    if !(speed.is_finite() && speed > 0.0) {
        return Err(bad("turn_speed", speed, "must be > 0 m/s"));
    }
    let curvature = 1.0 / radius;
    // Sprocket rad/s per m/s at a speed every curvature allows (the fitted and ideal
    // models' gains do not depend on speed).
    const PROBE: f64 = 0.01;
    let gain = model.inverse(curvature, PROBE)?.max_abs() / PROBE;
    let speed = speed.min(vehicle.max_sprocket_speed / gain * (1.0 - 1e-9));
    let sprockets = model.inverse(curvature, speed)?;
    let turn = MwdSolver::new(vehicle).solve(sprockets)?;
    let (left, right) = turn.track_forces();
    let r = vehicle.sprocket_radius;
    let torques = (r * left, r * right);
    Ok(TurningResistance {
        radius,
        speed,
        sprockets,
        track_forces: (left, right),
        sprocket_torques: torques,
        turning_moment: 0.5 * vehicle.gauge * (right - left),
        power: torques.0 * sprockets.left + torques.1 * sprockets.right,
    })
}

/// What a hub motor can give its wheel: the torque at the current limit and the wheel speed
/// at which the back-EMF reaches the supply voltage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorReach {
    /// `N K_t i_max` (N m).
    pub peak_torque: f64,
    /// `V_supply / (N K_b)` (rad/s), the no-load top speed of the wheel.
    pub top_wheel_speed: f64,
}

impl MotorReach {
    /// The reach of `motor` (tau = N K_t i_a, w_m = N w_s, e_a = K_b w_m).
    pub fn of(motor: &HubMotor) -> Self {
        Self {
            peak_torque: motor.gear_ratio * motor.torque_constant * motor.max_current,
            top_wheel_speed: motor.supply_voltage / (motor.gear_ratio * motor.back_emf_constant),
        }
    }

    /// True when the motor gives `case`'s wheel torque (N m) at wheel speed `speed` (rad/s):
    /// the torque within the peak, and the back-EMF plus the resistive drop of the current
    /// that torque takes, `K_b N w_s + R_a tau / (N K_t)`, within the supply.
    pub fn covers(&self, motor: &HubMotor, torque: f64, speed: f64) -> bool {
        let current = torque.abs() / (motor.gear_ratio * motor.torque_constant);
        let volts =
            motor.back_emf_constant * motor.gear_ratio * speed.abs() + motor.resistance * current;
        torque.abs() <= self.peak_torque && volts <= motor.supply_voltage
    }
}

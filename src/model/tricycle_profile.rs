//! The front-steer tricycle's vehicle profile: steering geometry, drive and steering limits,
//! footprint about the rear-axle midpoint, mass and the hub motor.

use super::profile::VehicleKind;
use super::tricycle::{TricycleError, TricycleKinematics};
use super::vehicle::{check_name_and_kind, invalid, parse_toml, range, FieldRange, VehicleError};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// The brushless hub motor that drives the front wheel (second paper, eqs. 48-51):
/// `V_a = R_a i_a + L_a di_a/dt + K_b w_m`, `tau_m = K_t i_a`, `tau = N tau_m`, `w_m = N w_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HubMotor {
    /// Armature resistance `R_a` (ohm).
    pub resistance: f64,
    /// Armature inductance `L_a` (H).
    pub inductance: f64,
    /// Back-EMF constant `K_b` (V s/rad).
    pub back_emf_constant: f64,
    /// Torque constant `K_t` (N m/A).
    pub torque_constant: f64,
    /// Gear ratio `N` from the wheel to the rotor (1 for a direct hub drive).
    pub gear_ratio: f64,
    /// Supply voltage, the largest `|V_a|` (V).
    pub supply_voltage: f64,
    /// Current limit of the drive electronics, the largest `|i_a|` (A).
    pub max_current: f64,
}

/// A front-steer tricycle, in SI units. Its pose is that of the rear-axle midpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tricycle {
    /// Human-readable name.
    pub name: String,
    /// Always [`VehicleKind::Tricycle`] (the key that tells the profile's kind).
    pub kind: VehicleKind,
    /// Wheel base `d`: front wheel contact to the rear-axle midpoint (m).
    pub wheel_base: f64,
    /// Distance between the two rear wheels (m).
    pub rear_track: f64,
    /// Front (drive) wheel radius `r` (m).
    pub wheel_radius: f64,
    /// Largest steering angle magnitude `gamma_max` (rad, in (0, pi/2]); at pi/2 the robot
    /// can turn in place about the rear-axle midpoint.
    pub max_steering_angle: f64,
    /// Largest steering rate magnitude (rad/s).
    pub max_steering_rate: f64,
    /// Largest drive-wheel speed magnitude (rad/s).
    pub max_drive_speed: f64,
    /// Largest drive-wheel angular acceleration magnitude (rad/s²).
    pub max_drive_accel: f64,
    /// Collision footprint length along body x (m), centred at `footprint_offset`.
    pub footprint_length: f64,
    /// Collision footprint width along body y (m), centred on the body x axis.
    pub footprint_width: f64,
    /// Where the footprint's centre lies ahead of the rear-axle midpoint (m).
    pub footprint_offset: f64,
    /// Mass with battery `m` (kg).
    pub mass: f64,
    /// Yaw moment of inertia about the rear-axle midpoint `I` (kg m²).
    pub inertia: f64,
    /// Moment of inertia of one wheel about its axle `I_w` (kg m²).
    pub wheel_inertia: f64,
    /// The drive wheel's hub motor.
    pub motor: HubMotor,
}

/// Keys a tricycle profile must set, with what each one is.
const REQUIRED_KEYS: [(&str, &str); 16] = [
    ("name", "a human-readable name, in quotes"),
    ("kind", "the vehicle kind, \"tricycle\""),
    ("wheel_base", "front wheel to rear-axle midpoint d, m"),
    ("rear_track", "distance between the rear wheels, m"),
    ("wheel_radius", "front wheel radius r, m"),
    ("max_steering_angle", "steering angle limit, rad"),
    ("max_steering_rate", "steering rate limit, rad/s"),
    ("max_drive_speed", "drive wheel speed limit, rad/s"),
    ("max_drive_accel", "drive wheel acceleration limit, rad/s²"),
    ("footprint_length", "collision rectangle length, m"),
    ("footprint_width", "collision rectangle width, m"),
    (
        "footprint_offset",
        "rectangle centre ahead of the rear-axle midpoint, m",
    ),
    ("mass", "mass m, kg"),
    ("inertia", "yaw inertia about the rear-axle midpoint, kg m²"),
    ("wheel_inertia", "one wheel's inertia about its axle, kg m²"),
    ("motor", "the [motor] table of hub-motor constants"),
];

/// The ranges every tricycle profile is checked against (files, command line and service).
pub const TRICYCLE_RANGES: [FieldRange<Tricycle>; 13] = [
    range(
        "wheel_base",
        0.01,
        100.0,
        "must be within [0.01, 100] m",
        |v| v.wheel_base,
    ),
    range(
        "rear_track",
        0.01,
        100.0,
        "must be within [0.01, 100] m",
        |v| v.rear_track,
    ),
    range(
        "wheel_radius",
        0.001,
        10.0,
        "must be within [0.001, 10] m",
        |v| v.wheel_radius,
    ),
    range(
        "max_steering_angle",
        0.01,
        FRAC_PI_2,
        "must be within [0.01, pi/2] rad",
        |v| v.max_steering_angle,
    ),
    range(
        "max_steering_rate",
        0.01,
        100.0,
        "must be within [0.01, 100] rad/s",
        |v| v.max_steering_rate,
    ),
    range(
        "max_drive_speed",
        0.01,
        1e4,
        "must be within [0.01, 1e4] rad/s",
        |v| v.max_drive_speed,
    ),
    range(
        "max_drive_accel",
        0.01,
        1e5,
        "must be within [0.01, 1e5] rad/s²",
        |v| v.max_drive_accel,
    ),
    range(
        "footprint_length",
        0.01,
        100.0,
        "must be within [0.01, 100] m",
        |v| v.footprint_length,
    ),
    range(
        "footprint_width",
        0.01,
        100.0,
        "must be within [0.01, 100] m",
        |v| v.footprint_width,
    ),
    range(
        "footprint_offset",
        -100.0,
        100.0,
        "must be within [-100, 100] m",
        |v| v.footprint_offset,
    ),
    range("mass", 0.01, 1e6, "must be within [0.01, 1e6] kg", |v| {
        v.mass
    }),
    range(
        "inertia",
        1e-6,
        1e7,
        "must be within [1e-6, 1e7] kg m²",
        |v| v.inertia,
    ),
    range(
        "wheel_inertia",
        0.0,
        1e3,
        "must be within [0, 1000] kg m²",
        |v| v.wheel_inertia,
    ),
];

/// The ranges of the `[motor]` table.
pub const MOTOR_RANGES: [FieldRange<HubMotor>; 7] = [
    range(
        "motor.resistance",
        1e-4,
        1e3,
        "must be within [0.0001, 1000] ohm",
        |m| m.resistance,
    ),
    range(
        "motor.inductance",
        1e-7,
        10.0,
        "must be within [1e-7, 10] H",
        |m| m.inductance,
    ),
    range(
        "motor.back_emf_constant",
        1e-4,
        100.0,
        "must be within [0.0001, 100] V s/rad",
        |m| m.back_emf_constant,
    ),
    range(
        "motor.torque_constant",
        1e-4,
        100.0,
        "must be within [0.0001, 100] N m/A",
        |m| m.torque_constant,
    ),
    range(
        "motor.gear_ratio",
        0.01,
        1e3,
        "must be within [0.01, 1000]",
        |m| m.gear_ratio,
    ),
    range(
        "motor.supply_voltage",
        0.1,
        1e4,
        "must be within [0.1, 10000] V",
        |m| m.supply_voltage,
    ),
    range(
        "motor.max_current",
        0.01,
        1e4,
        "must be within [0.01, 10000] A",
        |m| m.max_current,
    ),
];

/// The shipped tricycle profile (`vehicles/tricycle.toml`), as TOML text.
pub const TRICYCLE_TOML: &str = include_str!("../../vehicles/tricycle.toml");

impl Tricycle {
    /// Parses and validates a tricycle profile from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, VehicleError> {
        Self::parse(text, None)
    }

    /// The second paper's robot as shipped in `vehicles/tricycle.toml`.
    pub fn paper_example() -> Self {
        Self::from_toml_str(TRICYCLE_TOML).expect("the shipped tricycle profile is valid")
    }

    pub(crate) fn parse(text: &str, file: Option<&str>) -> Result<Self, VehicleError> {
        let v: Tricycle = parse_toml(text, file, &REQUIRED_KEYS)?;
        v.validate()?;
        Ok(v)
    }

    /// Checks every field; the first violation is returned, naming the field.
    pub fn validate(&self) -> Result<(), VehicleError> {
        check_name_and_kind(
            &self.name,
            self.kind,
            VehicleKind::Tricycle,
            "a tricycle profile has kind = \"tricycle\"",
        )?;
        for range in &TRICYCLE_RANGES {
            range.check(self)?;
        }
        for range in &MOTOR_RANGES {
            range.check(&self.motor)?;
        }
        let (rear, front) = self.footprint_extent();
        // The rear axle and the front wheel's contact lie inside the footprint.
        if rear > 0.0 || front < self.wheel_base {
            return Err(invalid(
                "footprint_offset",
                self.footprint_offset,
                "must keep the rear axle and the front wheel inside the footprint: footprint_offset - footprint_length / 2 <= 0 <= wheel_base <= footprint_offset + footprint_length / 2",
            ));
        }
        if self.rear_track > self.footprint_width {
            return Err(invalid(
                "rear_track",
                self.rear_track,
                "must be at most footprint_width (the rear wheels lie inside the footprint)",
            ));
        }
        if self.max_drive_speed * self.wheel_radius > 100.0 {
            return Err(invalid(
                "max_drive_speed",
                self.max_drive_speed,
                "times wheel_radius must be at most 100 m/s",
            ));
        }
        Ok(())
    }

    /// The footprint's rear and front ends along body x from the rear-axle midpoint (m).
    pub fn footprint_extent(&self) -> (f64, f64) {
        let half = 0.5 * self.footprint_length;
        (self.footprint_offset - half, self.footprint_offset + half)
    }

    /// The kinematic model of this tricycle (eqs. 1-2).
    pub fn kinematics(&self) -> Result<TricycleKinematics, TricycleError> {
        TricycleKinematics::new(
            self.wheel_base,
            self.wheel_radius,
            self.max_steering_angle,
            self.max_drive_speed,
        )
    }

    /// Largest midpoint speed straight ahead, `r max_drive_speed` (m/s).
    pub fn max_speed(&self) -> f64 {
        self.wheel_radius * self.max_drive_speed
    }

    /// The profile as TOML text (round-trips through [`Tricycle::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a tricycle always serialises")
    }
}

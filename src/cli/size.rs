//! `trackplan size`: the road load a vehicle's drive must meet (rolling, acceleration, grade
//! and drag forces, wheel torque and power), and what a steady turn costs a tracked
//! vehicle's tracks or whether a tricycle's hub motor covers each case.

use super::{emit_json, outln, value, CliError};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use trackplan::model::sizing::{
    size, turning_resistance, DriveCase, MotorReach, Sizing, SizingInputs,
};
use trackplan::model::{ModelKind, Tricycle, TurningModel, Vehicle, VehicleProfile};

/// Arguments of `trackplan size`. Unset inputs come from the vehicle (mass, sprocket or
/// drive-wheel radius, top speed, the acceleration its wheel limit gives) and, for the environment,
/// from the three-wheel robot's sizing example (rolling coefficient 0.03, 14 degree grade,
/// 1 m^2 frontal area, drag coefficient 0.75) in standard air (1.225 kg/m^3).
#[derive(Debug, Args)]
pub struct SizeArgs {
    /// Vehicle profile (TOML) [default: the paper's Table 1].
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Mass (kg) [default: the vehicle's weight / g, or a tricycle's mass].
    #[arg(long, value_name = "KG", value_parser = value::positive)]
    pub mass: Option<f64>,
    /// Rolling-resistance coefficient.
    #[arg(long, value_name = "C", value_parser = value::non_negative)]
    pub rolling_coefficient: Option<f64>,
    /// Grade to climb (degrees, 0 to 90).
    #[arg(long, value_name = "DEG", value_parser = value::within(0.0, 90.0))]
    pub grade_deg: Option<f64>,
    /// Frontal area (m^2).
    #[arg(long, value_name = "M2", value_parser = value::non_negative)]
    pub frontal_area: Option<f64>,
    /// Aerodynamic drag coefficient.
    #[arg(long, value_name = "C", value_parser = value::non_negative)]
    pub drag_coefficient: Option<f64>,
    /// Air density (kg/m^3).
    #[arg(long, value_name = "RHO", value_parser = value::non_negative)]
    pub air_density: Option<f64>,
    /// Driven wheel radius (m) [default: the sprocket or drive-wheel radius].
    #[arg(long, value_name = "M", value_parser = value::positive)]
    pub wheel_radius: Option<f64>,
    /// Acceleration to size for (m/s^2).
    #[arg(long, value_name = "A", value_parser = value::non_negative)]
    pub acceleration: Option<f64>,
    /// Speed to size for (m/s) [default: the top speed].
    #[arg(long, value_name = "V", value_parser = value::non_negative)]
    pub speed: Option<f64>,
    /// Path radius of the steady turn whose track forces are reported (m; tracked vehicles).
    #[arg(long, value_name = "M", default_value_t = 1.0, value_parser = value::positive)]
    pub turn_radius: f64,
    /// Path speed of that turn (m/s), lowered to what the sprocket limit allows at that
    /// radius [default: the top track speed].
    #[arg(long, value_name = "V", value_parser = value::positive)]
    pub turn_speed: Option<f64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `trackplan size`.
pub fn run(args: SizeArgs) -> Result<(), CliError> {
    let vehicle = VehicleProfile::load_or_default(args.vehicle.as_deref())?;
    let base = match &vehicle {
        VehicleProfile::Tracked(v) => SizingInputs::for_vehicle(v),
        VehicleProfile::Tricycle(t) => SizingInputs::for_tricycle(t),
    };
    let inputs = SizingInputs {
        mass: args.mass.unwrap_or(base.mass),
        rolling_coefficient: args.rolling_coefficient.unwrap_or(base.rolling_coefficient),
        grade: args.grade_deg.map_or(base.grade, f64::to_radians),
        frontal_area: args.frontal_area.unwrap_or(base.frontal_area),
        drag_coefficient: args.drag_coefficient.unwrap_or(base.drag_coefficient),
        air_density: args.air_density.unwrap_or(base.air_density),
        wheel_radius: args.wheel_radius.unwrap_or(base.wheel_radius),
        acceleration: args.acceleration.unwrap_or(base.acceleration),
        speed: args.speed.unwrap_or(base.speed),
    };
    let s = size(&inputs)?;
    let case =
        |c: &DriveCase| json!({"force_n": c.force, "torque_nm": c.torque, "power_w": c.power});
    let mut value = json!({
        "status": "ok",
        "vehicle_kind": vehicle.kind(),
        "inputs": {
            "mass_kg": inputs.mass, "rolling_coefficient": inputs.rolling_coefficient,
            "grade_rad": inputs.grade, "frontal_area_m2": inputs.frontal_area,
            "drag_coefficient": inputs.drag_coefficient, "air_density_kg_m3": inputs.air_density,
            "wheel_radius_m": inputs.wheel_radius, "acceleration_mps2": inputs.acceleration,
            "speed_mps": inputs.speed,
        },
        "rolling_resistance_n": s.rolling_resistance,
        "acceleration_force_n": s.acceleration_force,
        "grade_force_n": s.grade_force,
        "aerodynamic_drag_n": s.drag,
        "total_tractive_force_n": s.total_force,
        "wheel_torque_nm": s.total_torque,
        "wheel_speed_rad_s": s.wheel_speed,
        "cruise": case(&s.cruise),
        "grade": case(&s.grade_climb),
        "accelerating": case(&s.accelerating),
    });
    if !args.json {
        outln!(
            "inputs: {:.3} kg, rolling {}, grade {:.2} deg, {} m^2 x c_d {} in {} kg/m^3, wheel radius {} m, {} m/s^2, {} m/s",
            inputs.mass, inputs.rolling_coefficient, inputs.grade.to_degrees(), inputs.frontal_area,
            inputs.drag_coefficient, inputs.air_density, inputs.wheel_radius, inputs.acceleration, inputs.speed
        )?;
        outln!(
            "forces: rolling {:.3} N, acceleration {:.3} N, grade {:.3} N, drag {:.3} N; total {:.3} N, wheel torque {:.3} N m at {:.2} rad/s",
            s.rolling_resistance, s.acceleration_force, s.grade_force, s.drag, s.total_force, s.total_torque, s.wheel_speed
        )?;
        for (name, c) in [
            ("cruise", &s.cruise),
            ("grade", &s.grade_climb),
            ("accelerating", &s.accelerating),
        ] {
            outln!(
                "  {name:<13} {:>9.3} N {:>9.3} N m {:>10.2} W",
                c.force,
                c.torque,
                c.power
            )?;
        }
    }
    match &vehicle {
        VehicleProfile::Tracked(v) => tracked_turn(&args, v, &mut value)?,
        VehicleProfile::Tricycle(t) => motor(&args, t, &s, &mut value)?,
    }
    if args.json {
        emit_json(&value)?;
    }
    Ok(())
}

/// A tracked vehicle's steady turn: its sprocket speeds, track forces and power.
fn tracked_turn(
    args: &SizeArgs,
    vehicle: &Vehicle,
    value: &mut serde_json::Value,
) -> Result<(), CliError> {
    let model = TurningModel::build(ModelKind::Fitted, vehicle)?;
    let turn_speed = args.turn_speed.unwrap_or(vehicle.max_track_speed());
    let t = turning_resistance(vehicle, &model, args.turn_radius, turn_speed)?;
    value["turning"] = json!({
        "radius_m": t.radius, "speed_mps": t.speed,
        "sprockets_rad_s": [t.sprockets.left, t.sprockets.right],
        "track_forces_n": [t.track_forces.0, t.track_forces.1],
        "sprocket_torques_nm": [t.sprocket_torques.0, t.sprocket_torques.1],
        "turning_moment_nm": t.turning_moment, "power_w": t.power,
    });
    if args.json {
        return Ok(());
    }
    outln!(
        "turn of radius {} m at {:.3} m/s: sprockets {:.2} / {:.2} rad/s, track forces {:.2} / {:.2} N, torques {:.3} / {:.3} N m, turning moment {:.2} N m, {:.2} W",
        t.radius, t.speed, t.sprockets.left, t.sprockets.right, t.track_forces.0, t.track_forces.1,
        t.sprocket_torques.0, t.sprocket_torques.1, t.turning_moment, t.power
    )
}

/// A tricycle's hub motor against the three cases: its peak torque and top wheel speed, and
/// whether it covers each.
fn motor(
    args: &SizeArgs,
    tricycle: &Tricycle,
    s: &Sizing,
    value: &mut serde_json::Value,
) -> Result<(), CliError> {
    let reach = MotorReach::of(&tricycle.motor);
    let covers = |c: &DriveCase| reach.covers(&tricycle.motor, c.torque, s.wheel_speed);
    value["motor"] = json!({
        "peak_torque_nm": reach.peak_torque,
        "top_wheel_speed_rad_s": reach.top_wheel_speed,
        "covers": {
            "cruise": covers(&s.cruise),
            "grade": covers(&s.grade_climb),
            "accelerating": covers(&s.accelerating),
        },
    });
    if args.json {
        return Ok(());
    }
    let yes = |b: bool| if b { "yes" } else { "no" };
    outln!(
        "hub motor: peak {:.3} N m, top wheel speed {:.2} rad/s; covers cruise {}, grade {}, accelerating {}",
        reach.peak_torque,
        reach.top_wheel_speed,
        yes(covers(&s.cruise)),
        yes(covers(&s.grade_climb)),
        yes(covers(&s.accelerating))
    )
}

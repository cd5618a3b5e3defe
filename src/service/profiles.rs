//! Vehicle profiles of either kind to and from `VehicleProfile` messages: a message without a
//! kind is a tracked vehicle, as it was before tricycles, so existing clients keep working.

use super::proto;
use super::status::FieldViolation;
use crate::model::{
    HubMotor, MeasuredTurning, Tricycle, Vehicle, VehicleError, VehicleKind, VehicleProfile,
};

/// A vehicle profile message as a validated profile of its kind; violations name
/// `field.<key>` (`field.tricycle.<key>` for a tricycle's own fields).
pub(crate) fn vehicle_from_profile(
    p: &proto::VehicleProfile,
    field: &str,
) -> Result<VehicleProfile, FieldViolation> {
    match proto::VehicleKind::try_from(p.kind) {
        Ok(proto::VehicleKind::Unspecified | proto::VehicleKind::Tracked) => {
            if p.tricycle.is_some() {
                return Err(FieldViolation::new(
                    format!("{field}.tricycle"),
                    "is set on a tracked profile: set kind = VEHICLE_KIND_TRICYCLE, or leave it unset",
                ));
            }
            tracked(p, field).map(VehicleProfile::Tracked)
        }
        Ok(proto::VehicleKind::Tricycle) => tricycle(p, field).map(VehicleProfile::Tricycle),
        Err(_) => Err(FieldViolation::new(
            format!("{field}.kind"),
            format!(
                "unknown vehicle kind {}; expected VEHICLE_KIND_TRACKED or _TRICYCLE",
                p.kind
            ),
        )),
    }
}

/// The violation a profile's validation error is, named by its key.
fn violation(e: VehicleError, field: &str, table: &str) -> FieldViolation {
    match e {
        VehicleError::Invalid { field: key, .. } => {
            let key = if table.is_empty() || key.starts_with("footprint") || key == "name" {
                key.to_string()
            } else {
                format!("{table}.{key}")
            };
            FieldViolation::new(format!("{field}.{key}"), e.to_string())
        }
        e => FieldViolation::new(field, e.to_string()),
    }
}

fn tracked(p: &proto::VehicleProfile, field: &str) -> Result<Vehicle, FieldViolation> {
    let vehicle = Vehicle {
        name: p.name.clone(),
        kind: VehicleKind::Tracked,
        gauge: p.gauge,
        contact_length: p.contact_length,
        sprocket_radius: p.sprocket_radius,
        axles: p.axles,
        weight: p.weight,
        friction: p.friction,
        footprint_length: p.footprint_length,
        footprint_width: p.footprint_width,
        footprint_offset: p.footprint_offset,
        max_sprocket_speed: p.max_sprocket_speed,
        max_sprocket_accel: p.max_sprocket_accel,
        turning: p.turning.as_ref().map(|t| MeasuredTurning {
            c1: t.c1,
            c2: t.c2,
            c3: t.c3,
            c4: t.c4,
            icr_offset: t.icr_offset,
        }),
    };
    vehicle.validate().map_err(|e| violation(e, field, ""))?;
    Ok(vehicle)
}

fn tricycle(p: &proto::VehicleProfile, field: &str) -> Result<Tricycle, FieldViolation> {
    let Some(t) = &p.tricycle else {
        return Err(FieldViolation::new(
            format!("{field}.tricycle"),
            "is required for kind = VEHICLE_KIND_TRICYCLE",
        ));
    };
    let Some(m) = &t.motor else {
        return Err(FieldViolation::new(
            format!("{field}.tricycle.motor"),
            "is required: the hub motor's constants",
        ));
    };
    let track_fields = [
        ("gauge", p.gauge),
        ("contact_length", p.contact_length),
        ("sprocket_radius", p.sprocket_radius),
        ("axles", f64::from(p.axles)),
        ("weight", p.weight),
        ("friction", p.friction),
        ("max_sprocket_speed", p.max_sprocket_speed),
        ("max_sprocket_accel", p.max_sprocket_accel),
    ];
    if let Some((key, _)) = track_fields.iter().find(|(_, v)| *v != 0.0) {
        return Err(FieldViolation::new(
            format!("{field}.{key}"),
            "is a track field: a tricycle leaves it unset",
        ));
    }
    if p.turning.is_some() {
        return Err(FieldViolation::new(
            format!("{field}.turning"),
            "is a tracked vehicle's measured turning: a tricycle leaves it unset",
        ));
    }
    let vehicle = Tricycle {
        name: p.name.clone(),
        kind: VehicleKind::Tricycle,
        wheel_base: t.wheel_base,
        rear_track: t.rear_track,
        wheel_radius: t.wheel_radius,
        max_steering_angle: t.max_steering_angle,
        max_steering_rate: t.max_steering_rate,
        max_drive_speed: t.max_drive_speed,
        max_drive_accel: t.max_drive_accel,
        footprint_length: p.footprint_length,
        footprint_width: p.footprint_width,
        footprint_offset: p.footprint_offset,
        mass: t.mass,
        inertia: t.inertia,
        wheel_inertia: t.wheel_inertia,
        motor: HubMotor {
            resistance: m.resistance,
            inductance: m.inductance,
            back_emf_constant: m.back_emf_constant,
            torque_constant: m.torque_constant,
            gear_ratio: m.gear_ratio,
            supply_voltage: m.supply_voltage,
            max_current: m.max_current,
        },
    };
    vehicle
        .validate()
        .map_err(|e| violation(e, field, "tricycle"))?;
    Ok(vehicle)
}

/// A vehicle profile of either kind as a message.
pub fn profile_msg(v: &VehicleProfile) -> proto::VehicleProfile {
    match v {
        VehicleProfile::Tracked(v) => tracked_msg(v),
        VehicleProfile::Tricycle(v) => tricycle_msg(v),
    }
}

fn tracked_msg(v: &Vehicle) -> proto::VehicleProfile {
    proto::VehicleProfile {
        name: v.name.clone(),
        gauge: v.gauge,
        contact_length: v.contact_length,
        sprocket_radius: v.sprocket_radius,
        axles: v.axles,
        weight: v.weight,
        friction: v.friction,
        footprint_length: v.footprint_length,
        footprint_width: v.footprint_width,
        footprint_offset: v.footprint_offset,
        max_sprocket_speed: v.max_sprocket_speed,
        max_sprocket_accel: v.max_sprocket_accel,
        turning: v.turning.as_ref().map(|t| proto::MeasuredTurning {
            c1: t.c1,
            c2: t.c2,
            c3: t.c3,
            c4: t.c4,
            icr_offset: t.icr_offset,
        }),
        kind: proto::VehicleKind::Tracked as i32,
        tricycle: None,
    }
}

fn tricycle_msg(v: &Tricycle) -> proto::VehicleProfile {
    let m = &v.motor;
    proto::VehicleProfile {
        name: v.name.clone(),
        footprint_length: v.footprint_length,
        footprint_width: v.footprint_width,
        footprint_offset: v.footprint_offset,
        kind: proto::VehicleKind::Tricycle as i32,
        tricycle: Some(proto::TricycleProfile {
            wheel_base: v.wheel_base,
            rear_track: v.rear_track,
            wheel_radius: v.wheel_radius,
            max_steering_angle: v.max_steering_angle,
            max_steering_rate: v.max_steering_rate,
            max_drive_speed: v.max_drive_speed,
            max_drive_accel: v.max_drive_accel,
            mass: v.mass,
            inertia: v.inertia,
            wheel_inertia: v.wheel_inertia,
            motor: Some(proto::HubMotor {
                resistance: m.resistance,
                inductance: m.inductance,
                back_emf_constant: m.back_emf_constant,
                torque_constant: m.torque_constant,
                gear_ratio: m.gear_ratio,
                supply_voltage: m.supply_voltage,
                max_current: m.max_current,
            }),
        }),
        ..proto::VehicleProfile::default()
    }
}

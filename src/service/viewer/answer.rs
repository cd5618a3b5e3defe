//! The viewer's answers as JSON: the served maps and vehicles, a map's picture, a plan with
//! its pictures and numbers, and errors as an HTTP status with a body naming the field.
//!
//! The pictures are drawn here, on the server, by [`crate::viz`], the code that draws `plan
//! --svg` and `plan --profile-svg`: the page shows the same picture the command line writes,
//! and [`PlotFrame`] tells it where the map lies in the picture's pixels for clicks.

use super::super::planner::Planned;
use super::super::state::{MapEntry, ServiceState, VehicleRecord};
use super::super::status;
use super::query::query_field;
use crate::map::{CollisionChecker, Footprint};
use crate::plan::PlanResult;
use crate::viz::{self, MapPicture, PlotFrame};
use axum::http::StatusCode;
use serde_json::{json, Value};
use tonic::{Code, Status};
use tonic_types::StatusExt;

/// How far past the plan's own least clearance the picture's clearance mark is searched for
/// (m), as `plan --svg` does.
const CLEARANCE_SLACK: f64 = 0.05;

/// The HTTP status of a service status: the request's fault 4xx, the server's 5xx.
pub(crate) fn http_status(code: Code) -> StatusCode {
    match code {
        Code::Ok => StatusCode::OK,
        Code::InvalidArgument | Code::OutOfRange => StatusCode::BAD_REQUEST,
        Code::NotFound => StatusCode::NOT_FOUND,
        // Well-formed, but not plannable on this map: occupied ends, no path, another version.
        Code::FailedPrecondition => StatusCode::UNPROCESSABLE_ENTITY,
        Code::ResourceExhausted => StatusCode::TOO_MANY_REQUESTS,
        Code::DeadlineExceeded => StatusCode::GATEWAY_TIMEOUT,
        Code::Unavailable => StatusCode::SERVICE_UNAVAILABLE,
        // The caller went away; nobody reads this answer (nginx's "client closed request").
        Code::Cancelled => StatusCode::from_u16(499).unwrap_or(StatusCode::BAD_REQUEST),
        _ => StatusCode::INTERNAL_SERVER_ERROR,
    }
}

/// The viewer key a reason without field violations is about, if any.
fn reason_field(reason: &str) -> Option<&'static str> {
    match reason {
        "map_not_found" | "map_version_mismatch" => Some("map"),
        "vehicle_not_found" => Some("vehicle"),
        "start_occupied" | "start_outside_map" => Some("start"),
        "goal_occupied" | "goal_outside_map" => Some("goal"),
        "timeout" => Some("budget_ms"),
        "deadline_exceeded" => Some("deadline_ms"),
        _ => None,
    }
}

/// The HTTP status and JSON body of a refused request: `{"error": {"status", "code",
/// "reason", "message", "field", "violations": [{"field", "description"}]}}`, with the
/// service's field names turned into the viewer's keys.
pub(crate) fn error_body(s: &Status) -> (StatusCode, Value) {
    let http = http_status(s.code());
    let reason = status::reason_of(s).unwrap_or_else(|| "internal".into());
    let violations: Vec<Value> = s
        .get_details_bad_request()
        .map(|b| b.field_violations)
        .unwrap_or_default()
        .into_iter()
        .map(|v| json!({"field": query_field(&v.field), "description": v.description}))
        .collect();
    let field = violations
        .first()
        .and_then(|v| v["field"].as_str().map(str::to_string))
        .or_else(|| reason_field(&reason).map(str::to_string));
    let body = json!({
        "error": {
            "status": http.as_u16(),
            "code": format!("{:?}", s.code()),
            "reason": reason,
            "message": s.message(),
            "field": field,
            "violations": violations,
        }
    });
    (http, body)
}

/// The body of a refusal made before the request reached the service (`reason`, about
/// `field`), such as a body too large; `code` is the gRPC code of its kind, as in
/// [`error_body`].
pub(crate) fn refusal(
    http: StatusCode,
    code: Code,
    reason: &str,
    field: &str,
    message: String,
) -> Value {
    json!({
        "error": {
            "status": http.as_u16(),
            "code": format!("{code:?}"),
            "reason": reason,
            "message": message,
            "field": field,
            "violations": [{"field": field, "description": message}],
        }
    })
}

/// The served maps and vehicles, for the page's choices.
pub(crate) fn catalogue(state: &ServiceState) -> Value {
    let maps: Vec<Value> = state
        .maps()
        .iter()
        .map(|m| {
            let g = m.handle.grid();
            let (w, h) = g.extent();
            json!({
                "id": m.id,
                "version": m.version_hex(),
                "width_m": w,
                "height_m": h,
                "resolution_m": g.resolution(),
                "origin": [g.origin().x, g.origin().y],
            })
        })
        .collect();
    let vehicles: Vec<Value> = state
        .vehicle_records()
        .iter()
        .map(|v| json!({"id": v.id, "name": v.vehicle.name(), "kind": v.vehicle.kind()}))
        .collect();
    json!({
        "maps": maps,
        "vehicles": vehicles,
        "models": ["fitted", "physics", "ideal"],
        "modes": ["tracked", "forward", "reverse"],
        "default_budget_ms": state.config.default_budget_ms,
    })
}

fn frame_json(f: &PlotFrame) -> Value {
    json!({
        "width_px": f.width_px,
        "height_px": f.height_px,
        "left_px": f.left_px,
        "top_px": f.top_px,
        "plot_width_px": f.plot_width_px,
        "plot_height_px": f.plot_height_px,
        "x_min": f.x_min,
        "x_max": f.x_max,
        "y_min": f.y_min,
        "y_max": f.y_max,
    })
}

fn drawing_failed(e: impl std::fmt::Display) -> Status {
    status::status(
        Code::Internal,
        "internal",
        format!("the picture could not be drawn: {e}"),
    )
}

fn footprint(vehicle: &VehicleRecord) -> Result<Footprint, Status> {
    // A served vehicle was validated when it was registered: a failure is the server's.
    let (length, width, offset) = vehicle.vehicle.footprint();
    Footprint::new(length, width)
        .and_then(|f| f.with_offset(offset))
        .map_err(drawing_failed)
}

/// A map alone, drawn for `vehicle`'s footprint: `{"map", "svg", "frame"}`.
pub(crate) fn map_answer(map: &MapEntry, vehicle: &VehicleRecord) -> Result<Value, Status> {
    let footprint = footprint(vehicle)?;
    let mut picture = MapPicture::new(map.handle.grid(), &footprint);
    picture.title = format!(
        "map {}: click and drag for the start, then the goal",
        map.id
    );
    let svg = picture.to_svg().map_err(drawing_failed)?;
    Ok(json!({
        "map": {"id": map.id, "version": map.version_hex()},
        "svg": svg,
        "frame": frame_json(&picture.frame()),
    }))
}

/// A plan with its numbers and pictures: `{"map", "vehicle", "model", "stats", "segments",
/// "svg", "frame", "profile_svg"}`. Lengths are m, times s (planning and queueing ms),
/// angles rad; `duration_s` and `profile_svg` are null for a start already at the goal.
pub(crate) fn plan_answer(planned: &Planned) -> Result<Value, Status> {
    let Planned {
        bound,
        timed,
        planner,
        ..
    } = planned;
    let plan = &timed.plan;
    let model = bound.input.model.to_string();
    let footprint = footprint(&bound.vehicle)?;
    let mut checker = CollisionChecker::new(bound.map.handle.clone(), footprint.clone());
    let mut points = Vec::new();
    if let Some(o) = &bound.obstacles {
        points = o.points().collect();
        checker = checker.with_obstacles(o.clone());
    }
    let ends = (bound.input.request.start, bound.input.request.goal);
    let grid = bound.map.handle.grid();
    let mut picture = viz::plan_picture(
        (grid, &checker),
        &footprint,
        points,
        ends,
        plan,
        CLEARANCE_SLACK,
    );
    let s = &plan.stats;
    picture.title = format!(
        "{model} model: {:.2} m, {} segments, {} cusps, min clearance {:.3} m",
        s.length, s.segments, s.cusps, s.min_clearance
    );
    let svg = picture.to_svg().map_err(drawing_failed)?;
    let profile_svg = match &timed.timed {
        Some(t) => Some(
            viz::actuator_profile_svg(&t.profile, &t.reference, &bound.vehicle.vehicle)
                .map_err(drawing_failed)?,
        ),
        None => None,
    };
    Ok(json!({
        "map": {"id": bound.map.id, "version": bound.map.version_hex()},
        "vehicle": {"id": bound.vehicle.id, "name": bound.vehicle.vehicle.name(), "kind": bound.vehicle.vehicle.kind()},
        "model": model,
        "min_turn_radius_m": planner.min_radius(),
        "stats": stats_json(planned),
        "segments": segments_json(plan),
        "svg": svg,
        "frame": frame_json(&picture.frame()),
        "profile_svg": profile_svg,
    }))
}

/// A plan's numbers: lengths m, times s (planning and queueing ms), angles rad, energy J;
/// the sprocket peak is a tracked vehicle's, the drive and steering peaks a tricycle's (null
/// for the other kind).
fn stats_json(planned: &Planned) -> Value {
    let s = &planned.timed.plan.stats;
    let timed = planned.timed.timed.as_ref();
    json!({
        "length_m": s.length,
        "reverse_length_m": s.reverse_length,
        "duration_s": timed.map(|t| t.profile.duration()),
        "min_clearance_m": s.min_clearance,
        "peak_sprocket_speed_rad_s": timed.and_then(|t| t.profile.sprockets()).map(|p| p.peak_sprocket_speed),
        "peak_drive_speed_rad_s": timed.and_then(|t| t.profile.steering()).map(|p| p.peak_drive_speed),
        "peak_steering_rate_rad_s": timed.and_then(|t| t.profile.steering()).map(|p| p.peak_steering_rate),
        "energy_j": timed.map(|t| t.profile.energy()),
        "cusps": s.cusps,
        "pivot_angle_rad": s.pivot_angle,
        "segments": s.segments,
        "planning_ms": s.planning_ms,
        "queue_ms": planned.queue_ms,
    })
}

/// Each segment's kind, length (m), direction and pivot angle (rad).
fn segments_json(plan: &PlanResult) -> Vec<Value> {
    plan.segments
        .iter()
        .map(|g| {
            json!({
                "kind": viz::kind_name(g.kind()),
                "length_m": g.travel(),
                "reverse": !g.is_pivot() && g.direction() < 0,
                "pivot_angle_rad": if g.is_pivot() { g.heading_change() } else { 0.0 },
            })
        })
        .collect()
}

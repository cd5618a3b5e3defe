//! Conversions between the `trackplan.v1` messages and the library's types, with the
//! validation that turns a malformed message into field violations (INVALID_ARGUMENT).
//!
//! **Advanced API**: public for the `trackplan` binary and the service tests.

use super::config::ServiceConfig;
use super::proto;
use super::state::{MapEntry, VehicleRecord};
use super::status::FieldViolation;
use crate::geometry::{Point2, Pose2};
use crate::map::{Cell, MapError, OccupancyGrid};
use crate::model::{
    FitCoefficients, FitReport, ModelKind, SprocketSpeeds, SteadyTurn, VehicleProfile,
};
use crate::path::{Direction, MotionState};
use crate::plan::{
    GoalTolerance, PlanMode, PlanRequest, PlanResult, Planner, Segment, SegmentKind, StageOutcome,
};
use crate::profile::{Reference, SprocketProfile, SteerProfile};
use std::time::Duration;

pub use crate::plan::limits::{MAX_POSE_COORDINATE as MAX_COORDINATE, MAX_YAW};
use crate::plan::limits::{MAX_POSITION_TOLERANCE, MAX_SAFETY_MARGIN};

/// Longest `request_id` (bytes).
pub const MAX_REQUEST_ID: usize = 128;

/// Which vehicle a request names.
#[derive(Debug, Clone, PartialEq)]
pub enum VehicleChoice {
    /// A registered id.
    Id(String),
    /// A profile sent inline.
    Inline(Box<VehicleProfile>),
}

/// A validated plan request.
#[derive(Debug, Clone)]
pub struct PlanInput {
    /// The caller's id.
    pub request_id: String,
    /// The map's id.
    pub map_id: String,
    /// The version the caller expects.
    pub map_version: Option<u64>,
    /// The vehicle.
    pub vehicle: VehicleChoice,
    /// The turning model.
    pub model: ModelKind,
    /// The library request; its budget is what the caller asked (the deadline may cut it).
    pub request: PlanRequest,
    /// Extra obstacle points.
    pub obstacles: Vec<Point2>,
    /// Leave out the dense poses.
    pub omit_poses: bool,
    /// Sample period of the profile and reference (s), when asked for.
    pub profile_period: Option<f64>,
    /// Add the plan as a VDA 5050 order.
    pub vda5050_order: bool,
    /// Sprocket speeds the start state is given by, turned into a motion by the vehicle's
    /// model (rad/s).
    pub start_sprockets: Option<SprocketSpeeds>,
}

pub use super::profiles::profile_msg;
pub use crate::profile::{MAX_SAMPLE_PERIOD, MIN_SAMPLE_PERIOD};

fn finite_coordinate(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_COORDINATE
}

/// A required pose; violations are added to `out`.
fn pose(p: Option<&proto::Pose2D>, field: &str, out: &mut Vec<FieldViolation>) -> Pose2 {
    let Some(p) = p else {
        out.push(FieldViolation::new(field, "is required"));
        return Pose2::default();
    };
    for (name, v) in [("x", p.x), ("y", p.y)] {
        if !finite_coordinate(v) {
            out.push(FieldViolation::new(
                format!("{field}.{name}"),
                format!("must be a finite number of metres within ±{MAX_COORDINATE:e}, got {v}"),
            ));
        }
    }
    if !(p.yaw.is_finite() && p.yaw.abs() <= MAX_YAW) {
        out.push(FieldViolation::new(
            format!("{field}.yaw"),
            format!(
                "must be a finite angle within ±{MAX_YAW:e} rad, got {}",
                p.yaw
            ),
        ));
    }
    Pose2::new(p.x, p.y, p.yaw)
}

/// A map id or vehicle id: 1 to 64 characters of `[A-Za-z0-9_.-]`, not starting with `.`
/// (ids name files in the served directories: no `.`, `..` or hidden files).
pub(crate) fn check_id(id: &str, field: &str) -> Result<(), FieldViolation> {
    let ok = !id.is_empty()
        && id.len() <= 64
        && !id.starts_with('.')
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'-'));
    if ok {
        Ok(())
    } else {
        Err(FieldViolation::new(
            field,
            format!(
                "must be 1 to 64 characters of A-Z a-z 0-9 _ . -, not starting with `.`, got \"{}\"",
                super::status::shown(id)
            ),
        ))
    }
}

/// A 16-hex-digit version.
pub(crate) fn parse_version(s: &str, field: &str) -> Result<u64, FieldViolation> {
    if s.len() == 16 {
        if let Ok(v) = u64::from_str_radix(s, 16) {
            return Ok(v);
        }
    }
    Err(FieldViolation::new(
        field,
        format!(
            "must be 16 hexadecimal digits (as Maps.Get reports), got \"{}\"",
            super::status::shown(s)
        ),
    ))
}

/// The plan mode of an enum value.
fn mode(value: i32) -> Result<PlanMode, FieldViolation> {
    match proto::PlanMode::try_from(value) {
        Ok(proto::PlanMode::Unspecified | proto::PlanMode::Tracked) => Ok(PlanMode::Tracked),
        Ok(proto::PlanMode::Forward) => Ok(PlanMode::Forward),
        Ok(proto::PlanMode::Reverse) => Ok(PlanMode::Reverse),
        Err(_) => Err(FieldViolation::new(
            "mode",
            format!("unknown mode {value}; expected PLAN_MODE_TRACKED, _FORWARD or _REVERSE"),
        )),
    }
}

/// The model kind of an enum value.
fn model(value: i32) -> Result<ModelKind, FieldViolation> {
    match proto::ModelKind::try_from(value) {
        Ok(proto::ModelKind::Unspecified | proto::ModelKind::Fitted) => Ok(ModelKind::Fitted),
        Ok(proto::ModelKind::Physics) => Ok(ModelKind::Physics),
        Ok(proto::ModelKind::Ideal) => Ok(ModelKind::Ideal),
        Ok(proto::ModelKind::Kinematic) => Ok(ModelKind::Kinematic),
        Err(_) => Err(FieldViolation::new(
            "model",
            format!("unknown model {value}; expected MODEL_KIND_FITTED, _PHYSICS or _IDEAL"),
        )),
    }
}

/// The vehicle a selector names (unset: the default vehicle).
pub(crate) fn vehicle_choice(
    selector: Option<&proto::VehicleSelector>,
    field: &str,
) -> Result<VehicleChoice, FieldViolation> {
    use proto::vehicle_selector::Vehicle as Sel;
    match selector.and_then(|s| s.vehicle.as_ref()) {
        None => Ok(VehicleChoice::Id(
            super::state::DEFAULT_VEHICLE_ID.to_string(),
        )),
        Some(Sel::VehicleId(id)) => {
            check_id(id, &format!("{field}.vehicle_id"))?;
            Ok(VehicleChoice::Id(id.clone()))
        }
        Some(Sel::Profile(p)) => Ok(VehicleChoice::Inline(Box::new(
            super::profiles::vehicle_from_profile(p, &format!("{field}.profile"))?,
        ))),
    }
}

/// A protobuf duration as a positive duration; violations name `field`.
fn duration(d: &prost_types::Duration, field: &str) -> Result<Duration, FieldViolation> {
    if d.seconds < 0 || d.nanos < 0 || d.nanos >= 1_000_000_000 || (d.seconds == 0 && d.nanos == 0)
    {
        return Err(FieldViolation::new(
            field,
            format!(
                "must be a positive duration, got {} s {} ns",
                d.seconds, d.nanos
            ),
        ));
    }
    Ok(Duration::new(d.seconds as u64, d.nanos as u32))
}

/// Validates a plan request against the server's limits.
pub fn plan_input(
    r: &proto::PlanRequest,
    config: &ServiceConfig,
) -> Result<PlanInput, Vec<FieldViolation>> {
    let mut out = Vec::new();
    if r.request_id.len() > MAX_REQUEST_ID {
        out.push(FieldViolation::new(
            "request_id",
            format!("is {} bytes; at most {MAX_REQUEST_ID}", r.request_id.len()),
        ));
    }
    if let Err(v) = check_id(&r.map_id, "map_id") {
        out.push(v);
    }
    let map_version = match &r.map_version {
        Some(s) => parse_version(s, "map_version")
            .map_err(|v| out.push(v))
            .ok(),
        None => None,
    };
    let start = pose(r.start.as_ref(), "start", &mut out);
    let goal = pose(r.goal.as_ref(), "goal", &mut out);
    let mut tolerance = GoalTolerance::default();
    if let Some(t) = &r.goal_tolerance {
        if !(t.position.is_finite() && t.position >= 0.0 && t.position <= MAX_POSITION_TOLERANCE) {
            out.push(FieldViolation::new(
                "goal_tolerance.position",
                format!(
                    "must be 0 (default) to {MAX_POSITION_TOLERANCE} m, got {}",
                    t.position
                ),
            ));
        } else if t.position > 0.0 {
            tolerance.position = t.position;
        }
        if t.any_yaw {
            tolerance.yaw = None;
        } else if !(t.yaw.is_finite() && t.yaw >= 0.0 && t.yaw <= std::f64::consts::PI) {
            out.push(FieldViolation::new(
                "goal_tolerance.yaw",
                format!("must be 0 (default) to pi rad, got {}", t.yaw),
            ));
        } else if t.yaw > 0.0 {
            tolerance.yaw = Some(t.yaw);
        }
    }
    let vehicle = vehicle_choice(r.vehicle.as_ref(), "vehicle").map_err(|v| out.push(v));
    let mode = mode(r.mode).map_err(|v| out.push(v));
    let model = model(r.model).map_err(|v| out.push(v));
    let budget = match &r.time_budget {
        None => Ok(config.default_budget()),
        Some(d) => duration(d, "time_budget").and_then(|b| {
            if b > config.max_budget() {
                Err(FieldViolation::new(
                    "time_budget",
                    format!(
                        "{:.3} s is more than this server's limit of {:.3} s",
                        b.as_secs_f64(),
                        config.max_budget().as_secs_f64()
                    ),
                ))
            } else {
                Ok(b)
            }
        }),
    }
    .map_err(|v| out.push(v));
    if r.obstacle_points.len() > config.max_obstacle_points {
        out.push(FieldViolation::new(
            "obstacle_points",
            format!(
                "{} points is more than this server's limit of {}",
                r.obstacle_points.len(),
                config.max_obstacle_points
            ),
        ));
    }
    let mut obstacles = Vec::with_capacity(r.obstacle_points.len());
    for (i, p) in r.obstacle_points.iter().enumerate() {
        if finite_coordinate(p.x) && finite_coordinate(p.y) {
            obstacles.push(Point2::new(p.x, p.y));
        } else {
            out.push(FieldViolation::new(
                format!("obstacle_points[{i}]"),
                format!(
                    "must be finite metres within ±{MAX_COORDINATE:e}, got ({}, {})",
                    p.x, p.y
                ),
            ));
            break;
        }
    }
    if !(r.safety_margin.is_finite() && (0.0..=MAX_SAFETY_MARGIN).contains(&r.safety_margin)) {
        out.push(FieldViolation::new(
            "safety_margin",
            format!(
                "must be 0 to {MAX_SAFETY_MARGIN} m, got {}",
                r.safety_margin
            ),
        ));
    }
    if let Some(p) = r.profile_sample_period {
        if !(p.is_finite() && (MIN_SAMPLE_PERIOD..=MAX_SAMPLE_PERIOD).contains(&p)) {
            out.push(FieldViolation::new(
                "profile_sample_period",
                format!("must be {MIN_SAMPLE_PERIOD} to {MAX_SAMPLE_PERIOD} s, got {p}"),
            ));
        }
    }
    let mut start_state = MotionState::REST;
    let mut start_sprockets = None;
    if let Some(st) = &r.start_state {
        match &st.sprockets {
            Some(s) if s.left.is_finite() && s.right.is_finite() => {
                start_sprockets = Some(SprocketSpeeds::new(s.left, s.right));
            }
            Some(s) => out.push(FieldViolation::new(
                "start_state.sprockets",
                format!("must be finite rad/s, got ({}, {})", s.left, s.right),
            )),
            None => {
                start_state = MotionState {
                    speed: st.speed,
                    curvature: st.curvature,
                };
            }
        }
    }
    let previous = if r.previous_segments.is_empty() {
        None
    } else {
        super::segments::previous_from_msgs(&r.previous_segments)
            .map_err(|v| out.push(v))
            .ok()
    };
    let (vehicle, mode, model, budget) = match (vehicle, mode, model, budget) {
        (Ok(v), Ok(m), Ok(k), Ok(b)) if out.is_empty() => (v, m, k, b),
        _ => return Err(out),
    };
    let mut request = PlanRequest::new(start, goal).with_mode(mode);
    request.tolerance = tolerance;
    request.time_budget = budget;
    request.safety_margin = r.safety_margin;
    request.start_state = start_state;
    request.previous = previous.map(Into::into);
    request.stop_when_blocked = r.stop_when_blocked;
    Ok(PlanInput {
        start_sprockets,
        request_id: r.request_id.clone(),
        map_id: r.map_id.clone(),
        map_version,
        vehicle,
        model,
        request,
        obstacles,
        omit_poses: r.omit_poses,
        profile_period: r.profile_sample_period,
        vda5050_order: r.vda5050_order,
    })
}

fn pose_msg(p: Pose2) -> proto::Pose2D {
    proto::Pose2D {
        x: p.x,
        y: p.y,
        yaw: p.yaw,
    }
}

fn segment_msg(s: &Segment) -> proto::Segment {
    let kind = match s.kind() {
        SegmentKind::Line => proto::SegmentKind::Line,
        SegmentKind::Arc => proto::SegmentKind::Arc,
        SegmentKind::Pivot => proto::SegmentKind::Pivot,
        SegmentKind::Transition => proto::SegmentKind::Transition,
    };
    let pivot = s.is_pivot();
    proto::Segment {
        kind: kind as i32,
        start: Some(pose_msg(s.start)),
        length: s.travel(),
        curvature: s.curvature(),
        curvature_end: s.curvature_end(),
        reverse: !pivot && s.direction() < 0,
        pivot_angle: if pivot { s.heading_change() } else { 0.0 },
        sprockets: s.command.sprockets().map(|w| proto::SprocketSpeeds {
            left: w.left,
            right: w.right,
        }),
        steering: s.command.steering().map(|c| proto::SteerCommand {
            steering_angle: c.steering_angle,
            drive_speed: c.drive_speed,
        }),
    }
}

/// The fitted constants as a message.
pub(crate) fn coefficients_msg(c: &FitCoefficients) -> proto::FitCoefficients {
    proto::FitCoefficients {
        c1: c.c1,
        c2: c.c2,
        c3: c.c3,
        c4: c.c4,
    }
}

fn model_kind_msg(kind: ModelKind) -> proto::ModelKind {
    match kind {
        ModelKind::Fitted => proto::ModelKind::Fitted,
        ModelKind::Physics => proto::ModelKind::Physics,
        ModelKind::Ideal => proto::ModelKind::Ideal,
        ModelKind::Kinematic => proto::ModelKind::Kinematic,
    }
}

/// A sprocket profile as a message.
pub(crate) fn sprocket_profile_msg(p: &SprocketProfile, period: f64) -> proto::SprocketProfile {
    proto::SprocketProfile {
        sample_period: period,
        duration: p.duration,
        energy: p.energy,
        peak_sprocket_speed: p.peak_sprocket_speed,
        outside_fitted_domain: p.outside_fitted_domain as u32,
        samples: p
            .samples
            .iter()
            .map(|s| proto::SprocketSample {
                t: s.t,
                left: s.wl,
                right: s.wr,
                torque_left: s.torque_l,
                torque_right: s.torque_r,
                power: s.power,
                in_fitted_domain: s.fitted_domain,
            })
            .collect(),
    }
}

/// A tricycle's steering profile as a message.
pub(crate) fn steering_profile_msg(p: &SteerProfile, period: f64) -> proto::SteeringProfile {
    proto::SteeringProfile {
        sample_period: period,
        duration: p.duration,
        energy: p.energy,
        peak_drive_speed: p.peak_drive_speed,
        peak_steering_rate: p.peak_steering_rate,
        samples: p
            .samples
            .iter()
            .map(|s| proto::SteeringSample {
                t: s.t,
                steering_angle: s.steering_angle,
                steering_rate: s.steering_rate,
                drive_speed: s.drive_speed,
                drive_torque: s.drive_torque,
                power: s.power,
            })
            .collect(),
    }
}

/// Tracking references as a message.
pub(crate) fn reference_msg(samples: &[Reference]) -> proto::TrackingReference {
    proto::TrackingReference {
        samples: samples
            .iter()
            .map(|r| proto::ReferenceSample {
                t: r.t,
                pose: Some(pose_msg(r.pose)),
                v: r.v,
                w: r.w,
                dv: r.dv,
                dw: r.dw,
                curvature: r.curvature,
                reverse: r.direction == Some(Direction::Reverse),
                pivot: r.direction.is_none(),
                segment: r.segment as u32,
                side_slip: r.side_slip,
                path_speed: r.v / r.side_slip.cos(),
            })
            .collect(),
    }
}

/// The answer to a successful plan.
pub(crate) fn plan_response(
    input: &PlanInput,
    map: &MapEntry,
    vehicle: &VehicleRecord,
    planner: &Planner,
    result: &PlanResult,
    queue_ms: f64,
) -> proto::PlanResponse {
    let s = &result.stats;
    proto::PlanResponse {
        request_id: input.request_id.clone(),
        map_id: map.id.clone(),
        map_version: map.version_hex(),
        model: Some(proto::ModelInfo {
            kind: model_kind_msg(planner.model().kind()) as i32,
            coefficients: vehicle.coefficients.as_ref().map(coefficients_msg),
            min_turn_radius: planner.min_radius(),
            vehicle_id: vehicle.id.clone(),
            vehicle_name: vehicle.vehicle.name().to_string(),
        }),
        segments: result.segments.iter().map(segment_msg).collect(),
        poses: if input.omit_poses {
            Vec::new()
        } else {
            result.poses.iter().copied().map(pose_msg).collect()
        },
        stats: Some(proto::PlanStats {
            planning_ms: s.planning_ms,
            expansions: s.expansions as u64,
            shots: s.shots as u64,
            length: s.length,
            reverse_length: s.reverse_length,
            cusps: s.cusps as u32,
            pivot_angle: s.pivot_angle,
            min_clearance: s.min_clearance,
            safety_margin: s.safety_margin,
            cost: s.cost,
            queue_ms,
            total_turning: s.total_turning,
            bending_energy: s.bending_energy,
            curvature_sign_changes: s.curvature_sign_changes as u32,
            max_curvature_jump: s.max_curvature_jump,
            segment_count: s.segments as u32,
            reused: s.reused,
            stopping: s.stopping,
            stages: s
                .stages
                .named()
                .iter()
                .map(|&(stage, report)| proto::StageReport {
                    stage: stage.to_string(),
                    outcome: stage_outcome(report.outcome) as i32,
                    ms: report.ms,
                })
                .collect(),
        }),
        profile: None,
        steering_profile: None,
        reference: None,
        path_yaw: if input.omit_poses {
            Vec::new()
        } else {
            result.path_yaw.clone()
        },
        vda5050_order_json: String::new(),
    }
}

/// A stage's outcome on the wire.
fn stage_outcome(outcome: StageOutcome) -> proto::StageOutcome {
    match outcome {
        StageOutcome::Skipped => proto::StageOutcome::Skipped,
        StageOutcome::Done => proto::StageOutcome::Done,
        StageOutcome::Stopped => proto::StageOutcome::Stopped,
    }
}

/// A map's description.
pub(crate) fn map_info(m: &MapEntry) -> proto::MapInfo {
    let g = m.handle.grid();
    proto::MapInfo {
        id: m.id.clone(),
        version: m.version_hex(),
        width: g.width() as u32,
        height: g.height() as u32,
        resolution: g.resolution(),
        origin: Some(proto::Point2D {
            x: g.origin().x,
            y: g.origin().y,
        }),
        occupied_fraction: g.occupied_fraction(),
        unknown_is_free: g.unknown_is_free(),
        source: m.source.clone(),
        speed_limited_cells: g.speed_mask().map_or(0, |s| s.limited_cells() as u32),
        speed_filter_type: g
            .speed_mask()
            .map_or(0, |s| u32::from(s.unit().filter_type())),
    }
}

/// A grid as a message.
pub(crate) fn grid_msg(g: &OccupancyGrid) -> proto::OccupancyGrid {
    proto::OccupancyGrid {
        width: g.width() as u32,
        height: g.height() as u32,
        resolution: g.resolution(),
        origin: Some(proto::Point2D {
            x: g.origin().x,
            y: g.origin().y,
        }),
        cells: g.cells().iter().map(|&c| c as u8).collect(),
        unknown_is_free: g.unknown_is_free(),
        costs: g.costs().map(<[u8]>::to_vec).unwrap_or_default(),
        speed_mask: g.speed_mask().map(super::masks::speed_mask_msg),
    }
}

/// A grid message as a validated grid; violations name `field.<key>`.
pub(crate) fn grid_from_msg(
    g: &proto::OccupancyGrid,
    field: &str,
) -> Result<OccupancyGrid, FieldViolation> {
    let (w, h) = (g.width as usize, g.height as usize);
    let expected = w.checked_mul(h);
    if expected != Some(g.cells.len()) {
        return Err(FieldViolation::new(
            format!("{field}.cells"),
            format!(
                "has {} bytes; width x height = {w} x {h} needs {}",
                g.cells.len(),
                w.saturating_mul(h)
            ),
        ));
    }
    let origin = g.origin.unwrap_or_default();
    if !(finite_coordinate(origin.x) && finite_coordinate(origin.y)) {
        return Err(FieldViolation::new(
            format!("{field}.origin"),
            format!("must be finite metres within ±{MAX_COORDINATE:e}"),
        ));
    }
    let mut cells = Vec::with_capacity(g.cells.len());
    for (i, &b) in g.cells.iter().enumerate() {
        cells.push(match b {
            0 => Cell::Free,
            1 => Cell::Occupied,
            2 => Cell::Unknown,
            _ => {
                return Err(FieldViolation::new(
                    format!("{field}.cells"),
                    format!("byte {i} is {b}; cells are 0 (free), 1 (occupied) or 2 (unknown)"),
                ))
            }
        });
    }
    OccupancyGrid::new(
        w,
        h,
        g.resolution,
        Pose2::new(origin.x, origin.y, 0.0),
        cells,
    )
    .and_then(|grid| {
        if g.costs.is_empty() {
            return Ok(grid);
        }
        grid.with_costs(g.costs.clone())
    })
    .map(|grid| grid.with_unknown_is_free(g.unknown_is_free))
    .map_err(|e| match e {
        MapError::CellCount { found, .. } if found == g.costs.len() => FieldViolation::new(
            format!("{field}.costs"),
            format!(
                "has {found} bytes; it must be empty or width x height = {w} x {h} = {} bytes",
                w.saturating_mul(h)
            ),
        ),
        MapError::CostValue { index, value } => FieldViolation::new(
            format!("{field}.costs"),
            format!("byte {index} is {value}; costs are 0 to 99 (100 is occupied)"),
        ),
        e => FieldViolation::new(field.to_string(), e.to_string()),
    })
    .and_then(|grid| {
        super::masks::with_speed_mask(grid, g.speed_mask.as_ref(), &format!("{field}.speed_mask"))
    })
}

/// A registered vehicle as a message.
pub(crate) fn vehicle_entry(r: &VehicleRecord) -> proto::VehicleEntry {
    proto::VehicleEntry {
        id: r.id.clone(),
        profile: Some(super::profiles::profile_msg(&r.vehicle)),
        coefficients: r.coefficients.as_ref().map(coefficients_msg),
        min_turn_radius: r.planner(ModelKind::Fitted).min_radius(),
    }
}

fn finite_or_none(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// A physics solve as a message.
pub(crate) fn solve_msg(t: &SteadyTurn) -> proto::TurningModelSolveResponse {
    let m = &t.motion;
    let standstill = m.forward_speed == 0.0 && m.lateral_speed == 0.0 && m.yaw_rate == 0.0;
    proto::TurningModelSolveResponse {
        icr_x: if m.yaw_rate == 0.0 { 0.0 } else { t.icr_x() },
        icr_y: if m.yaw_rate == 0.0 {
            None
        } else {
            finite_or_none(t.icr_y())
        },
        yaw_rate: m.yaw_rate,
        velocity_x: m.forward_speed,
        velocity_y: m.lateral_speed,
        path_radius: if standstill || m.yaw_rate == 0.0 {
            None
        } else {
            finite_or_none(t.path_radius())
        },
        side_slip: if standstill { 0.0 } else { t.side_slip() },
        residual: t.residual,
        iterations: t.iterations as u32,
        wheels: t
            .wheels
            .iter()
            .map(|w| proto::WheelForce {
                x: w.x,
                y: w.y,
                force_x: w.force_x,
                force_y: w.force_y,
            })
            .collect(),
    }
}

/// A fit as a message.
pub(crate) fn fit_msg(r: &FitReport) -> proto::TurningModelFitResponse {
    proto::TurningModelFitResponse {
        coefficients: Some(coefficients_msg(&r.coefficients)),
        points: r.points as u32,
        max_icr_y_error: r.max_rel_err_ry,
        rms_icr_y_error: r.rms_rel_err_ry,
        max_yaw_rate_error: r.max_rel_err_wz,
        rms_yaw_rate_error: r.rms_rel_err_wz,
    }
}

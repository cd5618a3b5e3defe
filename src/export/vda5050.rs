//! A plan as a VDA 5050 2.1 order: the message a master control sends an AGV.
//!
//! Every driving segment becomes one edge between two nodes, so a node stands at the start,
//! at every joint and at the end. An edge's `trajectory` is the segment's NURBS
//! ([`super::nurbs`]: exact for lines and arcs, within [`super::nurbs::CLOTHOID_TOLERANCE`]
//! for clothoids), its `length` the distance driven (m), its `orientation` tangential: 0
//! forward, pi in reverse (the body faces away from the direction of travel). Edges forbid
//! rotation (`rotationAllowed: false`): the heading is the trajectory's. A pivot, which
//! traces no curve, is a node: its `theta` is the heading after turning in place, and since
//! the edge before it forbids rotation, VDA 5050 has the AGV rotate on that node.
//! Consecutive pivots make one node.
//!
//! Each node's `theta` is the body heading there (rad, in `[-pi, pi]`), without side slip:
//! the robot stands still at the ends, cusps and pivots, and between them the heading is the
//! path's. `maxSpeed` (m/s) is the peak speed of a timed trajectory on the edge, when one is
//! given. Sequence ids count nodes and edges in driving order (nodes even, edges odd), as the
//! standard suggests; all are released (the base, no horizon).

use super::nurbs::{segment_nurbs, NurbsError};
use super::ExportError;
use crate::geometry::{wrap_angle, Pose2};
use crate::plan::{PlanResult, Segment, SegmentKind};
use crate::profile::Trajectory;
use serde::Serialize;

/// The protocol version written in every header.
pub const VDA5050_VERSION: &str = "2.1.0";
/// Sample period for the peak speed on each edge (s).
const SPEED_PERIOD: f64 = 0.005;

/// What the order says beyond the plan: who sends it to whom, where, and how exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderOptions {
    /// Header id of the message (counted per topic by the sender).
    pub header_id: u64,
    /// When the order is sent.
    pub timestamp: std::time::SystemTime,
    /// The AGV's manufacturer.
    pub manufacturer: String,
    /// The AGV's serial number.
    pub serial_number: String,
    /// Order id; node and edge ids are made from it.
    pub order_id: String,
    /// Update id of the order (0 for a new order).
    pub order_update_id: u64,
    /// The map the positions refer to.
    pub map_id: String,
    /// How far from a node the AGV may pass and still count it traversed (m, >= 0).
    pub allowed_deviation_xy: f64,
    /// How far its heading may be from a node's theta (rad, in `[0, pi]`).
    pub allowed_deviation_theta: f64,
}

impl Default for OrderOptions {
    fn default() -> Self {
        Self {
            header_id: 0,
            timestamp: std::time::SystemTime::now(),
            manufacturer: "trackplan".into(),
            serial_number: "0".into(),
            order_id: "order".into(),
            order_update_id: 0,
            map_id: "map".into(),
            allowed_deviation_xy: 0.1,
            allowed_deviation_theta: 0.1,
        }
    }
}

/// A VDA 5050 order message.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Order {
    /// Header id of the message.
    pub header_id: u64,
    /// ISO 8601 time in UTC, `YYYY-MM-DDTHH:MM:SS.mmmZ`.
    pub timestamp: String,
    /// Protocol version, [`VDA5050_VERSION`].
    pub version: String,
    /// The AGV's manufacturer.
    pub manufacturer: String,
    /// The AGV's serial number.
    pub serial_number: String,
    /// Order id.
    pub order_id: String,
    /// Order update id.
    pub order_update_id: u64,
    /// Nodes in driving order.
    pub nodes: Vec<Node>,
    /// Edges in driving order, each between consecutive nodes.
    pub edges: Vec<Edge>,
}

/// A node of an order.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Node {
    /// Unique node id.
    pub node_id: String,
    /// Position in the order's sequence (even numbers).
    pub sequence_id: u64,
    /// What happens there (such as a rotation in place).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node_description: Option<String>,
    /// Part of the base (true) or the horizon.
    pub released: bool,
    /// Where, and at what heading.
    pub node_position: NodePosition,
    /// Actions on the node (none are written).
    pub actions: Vec<Action>,
}

/// A node's position on the map.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct NodePosition {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading the AGV takes on the node (rad, `[-pi, pi]`).
    pub theta: f64,
    /// Deviation radius that still counts as traversed (m).
    #[serde(rename = "allowedDeviationXY")]
    pub allowed_deviation_xy: f64,
    /// Heading deviation allowed (rad).
    pub allowed_deviation_theta: f64,
    /// The map.
    pub map_id: String,
}

/// An edge of an order.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Edge {
    /// Unique edge id.
    pub edge_id: String,
    /// Position in the order's sequence (odd numbers).
    pub sequence_id: u64,
    /// The segment's kind and direction.
    pub edge_description: String,
    /// Part of the base (true) or the horizon.
    pub released: bool,
    /// The node the edge leaves.
    pub start_node_id: String,
    /// The node the edge reaches.
    pub end_node_id: String,
    /// Peak planned speed on the edge (m/s), when the plan was timed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Body heading relative to the tangent (rad): 0 forward, pi in reverse.
    pub orientation: f64,
    /// `TANGENTIAL`: [`Edge::orientation`] is relative to the direction of travel.
    pub orientation_type: String,
    /// Whether the AGV may rotate on the edge (never: it follows the trajectory's heading).
    pub rotation_allowed: bool,
    /// Distance driven (m).
    pub length: f64,
    /// The curve to follow.
    pub trajectory: NurbsTrajectory,
    /// Actions on the edge (none are written).
    pub actions: Vec<Action>,
}

/// An edge's trajectory as a NURBS.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct NurbsTrajectory {
    /// Degree.
    pub degree: usize,
    /// Knots in `[0, 1]`, control points plus degree plus one of them.
    pub knot_vector: Vec<f64>,
    /// Control points with weights.
    pub control_points: Vec<ControlPoint>,
}

/// A weighted control point (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ControlPoint {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Weight (> 0).
    pub weight: f64,
}

/// An action (the type exists for completeness: the export writes none).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Action {
    /// The action's type.
    pub action_type: String,
    /// Unique action id.
    pub action_id: String,
    /// `NONE`, `SOFT` or `HARD`.
    pub blocking_type: String,
}

/// The plan as an order (see the module notes); `trajectory`, the timed plan, gives each
/// edge's `maxSpeed`.
pub fn to_vda5050_order(
    plan: &PlanResult,
    options: &OrderOptions,
    trajectory: Option<&Trajectory>,
) -> Result<Order, ExportError> {
    validate(options)?;
    let speeds = trajectory.map(|t| peak_speeds(t, plan.segments.len()));
    let mut b = Builder {
        options,
        nodes: Vec::new(),
        edges: Vec::new(),
    };
    let first = match plan.segments.first() {
        Some(s) => s.start,
        None => *plan.poses.first().ok_or(ExportError::NoPose)?,
    };
    b.node(first, None)?;
    let mut pivot = 0.0;
    for (k, s) in plan.segments.iter().enumerate() {
        if s.is_pivot() {
            pivot += s.heading_change();
            b.turn_last(s.end(), pivot)?;
            continue;
        }
        pivot = 0.0;
        let speed = speeds.as_ref().map(|v| v[k]);
        b.edge(k, s, speed)?;
    }
    Ok(Order {
        header_id: options.header_id,
        timestamp: super::utc_timestamp(options.timestamp),
        version: VDA5050_VERSION.into(),
        manufacturer: options.manufacturer.clone(),
        serial_number: options.serial_number.clone(),
        order_id: options.order_id.clone(),
        order_update_id: options.order_update_id,
        nodes: b.nodes,
        edges: b.edges,
    })
}

/// The order as JSON text.
pub fn to_vda5050_json(
    plan: &PlanResult,
    options: &OrderOptions,
    trajectory: Option<&Trajectory>,
) -> Result<String, ExportError> {
    let order = to_vda5050_order(plan, options, trajectory)?;
    serde_json::to_string_pretty(&order).map_err(|e| ExportError::Json(e.to_string()))
}

fn validate(o: &OrderOptions) -> Result<(), ExportError> {
    if !(o.allowed_deviation_xy.is_finite() && o.allowed_deviation_xy >= 0.0) {
        return Err(ExportError::Option {
            field: "allowed_deviation_xy",
            value: o.allowed_deviation_xy,
            reason: "must be finite and >= 0 (m)",
        });
    }
    let theta = o.allowed_deviation_theta;
    if !(theta.is_finite() && (0.0..=std::f64::consts::PI).contains(&theta)) {
        return Err(ExportError::Option {
            field: "allowed_deviation_theta",
            value: theta,
            reason: "must be between 0 and pi (rad)",
        });
    }
    Ok(())
}

/// The largest `|v|` (m/s) on each of `count` segments, sampled every [`SPEED_PERIOD`].
fn peak_speeds(trajectory: &Trajectory, count: usize) -> Vec<f64> {
    let mut peak = vec![0.0f64; count];
    for r in trajectory.sample(SPEED_PERIOD) {
        if let Some(p) = peak.get_mut(r.segment) {
            *p = p.max(r.v.abs());
        }
    }
    peak
}

/// The kind's name as in the plan's JSON.
fn kind_name(kind: SegmentKind) -> &'static str {
    match kind {
        SegmentKind::Line => "line",
        SegmentKind::Arc => "arc",
        SegmentKind::Transition => "transition",
        SegmentKind::Pivot => "pivot",
    }
}

/// Nodes and edges as they are added, with the ids and sequence numbers they get.
struct Builder<'a> {
    options: &'a OrderOptions,
    nodes: Vec<Node>,
    edges: Vec<Edge>,
}

impl Builder<'_> {
    fn node(&mut self, pose: Pose2, description: Option<String>) -> Result<(), ExportError> {
        if !pose.is_finite() {
            return Err(ExportError::NonFinitePose);
        }
        let k = self.nodes.len();
        self.nodes.push(Node {
            node_id: format!("{}-n{k}", self.options.order_id),
            sequence_id: 2 * k as u64,
            node_description: description,
            released: true,
            node_position: NodePosition {
                x: pose.x,
                y: pose.y,
                theta: wrap_angle(pose.yaw),
                allowed_deviation_xy: self.options.allowed_deviation_xy,
                allowed_deviation_theta: self.options.allowed_deviation_theta,
                map_id: self.options.map_id.clone(),
            },
            actions: Vec::new(),
        });
        Ok(())
    }

    /// The last node becomes a rotation in place by `angle` (rad) to `pose`'s heading.
    fn turn_last(&mut self, pose: Pose2, angle: f64) -> Result<(), ExportError> {
        if !pose.is_finite() {
            return Err(ExportError::NonFinitePose);
        }
        let node = self.nodes.last_mut().ok_or(ExportError::NoPose)?;
        node.node_position.theta = wrap_angle(pose.yaw);
        node.node_description = Some(format!("rotate in place by {angle:+.4} rad"));
        Ok(())
    }

    fn edge(&mut self, k: usize, s: &Segment, speed: Option<f64>) -> Result<(), ExportError> {
        let nurbs = segment_nurbs(s)
            .map_err(|source: NurbsError| ExportError::Segment { index: k, source })?;
        let from = self
            .nodes
            .last()
            .ok_or(ExportError::NoPose)?
            .node_id
            .clone();
        self.node(s.end(), None)?;
        let to = self.nodes[self.nodes.len() - 1].node_id.clone();
        let e = self.edges.len();
        let kind = kind_name(s.kind());
        let reverse = s.direction() < 0;
        self.edges.push(Edge {
            edge_id: format!("{}-e{e}", self.options.order_id),
            sequence_id: 2 * e as u64 + 1,
            edge_description: format!("{kind}, {}", if reverse { "reverse" } else { "forward" }),
            released: true,
            start_node_id: from,
            end_node_id: to,
            max_speed: speed,
            orientation: if reverse { std::f64::consts::PI } else { 0.0 },
            orientation_type: "TANGENTIAL".into(),
            rotation_allowed: false,
            length: s.travel(),
            trajectory: NurbsTrajectory {
                degree: nurbs.degree,
                knot_vector: nurbs.knots,
                control_points: nurbs
                    .points
                    .iter()
                    .map(|&(p, weight)| ControlPoint {
                        x: p.x,
                        y: p.y,
                        weight,
                    })
                    .collect(),
            },
            actions: Vec::new(),
        });
        Ok(())
    }
}

//! Segments in requests: an earlier answer's segments handed back as the plan the vehicle
//! follows (`PlanRequest.previous_segments`). Their numbers are checked by the planner's
//! request validation; here only what a message can lack.

use super::proto;
use super::status::FieldViolation;
use crate::geometry::Pose2;
use crate::model::{Actuation, SprocketSpeeds, SteerCommand};
use crate::plan::{Segment, MAX_PREVIOUS_SEGMENTS};

/// The segments of `msgs` (at `previous_segments`), or the first violation.
pub(crate) fn previous_from_msgs(msgs: &[proto::Segment]) -> Result<Vec<Segment>, FieldViolation> {
    if msgs.len() > MAX_PREVIOUS_SEGMENTS {
        return Err(FieldViolation::new(
            "previous_segments",
            format!(
                "has {} segments; at most {MAX_PREVIOUS_SEGMENTS}",
                msgs.len()
            ),
        ));
    }
    msgs.iter()
        .enumerate()
        .map(|(i, m)| {
            let field = |key: &str| format!("previous_segments[{i}].{key}");
            let Some(p) = m.start else {
                return Err(FieldViolation::new(field("start"), "is required"));
            };
            let start = Pose2::new(p.x, p.y, p.yaw);
            let mut segment = match proto::SegmentKind::try_from(m.kind) {
                Ok(proto::SegmentKind::Pivot) => Segment::pivot(start, m.pivot_angle),
                Ok(proto::SegmentKind::Unspecified) | Err(_) => {
                    return Err(FieldViolation::new(
                        field("kind"),
                        format!(
                            "is {}; a segment is a line, arc, transition or pivot",
                            m.kind
                        ),
                    ))
                }
                Ok(_) => Segment::transition(
                    start,
                    m.length,
                    m.curvature,
                    m.curvature_end,
                    if m.reverse { -1 } else { 1 },
                ),
            };
            if let Some(s) = m.sprockets {
                segment.command = Actuation::Tracks(SprocketSpeeds::new(s.left, s.right));
            }
            if let Some(s) = m.steering {
                segment.command = Actuation::Steer(SteerCommand {
                    steering_angle: s.steering_angle,
                    drive_speed: s.drive_speed,
                });
            }
            Ok(segment)
        })
        .collect()
}

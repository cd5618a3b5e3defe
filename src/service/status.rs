//! Errors as gRPC statuses. Every status carries a machine-readable reason twice: as a
//! `google.rpc.ErrorInfo` detail (domain `trackplan.v1`, reason in upper snake case) and as
//! the metadata key `trackplan-reason` (lower snake case, the planner's error code) for
//! clients that do not decode details. INVALID_ARGUMENT also carries a `google.rpc.BadRequest`
//! with one violation per offending field.
//!
//! **Advanced API**: public for the `trackplan` binary and the service tests; clients read the
//! reason from the `trackplan-reason` metadata.

use super::pool::PoolError;
use crate::plan::{PlanError, RequestError};
use crate::profile::ProfileError;
use std::collections::HashMap;
use tonic::metadata::MetadataValue;
use tonic::{Code, Status};
use tonic_types::{ErrorDetails, StatusExt};

/// The metadata key holding the reason.
pub const REASON_KEY: &str = "trackplan-reason";

/// The ErrorInfo domain.
pub const DOMAIN: &str = "trackplan.v1";

/// One invalid request field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldViolation {
    /// The field's path in the request, e.g. `start.yaw`.
    pub field: String,
    /// What is wrong and what is allowed.
    pub description: String,
}

impl FieldViolation {
    /// A violation of `field`.
    pub fn new(field: impl Into<String>, description: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            description: description.into(),
        }
    }
}

/// A status with `code`, `reason` (lower snake case) and `message`.
pub(crate) fn status(code: Code, reason: &str, message: impl Into<String>) -> Status {
    with_details(code, reason, message.into(), &[])
}

/// INVALID_ARGUMENT for these fields (at least one).
pub(crate) fn invalid(violations: &[FieldViolation]) -> Status {
    let message = violations
        .iter()
        .map(|v| format!("{}: {}", v.field, v.description))
        .collect::<Vec<_>>()
        .join("; ");
    with_details(
        Code::InvalidArgument,
        "invalid_request",
        message,
        violations,
    )
}

fn with_details(
    code: Code,
    reason: &str,
    message: String,
    violations: &[FieldViolation],
) -> Status {
    let mut details = ErrorDetails::new();
    details.set_error_info(
        reason.to_ascii_uppercase(),
        DOMAIN,
        HashMap::<String, String>::new(),
    );
    for v in violations {
        details.add_bad_request_violation(v.field.clone(), v.description.clone());
    }
    let mut status = Status::with_error_details(code, message, details);
    if let Ok(value) = MetadataValue::try_from(reason) {
        status.metadata_mut().insert(REASON_KEY, value);
    }
    status
}

/// The status for a planner error. `by_server` says a cancellation came from the server
/// shutting down rather than from the client.
pub(crate) fn from_plan_error(e: &PlanError, by_server: bool) -> Status {
    let code = match e {
        PlanError::InvalidRequest(_) => Code::InvalidArgument,
        PlanError::StartOutsideMap { .. } | PlanError::GoalOutsideMap { .. } => {
            Code::InvalidArgument
        }
        PlanError::StartOccupied { .. } | PlanError::GoalOccupied { .. } => {
            Code::FailedPrecondition
        }
        PlanError::NoValidPath { .. } | PlanError::CannotStop { .. } => Code::FailedPrecondition,
        PlanError::Timeout { .. } => Code::DeadlineExceeded,
        PlanError::Cancelled { .. } if by_server => Code::Unavailable,
        PlanError::Cancelled { .. } => Code::Cancelled,
        PlanError::Internal(_) => Code::Internal,
    };
    let violation = match e {
        PlanError::StartOutsideMap { .. } => Some(FieldViolation::new("start", e.to_string())),
        PlanError::GoalOutsideMap { .. } => Some(FieldViolation::new("goal", e.to_string())),
        PlanError::InvalidRequest(r) => Some(FieldViolation::new(request_field(r), r.to_string())),
        _ => None,
    };
    let reason = match e {
        PlanError::Cancelled { .. } if by_server => "shutting_down",
        _ => e.code(),
    };
    match violation {
        Some(v) => with_details(code, reason, e.to_string(), &[v]),
        None => status(code, reason, e.to_string()),
    }
}

/// The status for a plan that was found but not timed. `by_server` as in
/// [`from_plan_error`]; `deadline_cut` says the call's deadline set the budget.
pub(crate) fn from_timing_error(e: &ProfileError, by_server: bool, deadline_cut: bool) -> Status {
    match e {
        ProfileError::TooManySamples { .. } => with_details(
            Code::InvalidArgument,
            "too_many_samples",
            e.to_string(),
            &[FieldViolation::new("profile_sample_period", e.to_string())],
        ),
        ProfileError::DeadlineReached { .. } => {
            let why = if deadline_cut {
                "the budget was cut to fit the call's deadline"
            } else {
                "raise time_budget_ms"
            };
            status(Code::DeadlineExceeded, "timeout", format!("{e}: {why}"))
        }
        ProfileError::Cancelled { .. } if by_server => {
            status(Code::Unavailable, "shutting_down", e.to_string())
        }
        ProfileError::Cancelled { .. } => status(Code::Cancelled, "cancelled", e.to_string()),
        _ => status(
            Code::Internal,
            "profile_failed",
            format!("the plan was found but could not be timed: {e}"),
        ),
    }
}

/// The `PlanRequest` message field a request error is about. Costs and the expansion budget
/// have no message field (the service uses their defaults), so they keep the library's name.
fn request_field(e: &RequestError) -> String {
    match e {
        RequestError::NonFiniteStart { .. } => "start".into(),
        RequestError::NonFiniteGoal { .. } => "goal".into(),
        RequestError::PoseOutOfRange { field, .. } => (*field).into(),
        RequestError::PositionTolerance { .. } => "goal_tolerance.position".into(),
        RequestError::YawTolerance { .. } => "goal_tolerance.yaw".into(),
        RequestError::SafetyMargin { .. } => "safety_margin".into(),
        RequestError::ZeroTimeBudget => "time_budget".into(),
        RequestError::MapTooLarge { .. } => "map_id".into(),
        RequestError::StartState { .. } => "start_state".into(),
        RequestError::Previous { .. } => "previous_segments".into(),
        RequestError::Cost { .. } | RequestError::ZeroExpansions => e.field().unwrap_or_default(),
    }
}

/// The reason carried by a status (from its metadata), if any.
pub fn reason_of(status: &Status) -> Option<String> {
    status
        .metadata()
        .get(REASON_KEY)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string)
}

/// The status for a set-up job the set-up pool refused or lost.
pub(crate) fn setup_refused(e: PoolError) -> Status {
    match e {
        PoolError::Full { queue, .. } => status(
            Code::ResourceExhausted,
            "setup_overloaded",
            format!(
                "the set-up worker is busy and {queue} set-up jobs (vehicle builds, fits, puts) \
                 are waiting; retry later"
            ),
        ),
        PoolError::Closed => status(Code::Unavailable, "shutting_down", e.to_string()),
        PoolError::Lost => status(Code::Internal, "internal", "the set-up worker failed"),
    }
}

/// The status for a put over a quota: RESOURCE_EXHAUSTED naming the quota.
pub(crate) fn quota_exceeded(quota: &str, limit: u64, requested: u64) -> Status {
    let mut s = status(
        Code::ResourceExhausted,
        "quota_exceeded",
        format!(
            "the server's quota `{quota}` is {limit} and this put would make it {requested} \
             (see `trackplan serve --help`)"
        ),
    );
    if let Ok(v) = quota.parse() {
        s.metadata_mut().insert("trackplan-quota", v);
    }
    s
}

/// Longest caller-supplied text echoed in a message, metadata or log (characters).
pub const MAX_ECHO_CHARS: usize = 128;

/// Caller-supplied text as it may be echoed: control characters escaped (so a newline or
/// an ANSI escape cannot forge a log line) and cut at [`MAX_ECHO_CHARS`] with an ellipsis.
pub fn shown(text: &str) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == MAX_ECHO_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// UNAVAILABLE once the server is draining: every service refuses new calls alike.
pub(crate) fn unless_draining(state: &super::state::ServiceState) -> Result<(), Status> {
    if state.draining.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(status(
            Code::Unavailable,
            "shutting_down",
            "the server is shutting down; retry on another replica",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn violations(s: &Status) -> Vec<(String, String)> {
        s.get_details_bad_request()
            .map(|b| {
                b.field_violations
                    .into_iter()
                    .map(|v| (v.field, v.description))
                    .collect()
            })
            .unwrap_or_default()
    }

    #[test]
    fn request_errors_name_the_message_field() {
        for (e, field) in [
            (
                RequestError::YawTolerance { value: -1.0 },
                "goal_tolerance.yaw",
            ),
            (
                RequestError::PositionTolerance { value: 0.0 },
                "goal_tolerance.position",
            ),
            (
                RequestError::NonFiniteStart {
                    x: f64::NAN,
                    y: 0.0,
                    yaw: 0.0,
                },
                "start",
            ),
            (RequestError::SafetyMargin { value: 11.0 }, "safety_margin"),
            (RequestError::ZeroTimeBudget, "time_budget"),
            (
                RequestError::Cost {
                    field: "cusp_penalty",
                    value: -1.0,
                    allowed: "finite and >= 0",
                },
                "costs.cusp_penalty",
            ),
            (
                RequestError::MapTooLarge {
                    width: 1e6,
                    height: 1.0,
                    cell: 0.2,
                    max_side: 419430.4,
                },
                "map_id",
            ),
        ] {
            let s = from_plan_error(&PlanError::InvalidRequest(e), false);
            assert_eq!(s.code(), Code::InvalidArgument);
            assert_eq!(reason_of(&s).as_deref(), Some("invalid_request"));
            assert_eq!(violations(&s), vec![(field.to_string(), e.to_string())]);
        }
    }
}

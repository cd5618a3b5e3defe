//! Errors as gRPC statuses. Every status carries a machine-readable reason twice: as a
//! `google.rpc.ErrorInfo` detail (domain `trackplan.v1`, reason in upper snake case) and as
//! the metadata key `trackplan-reason` (lower snake case, the planner's error code) for
//! clients that do not decode details. INVALID_ARGUMENT also carries a `google.rpc.BadRequest`
//! with one violation per offending field.

use crate::plan::PlanError;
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
pub fn status(code: Code, reason: &str, message: impl Into<String>) -> Status {
    with_details(code, reason, message.into(), &[])
}

/// INVALID_ARGUMENT for these fields (at least one).
pub fn invalid(violations: &[FieldViolation]) -> Status {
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
pub fn from_plan_error(e: &PlanError, by_server: bool) -> Status {
    let code = match e {
        PlanError::InvalidRequest(_) => Code::InvalidArgument,
        PlanError::StartOutsideMap { .. } | PlanError::GoalOutsideMap { .. } => {
            Code::InvalidArgument
        }
        PlanError::StartOccupied { .. } | PlanError::GoalOccupied { .. } => {
            Code::FailedPrecondition
        }
        PlanError::NoValidPath { .. } => Code::FailedPrecondition,
        PlanError::Timeout { .. } => Code::DeadlineExceeded,
        PlanError::Cancelled { .. } if by_server => Code::Unavailable,
        PlanError::Cancelled { .. } => Code::Cancelled,
        PlanError::Internal(_) => Code::Internal,
    };
    let field = match e {
        PlanError::StartOutsideMap { .. } => Some("start"),
        PlanError::GoalOutsideMap { .. } => Some("goal"),
        _ => None,
    };
    match field {
        Some(field) => with_details(
            code,
            e.code(),
            e.to_string(),
            &[FieldViolation::new(field, e.to_string())],
        ),
        None => status(code, e.code(), e.to_string()),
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

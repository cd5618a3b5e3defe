//! `trackplan.v1.Planner`: Plan and PlanStream (whose streaming is `stream.rs`).
//!
//! A call is validated, bound to the map entry and planner it starts with, and handed to the
//! bounded worker pool. The call's deadline cuts the search budget; a backstop answers
//! DEADLINE_EXCEEDED just before the deadline if the worker has not answered, and dropping
//! the call (client cancel or disconnect) cancels the search through its ticket.

use super::convert::{self, PlanInput, VehicleChoice};
use super::deadline::{parse_grpc_timeout, Deadline};
use super::pool::PoolError;
use super::proto;
use super::state::{MapEntry, ServiceState, VehicleRecord};
use super::status::{self, FieldViolation};
use super::stream;
use crate::export::{to_vda5050_order, OrderOptions};
use crate::map::PointObstacles;
use crate::model::{TurningModel, VehicleProfile};
use crate::path::MotionState;
use crate::pipeline::{plan_and_time, PipelineError, TimedPlan};
use crate::plan::{PlanError, Planner};
use crate::profile::{ProfileConfig, Profiler};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, oneshot};
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Code, Request, Response, Status};

/// The Planner service.
#[derive(Debug, Clone)]
pub(crate) struct PlannerService {
    state: Arc<ServiceState>,
}

impl PlannerService {
    /// The service over `state`.
    pub(crate) fn new(state: Arc<ServiceState>) -> Self {
        Self { state }
    }
}

/// A plan bound to what it runs on.
pub(crate) struct Bound {
    /// The validated request.
    pub(crate) input: PlanInput,
    /// The map entry the plan started with (later puts do not change it).
    pub(crate) map: Arc<MapEntry>,
    /// The vehicle and its planners.
    pub(crate) vehicle: Arc<VehicleRecord>,
    /// The request's extra obstacle points, if any.
    pub(crate) obstacles: Option<Arc<PointObstacles>>,
}

/// A request the pool planned (and timed, when asked), with what it ran on: the gRPC answer
/// and the viewer's page are both made from this.
pub(crate) struct Planned {
    /// The request and what it was bound to.
    pub(crate) bound: Bound,
    /// The planner that ran it.
    pub(crate) planner: Arc<Planner>,
    /// The plan and its time law.
    pub(crate) timed: TimedPlan,
    /// Time the request waited for a worker (ms).
    pub(crate) queue_ms: f64,
}

/// What the worker sends back.
enum Finished {
    /// The pipeline ran.
    Ran {
        result: Box<Result<TimedPlan, PipelineError>>,
        queue_ms: f64,
        /// The deadline, not the request, set the budget.
        deadline_cut: bool,
    },
    /// The call's deadline had passed (less its margin) when a worker took the job.
    Expired,
    /// The call was cancelled before a worker took the job.
    Cancelled,
}

/// The profiler of a request that asks for a profile sampled every `period` (s).
fn profiler(
    model: &Arc<TurningModel>,
    vehicle: &VehicleProfile,
    period: f64,
) -> Result<Profiler, Status> {
    let config = ProfileConfig {
        sample_period: period,
        ..ProfileConfig::default()
    };
    // The period and the vehicle are validated with the request: a failure is the server's.
    Profiler::for_profile(model.clone(), vehicle, config)
        .map_err(|e| status::status(Code::Internal, "profile_failed", e.to_string()))
}

/// The call's deadline from its `grpc-timeout` header.
fn deadline_of<T>(request: &Request<T>, received: Instant, margin: Duration) -> Option<Deadline> {
    let value = request.metadata().get("grpc-timeout")?.to_str().ok()?;
    parse_grpc_timeout(value).map(|t| Deadline::new(received, t, margin))
}

/// Resolves the map, version and vehicle a validated request names.
async fn bind(state: &Arc<ServiceState>, input: PlanInput) -> Result<Bound, Status> {
    let map = state.map(&input.map_id).ok_or_else(|| {
        status::status(
            Code::NotFound,
            "map_not_found",
            format!("no map `{}` on this server (see Maps.List)", input.map_id),
        )
    })?;
    if let Some(expected) = input.map_version {
        if expected != map.handle.version() {
            return Err(status::status(
                Code::FailedPrecondition,
                "map_version_mismatch",
                format!(
                    "map `{}` is at version {}, not the requested {expected:016x}",
                    map.id,
                    map.version_hex()
                ),
            ));
        }
    }
    let vehicle = match &input.vehicle {
        VehicleChoice::Id(id) => state.vehicle(id).ok_or_else(|| {
            status::status(
                Code::NotFound,
                "vehicle_not_found",
                format!("no vehicle `{id}` on this server (see Vehicles.List)"),
            )
        })?,
        VehicleChoice::Inline(v) => match state.cached_inline_vehicle(v) {
            Some(record) => record,
            // Building the planners takes a fraction of a second: the set-up worker does it,
            // and a full set-up queue refuses the call before any of that work starts.
            None => {
                let (state2, v) = (state.clone(), (**v).clone());
                state
                    .setup
                    .run(move || state2.inline_vehicle(v))
                    .await
                    .map_err(status::setup_refused)?
                    .map_err(|e| {
                        status::invalid(&[FieldViolation::new("vehicle.profile", e.to_string())])
                    })?
            }
        },
    };
    let obstacles = if input.obstacles.is_empty() {
        None
    } else {
        let points = PointObstacles::new(&input.obstacles).map_err(|e| {
            status::invalid(&[FieldViolation::new("obstacle_points", e.to_string())])
        })?;
        Some(Arc::new(points))
    };
    Ok(Bound {
        input,
        map,
        vehicle,
        obstacles,
    })
}

/// The sample period (s) a bound plan is timed at: the requested profile's, or for a VDA 5050
/// order alone (whose edges need the timed speeds) the default profile's.
fn timing_period(input: &PlanInput) -> Option<f64> {
    input.profile_period.or(input
        .vda5050_order
        .then_some(ProfileConfig::default().sample_period))
}

/// Runs a bound plan on the pool and waits for it, within the deadline; gives the planner
/// that ran it, the plan and the time it queued (ms).
async fn execute(
    state: &Arc<ServiceState>,
    bound: &Bound,
    received: Instant,
    deadline: Option<Deadline>,
    progress: Option<Arc<AtomicU64>>,
) -> Result<(Arc<Planner>, TimedPlan, f64), Status> {
    let cancel = Arc::new(AtomicBool::new(false));
    // Dropped when this future is (the client went away) or returns: either way the search
    // stops.
    let _ticket = state.in_flight.register(cancel.clone());
    let planner = bound.vehicle.planner(bound.input.model).clone();
    let profiler = timing_period(&bound.input)
        .map(|p| {
            profiler(
                bound.vehicle.model(bound.input.model),
                &bound.vehicle.vehicle,
                p,
            )
        })
        .transpose()?;
    let (tx, rx) = oneshot::channel::<Finished>();
    let job = {
        let (state, map, obstacles) = (state.clone(), bound.map.clone(), bound.obstacles.clone());
        let planner = planner.clone();
        let mut request = bound.input.request.clone();
        if let Some(s) = bound.input.start_sprockets {
            request.start_state = MotionState::from_sprockets(planner.model(), s).map_err(|e| {
                status::invalid(&[FieldViolation::new(
                    "start_state.sprockets",
                    format!("the vehicle's turning model gives no motion to start from: {e}"),
                )])
            })?;
        }
        move || {
            let queue_ms = received.elapsed().as_secs_f64() * 1e3;
            let mut deadline_cut = false;
            if let Some(d) = deadline {
                match d.budget(Instant::now(), request.time_budget) {
                    Some(b) => {
                        deadline_cut = b < request.time_budget;
                        request.time_budget = b;
                    }
                    None => {
                        let _ = tx.send(Finished::Expired);
                        return;
                    }
                }
            }
            if cancel.load(Ordering::Relaxed) {
                let _ = tx.send(Finished::Cancelled);
                return;
            }
            request.cancel = Some(cancel);
            request.progress = progress;
            let started = Instant::now();
            let result = plan_and_time(
                &planner,
                &map.handle,
                obstacles,
                &request,
                profiler.as_ref(),
            );
            state.metrics.record_planning(started.elapsed());
            let _ = tx.send(Finished::Ran {
                result: Box::new(result),
                queue_ms,
                deadline_cut,
            });
        }
    };
    state.pool.try_submit(job).map_err(|e| match e {
        PoolError::Full { .. } => {
            status::status(Code::ResourceExhausted, "overloaded", e.to_string())
        }
        PoolError::Closed => status::status(Code::Unavailable, "shutting_down", e.to_string()),
        PoolError::Lost => status::status(Code::Internal, "internal", e.to_string()),
    })?;
    let expired = |d: &Deadline| {
        status::status(
            Code::DeadlineExceeded,
            "deadline_exceeded",
            format!(
                "the call's deadline ({:.1} ms after it arrived) came before the plan finished",
                d.at.duration_since(received).as_secs_f64() * 1e3
            ),
        )
    };
    let finished = match deadline {
        Some(d) => match tokio::time::timeout_at(d.backstop().into(), rx).await {
            Ok(r) => r,
            Err(_) => return Err(expired(&d)),
        },
        None => rx.await,
    };
    let by_server = state.aborted.load(Ordering::Relaxed);
    let shutting_down = || {
        status::status(
            Code::Unavailable,
            "shutting_down",
            "the server is shutting down",
        )
    };
    let (result, queue_ms, deadline_cut) = match finished {
        Ok(Finished::Ran {
            result,
            queue_ms,
            deadline_cut,
        }) => (*result, queue_ms, deadline_cut),
        Ok(Finished::Expired) => {
            return Err(expired(
                &deadline.expect("only a call with a deadline expires"),
            ))
        }
        Ok(Finished::Cancelled) if by_server => return Err(shutting_down()),
        Ok(Finished::Cancelled) => {
            return Err(status::status(
                Code::Cancelled,
                "cancelled",
                "the call was cancelled before planning started",
            ))
        }
        // The job ended without answering: it panicked.
        Err(_) if by_server => return Err(shutting_down()),
        Err(_) => {
            return Err(status::status(
                Code::Internal,
                "internal",
                "the planning worker failed",
            ))
        }
    };
    match result {
        Ok(timed) => Ok((planner, timed, queue_ms)),
        Err(PipelineError::Plan(e @ PlanError::Timeout { .. })) if deadline_cut => {
            Err(status::status(
                Code::DeadlineExceeded,
                e.code(),
                format!("{e}: the search budget was cut to fit the call's deadline"),
            ))
        }
        Err(PipelineError::Plan(e)) => Err(status::from_plan_error(&e, by_server)),
        Err(PipelineError::Timing { source, .. }) => {
            Err(status::from_timing_error(&source, by_server, deadline_cut))
        }
        // The plan is valid, so a failure to make its path is the server's, not the caller's.
        Err(e @ PipelineError::Path(_)) => Err(status::status(
            Code::Internal,
            "profile_failed",
            format!("the plan was found but could not be timed: {e}"),
        )),
    }
}

/// Validates, binds and runs one plan request: the one way a plan request is served, over
/// gRPC or from the viewer. `received` is when the call arrived; `deadline` the caller's.
pub(crate) async fn plan_request(
    state: &Arc<ServiceState>,
    message: &proto::PlanRequest,
    received: Instant,
    deadline: Option<Deadline>,
    progress: Option<Arc<AtomicU64>>,
) -> Result<Planned, Status> {
    status::unless_draining(state)?;
    let input = convert::plan_input(message, &state.config).map_err(|v| status::invalid(&v))?;
    let bound = bind(state, input).await?;
    let (planner, timed, queue_ms) = execute(state, &bound, received, deadline, progress).await?;
    Ok(Planned {
        bound,
        planner,
        timed,
        queue_ms,
    })
}

/// The gRPC answer to a planned request.
fn response(planned: &Planned) -> Result<proto::PlanResponse, Status> {
    let Planned {
        bound,
        planner,
        timed,
        queue_ms,
    } = planned;
    let mut response = convert::plan_response(
        &bound.input,
        &bound.map,
        &bound.vehicle,
        planner,
        &timed.plan,
        *queue_ms,
    );
    if let (Some(t), Some(period)) = (&timed.timed, bound.input.profile_period) {
        response.profile = t
            .profile
            .sprockets()
            .map(|p| convert::sprocket_profile_msg(p, period));
        response.steering_profile = t
            .profile
            .steering()
            .map(|p| convert::steering_profile_msg(p, period));
        response.reference = Some(convert::reference_msg(&t.reference));
    }
    if bound.input.vda5050_order {
        response.vda5050_order_json = vda5050_order_json(planned)?;
    }
    Ok(response)
}

/// The plan as a VDA 5050 order on the map's id, named by the request id.
fn vda5050_order_json(planned: &Planned) -> Result<String, Status> {
    let input = &planned.bound.input;
    let options = OrderOptions {
        map_id: planned.bound.map.id.clone(),
        order_id: if input.request_id.is_empty() {
            OrderOptions::default().order_id
        } else {
            input.request_id.clone()
        },
        ..OrderOptions::default()
    };
    let trajectory = planned.timed.timed.as_ref().map(|t| &t.trajectory);
    // A valid plan always has an order: failing to write one is the server's fault.
    let failed = |e: String| {
        status::status(
            Code::Internal,
            "internal",
            format!("the plan was found but could not be written as a VDA 5050 order: {e}"),
        )
    };
    let order = to_vda5050_order(&planned.timed.plan, &options, trajectory)
        .map_err(|e| failed(e.to_string()))?;
    serde_json::to_string(&order).map_err(|e| failed(e.to_string()))
}

/// Validates, binds and runs one plan request and makes its gRPC answer.
pub(crate) async fn plan_once(
    state: &Arc<ServiceState>,
    message: &proto::PlanRequest,
    received: Instant,
    deadline: Option<Deadline>,
    progress: Option<Arc<AtomicU64>>,
) -> Result<proto::PlanResponse, Status> {
    response(&plan_request(state, message, received, deadline, progress).await?)
}

/// Logs and counts an answered call.
pub(crate) fn finish_call(
    state: &ServiceState,
    method: &str,
    message: &proto::PlanRequest,
    received: Instant,
    outcome: &Result<proto::PlanResponse, Status>,
) {
    let times = outcome.as_ref().map(|r| {
        r.stats
            .as_ref()
            .map_or((0.0, 0.0), |s| (s.planning_ms, s.queue_ms))
    });
    record_call(state, method, message, received, times);
}

/// Logs and counts an answered plan call of `method`: `outcome` is the planning and queue
/// times (ms) of an answer, or the status of a refusal.
pub(crate) fn record_call(
    state: &ServiceState,
    method: &str,
    message: &proto::PlanRequest,
    received: Instant,
    outcome: Result<(f64, f64), &Status>,
) {
    let elapsed = received.elapsed();
    let code = outcome.map_or_else(Status::code, |_| Code::Ok);
    state.metrics.record_call(method, code, elapsed);
    let (planning_ms, queue_ms) = outcome.unwrap_or((0.0, 0.0));
    let reason = outcome
        .err()
        .and_then(status::reason_of)
        .unwrap_or_else(|| "ok".to_string());
    tracing::info!(
        method,
        request_id = %status::shown(&message.request_id),
        map = %status::shown(&message.map_id),
        outcome = %reason,
        code = ?code,
        planning_ms,
        queue_ms,
        elapsed_ms = elapsed.as_secs_f64() * 1e3,
        "plan answered"
    );
}

#[tonic::async_trait]
impl proto::planner_server::Planner for PlannerService {
    async fn plan(
        &self,
        request: Request<proto::PlanRequest>,
    ) -> Result<Response<proto::PlanResponse>, Status> {
        let received = Instant::now();
        let margin = Duration::from_millis(self.state.config.deadline_margin_ms);
        let deadline = deadline_of(&request, received, margin);
        let message = request.into_inner();
        let outcome = plan_once(&self.state, &message, received, deadline, None).await;
        finish_call(&self.state, "Plan", &message, received, &outcome);
        outcome.map(Response::new)
    }

    type PlanStreamStream = ReceiverStream<Result<proto::PlanStreamResponse, Status>>;

    async fn plan_stream(
        &self,
        request: Request<proto::PlanStreamRequest>,
    ) -> Result<Response<Self::PlanStreamStream>, Status> {
        let received = Instant::now();
        let margin = Duration::from_millis(self.state.config.deadline_margin_ms);
        let deadline = deadline_of(&request, received, margin);
        let message = request.into_inner();
        let (chunk, interval) = stream::stream_settings(&message)?;
        let Some(plan) = message.request else {
            return Err(status::invalid(&[FieldViolation::new(
                "request",
                "is required",
            )]));
        };
        let (tx, rx) = mpsc::channel(stream::STREAM_BUFFER);
        let state = self.state.clone();
        tokio::spawn(async move {
            stream::stream_plan(state, plan, received, deadline, chunk, interval, tx).await;
        });
        Ok(Response::new(ReceiverStream::new(rx)))
    }
}

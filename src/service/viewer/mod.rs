//! The browser viewer, served on the HTTP listener beside `/metrics`: a page (`/`, with its
//! script `/viewer.js`, both built into the binary) and its JSON endpoints.
//!
//! - `GET /api/maps`: the served maps and vehicles.
//! - `GET /api/map?map=ID[&vehicle=ID]`: one map's picture and where it lies in its pixels.
//! - `GET /api/plan?map=..&start=x,y,yaw&goal=x,y,yaw[&vehicle&model&mode&budget_ms&
//!   deadline_ms&safety_margin]`, or `POST /api/plan` with those keys in a JSON object: a
//!   plan, its numbers and its pictures.
//!
//! A plan goes through [`super::planner::plan_request`], the path every gRPC `Plan` takes:
//! the same validation, worker pool and admission (a full queue is 429), deadline handling
//! (`deadline_ms` acts as the call's `grpc-timeout`) and error reasons, answered as an HTTP
//! status with a JSON body naming the key at fault. The page's own URL carries the same keys,
//! so a plan can be shared as a link.

mod answer;
mod query;

pub use query::VIEWER_SAMPLE_PERIOD;

use super::deadline::Deadline;
use super::planner::{plan_request, record_call};
use super::state::ServiceState;
use super::status::{self, FieldViolation};
use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, Method, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde_json::Value;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tonic::{Code, Status};

/// The page: markup and style, no script of its own.
const PAGE: &str = include_str!("page.html");
/// The page's script.
const SCRIPT: &str = include_str!("viewer.js");
/// What the page may load: only this server's own script and its inline SVG, nothing from
/// the network.
const CONTENT_SECURITY_POLICY: &str =
    "default-src 'none'; script-src 'self'; connect-src 'self'; style-src 'unsafe-inline'; img-src 'self' data:";

/// The method name viewer plans are counted and logged under.
const METHOD: &str = "Viewer.Plan";

/// The viewer's routes on `state`.
pub(crate) fn routes(state: Arc<ServiceState>) -> axum::Router {
    axum::Router::new()
        .route(
            "/",
            get(|| async { static_file(PAGE, "text/html; charset=utf-8") }),
        )
        .route(
            "/viewer.js",
            get(|| async { static_file(SCRIPT, "text/javascript; charset=utf-8") }),
        )
        .route("/api/maps", get(maps))
        .route("/api/map", get(map))
        .route("/api/plan", get(plan).post(plan))
        .fallback(not_found)
        .with_state(state)
}

fn static_file(text: &'static str, content_type: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CONTENT_SECURITY_POLICY, CONTENT_SECURITY_POLICY),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        text,
    )
        .into_response()
}

fn json_reply(http: StatusCode, body: &Value) -> Response {
    (
        http,
        [(header::CONTENT_TYPE, "application/json")],
        body.to_string(),
    )
        .into_response()
}

fn status_reply(s: &Status) -> Response {
    let (http, body) = answer::error_body(s);
    json_reply(http, &body)
}

async fn not_found(request: Request) -> Response {
    let message = format!(
        "no page {} here (see /, /api/maps, /api/map, /api/plan)",
        request.uri().path()
    );
    json_reply(
        StatusCode::NOT_FOUND,
        &answer::refusal(
            StatusCode::NOT_FOUND,
            Code::NotFound,
            "not_found",
            "path",
            message,
        ),
    )
}

async fn maps(State(state): State<Arc<ServiceState>>) -> Response {
    json_reply(StatusCode::OK, &answer::catalogue(&state))
}

/// `GET /api/map`: a map alone, drawn off the async threads.
async fn map(State(state): State<Arc<ServiceState>>, request: Request) -> Response {
    let pairs = match query::pairs_from_query(request.uri().query().unwrap_or("")) {
        Ok(p) => p,
        Err(v) => return status_reply(&status::invalid(&[v])),
    };
    let get = |key: &str| pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
    let Some(map_id) = get("map") else {
        return status_reply(&status::invalid(&[FieldViolation::new(
            "map",
            "is required",
        )]));
    };
    let vehicle_id = get("vehicle").unwrap_or_else(|| super::DEFAULT_VEHICLE_ID.into());
    let Some(map) = state.map(&map_id) else {
        return status_reply(&status::status(
            Code::NotFound,
            "map_not_found",
            format!(
                "no map `{}` on this server (see /api/maps)",
                status::shown(&map_id)
            ),
        ));
    };
    let Some(vehicle) = state.vehicle(&vehicle_id) else {
        return status_reply(&status::status(
            Code::NotFound,
            "vehicle_not_found",
            format!(
                "no vehicle `{}` on this server (see /api/maps)",
                status::shown(&vehicle_id)
            ),
        ));
    };
    match tokio::task::spawn_blocking(move || answer::map_answer(&map, &vehicle)).await {
        Ok(Ok(body)) => json_reply(StatusCode::OK, &body),
        Ok(Err(s)) => status_reply(&s),
        Err(e) => status_reply(&drawing_lost(e)),
    }
}

fn drawing_lost(e: tokio::task::JoinError) -> Status {
    status::status(
        Code::Internal,
        "internal",
        format!("drawing the picture failed: {e}"),
    )
}

/// The key-value pairs of a plan request: the query of a GET, the JSON body of a POST (at
/// most `max_http_body_bytes`).
async fn request_pairs(
    state: &ServiceState,
    request: Request,
) -> Result<Vec<(String, String)>, Response> {
    let query = request.uri().query().unwrap_or("").to_string();
    if query.len() > query::MAX_QUERY_BYTES {
        let message = format!(
            "the query is {} bytes; a viewer request is at most {}",
            query.len(),
            query::MAX_QUERY_BYTES
        );
        let http = StatusCode::URI_TOO_LONG;
        return Err(json_reply(
            http,
            &answer::refusal(
                http,
                Code::InvalidArgument,
                "query_too_long",
                "query",
                message,
            ),
        ));
    }
    if request.method() != Method::POST {
        return query::pairs_from_query(&query).map_err(|v| status_reply(&status::invalid(&[v])));
    }
    let limit = state.config.max_http_body_bytes;
    let too_large = || {
        let http = StatusCode::PAYLOAD_TOO_LARGE;
        let message = format!("the body is over this server's limit of {limit} bytes");
        json_reply(
            http,
            &answer::refusal(
                http,
                Code::ResourceExhausted,
                "body_too_large",
                "body",
                message,
            ),
        )
    };
    let declared = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok()?.parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit as u64) {
        return Err(too_large());
    }
    let body: Body = request.into_body();
    let bytes = axum::body::to_bytes(body, limit)
        .await
        .map_err(|_| too_large())?;
    query::pairs_from_json(&bytes).map_err(|v| status_reply(&status::invalid(&[v])))
}

/// `GET` or `POST /api/plan`: one plan through the service's planning path, answered with its
/// numbers and pictures.
async fn plan(State(state): State<Arc<ServiceState>>, request: Request) -> Response {
    let received = Instant::now();
    let pairs = match request_pairs(&state, request).await {
        Ok(p) => p,
        Err(reply) => return reply,
    };
    let viewer = match query::plan_request(&pairs) {
        Ok(r) => r,
        Err(v) => return status_reply(&status::invalid(&v)),
    };
    let margin = Duration::from_millis(state.config.deadline_margin_ms);
    let deadline = viewer.deadline.map(|t| Deadline::new(received, t, margin));
    let outcome = plan_request(&state, &viewer.message, received, deadline, None).await;
    let times = outcome
        .as_ref()
        .map(|p| (p.timed.plan.stats.planning_ms, p.queue_ms));
    record_call(&state, METHOD, &viewer.message, received, times);
    let planned = match outcome {
        Ok(p) => p,
        Err(s) => return status_reply(&s),
    };
    match tokio::task::spawn_blocking(move || answer::plan_answer(&planned)).await {
        Ok(Ok(body)) => json_reply(StatusCode::OK, &body),
        Ok(Err(s)) => status_reply(&s),
        Err(e) => status_reply(&drawing_lost(e)),
    }
}

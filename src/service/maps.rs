//! `trackplan.v1.Maps`: List, Get, Put.

use super::convert;
use super::masks;
use super::proto;
use super::state::{PutError, ServiceState};
use super::status::{self, FieldViolation};
use super::store;
use crate::map::MapHandle;
use std::sync::Arc;
use std::time::Instant;
use tonic::{Code, Request, Response, Status};

/// The Maps service.
#[derive(Debug, Clone)]
pub(crate) struct MapsService {
    state: Arc<ServiceState>,
}

impl MapsService {
    /// The service over `state`.
    pub(crate) fn new(state: Arc<ServiceState>) -> Self {
        Self { state }
    }
}

fn not_found(id: &str) -> Status {
    status::status(
        Code::NotFound,
        "map_not_found",
        format!("no map `{id}` on this server (see Maps.List)"),
    )
}

/// Stores the map, then writes it to the maps directory before the answer; a write that
/// fails undoes the put, so what is served is what a restart serves.
fn put_durably(
    state: &ServiceState,
    id: &str,
    grid: crate::map::OccupancyGrid,
    if_version: Option<Option<u64>>,
) -> Result<std::sync::Arc<crate::service::state::MapEntry>, PutError> {
    let before = state.map(id);
    let entry = state.put_map(id, MapHandle::new(grid), if_version)?;
    let dir = &state.config.maps_dir;
    if let Err(e) = store::persist_map(dir, id, entry.handle.grid()) {
        state.restore_map(id, before);
        return Err(PutError::NotDurable(e.to_string()));
    }
    state.disk.note_map(dir, id);
    Ok(entry)
}

impl MapsService {
    async fn list_call(
        &self,
        _request: Request<proto::MapsListRequest>,
    ) -> Result<Response<proto::MapsListResponse>, Status> {
        status::unless_draining(&self.state)?;
        let maps = self
            .state
            .maps()
            .iter()
            .map(|m| convert::map_info(m))
            .collect();
        Ok(Response::new(proto::MapsListResponse { maps }))
    }

    async fn get_call(
        &self,
        request: Request<proto::MapsGetRequest>,
    ) -> Result<Response<proto::MapsGetResponse>, Status> {
        status::unless_draining(&self.state)?;
        let r = request.into_inner();
        convert::check_id(&r.map_id, "map_id").map_err(|v| status::invalid(&[v]))?;
        let map = self
            .state
            .map(&r.map_id)
            .ok_or_else(|| not_found(&r.map_id))?;
        Ok(Response::new(proto::MapsGetResponse {
            info: Some(convert::map_info(&map)),
            grid: r
                .include_cells
                .then(|| convert::grid_msg(map.handle.grid())),
        }))
    }

    async fn put_call(
        &self,
        request: Request<proto::MapsPutRequest>,
    ) -> Result<Response<proto::MapsPutResponse>, Status> {
        let started = Instant::now();
        status::unless_draining(&self.state)?;
        let r = request.into_inner();
        let mut violations = Vec::new();
        if let Err(v) = convert::check_id(&r.map_id, "map_id") {
            violations.push(v);
        } else if crate::map::filters::MASK_STEM_TAILS
            .iter()
            .any(|t| r.map_id.to_ascii_lowercase().ends_with(t))
        {
            violations.push(FieldViolation::new(
                "map_id",
                format!(
                    "`{}` names a mask file (`.keepout`, `.speed`), not a map",
                    r.map_id
                ),
            ));
        }
        let if_version = match r.if_version.as_deref() {
            None => None,
            Some("") => Some(None),
            Some(s) => match convert::parse_version(s, "if_version") {
                Ok(v) => Some(Some(v)),
                Err(v) => {
                    violations.push(v);
                    None
                }
            },
        };
        let grid = match &r.grid {
            None => {
                violations.push(FieldViolation::new("grid", "is required"));
                None
            }
            Some(g) => convert::grid_from_msg(g, "grid")
                .and_then(|grid| masks::with_keepout(grid, r.keepout.as_ref(), "keepout"))
                .map_err(|v| violations.push(v))
                .ok(),
        };
        let Some(grid) = grid.filter(|_| violations.is_empty()) else {
            return Err(status::invalid(&violations));
        };
        // The distance transform and planner grids take tens of milliseconds on large maps.
        let state = self.state.clone();
        let id = r.map_id.clone();
        let stored = self
            .state
            .setup
            .run(move || put_durably(&state, &id, grid, if_version))
            .await
            .map_err(status::setup_refused)?;
        let entry = stored.map_err(|e| match e {
            PutError::VersionMismatch(current) => status::status(
                Code::FailedPrecondition,
                "map_version_mismatch",
                match current {
                    Some(v) => format!("map `{}` is at version {v:016x}", r.map_id),
                    None => format!("map `{}` does not exist", r.map_id),
                },
            ),
            PutError::Quota {
                quota,
                limit,
                requested,
            } => status::quota_exceeded(quota, limit, requested),
            PutError::State(e) => status::status(Code::Internal, "internal", e.to_string()),
            PutError::NotDurable(e) => status::status(
                Code::Internal,
                "not_durable",
                format!("the map could not be written to the maps directory: {e}"),
            ),
        })?;
        let prepare_ms = started.elapsed().as_secs_f64() * 1e3;
        tracing::info!(map = %entry.id, version = %entry.version_hex(), prepare_ms, "map put");
        Ok(Response::new(proto::MapsPutResponse {
            info: Some(convert::map_info(&entry)),
            prepare_ms,
        }))
    }
}

#[tonic::async_trait]
impl proto::maps_server::Maps for MapsService {
    async fn list(
        &self,
        request: Request<proto::MapsListRequest>,
    ) -> Result<Response<proto::MapsListResponse>, Status> {
        let started = Instant::now();
        let outcome = self.list_call(request).await;
        self.state
            .metrics
            .record_outcome("Maps.List", started, &outcome);
        outcome
    }

    async fn get(
        &self,
        request: Request<proto::MapsGetRequest>,
    ) -> Result<Response<proto::MapsGetResponse>, Status> {
        let started = Instant::now();
        let outcome = self.get_call(request).await;
        self.state
            .metrics
            .record_outcome("Maps.Get", started, &outcome);
        outcome
    }

    async fn put(
        &self,
        request: Request<proto::MapsPutRequest>,
    ) -> Result<Response<proto::MapsPutResponse>, Status> {
        let started = Instant::now();
        let outcome = self.put_call(request).await;
        self.state
            .metrics
            .record_outcome("Maps.Put", started, &outcome);
        outcome
    }
}

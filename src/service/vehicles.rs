//! `trackplan.v1.Vehicles`: List, Get, Put.

use super::convert;
use super::proto;
use super::state::{PutError, ServiceState, DEFAULT_VEHICLE_ID};
use super::status::{self, FieldViolation};
use std::sync::Arc;
use std::time::Instant;
use tonic::{Code, Request, Response, Status};

/// The Vehicles service.
#[derive(Debug, Clone)]
pub(crate) struct VehiclesService {
    state: Arc<ServiceState>,
}

impl VehiclesService {
    /// The service over `state`.
    pub(crate) fn new(state: Arc<ServiceState>) -> Self {
        Self { state }
    }
}

impl VehiclesService {
    async fn list_call(
        &self,
        _request: Request<proto::VehiclesListRequest>,
    ) -> Result<Response<proto::VehiclesListResponse>, Status> {
        status::unless_draining(&self.state)?;
        let vehicles = self
            .state
            .vehicle_records()
            .iter()
            .map(|r| convert::vehicle_entry(r))
            .collect();
        Ok(Response::new(proto::VehiclesListResponse { vehicles }))
    }

    async fn get_call(
        &self,
        request: Request<proto::VehiclesGetRequest>,
    ) -> Result<Response<proto::VehiclesGetResponse>, Status> {
        status::unless_draining(&self.state)?;
        let r = request.into_inner();
        convert::check_id(&r.vehicle_id, "vehicle_id").map_err(|v| status::invalid(&[v]))?;
        let record = self.state.vehicle(&r.vehicle_id).ok_or_else(|| {
            status::status(
                Code::NotFound,
                "vehicle_not_found",
                format!(
                    "no vehicle `{}` on this server (see Vehicles.List)",
                    r.vehicle_id
                ),
            )
        })?;
        Ok(Response::new(proto::VehiclesGetResponse {
            vehicle: Some(convert::vehicle_entry(&record)),
        }))
    }

    async fn put_call(
        &self,
        request: Request<proto::VehiclesPutRequest>,
    ) -> Result<Response<proto::VehiclesPutResponse>, Status> {
        status::unless_draining(&self.state)?;
        let r = request.into_inner();
        let mut violations = Vec::new();
        if let Err(v) = convert::check_id(&r.vehicle_id, "vehicle_id") {
            violations.push(v);
        } else if r.vehicle_id == DEFAULT_VEHICLE_ID {
            violations.push(FieldViolation::new(
                "vehicle_id",
                "`default` is the built-in vehicle and cannot be replaced",
            ));
        }
        let vehicle = match &r.profile {
            None => {
                violations.push(FieldViolation::new("profile", "is required"));
                None
            }
            Some(p) => super::profiles::vehicle_from_profile(p, "profile")
                .map_err(|v| violations.push(v))
                .ok(),
        };
        let Some(vehicle) = vehicle.filter(|_| violations.is_empty()) else {
            return Err(status::invalid(&violations));
        };
        // Building planners (turning model, heuristic tables) takes a fraction of a second.
        let state = self.state.clone();
        let id = r.vehicle_id.clone();
        let record = self
            .state
            .setup
            .run(move || {
                let before = state.vehicle(&id);
                let record = state.put_vehicle(&id, vehicle)?;
                if let Some(dir) = &state.config.vehicles_dir {
                    // A write that fails undoes the put, as for maps.
                    if let Err(e) = super::store::persist_vehicle(dir, &id, &record.vehicle) {
                        state.restore_vehicle(&id, before);
                        return Err(PutError::NotDurable(e.to_string()));
                    }
                    state.disk.note_vehicle(dir, &id);
                }
                Ok(record)
            })
            .await
            .map_err(status::setup_refused)?
            .map_err(|e| match e {
                PutError::Quota {
                    quota,
                    limit,
                    requested,
                } => status::quota_exceeded(quota, limit, requested),
                e @ PutError::NotDurable(_) => {
                    status::status(Code::Internal, "not_durable", e.to_string())
                }
                e => status::invalid(&[FieldViolation::new("profile", e.to_string())]),
            })?;
        tracing::info!(vehicle = %record.id, "vehicle put");
        Ok(Response::new(proto::VehiclesPutResponse {
            vehicle: Some(convert::vehicle_entry(&record)),
        }))
    }
}

#[tonic::async_trait]
impl proto::vehicles_server::Vehicles for VehiclesService {
    async fn list(
        &self,
        request: Request<proto::VehiclesListRequest>,
    ) -> Result<Response<proto::VehiclesListResponse>, Status> {
        let started = Instant::now();
        let outcome = self.list_call(request).await;
        self.state
            .metrics
            .record_outcome("Vehicles.List", started, &outcome);
        outcome
    }

    async fn get(
        &self,
        request: Request<proto::VehiclesGetRequest>,
    ) -> Result<Response<proto::VehiclesGetResponse>, Status> {
        let started = Instant::now();
        let outcome = self.get_call(request).await;
        self.state
            .metrics
            .record_outcome("Vehicles.Get", started, &outcome);
        outcome
    }

    async fn put(
        &self,
        request: Request<proto::VehiclesPutRequest>,
    ) -> Result<Response<proto::VehiclesPutResponse>, Status> {
        let started = Instant::now();
        let outcome = self.put_call(request).await;
        self.state
            .metrics
            .record_outcome("Vehicles.Put", started, &outcome);
        outcome
    }
}

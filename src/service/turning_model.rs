//! `trackplan.v1.TurningModel`: Solve and Fit on the MWD physics, and Calibrate (in
//! `calibrate.rs`).

use super::convert::{self, VehicleChoice};
use super::deadline::parse_grpc_timeout;
use super::proto;
use super::state::ServiceState;
use super::status::{self, FieldViolation};
use crate::model::{fit, FitGrid, MwdSolver, SprocketSpeeds, Vehicle, VehicleProfile};
use std::sync::Arc;
use std::time::Instant;
use tonic::{Code, Request, Response, Status, Streaming};

/// Largest number of sweep points a Fit call may ask for (about a second of solving).
pub(crate) const MAX_FIT_POINTS: usize = 200_000;

/// The TurningModel service.
#[derive(Debug, Clone)]
pub(crate) struct TurningModelService {
    state: Arc<ServiceState>,
}

impl TurningModelService {
    /// The service over `state`.
    pub(crate) fn new(state: Arc<ServiceState>) -> Self {
        Self { state }
    }

    /// The tracked vehicle `selector` names: the turning model's calls are about tracks.
    fn vehicle(&self, selector: Option<&proto::VehicleSelector>) -> Result<Vehicle, Status> {
        let profile = match convert::vehicle_choice(selector, "vehicle")
            .map_err(|v| status::invalid(&[v]))?
        {
            VehicleChoice::Inline(v) => *v,
            VehicleChoice::Id(id) => self
                .state
                .vehicle(&id)
                .map(|r| r.vehicle.clone())
                .ok_or_else(|| {
                    status::status(
                        Code::NotFound,
                        "vehicle_not_found",
                        format!("no vehicle `{id}` on this server (see Vehicles.List)"),
                    )
                })?,
        };
        match profile {
            VehicleProfile::Tracked(v) => Ok(v),
            VehicleProfile::Tricycle(t) => Err(status::invalid(&[FieldViolation::new(
                "vehicle",
                format!(
                    "`{}` is a tricycle: the TurningModel calls solve, fit and calibrate tracks",
                    status::shown(&t.name)
                ),
            )])),
        }
    }
}

fn internal(e: impl std::fmt::Display) -> Status {
    status::status(Code::Internal, "internal", e.to_string())
}

impl TurningModelService {
    async fn solve_call(
        &self,
        request: Request<proto::TurningModelSolveRequest>,
    ) -> Result<Response<proto::TurningModelSolveResponse>, Status> {
        status::unless_draining(&self.state)?;
        let r = request.into_inner();
        let vehicle = self.vehicle(r.vehicle.as_ref())?;
        let Some(s) = r.sprockets else {
            return Err(status::invalid(&[FieldViolation::new(
                "sprockets",
                "is required",
            )]));
        };
        let limit = vehicle.max_sprocket_speed;
        let mut violations = Vec::new();
        for (field, v) in [("sprockets.left", s.left), ("sprockets.right", s.right)] {
            if !(v.is_finite() && v.abs() <= limit) {
                violations.push(FieldViolation::new(
                    field,
                    format!("must be finite and within the vehicle's ±{limit} rad/s, got {v}"),
                ));
            }
        }
        if !violations.is_empty() {
            return Err(status::invalid(&violations));
        }
        let turn = MwdSolver::new(&vehicle)
            .solve(SprocketSpeeds::new(s.left, s.right))
            .map_err(internal)?;
        Ok(Response::new(convert::solve_msg(&turn)))
    }

    async fn fit_call(
        &self,
        request: Request<proto::TurningModelFitRequest>,
    ) -> Result<Response<proto::TurningModelFitResponse>, Status> {
        status::unless_draining(&self.state)?;
        let r = request.into_inner();
        let vehicle = self.vehicle(r.vehicle.as_ref())?;
        let default = FitGrid::default();
        let or = |v: f64, d: f64| if v == 0.0 { d } else { v };
        let grid = FitGrid {
            min_speed: or(r.min_speed, default.min_speed),
            max_speed: or(r.max_speed, default.max_speed),
            step: or(r.step, default.step),
        };
        let field = if !(grid.min_speed.is_finite() && grid.min_speed > 0.0) {
            "min_speed"
        } else if !(grid.max_speed.is_finite() && grid.max_speed > grid.min_speed) {
            "max_speed"
        } else {
            "step"
        };
        let points = grid
            .points()
            .map_err(|e| status::invalid(&[FieldViolation::new(field, e.to_string())]))?
            .len();
        if points > MAX_FIT_POINTS {
            return Err(status::invalid(&[FieldViolation::new(
                "step",
                format!("the sweep has {points} points; at most {MAX_FIT_POINTS}"),
            )]));
        }
        if grid.max_speed > vehicle.max_sprocket_speed {
            return Err(status::invalid(&[FieldViolation::new(
                "max_speed",
                format!(
                    "{} rad/s is above the vehicle's limit of {} rad/s",
                    grid.max_speed, vehicle.max_sprocket_speed
                ),
            )]));
        }
        let report = self
            .state
            .setup
            .run(move || fit(&vehicle, &grid))
            .await
            .map_err(status::setup_refused)?
            .map_err(|e| status::invalid(&[FieldViolation::new("vehicle", e.to_string())]))?;
        Ok(Response::new(convert::fit_msg(&report)))
    }
}

#[tonic::async_trait]
impl proto::turning_model_server::TurningModel for TurningModelService {
    async fn solve(
        &self,
        request: Request<proto::TurningModelSolveRequest>,
    ) -> Result<Response<proto::TurningModelSolveResponse>, Status> {
        let started = Instant::now();
        let outcome = self.solve_call(request).await;
        self.state
            .metrics
            .record_outcome("TurningModel.Solve", started, &outcome);
        outcome
    }

    async fn fit(
        &self,
        request: Request<proto::TurningModelFitRequest>,
    ) -> Result<Response<proto::TurningModelFitResponse>, Status> {
        let started = Instant::now();
        let outcome = self.fit_call(request).await;
        self.state
            .metrics
            .record_outcome("TurningModel.Fit", started, &outcome);
        outcome
    }

    async fn calibrate(
        &self,
        request: Request<Streaming<proto::TurningModelCalibrateRequest>>,
    ) -> Result<Response<proto::TurningModelCalibrateResponse>, Status> {
        let started = Instant::now();
        let timeout = request
            .metadata()
            .get("grpc-timeout")
            .and_then(|v| v.to_str().ok())
            .and_then(parse_grpc_timeout);
        let stream = request.into_inner();
        let outcome =
            super::calibrate::calibrate_call(&self.state, stream, timeout, |s| self.vehicle(s))
                .await
                .map(Response::new);
        self.state
            .metrics
            .record_outcome("TurningModel.Calibrate", started, &outcome);
        outcome
    }
}

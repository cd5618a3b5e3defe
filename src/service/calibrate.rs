//! `TurningModel.Calibrate`: driving logs streamed by the client, the calibrated profile back.
//!
//! The stream is read with the same limits as `trackplan model calibrate` (64 logs,
//! 1,000,000 samples), within the call's deadline and at most [`STREAM_IDLE_LIMIT`] between
//! messages, so a stalled client cannot hold the call open; the fit runs on the set-up thread.

use super::proto;
use super::state::ServiceState;
use super::status::{self, FieldViolation};
use crate::model::calibrate::{
    calibrate, CalibrateError, Calibration, CalibrationOptions, DrivingLog, Estimate, LogSample,
    MAX_LOGS, MAX_LOG_ROWS,
};
use crate::model::{Vehicle, VehicleProfile};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tonic::{Code, Status, Streaming};

/// The longest wait for the client's next message.
pub(crate) const STREAM_IDLE_LIMIT: Duration = Duration::from_secs(30);

/// The longest a whole stream may take without a deadline of its own.
pub(crate) const STREAM_LIMIT: Duration = Duration::from_secs(600);

/// What the stream delivered.
struct Received {
    vehicle: Vehicle,
    options: CalibrationOptions,
    logs: Vec<DrivingLog>,
}

/// Reads the whole stream, checking every message as it comes.
/// The vehicle is looked up as soon as the first message names it, so a wrong id fails
/// before the logs are sent.
async fn receive(
    mut stream: Streaming<proto::TurningModelCalibrateRequest>,
    until: Instant,
    vehicle_of: impl Fn(Option<&proto::VehicleSelector>) -> Result<Vehicle, Status>,
) -> Result<Received, Status> {
    let mut received = Received {
        vehicle: vehicle_of(None)?,
        options: CalibrationOptions::default(),
        logs: Vec::new(),
    };
    let mut rows = 0usize;
    for index in 0usize.. {
        let left = until.saturating_duration_since(Instant::now());
        let wait = left.min(STREAM_IDLE_LIMIT);
        let message = match tokio::time::timeout(wait, stream.message()).await {
            Err(_) => {
                return Err(status::status(
                    Code::DeadlineExceeded,
                    "stream_stalled",
                    format!(
                        "no message for {:.0} s after message {index} (or the call's time ran out)",
                        wait.as_secs_f64()
                    ),
                ))
            }
            Ok(Err(e)) => return Err(e),
            Ok(Ok(None)) => break,
            Ok(Ok(Some(m))) => m,
        };
        if index == 0 {
            received.options = options(&message)?;
            if message.vehicle.is_some() {
                received.vehicle = vehicle_of(message.vehicle.as_ref())?;
            }
        } else if message.vehicle.is_some()
            || message.window.is_some()
            || message.min_sprocket_speed.is_some()
        {
            return Err(status::invalid(&[FieldViolation::new(
                format!("message[{index}]"),
                "only the first message may set vehicle, window and min_sprocket_speed",
            )]));
        }
        rows += message.samples.len();
        if rows > MAX_LOG_ROWS {
            return Err(status::status(
                Code::ResourceExhausted,
                "too_many_samples",
                format!("a calibration takes at most {MAX_LOG_ROWS} samples; downsample the logs"),
            ));
        }
        add_samples(&mut received.logs, &message, index)?;
    }
    Ok(received)
}

fn options(first: &proto::TurningModelCalibrateRequest) -> Result<CalibrationOptions, Status> {
    let default = CalibrationOptions::default();
    let options = CalibrationOptions {
        window: first.window.unwrap_or(default.window),
        min_sprocket_speed: first
            .min_sprocket_speed
            .unwrap_or(default.min_sprocket_speed),
    };
    options
        .validate()
        .map_err(|e| status::invalid(&[FieldViolation::new(e.option, e.message)]))?;
    Ok(options)
}

/// Appends a message's samples to the current log, or to a new one when it names another.
fn add_samples(
    logs: &mut Vec<DrivingLog>,
    message: &proto::TurningModelCalibrateRequest,
    index: usize,
) -> Result<(), Status> {
    let name = match message.log.as_str() {
        "" => logs.last().map_or("log".to_string(), |l| l.name.clone()),
        named => status::shown(named),
    };
    if logs.last().is_none_or(|l| l.name != name) {
        if logs.len() == MAX_LOGS {
            return Err(status::invalid(&[FieldViolation::new(
                format!("message[{index}].log"),
                format!("a calibration takes at most {MAX_LOGS} logs"),
            )]));
        }
        logs.push(DrivingLog::new(&name));
    }
    let log = logs.last_mut().expect("just ensured");
    for (k, s) in message.samples.iter().enumerate() {
        let sample = LogSample {
            t: s.t,
            x: s.x,
            y: s.y,
            yaw: s.yaw,
            left: s.wl,
            right: s.wr,
        };
        log.push(sample).map_err(|e| {
            status::invalid(&[FieldViolation::new(
                format!("message[{index}].samples[{k}]"),
                e.to_string(),
            )])
        })?;
    }
    Ok(())
}

/// The Calibrate call.
pub(crate) async fn calibrate_call(
    state: &Arc<ServiceState>,
    stream: Streaming<proto::TurningModelCalibrateRequest>,
    timeout: Option<Duration>,
    vehicle_of: impl Fn(Option<&proto::VehicleSelector>) -> Result<Vehicle, Status>,
) -> Result<proto::TurningModelCalibrateResponse, Status> {
    status::unless_draining(state)?;
    // Stop reading at nine tenths of the client's deadline, so the answer still reaches it.
    let limit = timeout.map_or(STREAM_LIMIT, |t| t.mul_f64(0.9).min(STREAM_LIMIT));
    let until = Instant::now() + limit;
    let received = receive(stream, until, vehicle_of).await?;
    let (base, logs, options) = (received.vehicle, received.logs, received.options);
    let result = state
        .setup
        .run(move || calibrate(&base, &logs, &options))
        .await
        .map_err(status::setup_refused)?;
    match result {
        Ok(c) => Ok(response(&c)),
        Err(e @ CalibrateError::LogCount(0)) => Err(status::invalid(&[FieldViolation::new(
            "samples",
            e.to_string(),
        )])),
        Err(e) => Err(status::status(
            Code::InvalidArgument,
            "calibration_failed",
            e.to_string(),
        )),
    }
}

fn residuals(r: &crate::model::calibrate::TwistResiduals) -> proto::TwistResiduals {
    proto::TwistResiduals {
        forward_speed: r.forward_speed,
        lateral_speed: r.lateral_speed,
        yaw_rate: r.yaw_rate,
    }
}

fn estimate(e: &Estimate) -> proto::CalibrationEstimate {
    proto::CalibrationEstimate {
        name: e.name.to_string(),
        unit: e.unit.to_string(),
        value: e.value,
        base: e.base,
        std_error: e.std_error,
        tolerance: e.tolerance,
        identified: e.identified,
    }
}

fn response(c: &Calibration) -> proto::TurningModelCalibrateResponse {
    proto::TurningModelCalibrateResponse {
        profile: Some(super::profiles::profile_msg(&VehicleProfile::Tracked(
            c.vehicle.clone(),
        ))),
        profile_toml: c.vehicle.to_toml_string(),
        estimates: c.estimates.iter().map(estimate).collect(),
        pivot_yaw_gain: c.pivot_yaw_gain,
        rows: c.samples.rows as u64,
        arcs: c.samples.arcs as u64,
        pivots: c.samples.pivots as u64,
        skipped: c.samples.skipped as u64,
        seconds: c.samples.seconds,
        max_speed: c.samples.max_speed,
        max_curvature: c.samples.max_curvature,
        base_residuals: Some(residuals(&c.base_residuals)),
        residuals: Some(residuals(&c.residuals)),
        replays: c
            .replays
            .iter()
            .map(|r| proto::LogReplay {
                log: r.log.clone(),
                duration: r.duration,
                distance: r.distance,
                base_position_error: r.base_position_error,
                position_error: r.position_error,
                base_heading_error: r.base_heading_error,
                heading_error: r.heading_error,
            })
            .collect(),
        physics: c.physics.as_ref().map(|p| proto::PhysicsExplanation {
            friction: Some(estimate(&p.friction)),
            com_x: Some(estimate(&p.com_x)),
            com_y: Some(estimate(&p.com_y)),
            contact_length: Some(estimate(&p.contact_length)),
            residuals: Some(residuals(&p.residuals)),
            samples: p.samples as u64,
        }),
    }
}

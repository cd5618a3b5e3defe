//! `PlanStream`: progress while the search runs, then the answer of [`super::planner`]'s
//! plan path with its poses and samples in chunks, each made when the reader takes it.

use super::deadline::Deadline;
use super::planner::{finish_call, plan_once};
use super::proto;
use super::state::ServiceState;
use super::status::{self, FieldViolation};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use tonic::Status;

/// Default poses per streamed chunk.
const DEFAULT_POSES_PER_CHUNK: usize = 4096;

/// Messages a stream holds for a slow reader beyond what the transport buffers.
pub(crate) const STREAM_BUFFER: usize = 4;

/// Default interval between progress messages.
const DEFAULT_PROGRESS_INTERVAL: Duration = Duration::from_millis(100);

/// Poses per chunk and the progress interval of a stream request.
pub(crate) fn stream_settings(m: &proto::PlanStreamRequest) -> Result<(usize, Duration), Status> {
    let chunk = match m.poses_per_chunk {
        0 => DEFAULT_POSES_PER_CHUNK,
        n if n <= 1_000_000 => n as usize,
        n => {
            return Err(status::invalid(&[FieldViolation::new(
                "poses_per_chunk",
                format!("must be 0 (default 4096) to 1000000, got {n}"),
            )]))
        }
    };
    let interval = match &m.progress_interval {
        None => DEFAULT_PROGRESS_INTERVAL,
        Some(d) => {
            let valid = d.seconds >= 0 && (0..1_000_000_000).contains(&d.nanos);
            let value = Duration::new(
                d.seconds.max(0) as u64,
                d.nanos.clamp(0, 999_999_999) as u32,
            );
            if valid && value.is_zero() {
                DEFAULT_PROGRESS_INTERVAL
            } else if valid
                && (Duration::from_millis(10)..=Duration::from_secs(3600)).contains(&value)
            {
                value
            } else {
                return Err(status::invalid(&[FieldViolation::new(
                    "progress_interval",
                    format!(
                        "must be unset, zero (default 100 ms) or 10 ms to 1 h, got {} s {} ns",
                        d.seconds, d.nanos
                    ),
                )]));
            }
        }
    };
    Ok((chunk, interval))
}

/// Runs a streamed plan: progress until the plan ends, then the result and its pose chunks.
/// Returning early (the client went away) drops the plan future, which cancels the search.
pub(crate) async fn stream_plan(
    state: Arc<ServiceState>,
    plan: proto::PlanRequest,
    received: Instant,
    deadline: Option<Deadline>,
    chunk: usize,
    interval: Duration,
    tx: mpsc::Sender<Result<proto::PlanStreamResponse, Status>>,
) {
    use proto::plan_stream_response::Event;
    let progress = Arc::new(AtomicU64::new(0));
    let outcome = {
        let run = plan_once(&state, &plan, received, deadline, Some(progress.clone()));
        tokio::pin!(run);
        let mut ticker = tokio::time::interval_at(tokio::time::Instant::now() + interval, interval);
        loop {
            tokio::select! {
                outcome = &mut run => break outcome,
                _ = ticker.tick() => {
                    let event = Event::Progress(proto::PlanProgress {
                        elapsed_ms: received.elapsed().as_secs_f64() * 1e3,
                        expansions: progress.load(Ordering::Relaxed),
                    });
                    let message = proto::PlanStreamResponse {
                        event: Some(event),
                        ..Default::default()
                    };
                    if tx.send(Ok(message)).await.is_err() {
                        return;
                    }
                }
                _ = tx.closed() => return,
            }
        }
    };
    finish_call(&state, "PlanStream", &plan, received, &outcome);
    let mut response = match outcome {
        Ok(r) => r,
        Err(e) => {
            let _ = tx.send(Err(e)).await;
            return;
        }
    };
    let poses = std::mem::take(&mut response.poses);
    let samples = response
        .profile
        .as_mut()
        .map(|p| std::mem::take(&mut p.samples))
        .unwrap_or_default();
    let steering = response
        .steering_profile
        .as_mut()
        .map(|p| std::mem::take(&mut p.samples))
        .unwrap_or_default();
    let references = response
        .reference
        .as_mut()
        .map(|r| std::mem::take(&mut r.samples))
        .unwrap_or_default();
    let header = proto::PlanStreamResponse {
        event: Some(Event::Result(response)),
        pose_count: poses.len() as u64,
        profile_sample_count: samples.len() as u64,
        reference_sample_count: references.len() as u64,
        steering_sample_count: steering.len() as u64,
    };
    if tx.send(Ok(header)).await.is_err() {
        return;
    }
    let sent = send_chunks(&tx, &poses, chunk, |offset, poses| {
        Event::Poses(proto::PoseChunk { offset, poses })
    })
    .await
        && send_chunks(&tx, &samples, chunk, |offset, samples| {
            Event::ProfileSamples(proto::ProfileChunk { offset, samples })
        })
        .await
        && send_chunks(&tx, &steering, chunk, |offset, samples| {
            Event::SteeringSamples(proto::SteeringChunk { offset, samples })
        })
        .await;
    if sent {
        send_chunks(&tx, &references, chunk, |offset, samples| {
            Event::ReferenceSamples(proto::ReferenceChunk { offset, samples })
        })
        .await;
    }
}

/// Sends `items` in chunks of `chunk`, each built when the channel has room for it, so a slow
/// reader holds the plan and a few chunks whatever the chunk size; false once the reader is
/// gone.
async fn send_chunks<T: Clone>(
    tx: &mpsc::Sender<Result<proto::PlanStreamResponse, Status>>,
    items: &[T],
    chunk: usize,
    event: impl Fn(u64, Vec<T>) -> proto::plan_stream_response::Event,
) -> bool {
    for (i, part) in items.chunks(chunk).enumerate() {
        let message = proto::PlanStreamResponse {
            event: Some(event((i * chunk) as u64, part.to_vec())),
            ..Default::default()
        };
        if tx.send(Ok(message)).await.is_err() {
            return false;
        }
    }
    true
}

//! A minimal Rust client: one plan on the shipped warehouse map.
//!
//! Start the server (`cargo run --release -- serve`), then
//! `cargo run --release --example plan_client [-- http://127.0.0.1:50051]`.

use std::io::Write;
use std::time::Instant;
use trackplan::service::proto::planner_client::PlannerClient;
use trackplan::service::proto::{PlanRequest, Pose2D, SegmentKind};

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let addr = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "http://127.0.0.1:50051".to_string());
    let mut client = PlannerClient::connect(addr).await?;
    let request = PlanRequest {
        request_id: "example-1".into(),
        map_id: "warehouse".into(),
        start: Some(Pose2D {
            x: 2.0,
            y: 3.0,
            yaw: std::f64::consts::FRAC_PI_2,
        }),
        goal: Some(Pose2D {
            x: 20.0,
            y: 16.0,
            yaw: 0.0,
        }),
        ..Default::default()
    };
    let sent = Instant::now();
    let response = match client.plan(request).await {
        Ok(r) => r.into_inner(),
        Err(status) => {
            // The reason (e.g. "no_valid_path") is in the `trackplan-reason` metadata.
            let reason = trackplan::service::status::reason_of(&status).unwrap_or_default();
            eprintln!(
                "plan failed: {:?} {reason}: {}",
                status.code(),
                status.message()
            );
            std::process::exit(1);
        }
    };
    let round_trip_ms = sent.elapsed().as_secs_f64() * 1e3;
    let stats = response.stats.unwrap_or_default();
    // `writeln!`, not `println!`: a reader that closes the pipe (`| head -1`) ends the
    // output quietly instead of a panic.
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "map {} version {}: {} segments, {:.2} m, planned in {:.2} ms (queued {:.2} ms), round trip {:.2} ms",
        response.map_id,
        response.map_version,
        response.segments.len(),
        stats.length,
        stats.planning_ms,
        stats.queue_ms,
        round_trip_ms
    );
    for s in &response.segments {
        let p = s.start.unwrap_or_default();
        let sp = s.sprockets.unwrap_or_default();
        let kind = SegmentKind::try_from(s.kind).map_or("unknown", |k| k.as_str_name());
        let written = writeln!(
            out,
            "  {kind} from ({:.2}, {:.2}, {:.2}) length {:.3} m curvature {:+.3} 1/m pivot {:+.3} rad sprockets ({:+.2}, {:+.2}) rad/s",
            p.x, p.y, p.yaw, s.length, s.curvature, s.pivot_angle, sp.left, sp.right
        );
        if written.is_err() {
            break;
        }
    }
    Ok(())
}

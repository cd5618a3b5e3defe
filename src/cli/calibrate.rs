//! `trackplan model calibrate`: a vehicle profile whose turning model reproduces driving logs.

use super::{emit_json, outln, value, CliError};
use clap::Args;
use serde_json::json;
use std::path::{Path, PathBuf};
use trackplan::model::calibrate::{
    calibrate, Calibration, CalibrationOptions, DrivingLog, MAX_LOG_ROWS,
};
use trackplan::model::Vehicle;

/// Options of `model calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// A driving log (CSV with the columns t, x, y, yaw, wl, wr; see docs/model.md); repeatable.
    #[arg(long = "log", value_name = "FILE.csv", required = true)]
    logs: Vec<PathBuf>,
    /// The profile to calibrate: its geometry, limits and physics are kept [default: the
    /// paper's Table 1].
    #[arg(long, value_name = "FILE")]
    vehicle: Option<PathBuf>,
    /// Where to write the calibrated profile (TOML). Nothing is written when the logs
    /// determine no constant.
    #[arg(long, value_name = "FILE.toml")]
    out: PathBuf,
    /// Width of the window each sample's velocity is estimated over (s).
    #[arg(long, value_name = "S", default_value_t = 0.3, value_parser = value::positive)]
    window: f64,
    /// Skip samples whose faster sprocket turns slower than this (rad/s).
    #[arg(long, value_name = "RAD_S", default_value_t = 1.0, value_parser = value::finite)]
    min_sprocket_speed: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Runs `model calibrate`.
pub fn run(args: CalibrateArgs) -> Result<(), CliError> {
    let base = Vehicle::load_or_default(args.vehicle.as_deref())?;
    let mut logs = Vec::with_capacity(args.logs.len());
    let mut budget = MAX_LOG_ROWS;
    for path in &args.logs {
        let file = std::fs::File::open(path)
            .map_err(|e| format!("cannot read --log {}: {e}", path.display()))?;
        let log = DrivingLog::read(
            &path.display().to_string(),
            std::io::BufReader::new(file),
            budget,
        )?;
        budget -= log.samples.len();
        logs.push(log);
    }
    let options = CalibrationOptions {
        window: args.window,
        min_sprocket_speed: args.min_sprocket_speed,
    };
    let result = super::progress::during("calibrating the turning model", || {
        calibrate(&base, &logs, &options)
    })?;
    write_profile(&args.out, &result, args.logs.len())?;
    if args.json {
        emit_json(&json!({
            "out": args.out.display().to_string(),
            "vehicle": result.vehicle.name,
            "turning": result.turning,
            "estimates": result.estimates,
            "pivot_yaw_gain": result.pivot_yaw_gain,
            "samples": result.samples,
            "base_residuals": result.base_residuals,
            "residuals": result.residuals,
            "replays": result.replays,
            "physics": result.physics,
            "options": result.options,
        }))?;
    } else {
        print_text(&args.out, &result)?;
    }
    Ok(())
}

/// Writes the profile with a header saying where it came from, through a temporary file so
/// a failed write leaves no half profile.
fn write_profile(out: &Path, result: &Calibration, logs: usize) -> Result<(), CliError> {
    let kept: Vec<&str> = result
        .estimates
        .iter()
        .filter(|e| !e.identified)
        .map(|e| e.name)
        .collect();
    let mut text = format!(
        "# Calibrated by `trackplan model calibrate` from {logs} driving log(s), {} samples used.\n",
        result.samples.arcs + result.samples.pivots
    );
    if !kept.is_empty() {
        text.push_str(&format!(
            "# Not determined by the logs, kept from the base profile: {}.\n",
            kept.join(", ")
        ));
    }
    text.push_str(&result.vehicle.to_toml_string());
    let tmp = out.with_extension("toml.partial");
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, out))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("cannot write --out {}: {e}", out.display()).into()
        })
}

fn print_text(out: &Path, r: &Calibration) -> Result<(), CliError> {
    let s = r.samples;
    outln!(
        "calibrated `{}` from {} rows: {} arc and {} pivot samples used, {} skipped, {} down-weighted",
        r.vehicle.name,
        s.rows,
        s.arcs,
        s.pivots,
        s.skipped,
        s.downweighted
    )?;
    outln!(
        "  the samples cover {:.1} s, speeds up to {:.2} m/s and curvatures up to {:.2} 1/m",
        s.seconds,
        s.max_speed,
        s.max_curvature
    )?;
    outln!("  constant     value         base          std error    identified")?;
    for e in &r.estimates {
        outln!(
            "  {:<11}  {:<12.6}  {:<12.6}  {:<11}  {}",
            e.name,
            e.value,
            e.base,
            e.std_error
                .map_or("not excited".to_string(), |v| format!("{v:.2e}")),
            if e.identified {
                "yes".to_string()
            } else {
                format!("no (tolerance {:.0e}): base kept", e.tolerance)
            }
        )?;
    }
    if let Some(g) = r.pivot_yaw_gain {
        outln!(
            "  pivots show a yaw gain of {g:.4} (c3 {:.4})",
            r.turning.c3
        )?;
    }
    if let Some(p) = &r.physics {
        let shown = |e: &trackplan::model::calibrate::Estimate| match e.identified {
            true => format!("{:.3} (+-{:.1e})", e.value, e.std_error.unwrap_or(0.0)),
            false => format!("not determined, {:.3} kept", e.base),
        };
        outln!(
            "  the physics explains the logs with friction {} (profile {:.3}), centre of mass {} m forward, {} m left, track contact {} m (profile {:.3}); twist residual rms v_x {:.4} m/s, v_y {:.4} m/s, w_z {:.4} rad/s",
            shown(&p.friction),
            p.friction.base,
            shown(&p.com_x),
            shown(&p.com_y),
            shown(&p.contact_length),
            p.contact_length.base,
            p.residuals.forward_speed,
            p.residuals.lateral_speed,
            p.residuals.yaw_rate
        )?;
    }
    let (b, c) = (r.base_residuals, r.residuals);
    outln!(
        "  twist residual rms: v_x {:.4} -> {:.4} m/s, v_y {:.4} -> {:.4} m/s, w_z {:.4} -> {:.4} rad/s",
        b.forward_speed,
        c.forward_speed,
        b.lateral_speed,
        c.lateral_speed,
        b.yaw_rate,
        c.yaw_rate
    )?;
    for p in &r.replays {
        outln!(
            "  replay {} ({:.1} s, {:.1} m): final error {:.3} m / {:.3} rad with the base model, {:.3} m / {:.3} rad calibrated",
            p.log,
            p.duration,
            p.distance,
            p.base_position_error,
            p.base_heading_error,
            p.position_error,
            p.heading_error
        )?;
    }
    outln!("wrote {}", out.display())?;
    Ok(())
}

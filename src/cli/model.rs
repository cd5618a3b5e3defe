//! `trackplan model solve`, `trackplan model fit` and `trackplan model calibrate`.

use super::{emit_json, outln, short, value, CliError};
use clap::Subcommand;
use serde_json::json;
use std::path::PathBuf;
use trackplan::model::{fit, FitGrid, MwdSolver, SprocketSpeeds, Vehicle};

/// Model commands.
#[derive(Debug, Subcommand)]
pub enum ModelCmd {
    /// Solve the MWD steady turn for one pair of sprocket speeds.
    Solve {
        /// Left sprocket speed (rad/s), within the vehicle's limit.
        #[arg(long, value_name = "RAD_S", allow_hyphen_values = true, value_parser = value::finite)]
        wl: f64,
        /// Right sprocket speed (rad/s), within the vehicle's limit.
        #[arg(long, value_name = "RAD_S", allow_hyphen_values = true, value_parser = value::finite)]
        wr: f64,
        /// Vehicle profile (TOML) [default: the paper's Table 1].
        #[arg(long, value_name = "FILE")]
        vehicle: Option<PathBuf>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Fit c1..c4 over a grid of sprocket speeds and report the errors.
    Fit {
        /// Vehicle profile (TOML) [default: the paper's Table 1].
        #[arg(long, value_name = "FILE")]
        vehicle: Option<PathBuf>,
        /// Slowest sprocket speed of the sweep (rad/s).
        #[arg(long, value_name = "RAD_S", default_value_t = 1.0, allow_hyphen_values = true,
              value_parser = value::finite)]
        min_speed: f64,
        /// Fastest sprocket speed of the sweep (rad/s).
        #[arg(long, value_name = "RAD_S", default_value_t = 20.0, allow_hyphen_values = true,
              value_parser = value::finite)]
        max_speed: f64,
        /// Grid spacing (rad/s).
        #[arg(long, value_name = "RAD_S", default_value_t = 1.0, allow_hyphen_values = true,
              value_parser = value::positive)]
        step: f64,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Measure the turning constants from driving logs and write a calibrated profile.
    Calibrate(super::calibrate::CalibrateArgs),
}

/// Runs a model command.
pub fn run(cmd: ModelCmd) -> Result<(), CliError> {
    match cmd {
        ModelCmd::Calibrate(args) => super::calibrate::run(args),
        ModelCmd::Solve {
            wl,
            wr,
            vehicle,
            json,
        } => solve(wl, wr, vehicle, json),
        ModelCmd::Fit {
            vehicle,
            min_speed,
            max_speed,
            step,
            json,
        } => run_fit(
            vehicle,
            FitGrid {
                min_speed,
                max_speed,
                step,
            },
            json,
        ),
    }
}

/// A number for JSON: infinities (straight motion) become `null`.
fn num(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

fn solve(wl: f64, wr: f64, vehicle: Option<PathBuf>, as_json: bool) -> Result<(), CliError> {
    let vehicle = Vehicle::load_or_default(vehicle.as_deref())?;
    // The same refusal as the library's turning models and the gRPC service.
    let limit = vehicle.max_sprocket_speed;
    for (name, w) in [("--wl", wl), ("--wr", wr)] {
        if w.abs() > limit {
            return Err(format!(
                "{name} {} rad/s is beyond the vehicle's limit of ±{} rad/s",
                short(w),
                short(limit)
            )
            .into());
        }
    }
    let turn = MwdSolver::new(&vehicle).solve(SprocketSpeeds::new(wl, wr))?;
    let m = turn.motion;
    // A standstill has no path radius (and no ICR).
    let standstill = wl == 0.0 && wr == 0.0;
    let radius = (!standstill).then(|| turn.path_radius());
    let icr = (!standstill).then(|| (turn.icr_x(), turn.icr_y()));
    if as_json {
        emit_json(&json!({
            "wl": wl, "wr": wr,
            "rx": icr.map_or(serde_json::Value::Null, |c| num(c.0)),
            "ry": icr.map_or(serde_json::Value::Null, |c| num(c.1)), "wz": m.yaw_rate,
            "vx": m.forward_speed, "vy": m.lateral_speed,
            "radius": radius.map_or(serde_json::Value::Null, num), "alpha": turn.side_slip(),
            "residual": turn.residual, "iterations": turn.iterations,
            "wheels": turn.wheels.iter().map(|w| json!({
                "side": format!("{:?}", w.side).to_lowercase(), "x": w.x, "y": w.y,
                "fx": w.force_x, "fy": w.force_y, "slip_x": w.slip_x, "slip_y": w.slip_y,
            })).collect::<Vec<_>>(),
        }))?;
    } else {
        outln!("vehicle {} (k = {})", vehicle.name, vehicle.axles)?;
        outln!("w_l = {wl} rad/s, w_r = {wr} rad/s")?;
        match icr {
            Some((rx, ry)) => outln!(
                "R_x = {rx:.6} m, R_y = {ry:.6} m, w_z = {:.6} rad/s",
                m.yaw_rate
            )?,
            None => outln!("no ICR (standstill), w_z = {:.6} rad/s", m.yaw_rate)?,
        }
        outln!(
            "v_x = {:.6} m/s, v_y = {:.6} m/s, radius = {}, alpha = {:.6} rad",
            m.forward_speed,
            m.lateral_speed,
            match radius {
                None => "none (standstill)".to_string(),
                Some(r) if r.is_infinite() => "inf (straight)".to_string(),
                Some(r) => format!("{r:.6} m"),
            },
            turn.side_slip()
        )?;
        outln!(
            "residual = {:.2e} ({} iterations)",
            turn.residual,
            turn.iterations
        )?;
    }
    Ok(())
}

fn run_fit(vehicle: Option<PathBuf>, grid: FitGrid, as_json: bool) -> Result<(), CliError> {
    let vehicle = Vehicle::load_or_default(vehicle.as_deref())?;
    let report = super::progress::during("fitting the turning model to the physics", || {
        fit(&vehicle, &grid)
    })?;
    let c = report.coefficients;
    if as_json {
        emit_json(&json!({
            "vehicle": vehicle.name,
            "c1": c.c1, "c2": c.c2, "c3": c.c3, "c4_rad": c.c4, "c4_deg": c.c4_deg(),
            "max_rel_err_ry": report.max_rel_err_ry, "rms_rel_err_ry": report.rms_rel_err_ry,
            "max_rel_err_wz": report.max_rel_err_wz, "rms_rel_err_wz": report.rms_rel_err_wz,
            "max_abs_err_alpha": report.max_abs_err_alpha, "max_residual": report.max_residual,
            "points": report.points,
            "grid": {"min_speed": grid.min_speed, "max_speed": grid.max_speed, "step": grid.step},
        }))?;
    } else {
        let p = trackplan::model::FitCoefficients::PAPER;
        outln!(
            "fitted turning model for vehicle `{}` over {} <= w_l < w_r <= {} rad/s, step {} ({} points)",
            vehicle.name, grid.min_speed, grid.max_speed, grid.step, report.points
        )?;
        outln!(
            "  R_y   = c1 R_ydd + c2   c1 = {:.4}  c2 = {:+.4} m   (paper: 1.60, 0.50)",
            c.c1,
            c.c2
        )?;
        outln!(
            "  w_z   = c3 w_zdd        c3 = {:.4}               (paper: {:.2})",
            c.c3,
            p.c3
        )?;
        outln!(
            "  alpha = c4 v^2          c4 = {:.4e} rad/(rad/s)^2 = {:.4e} deg/(rad/s)^2   (paper: {:.3e})",
            c.c4,
            c.c4_deg(),
            p.c4
        )?;
        outln!(
            "  R_y relative error: max {:.3} %, rms {:.3} %",
            100.0 * report.max_rel_err_ry,
            100.0 * report.rms_rel_err_ry
        )?;
        outln!(
            "  w_z relative error: max {:.3} %, rms {:.3} %",
            100.0 * report.max_rel_err_wz,
            100.0 * report.rms_rel_err_wz
        )?;
        outln!(
            "  alpha absolute error: max {:.2e} rad; physics residual max {:.1e}",
            report.max_abs_err_alpha,
            report.max_residual
        )?;
    }
    Ok(())
}

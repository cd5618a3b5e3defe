//! Body command `(v, w)` to sprocket speeds through the inverse turning model, for any pair:
//! arcs, pivots and everything between.
//!
//! The turning model's inverse covers same-direction arcs up to its largest curvature
//! `kappa_max` and its pivot covers `v = 0`. A command tighter than `kappa_max` (needing
//! counter-rotating tracks) is split into the tightest arc at the same forward speed plus a
//! pivot for the remaining yaw rate, `s = inverse(±kappa_max, v) + pivot(w ∓ kappa_max v)`,
//! which is continuous at `|w| = kappa_max |v|` and exact for the ideal drive (whose map is
//! linear). The inverse is evaluated at the commanded speed, so speed-dependent slip in the
//! physics table is accounted for; only commands beyond the sprocket limit are computed at a
//! scaled-down speed and scaled back (exact for the ideal and fitted models, which are
//! linear in speed along a ray).

use crate::model::{ModelError, SprocketSpeeds, TurningModel};

/// Sprocket speeds (rad/s) that drive body forward speed `v` (m/s, negative backs up) and
/// yaw rate `w` (rad/s, CCW positive) in `model`, possibly beyond the sprocket limit (the
/// caller saturates). Errors only for non-finite input or a failed numerical inverse.
pub fn body_to_sprockets(
    model: &TurningModel,
    v: f64,
    w: f64,
) -> Result<SprocketSpeeds, ModelError> {
    // Standing still is no command at all, not the inverse's round-off.
    if v == 0.0 && w == 0.0 {
        return Ok(SprocketSpeeds::new(0.0, 0.0));
    }
    match within_limit(model, v, w) {
        Ok(s) => Ok(s),
        Err(ModelError::SprocketLimit { .. }) | Err(ModelError::NoInverse { .. }) => {
            // Beyond the limit: solve a command scaled to half the limit, then scale back.
            let r = track_speed_bound(model, v, w);
            let scale = 0.5 / r.max(1e-300);
            if scale >= 1.0 {
                return within_limit(model, v, w);
            }
            let s = within_limit(model, v * scale, w * scale)?;
            Ok(SprocketSpeeds::new(s.left / scale, s.right / scale))
        }
        Err(e) => Err(e),
    }
}

/// A generous estimate of `max |s| / limit` for `(v, w)`: the ideal drive with a yaw gain of
/// one half (real tracks turn slower than ideal, so they need more sprocket difference).
fn track_speed_bound(model: &TurningModel, v: f64, w: f64) -> f64 {
    // Ideal drive: w_mean = v / r, w_diff / 2 = w d / (2 r); r and d are not exposed by every
    // model, so use the model itself at unit commands (within the limit by construction).
    let limit = model.max_wheel_speed();
    let unit_v = within_limit(model, 1e-3, 0.0).map(|s| s.max_abs() / 1e-3);
    let unit_w = model.pivot(1e-3).map(|s| s.max_abs() / 1e-3);
    match (unit_v, unit_w) {
        (Ok(a), Ok(b)) => 2.0 * (a * v.abs() + b * w.abs()) / limit,
        _ => f64::INFINITY,
    }
}

fn within_limit(model: &TurningModel, v: f64, w: f64) -> Result<SprocketSpeeds, ModelError> {
    if !(v.is_finite() && w.is_finite()) {
        return Err(ModelError::NonFinite {
            what: "body command",
            value: if v.is_finite() { w } else { v },
        });
    }
    if v == 0.0 {
        return model.pivot(w);
    }
    let kappa_max = model.max_curvature();
    let kappa = w / v;
    if kappa.abs() <= kappa_max {
        return model.inverse(kappa, v);
    }
    let arc_kappa = kappa_max * kappa.signum();
    let arc = model.inverse(arc_kappa, v)?;
    let spin = model.pivot(w - arc_kappa * v)?;
    Ok(SprocketSpeeds::new(
        arc.left + spin.left,
        arc.right + spin.right,
    ))
}

/// Scales `s` down uniformly so neither sprocket exceeds `limit` (rad/s), which keeps their
/// ratio and so the commanded curvature. Returns the command and whether it was scaled.
pub fn saturate(s: SprocketSpeeds, limit: f64) -> (SprocketSpeeds, bool) {
    let m = s.max_abs();
    if m <= limit || m == 0.0 {
        (s, false)
    } else {
        let k = limit / m;
        (SprocketSpeeds::new(s.left * k, s.right * k), true)
    }
}

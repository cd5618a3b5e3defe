//! Each sample's body twist from the logged poses: slopes of straight-line fits over a
//! centred window, rotated into the body frame, with the sprocket speeds averaged the way the
//! slopes weigh the rates they measure.

use super::{CalibrationOptions, DrivingLog, LogSample, Observation};
use crate::geometry::wrap_angle;
use crate::model::motion::{BodyMotion, SprocketSpeeds};

/// The most rows one window uses; a denser log is thinned to this inside each window, which
/// bounds the work per sample whatever the log's rate.
const MAX_WINDOW_ROWS: usize = 200;

/// Twist estimates for `log`, and the mean number of rows per window.
pub(super) fn observe(
    log: &DrivingLog,
    options: &CalibrationOptions,
    min_ratio: f64,
) -> (Vec<Observation>, f64) {
    let s = &log.samples;
    let mut yaw = Vec::with_capacity(s.len());
    for (i, sample) in s.iter().enumerate() {
        let unwrapped = match i {
            0 => sample.yaw,
            _ => {
                let prev: f64 = yaw[i - 1];
                prev + wrap_angle(sample.yaw - prev)
            }
        };
        yaw.push(unwrapped);
    }
    let half = 0.5 * options.window;
    // gaps[j]: intervals longer than half a window among the first j.
    let mut gaps = vec![0usize; s.len()];
    for j in 1..s.len() {
        gaps[j] = gaps[j - 1] + usize::from(s[j].t - s[j - 1].t > half);
    }
    let (mut lo, mut hi) = (0, 0);
    let mut out = Vec::new();
    let mut rows_in_windows = 0usize;
    let mut picked: Vec<(LogSample, f64)> = Vec::with_capacity(MAX_WINDOW_ROWS + 1);
    for i in 0..s.len() {
        let t = s[i].t;
        while s[lo].t < t - half {
            lo += 1;
        }
        while hi + 1 < s.len() && s[hi + 1].t <= t + half {
            hi += 1;
        }
        // A full window on both sides, without a gap of more than half of it.
        let complete = lo > 0 && hi + 1 < s.len() && hi - lo >= 2;
        if !complete || gaps[hi] != gaps[lo] {
            continue;
        }
        let stride = (hi - lo + 1).div_ceil(MAX_WINDOW_ROWS);
        picked.clear();
        picked.extend((lo..=hi).step_by(stride).map(|j| (s[j], yaw[j])));
        let Some((twist, sprockets)) = window_twist(&picked, t) else {
            continue;
        };
        let Some(pivot) = classify(sprockets, options.min_sprocket_speed, min_ratio) else {
            continue;
        };
        out.push(Observation {
            twist,
            sprockets,
            pivot,
            duration: 0.5 * (s[i + 1].t - s[i - 1].t),
        });
        rows_in_windows += picked.len();
    }
    let mean_window = rows_in_windows as f64 / out.len().max(1) as f64;
    (out, mean_window)
}

/// The body twist at `t` and the sprocket speeds that go with it, from the window's samples
/// (each with its unwrapped heading). Positions are taken relative to the window's first so
/// that large map coordinates lose no precision.
fn window_twist(window: &[(LogSample, f64)], t: f64) -> Option<(BodyMotion, SprocketSpeeds)> {
    let n = window.len() as f64;
    let (origin, yaw0) = window.first()?;
    let t_mean = window.iter().map(|(w, _)| w.t).sum::<f64>() / n;
    let (mut st, mut st4) = (0.0, 0.0);
    let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
    let mut mw = 0.0;
    for (w, q) in window {
        let dt = w.t - t_mean;
        let q = q - yaw0;
        st += dt * dt;
        st4 += dt.powi(4);
        sx += dt * (w.x - origin.x);
        sy += dt * (w.y - origin.y);
        sw += dt * q;
        mw += q;
    }
    if st <= 0.0 {
        return None;
    }
    let wz = sw / st;
    // On an arc the world velocity turns at w_z inside the window, which shortens the fitted
    // slope by the factor 1 - w_z² sum(dt⁴) / (6 sum(dt²)) (its cubic term).
    let shortening = 1.0 - wz * wz * st4 / (6.0 * st);
    if shortening <= 0.5 {
        // Turning so fast within the window that the slope says little.
        return None;
    }
    let (vx, vy) = (sx / st / shortening, sy / st / shortening);
    let heading = yaw0 + mw / n + wz * (t - t_mean);
    let (sn, cs) = heading.sin_cos();
    let twist = BodyMotion {
        forward_speed: cs * vx + sn * vy,
        lateral_speed: -sn * vx + cs * vy,
        yaw_rate: wz,
    };
    Some((twist, kernel_mean(window, t_mean, st)))
}

/// The sprocket speeds averaged with the kernel that the slope of a straight-line fit puts on
/// the rate it measures: over `[t_j, t_j+1]` the weight is `sum_(i>j) (t_i - t_mean) / S`
/// with `S = sum (t_i - t_mean)²` (weights summing to one). A twist linear in the sprocket
/// speeds (the yaw rate) is then matched exactly however the speeds vary in the window.
fn kernel_mean(window: &[(LogSample, f64)], t_mean: f64, st: f64) -> SprocketSpeeds {
    let mut tail: f64 = window.iter().map(|(w, _)| w.t - t_mean).sum();
    let (mut left, mut right) = (0.0, 0.0);
    for pair in window.windows(2) {
        let (a, b) = (pair[0].0, pair[1].0);
        tail -= a.t - t_mean;
        let weight = tail / st * (b.t - a.t);
        left += weight * 0.5 * (a.left + b.left);
        right += weight * 0.5 * (a.right + b.right);
    }
    SprocketSpeeds::new(left, right)
}

/// `Some(false)` for an arc, `Some(true)` for a pivot, `None` to skip.
fn classify(s: SprocketSpeeds, min_speed: f64, min_ratio: f64) -> Option<bool> {
    let fast = s.max_abs();
    if fast < min_speed.max(1e-9) {
        return None;
    }
    let slow = s.left.abs().min(s.right.abs());
    if s.left * s.right >= 0.0 {
        (slow / fast >= min_ratio).then_some(false)
    } else {
        ((s.left + s.right).abs() <= 0.1 * fast).then_some(true)
    }
}

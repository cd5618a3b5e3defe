//! A plan that begins in motion: the lead-in the vehicle drives while it can still stop.
//!
//! A vehicle moving at speed `v0` on curvature `kappa0` cannot pivot, reverse or jump to
//! another curvature at once. A plan from such a state therefore begins with a *lead-in*: a
//! clothoid from `kappa0` to a target curvature `kappa_t` followed by an arc (or line) of
//! `kappa_t`, in the direction of motion, long enough that the vehicle can stop on it within
//! its sprocket limits. The search plans from the lead-in's end as from rest; whatever it
//! chooses there (drive on, pivot, reverse) the profile can time, because the vehicle could
//! have stopped by then.
//!
//! With `w_j = g_j(kappa) v` per track (`g_j` from the turning model's inverse), the
//! sprocket acceleration is `dw_j/dt = g_j a + (dg_j/dkappa) (dkappa/ds) v²`. With
//! `A = lead_in_share * max_wheel_accel` ([`crate::plan::Tuning::lead_in_share`]):
//! - the clothoid's sharpness is `sigma = A / (v0² max |dg_j/dkappa|)`, so bending takes at
//!   most `A` at `v0` (less as the vehicle slows), over `|kappa_t - kappa0| / sigma`;
//! - braking on it at `a_c = A / G` (`G = max |g_j|` over the curvatures it passes) takes
//!   another `A` at most, leaving `v1² = v0² - 2 a_c L_c`;
//! - on the arc, braking at `a_h = 2 A / G_t` stops within `v1² / (2 a_h)`, plus
//!   [`crate::plan::Tuning::lead_in_slack`].
//!
//! These are sufficient conditions: the profile's own time-optimal law brakes later.
//! Candidates aim at straight ahead, the current curvature and gentler and tighter turns
//! either way (those the tracks can drive at the speed there); the planner checks them
//! against the map and searches from the most promising free one.

use super::segment::Segment;
use super::tuning::TUNING;
use crate::geometry::Pose2;
use crate::model::{ModelError, TurningModel};
use crate::path::MotionState;

/// One way to begin: its segments (a clothoid, when the curvature changes, and an arc or line)
/// and where the search takes over.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LeadIn {
    /// In order, from the start pose.
    pub segments: Vec<Segment>,
    /// The curvature it ends on (1/m).
    pub target: f64,
}

impl LeadIn {
    /// The pose the search starts from.
    pub(crate) fn end(&self) -> Pose2 {
        self.segments.last().map_or(Pose2::default(), Segment::end)
    }

    /// Distance driven (m).
    pub(crate) fn length(&self) -> f64 {
        self.segments.iter().map(Segment::length).sum()
    }
}

/// Curvature samples per candidate when bounding `g_j` and its slope.
const SAMPLES: usize = 8;

/// Speed at which the gains are evaluated (m/s): within the sprocket limit at every
/// curvature; the ideal and fitted models' gains do not depend on it, the physics table's
/// slowly (the profile evaluates them the same way).
const PROBE: f64 = 0.1;

/// The largest `|g_j|` over `[from, to]` and the largest `|dg_j/dkappa|` between samples, in
/// the direction of `speed` (rad/s per m/s; rad/s per m/s per 1/m).
pub(crate) fn gain_bounds(
    model: &TurningModel,
    from: f64,
    to: f64,
    speed: f64,
) -> Result<(f64, f64), ModelError> {
    let probe = PROBE.copysign(speed);
    let gain = |kappa: f64| model.wheel_gains(kappa, probe).map(|[a, b]| (a, b));
    let (mut most, mut slope) = (0.0_f64, 0.0_f64);
    let mut prev = gain(from)?;
    most = most.max(prev.0.abs()).max(prev.1.abs());
    if to == from {
        // Bending does not happen; the slope at the start bounds nothing.
        return Ok((most, 0.0));
    }
    for i in 1..=SAMPLES {
        let kappa = from + (to - from) * i as f64 / SAMPLES as f64;
        let next = gain(kappa)?;
        let dk = (to - from).abs() / SAMPLES as f64;
        slope = slope
            .max((next.0 - prev.0).abs() / dk)
            .max((next.1 - prev.1).abs() / dk);
        most = most.max(next.0.abs()).max(next.1.abs());
        prev = next;
    }
    Ok((most, slope))
}

/// The lead-in from `start` in `state` ending on curvature `target` (1/m), or `None` when
/// the wheels cannot drive `target` at the speed the vehicle has there.
pub(crate) fn lead_in(
    model: &TurningModel,
    max_wheel_accel: f64,
    start: Pose2,
    state: MotionState,
    target: f64,
) -> Result<Option<LeadIn>, ModelError> {
    let (v0, kappa0) = (state.speed.abs(), state.curvature);
    let dir: i8 = if state.speed < 0.0 { -1 } else { 1 };
    let share = TUNING.lead_in_share * max_wheel_accel;
    let (most, slope) = gain_bounds(model, kappa0, target, state.speed)?;
    let (at_target, _) = gain_bounds(model, target, target, state.speed)?;
    let bend = if slope > 0.0 {
        (target - kappa0).abs() * v0 * v0 * slope / share
    } else {
        0.0
    };
    let v1_squared = (v0 * v0 - 2.0 * share / most * bend).max(0.0);
    if at_target * v1_squared.sqrt() > model.max_wheel_speed() {
        return Ok(None);
    }
    let hold = v1_squared / (2.0 * 2.0 * share / at_target) + TUNING.lead_in_slack;
    let mut segments = Vec::with_capacity(2);
    let mut at = start;
    if bend > TUNING.min_piece.min(1e-3) {
        let clothoid = Segment::transition(at, bend, kappa0, target, dir);
        at = clothoid.end();
        segments.push(clothoid);
    }
    segments.push(Segment::drive(at, hold, target, dir));
    Ok(Some(LeadIn { segments, target }))
}

/// Every candidate lead-in from `start` in `state`, straight ahead first, then the current
/// curvature, then turns of a quarter and a half of the tightest arc either way; those the
/// tracks cannot drive at the speed there are left out. Curvatures within 1e-3 1/m of one
/// already listed are not repeated.
pub(crate) fn candidates(
    model: &TurningModel,
    max_wheel_accel: f64,
    start: Pose2,
    state: MotionState,
) -> Result<Vec<LeadIn>, ModelError> {
    let kmax = model.max_curvature();
    let mut targets: Vec<f64> = Vec::new();
    for t in [
        0.0,
        state.curvature,
        0.25 * kmax,
        -0.25 * kmax,
        0.5 * kmax,
        -0.5 * kmax,
    ] {
        if targets.iter().all(|&k| (k - t).abs() > 1e-3) {
            targets.push(t);
        }
    }
    let mut out = Vec::with_capacity(targets.len());
    for t in targets {
        if let Some(l) = lead_in(model, max_wheel_accel, start, state, t)? {
            out.push(l);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelKind, Vehicle};

    fn model() -> (TurningModel, Vehicle) {
        let v = Vehicle::default();
        (TurningModel::build(ModelKind::Ideal, &v).unwrap(), v)
    }

    #[test]
    fn a_straight_lead_in_is_the_braking_distance_plus_the_slack() {
        // Ideal drive, straight: g = 1 / r, braking at 2 A r = 2 * 0.4 * 10 * 0.05 = 0.4 m/s²,
        // so from 0.8 m/s the stop takes 0.64 / 0.8 = 0.8 m.
        let (m, v) = model();
        let state = MotionState {
            speed: 0.8,
            curvature: 0.0,
        };
        let l = lead_in(&m, v.max_sprocket_accel, Pose2::default(), state, 0.0)
            .unwrap()
            .unwrap();
        assert_eq!(l.segments.len(), 1);
        let a = 2.0 * TUNING.lead_in_share * v.max_sprocket_accel * v.sprocket_radius;
        let expect = 0.64 / (2.0 * a) + TUNING.lead_in_slack;
        assert!(
            (l.length() - expect).abs() < 1e-9,
            "{} {expect}",
            l.length()
        );
        assert!((l.end().x - expect).abs() < 1e-9 && l.end().y.abs() < 1e-12);
    }

    #[test]
    fn straightening_bends_at_the_sharpness_the_tracks_allow() {
        // Ideal drive: g_l,r = (1 -+ kappa d / 2) / r, so dg/dkappa = d / (2 r) and the
        // clothoid from kappa0 to 0 is |kappa0| v0² d / (2 r A) long.
        let (m, v) = model();
        let state = MotionState {
            speed: -0.5,
            curvature: 0.4,
        };
        let l = lead_in(&m, v.max_sprocket_accel, Pose2::default(), state, 0.0)
            .unwrap()
            .unwrap();
        let share = TUNING.lead_in_share * v.max_sprocket_accel;
        let expect = 0.4 * 0.25 * v.gauge / (2.0 * v.sprocket_radius * share);
        let first = l.segments[0];
        assert!((first.length() - expect).abs() < 1e-9, "{}", first.length());
        assert_eq!(first.direction(), -1);
        assert_eq!((first.curvature(), first.curvature_end()), (0.4, 0.0));
        // The arc after it continues at the clothoid's end pose and curvature.
        let second = l.segments[1];
        assert_eq!(second.start, first.end());
        assert_eq!(second.curvature(), 0.0);
    }

    #[test]
    fn candidates_are_distinct_and_begin_at_the_start_state() {
        let (m, v) = model();
        let state = MotionState {
            speed: 0.3,
            curvature: 0.0,
        };
        let start = Pose2::new(1.0, 2.0, 0.5);
        let all = candidates(&m, v.max_sprocket_accel, start, state).unwrap();
        assert!(all.len() >= 4, "{}", all.len());
        assert_eq!(all[0].target, 0.0);
        for (i, c) in all.iter().enumerate() {
            assert_eq!(c.segments[0].start, start);
            assert_eq!(c.segments[0].curvature(), 0.0);
            assert!(all[..i].iter().all(|o| (o.target - c.target).abs() > 1e-3));
        }
    }
}

//! The backstepping law on an ideal unicycle integrated here (independent of the plant), its
//! Lyapunov function, the critically damped linearisation, and the sprocket mapping.

mod support;

use std::sync::Arc;
use support::control::unicycle_reference;
use trackplan::control::{ControlError, Controller, Gains, Variant};
use trackplan::geometry::Pose2;
use trackplan::model::{ModelKind, TurningModel, Vehicle};
use trackplan::profile::body_to_sprockets;

fn controller(variant: Variant) -> Controller {
    let v = Vehicle::default();
    let model = Arc::new(TurningModel::build(ModelKind::Ideal, &v).unwrap());
    Controller::new(model, Gains::default(), variant, v.max_sprocket_speed).unwrap()
}

/// Kanayama's Lyapunov function `V = (e_x² + e_y²)/2 + (1 - cos e_theta)/k_y`.
fn lyapunov(r: Pose2, p: Pose2, k_y: f64) -> f64 {
    let b = p.to_body(r.position());
    0.5 * (b.x * b.x + b.y * b.y) + (1.0 - (r.yaw - p.yaw).cos()) / k_y
}

/// Integrates an ideal unicycle under the controller by RK4 (command held per 1 ms step);
/// returns `V` every step.
fn run(c: &mut Controller, v: f64, w: f64, start: Pose2, seconds: f64) -> (Vec<f64>, Pose2) {
    let dt = 1e-3;
    let mut p = start;
    let mut out = Vec::new();
    for k in 0..(seconds / dt) as usize {
        let t = k as f64 * dt;
        let r = unicycle_reference(v, w, t);
        out.push(lyapunov(r.pose, p, Gains::default().k_y));
        let (cv, cw, _) = c.body_command(&r, p, dt);
        let f = |q: Pose2| (cv * q.yaw.cos(), cv * q.yaw.sin(), cw);
        let k1 = f(p);
        let k2 = f(Pose2::new(
            p.x + 0.5 * dt * k1.0,
            p.y + 0.5 * dt * k1.1,
            p.yaw + 0.5 * dt * k1.2,
        ));
        let k3 = f(Pose2::new(
            p.x + 0.5 * dt * k2.0,
            p.y + 0.5 * dt * k2.1,
            p.yaw + 0.5 * dt * k2.2,
        ));
        let k4 = f(Pose2::new(
            p.x + dt * k3.0,
            p.y + dt * k3.1,
            p.yaw + dt * k3.2,
        ));
        p = Pose2::new(
            p.x + dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
            p.y + dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
            p.yaw + dt / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2),
        );
    }
    (out, p)
}

fn non_increasing(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9) + 1e-12)
}

#[test]
fn lyapunov_function_never_increases_forward_reverse_and_turning() {
    for (v, w) in [(0.8, 0.0), (0.5, 0.6), (-0.6, 0.0), (-0.4, -0.5)] {
        let mut c = controller(Variant::PLAIN);
        let (values, _) = run(&mut c, v, w, Pose2::new(-0.2, 0.3, 0.4), 6.0);
        assert!(non_increasing(&values), "V grew for v = {v}, w = {w}");
        assert!(
            values.last().unwrap() < &(0.05 * values[0]),
            "slow for {v}, {w}"
        );
    }
}

#[test]
fn kanayamas_reverse_heading_term_would_be_unstable_ours_is_not() {
    // With v_r < 0 Kanayama's v_r k_theta sin(e_theta) has the wrong sign; ours uses |v_r|.
    let mut c = controller(Variant::PLAIN);
    let (values, end) = run(&mut c, -0.5, 0.0, Pose2::new(0.0, 0.0, 0.3), 8.0);
    assert!(non_increasing(&values));
    let r = unicycle_reference(-0.5, 0.0, 8.0).pose;
    assert!((end.yaw - r.yaw).abs() < 1e-3 && (end.y - r.y).abs() < 1e-3);
}

#[test]
fn lateral_error_decays_critically_damped() {
    // Linearised per metre: e'' + k_theta e' + k_y e = 0 with k_theta = 2 sqrt(k_y), decay
    // length L = 1 / sqrt(k_y) = 0.5 m: e(s) = e0 (1 + s / L) exp(-s / L), no overshoot.
    let (v, e0, l) = (0.5, 0.005, 0.5);
    let mut c = controller(Variant::PLAIN);
    for seconds in [1.0, 2.0, 4.0] {
        c.reset();
        let (_, end) = run(&mut c, v, 0.0, Pose2::new(0.0, -e0, 0.0), seconds);
        let s = v * seconds;
        let expected = e0 * (1.0 + s / l) * (-s / l).exp();
        let lateral = -end.y; // the error is measured from the robot towards the reference
        assert!(
            (lateral - expected).abs() < 0.02 * e0,
            "at {s} m: {lateral} vs {expected}"
        );
    }
}

#[test]
fn pivot_safe_variant_corrects_heading_at_rest() {
    // Zero reference speed: plain Kanayama leaves a heading error alone, pivot-safe removes it
    // with the time constant 1 / k_pivot = 0.5 s (sin e ~ e).
    let mut plain = controller(Variant::PLAIN);
    let (_, p) = run(&mut plain, 0.0, 0.0, Pose2::new(0.0, 0.0, 0.05), 2.0);
    assert!((p.yaw - 0.05).abs() < 1e-9);
    let mut safe = controller(Variant::PIVOT_SAFE);
    let (values, p) = run(&mut safe, 0.0, 0.0, Pose2::new(0.0, 0.0, 0.05), 2.0);
    assert!(non_increasing(&values));
    let expected = 0.05 * (-2.0f64 * 2.0).exp();
    assert!(
        (p.yaw - expected).abs() < 0.02 * expected,
        "{} vs {expected}",
        p.yaw
    );
}

#[test]
fn integral_variant_removes_a_constant_speed_bias() {
    // The unicycle drives 5 % slower than commanded: plain leaves an along-track lag of
    // 0.05 v / k_x, the integral variant drives it to zero.
    let lag = |variant| {
        let mut c = controller(variant);
        let dt = 1e-3;
        let mut p = Pose2::default();
        for k in 0..20000 {
            let r = unicycle_reference(0.6, 0.0, k as f64 * dt);
            let (cv, cw, _) = c.body_command(&r, p, dt);
            let v = 0.95 * cv;
            p = Pose2::new(
                p.x + dt * v * p.yaw.cos(),
                p.y + dt * v * p.yaw.sin(),
                p.yaw + dt * cw,
            );
        }
        0.6 * 20.0 - p.x
    };
    let plain = lag(Variant::PLAIN);
    assert!((plain - 0.05 * 0.6 / (0.95 * 2.0)).abs() < 1e-3, "{plain}");
    assert!(lag(Variant::INTEGRAL).abs() < 1e-3);
}

#[test]
fn saturation_keeps_the_commanded_curvature() {
    let mut c = controller(Variant::PLAIN);
    let r = unicycle_reference(3.0, 2.0, 0.0); // far beyond the 1 m/s top speed
    let cmd = c.step(&r, r.pose, 0.01).unwrap();
    assert!(cmd.saturated);
    assert!((cmd.sprockets.max_abs() - 20.0).abs() < 1e-9);
    let model = TurningModel::build(ModelKind::Ideal, &Vehicle::default()).unwrap();
    let raw = body_to_sprockets(&model, 3.0, 2.0).unwrap();
    assert!((cmd.sprockets.left / cmd.sprockets.right - raw.left / raw.right).abs() < 1e-12);
    let m = model.forward(cmd.sprockets).unwrap();
    assert!((m.yaw_rate / m.forward_speed - 2.0 / 3.0).abs() < 1e-9);
}

#[test]
fn commands_tighter_than_arcs_blend_arc_and_pivot_continuously() {
    let model = TurningModel::build(ModelKind::Fitted, &Vehicle::default()).unwrap();
    let kmax = model.max_curvature();
    let v = 0.2;
    let at = |w: f64| body_to_sprockets(&model, v, w).unwrap();
    let (below, above) = (at(kmax * v * (1.0 - 1e-9)), at(kmax * v * (1.0 + 1e-9)));
    assert!((below.left - above.left).abs() < 1e-6 && (below.right - above.right).abs() < 1e-6);
    let pivot = body_to_sprockets(&model, 0.0, 1.0).unwrap();
    assert!(pivot.left < 0.0 && pivot.right > 0.0);
}

#[test]
fn bad_gains_are_typed_errors() {
    let v = Vehicle::default();
    let model = Arc::new(TurningModel::build(ModelKind::Ideal, &v).unwrap());
    let gains = Gains {
        k_y: 0.0,
        ..Gains::default()
    };
    assert!(matches!(
        Controller::new(model.clone(), gains, Variant::PLAIN, 20.0),
        Err(ControlError::InvalidGain { field: "k_y", .. })
    ));
    assert!(matches!(
        Controller::new(model, Gains::default(), Variant::PLAIN, f64::NAN),
        Err(ControlError::InvalidLimit(_))
    ));
}

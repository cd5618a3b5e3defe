//! The adaptive variant on a kinematic skid-steer plant integrated here: a body that turns
//! about a point `x0` ahead of its geometric centre, so the centre slides sideways at
//! `-x0 w`. Checked against that known offset, the augmented Lyapunov function and the
//! pivot's geometry.

mod support;

use std::sync::Arc;
use support::control::unicycle_reference;
use trackplan::control::{ControlError, Controller, Gains, Variant};
use trackplan::geometry::Pose2;
use trackplan::model::{ModelKind, TurningModel, Vehicle};
use trackplan::profile::Reference;

/// The ICR offset of the plant (m ahead of the geometric centre).
const X0: f64 = 0.12;
const DT: f64 = 1e-3;

fn controller(variant: Variant, gains: Gains) -> Controller {
    let v = Vehicle::default();
    let model = Arc::new(TurningModel::build(ModelKind::Ideal, &v).unwrap());
    Controller::new(model, gains, variant, v.max_sprocket_speed).unwrap()
}

/// One RK4 step of the plant under the body command `(v, w)` held for `DT`.
fn plant_step(p: Pose2, v: f64, w: f64) -> Pose2 {
    let lateral = -X0 * w;
    let f = |q: Pose2| {
        let (s, c) = q.yaw.sin_cos();
        (v * c - lateral * s, v * s + lateral * c, w)
    };
    let at = |k: (f64, f64, f64), h: f64| Pose2::new(p.x + h * k.0, p.y + h * k.1, p.yaw + h * k.2);
    let k1 = f(p);
    let k2 = f(at(k1, 0.5 * DT));
    let k3 = f(at(k2, 0.5 * DT));
    let k4 = f(at(k3, DT));
    Pose2::new(
        p.x + DT / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
        p.y + DT / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
        p.yaw + DT / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2),
    )
}

/// `point` pushed `ahead` metres along its heading.
fn ahead(point: Pose2, ahead: f64) -> Pose2 {
    Pose2::new(
        point.x + ahead * point.yaw.cos(),
        point.y + ahead * point.yaw.sin(),
        point.yaw,
    )
}

/// Distance of `q` from the reference pose (m).
fn miss(r: &Reference, q: Pose2) -> f64 {
    q.position().distance(r.pose.position())
}

/// Runs `seconds` on the reference `(v, w)` from `start`; calls `each(t, r, pose, c)` after
/// every command.
fn run(
    c: &mut Controller,
    (v, w): (f64, f64),
    start: Pose2,
    seconds: f64,
    mut each: impl FnMut(f64, &Reference, Pose2, &Controller),
) -> Pose2 {
    let mut p = start;
    for k in 0..(seconds / DT) as usize {
        let t = k as f64 * DT;
        let r = unicycle_reference(v, w, t);
        let (cv, cw, _) = c.body_command(&r, p, DT);
        each(t, &r, p, c);
        p = plant_step(p, cv, cw);
    }
    p
}

#[test]
fn the_estimate_learns_the_icr_offset_and_the_icr_then_holds_the_path() {
    let arc = (0.5, 0.4);
    let mut adaptive = controller(Variant::ADAPTIVE, Gains::default());
    let (mut late_adaptive, mut at_20s) = (0.0_f64, f64::NAN);
    run(&mut adaptive, arc, Pose2::default(), 60.0, |t, r, p, c| {
        if (t - 20.0).abs() < 0.5 * DT {
            at_20s = c.icr_estimate();
        }
        if t > 50.0 {
            late_adaptive = late_adaptive.max(miss(r, ahead(p, c.icr_estimate())));
        }
    });
    // 10 m of a 0.8 /m turn: over six of the linearised decay lengths 1 / kappa² (m).
    assert!((at_20s - X0).abs() < 0.005, "{at_20s}");
    assert!(
        (adaptive.icr_estimate() - X0).abs() < 0.001,
        "{}",
        adaptive.icr_estimate()
    );
    // The full variant tracks the centre, which the plant cannot hold on the arc.
    let mut full = controller(Variant::FULL, Gains::default());
    let mut late_full: f64 = 0.0;
    run(&mut full, arc, Pose2::default(), 60.0, |t, r, p, _| {
        if t > 50.0 {
            late_full = late_full.max(miss(r, p));
        }
    });
    assert!(
        late_adaptive < 0.005 && late_adaptive < late_full / 5.0,
        "adaptive {late_adaptive}, full {late_full}"
    );
}

#[test]
fn the_augmented_lyapunov_function_never_increases_once_the_point_is_at_the_estimate() {
    // Without the gate (adapt_gate very large) and once lambda = 1 (after 1 / icr_blend_rate),
    // V_a = (e_x² + e_y²)/2 + (1 - cos e_theta)/k_y + (x0 - x̂)²/(2 gamma) of the point
    // q = p + x̂ h must not grow.
    let gains = Gains {
        adapt_gate: 1e9,
        ..Gains::default()
    };
    let variant = Variant {
        integral: false,
        pivot_safe: false,
        adaptive: true,
    };
    for arc in [(0.5, 0.4), (0.6, -0.3), (-0.4, 0.5)] {
        let mut c = controller(variant, gains);
        let mut values = Vec::new();
        run(
            &mut c,
            arc,
            Pose2::new(-0.1, 0.08, 0.15),
            20.0,
            |t, r, p, c| {
                if t >= 1.0 / gains.icr_blend_rate + DT {
                    let q = ahead(p, c.icr_estimate());
                    let b = q.to_body(r.pose.position());
                    let estimate = X0 - c.icr_estimate();
                    values.push(
                        0.5 * (b.x * b.x + b.y * b.y)
                            + (1.0 - (r.pose.yaw - q.yaw).cos()) / gains.k_y
                            + estimate * estimate / (2.0 * gains.k_adapt),
                    );
                }
            },
        );
        let worst = values
            .windows(2)
            .map(|w| (w[1] - w[0]) / w[0])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(worst < 1e-6, "V_a grew by {worst} on {arc:?}");
        assert!(
            values.last().unwrap() < &(0.2 * values[0]),
            "{arc:?}: {} -> {}",
            values[0],
            values.last().unwrap()
        );
    }
}

#[test]
fn a_pivot_turns_about_the_icr_the_centre_circles_it() {
    // A half-turn pivot from rest at the reference pose. The plant's centre circles its ICR
    // at radius x0, which no law can stop at v = 0: tracking the centre (full), it ends
    // more than x0 off. The adaptive variant, knowing x0, moves the body back by x0 while
    // its point shifts to the ICR (1 / icr_blend_rate), so the ICR sits on the reference
    // and stays there while the centre circles it. While the point shifts, the body turns
    // about a point between the centre and the ICR, so the ICR drifts sideways by about
    // x0 w / (2 icr_blend_rate) = 0.015 m, which no law can take back at v = 0.
    let pivot = (0.0, 0.5);
    let half_turn = std::f64::consts::PI / 0.5;
    let origin = Pose2::default().position();
    let mut full = controller(Variant::FULL, Gains::default());
    let end = run(
        &mut full,
        pivot,
        Pose2::default(),
        half_turn,
        |_, _, _, _| {},
    );
    assert!(end.position().distance(origin) > X0, "{end:?}");

    let mut adaptive = controller(Variant::ADAPTIVE, Gains::default());
    adaptive.set_icr_estimate(X0);
    let (mut icr_off, mut centre_off) = (0.0_f64, Vec::new());
    let blended = 1.0 / Gains::default().icr_blend_rate;
    run(
        &mut adaptive,
        pivot,
        Pose2::default(),
        half_turn,
        |t, _, p, _| {
            if t > blended + 0.1 {
                icr_off = icr_off.max(ahead(p, X0).position().distance(origin));
                centre_off.push(p.position().distance(origin));
            }
        },
    );
    assert!(icr_off < 0.03, "the ICR moved {icr_off} m");
    assert!(
        centre_off.iter().all(|d| (d - X0).abs() < 0.03),
        "{centre_off:?}"
    );
}

#[test]
fn at_rest_the_control_point_returns_to_the_centre() {
    // A stop: the reference at rest where the robot is. With the blend back at 0 the law
    // sees no error whatever the estimate, so it commands nothing.
    let mut c = controller(Variant::ADAPTIVE, Gains::default());
    c.set_icr_estimate(X0);
    let rest = unicycle_reference(0.0, 0.0, 0.0);
    let (v, w, e) = c.body_command(&rest, rest.pose, 0.01);
    assert_eq!((v, w), (0.0, 0.0));
    assert_eq!((e.along, e.cross), (0.0, 0.0));
    // Moving, the point reaches the estimate at icr_blend_rate: after 0.25 s, half of it.
    let mut along = 0.0;
    for k in 0..25 {
        let r = unicycle_reference(0.5, 0.0, 0.0);
        along = c.body_command(&r, r.pose, 0.01).2.along;
        assert_eq!(
            c.icr_estimate(),
            X0,
            "no cross-track error, no learning ({k})"
        );
    }
    assert!((along + 0.5 * X0).abs() < 1e-9, "{along}");
}

#[test]
fn the_estimate_is_kept_by_reset_clamped_and_zero_for_other_variants() {
    let mut c = controller(Variant::ADAPTIVE, Gains::default());
    c.set_icr_estimate(0.12);
    c.reset();
    assert_eq!(c.icr_estimate(), 0.12);
    c.set_icr_estimate(5.0);
    assert_eq!(c.icr_estimate(), Gains::default().icr_limit);
    c.set_icr_estimate(f64::NAN);
    assert_eq!(c.icr_estimate(), 0.0);
    let mut full = controller(Variant::FULL, Gains::default());
    run(
        &mut full,
        (0.5, 0.4),
        Pose2::default(),
        5.0,
        |_, _, _, _| {},
    );
    assert_eq!(full.icr_estimate(), 0.0);
}

#[test]
fn bad_adaptive_gains_are_typed_errors() {
    let v = Vehicle::default();
    let model = Arc::new(TurningModel::build(ModelKind::Ideal, &v).unwrap());
    type Spoil = fn(&mut Gains);
    let cases: [(&str, Spoil); 5] = [
        ("k_adapt", |g| g.k_adapt = f64::NAN),
        ("k_adapt", |g| g.k_adapt = -1.0),
        ("icr_limit", |g| g.icr_limit = f64::INFINITY),
        ("icr_blend_rate", |g| g.icr_blend_rate = 0.0),
        ("adapt_gate", |g| g.adapt_gate = 0.0),
    ];
    for (expected, spoil) in cases {
        let mut gains = Gains::default();
        spoil(&mut gains);
        match Controller::new(model.clone(), gains, Variant::ADAPTIVE, 20.0) {
            Err(ControlError::InvalidGain { field, .. }) => assert_eq!(field, expected),
            other => panic!("{expected}: {other:?}"),
        }
    }
}

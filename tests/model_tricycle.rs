//! The front-steer tricycle's kinematics against the second paper's closed forms and
//! independent geometric facts: no-slip directions, turning radii, round trips and limits.

use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_6};
use trackplan::model::tricycle::{SteerCommand, TricycleError, TricycleKinematics};

fn paper() -> TricycleKinematics {
    TricycleKinematics::paper_example()
}

fn command(steering_angle: f64, drive_speed: f64) -> SteerCommand {
    SteerCommand {
        steering_angle,
        drive_speed,
    }
}

#[test]
fn the_papers_closed_forms_hold_at_known_angles() {
    let k = paper();
    let (d, r) = (0.73, 0.0762);
    // Straight ahead: all the wheel's speed is forward speed.
    let m = k.forward(command(0.0, 10.0)).unwrap();
    assert_eq!((m.forward_speed, m.yaw_rate), (10.0 * r, 0.0));
    assert!(k.turning_radius(0.0).is_infinite());
    // 30 degrees: V = V_s cos 30, w = V_s sin 30 / d, R = d tan 60 = d sqrt 3.
    let m = k.forward(command(FRAC_PI_6, 10.0)).unwrap();
    let v_s = 10.0 * r;
    assert!((m.forward_speed - v_s * 3f64.sqrt() / 2.0).abs() < 1e-12);
    assert!((m.yaw_rate - 0.5 * v_s / d).abs() < 1e-12);
    assert!((k.turning_radius(FRAC_PI_6) - d * 3f64.sqrt()).abs() < 1e-12);
    // A right angle: the robot spins about the rear-axle midpoint.
    let m = k.forward(command(FRAC_PI_2, 10.0)).unwrap();
    assert!(m.forward_speed.abs() < 1e-15);
    assert!((m.yaw_rate - v_s / d).abs() < 1e-12);
    assert!(k.turning_radius(FRAC_PI_2).abs() < 1e-15);
    assert_eq!(m.lateral_speed, 0.0);
}

proptest! {
    /// Rigid-body facts the model must respect: the front wheel at (d, 0) moves along its
    /// own heading at `V_s`, the rear-axle midpoint has no sideways motion, and the midpoint
    /// turns on the radius the formula gives (`V = R w`).
    #[test]
    fn every_command_rolls_the_wheels_without_slip(
        gamma in -FRAC_PI_2..FRAC_PI_2,
        speed in -73.0f64..73.0,
    ) {
        let k = paper();
        let m = k.forward(command(gamma, speed)).unwrap();
        let v_s = speed * k.wheel_radius;
        // Velocity of the front wheel: midpoint velocity plus w x (d, 0).
        let (fx, fy) = (m.forward_speed, m.lateral_speed + m.yaw_rate * k.wheel_base);
        prop_assert!((fx - v_s * gamma.cos()).abs() < 1e-12);
        prop_assert!((fy - v_s * gamma.sin()).abs() < 1e-12);
        prop_assert_eq!(m.lateral_speed, 0.0);
        if gamma.abs() > 1e-6 && speed.abs() > 1e-6 {
            let radius = k.turning_radius(gamma);
            prop_assert!((m.forward_speed - radius * m.yaw_rate).abs() < 1e-9 * (1.0 + radius.abs()));
            prop_assert!((k.curvature(gamma) - m.yaw_rate / m.forward_speed).abs() < 1e-9 * (1.0 + k.curvature(gamma).abs()));
        }
    }

    /// The inverse gives the command whose forward motion is the asked arc and speed, or
    /// refuses exactly when the front wheel would have to turn faster than its limit: it
    /// covers `|v| / cos(gamma)` with `tan(gamma) = d kappa`.
    #[test]
    fn the_inverse_round_trips(curvature in -20.0f64..20.0, speed in -2.0f64..2.0) {
        let k = paper();
        let needed = speed.abs() * (1.0 + (k.wheel_base * curvature).powi(2)).sqrt() / k.wheel_radius;
        if needed > k.max_drive_speed * (1.0 + 1e-12) {
            let refused = matches!(k.inverse(curvature, speed), Err(TricycleError::DriveSpeedLimit { .. }));
            prop_assert!(refused);
            return Ok(());
        }
        let c = k.inverse(curvature, speed).unwrap();
        let m = k.forward(c).unwrap();
        prop_assert!((m.forward_speed - speed).abs() < 1e-12);
        prop_assert!((m.yaw_rate - curvature * speed).abs() < 1e-9);
        prop_assert!(c.steering_angle.abs() < FRAC_PI_2);
    }
}

#[test]
fn limits_and_pivots_are_refused_or_granted_by_the_geometry() {
    let k = paper();
    // The drive limit: 5.56 m/s straight is 73 rad/s; a tight turn needs more wheel speed.
    assert!(k.inverse(0.0, 5.5).is_ok());
    assert!(matches!(
        k.inverse(2.0, 5.5),
        Err(TricycleError::DriveSpeedLimit { .. })
    ));
    // A right-angle steering robot pivots; one that steers to 60 degrees cannot, and its
    // tightest radius is d tan 30.
    let turn = k.pivot(0.5).unwrap();
    assert_eq!(turn.steering_angle, FRAC_PI_2);
    let m = k.forward(turn).unwrap();
    assert!((m.yaw_rate - 0.5).abs() < 1e-12 && m.forward_speed.abs() < 1e-12);
    let limited = TricycleKinematics::new(0.73, 0.0762, 60f64.to_radians(), 73.0).unwrap();
    assert!(matches!(
        limited.pivot(0.5),
        Err(TricycleError::NoPivot { .. })
    ));
    let tightest = 0.73 * 30f64.to_radians().tan();
    assert!((limited.min_radius() - tightest).abs() < 1e-12);
    assert!(limited.inverse(0.99 / tightest, 0.5).is_ok());
    match limited.inverse(1.01 / tightest, 0.5) {
        Err(TricycleError::SteeringLimit { min_radius, .. }) => {
            assert!((min_radius - tightest).abs() < 1e-12)
        }
        other => panic!("{other:?}"),
    }
    assert!(limited.forward(command(1.1, 1.0)).is_err());
    // Bad numbers and geometry are typed errors.
    assert!(matches!(
        k.inverse(f64::NAN, 1.0),
        Err(TricycleError::NonFinite { .. })
    ));
    assert!(matches!(
        k.forward(command(0.1, f64::INFINITY)),
        Err(TricycleError::NonFinite { .. })
    ));
    for (d, r, g, w) in [
        (0.0, 0.07, 1.0, 10.0),
        (0.7, -1.0, 1.0, 10.0),
        (0.7, 0.07, 0.0, 10.0),
        (0.7, 0.07, 1.6, 10.0),
        (0.7, 0.07, 1.0, f64::NAN),
    ] {
        assert!(matches!(
            TricycleKinematics::new(d, r, g, w),
            Err(TricycleError::Geometry { .. })
        ));
    }
}

/// The clothoid sharpness a steering rate allows, `dgamma/dt / (d cos² gamma v)`, is the
/// derivative of `kappa = tan(gamma) / d` along the path (checked by finite differences).
#[test]
fn sharpness_is_the_curvature_rate_per_metre() {
    let k = paper();
    let (rate, speed, dt) = (0.8, 1.2, 1e-6);
    for gamma in [0.0, 0.3, -0.7, 1.2] {
        let kappa_rate =
            (k.curvature(gamma + rate * dt) - k.curvature(gamma - rate * dt)) / (2.0 * dt);
        let per_metre = kappa_rate / speed;
        let s = k.sharpness(gamma, rate, speed);
        assert!(
            (s - per_metre).abs() < 1e-6 * per_metre.abs().max(1.0),
            "{gamma}: {s} vs {per_metre}"
        );
    }
}

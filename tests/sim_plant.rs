//! The simulated plant: its loaded MWD solver against the project's `MwdSolver`, symmetry
//! under a centre-of-mass offset, the exact actuator against fine Euler integration, and the
//! perturbation spec.

use trackplan::model::{MwdSolver, SprocketSpeeds, Vehicle};
use trackplan::sim::{Actuator, LoadedMwd, PerturbError, Perturbations};

#[test]
fn loaded_solver_without_offset_is_the_mwd_solver() {
    let v = Vehicle::default();
    let loaded = LoadedMwd::new(&v, 0.0, 0.0);
    let reference = MwdSolver::new(&v);
    for s in [
        SprocketSpeeds::new(5.0, 10.0),
        SprocketSpeeds::new(1.0, 20.0),
        SprocketSpeeds::new(-8.0, 8.0),
        SprocketSpeeds::new(12.0, -3.0),
        SprocketSpeeds::new(-15.0, -14.0),
    ] {
        let a = loaded.solve_loaded(s).unwrap();
        let (b, _) = reference.solve_motion(s).unwrap();
        for (x, y) in [
            (a.forward_speed, b.forward_speed),
            (a.lateral_speed, b.lateral_speed),
            (a.yaw_rate, b.yaw_rate),
        ] {
            assert!((x - y).abs() < 1e-6 * (1.0 + y.abs()), "{s:?}: {x} vs {y}");
        }
    }
}

#[test]
fn lateral_offset_mirrors_with_the_command() {
    // The vehicle with its centre of mass to the left, driven (a, b), is the mirror image of
    // the one with it to the right driven (b, a): same speed, opposite yaw and slip.
    let v = Vehicle::default();
    let left = LoadedMwd::new(&v, 0.05, 0.08);
    let right = LoadedMwd::new(&v, 0.05, -0.08);
    let s = SprocketSpeeds::new(6.0, 11.0);
    let a = left.solve(s, None).unwrap();
    let b = right.solve(s.mirrored(), None).unwrap();
    assert!((a.forward_speed - b.forward_speed).abs() < 1e-9);
    assert!((a.yaw_rate + b.yaw_rate).abs() < 1e-9);
    assert!((a.lateral_speed + b.lateral_speed).abs() < 1e-9);
}

#[test]
fn offset_centre_of_mass_changes_the_turn_but_not_straight_motion() {
    let v = Vehicle::default();
    let plain = LoadedMwd::new(&v, 0.0, 0.0);
    let ahead = LoadedMwd::new(&v, 0.1, 0.0);
    let straight = ahead.solve(SprocketSpeeds::new(10.0, 10.0), None).unwrap();
    assert!((straight.forward_speed - 0.5).abs() < 1e-9 && straight.yaw_rate.abs() < 1e-9);
    let s = SprocketSpeeds::new(5.0, 10.0);
    let (a, b) = (plain.solve(s, None).unwrap(), ahead.solve(s, None).unwrap());
    assert!((a.yaw_rate - b.yaw_rate).abs() > 1e-4 * a.yaw_rate);
}

#[test]
fn actuator_is_the_exact_solution_of_its_ode() {
    let act = Actuator {
        lag: 0.05,
        accel: 10.0,
        speed: 20.0,
    };
    for (w0, c, dt) in [
        (0.0, 15.0, 0.3),
        (5.0, 5.2, 0.1),
        (10.0, -30.0, 0.5),
        (3.0, 2.0, 0.01),
    ] {
        // Euler at 1 us.
        let mut w = w0;
        let h = 1e-6;
        for _ in 0..(dt / h) as usize {
            let cc: f64 = f64::clamp(c, -20.0, 20.0);
            w += h * ((cc - w) / 0.05).clamp(-10.0, 10.0);
        }
        assert!((act.advance(w0, c, dt) - w).abs() < 1e-4, "{w0} {c} {dt}");
    }
}

#[test]
fn perturbation_spec_parses_and_rejects() {
    let p: Perturbations = "com=0.1,friction=0.7,radius=1.03,start=0.2/10,noise=0.01"
        .parse()
        .unwrap();
    let issue = Perturbations {
        noise: 0.01,
        ..Perturbations::reference_case()
    };
    assert_eq!(p, issue);
    let q: Perturbations = "com=0.05/-0.02".parse().unwrap();
    assert_eq!((q.com_x, q.com_y), (0.05, -0.02));
    assert!(matches!(
        "mass=3".parse::<Perturbations>(),
        Err(PerturbError::UnknownKey(_))
    ));
    assert!(matches!(
        "friction=-1".parse::<Perturbations>(),
        Err(PerturbError::Invalid {
            key: "friction",
            ..
        })
    ));
    assert!(matches!(
        "start=a/b".parse::<Perturbations>(),
        Err(PerturbError::BadValue { .. })
    ));
}

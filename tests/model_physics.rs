//! The MWD physics solver against independent facts: the ideal-drive limits, convergence in
//! the axle count, symmetries, the equilibrium equations recomputed from the wheel forces,
//! and the Coulomb law per wheel.

use proptest::prelude::*;
use trackplan::model::{
    ddv, MwdSolver, PhysicsError, SolverOptions, SprocketSpeeds, SteadyTurn, Vehicle,
};

fn table1() -> Vehicle {
    Vehicle::default()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Recomputes eqs. 7–9 from the reported per-wheel forces; returns the largest residual
/// relative to `mu W` (forces) and `mu W L` (moment).
fn equilibrium_residual(v: &Vehicle, t: &SteadyTurn) -> f64 {
    let m = v.mass();
    let (mut fx, mut fy, mut mz) = (0.0, 0.0, 0.0);
    for w in &t.wheels {
        fx += w.force_x;
        fy += w.force_y;
        mz += w.x * w.force_y - w.y * w.force_x;
    }
    let wz = t.motion.yaw_rate;
    // m R_x w_z² with R_x = -v_y / w_z, and m R_y w_z² with R_y = v_x / w_z.
    let cx = -m * t.motion.lateral_speed * wz;
    let cy = m * t.motion.forward_speed * wz;
    let force = v.friction * v.weight;
    let l = 0.5 * v.gauge.hypot(v.contact_length);
    ((fx - cx).abs() / force)
        .max((fy - cy).abs() / force)
        .max(mz.abs() / (force * l))
}

fn check_physical(v: &Vehicle, t: &SteadyTurn) {
    assert!(
        equilibrium_residual(v, t) <= 1e-9,
        "{:?}: residual {}",
        t.sprockets,
        equilibrium_residual(v, t)
    );
    let speed = v.sprocket_radius * t.sprockets.max_abs();
    for w in &t.wheels {
        let f = w.force_x.hypot(w.force_y);
        let s = w.slip_x.hypot(w.slip_y);
        let limit = v.friction * w.normal;
        assert!(f <= limit * (1.0 + 1e-12), "force beyond the friction cone");
        if s > 1e-4 * speed {
            // Sliding: full Coulomb force, opposite to the slip (eq. 3).
            assert!(
                rel(f, limit) < 1e-6,
                "sliding wheel has |f| = {f}, mu N = {limit}"
            );
            let cross = w.force_x * w.slip_y - w.force_y * w.slip_x;
            let dot = w.force_x * w.slip_x + w.force_y * w.slip_y;
            assert!(cross.abs() <= 1e-9 * f * s && dot < 0.0);
        }
    }
}

#[test]
fn short_contact_length_approaches_the_ideal_drive() {
    let mut v = table1();
    v.contact_length = 1e-4;
    let solver = MwdSolver::new(&v);
    for (wl, wr) in [
        (5.0, 10.0),
        (1.0, 20.0),
        (0.0, 8.0),
        (-3.0, -9.0),
        (12.0, 2.0),
    ] {
        let s = SprocketSpeeds::new(wl, wr);
        let t = solver.solve(s).unwrap();
        assert!(
            rel(t.icr_y(), ddv::icr_y(v.gauge, s)) < 1e-3,
            "R_y at {s:?}"
        );
        let wz = ddv::yaw_rate(v.gauge, v.sprocket_radius, s);
        assert!(rel(t.yaw_rate(), wz) < 1e-3, "w_z at {s:?}");
        check_physical(&v, &t);
    }
}

#[test]
fn short_tracks_stick_and_long_ones_skid() {
    // Below about 0.08 m of contact length (Table 1 otherwise) the wheel at the ICR sticks and
    // the turn is the ideal drive's to within the stick zone; at 0.1 m all wheels skid.
    let s = SprocketSpeeds::new(5.0, 10.0);
    let ideal = ddv::icr_y(0.5, s);
    let ry = |b: f64| {
        let mut v = table1();
        v.contact_length = b;
        MwdSolver::new(&v).solve(s).unwrap().icr_y()
    };
    for b in [0.01, 0.05, 0.07] {
        assert!(rel(ry(b), ideal) < 1e-5, "b = {b}: {}", ry(b));
    }
    assert!(rel(ry(0.1), ideal) > 1e-3);
}

#[test]
fn single_axle_is_the_ideal_drive() {
    let mut v = table1();
    v.axles = 1;
    let solver = MwdSolver::new(&v);
    for (wl, wr) in [
        (5.0, 10.0),
        (1.0, 20.0),
        (0.0, 8.0),
        (-3.0, -9.0),
        (-4.0, 6.0),
    ] {
        let s = SprocketSpeeds::new(wl, wr);
        let t = solver.solve(s).unwrap();
        let ideal = ddv::motion(v.gauge, v.sprocket_radius, s);
        assert!(rel(t.yaw_rate(), ideal.yaw_rate) < 1e-3);
        assert!((t.motion.forward_speed - ideal.forward_speed).abs() < 1e-3 * speed(&v, s));
        check_physical(&v, &t);
    }
}

fn speed(v: &Vehicle, s: SprocketSpeeds) -> f64 {
    v.sprocket_radius * s.max_abs()
}

#[test]
fn icr_distance_converges_as_axles_double() {
    for (wl, wr) in [(5.0, 10.0), (1.0, 20.0), (10.0, 12.0)] {
        let s = SprocketSpeeds::new(wl, wr);
        let ry: Vec<f64> = [8u32, 16, 32, 64, 128]
            .iter()
            .map(|&k| {
                let mut v = table1();
                v.axles = k;
                MwdSolver::new(&v).solve(s).unwrap().icr_y()
            })
            .collect();
        let changes: Vec<f64> = ry.windows(2).map(|w| w[1] - w[0]).collect();
        // Monotone: more axles spread the same friction more evenly, R_y shrinks.
        assert!(changes.iter().all(|&c| c < 0.0), "{ry:?}");
        for c in changes.windows(2) {
            assert!(c[1].abs() < 0.6 * c[0].abs(), "{ry:?}");
        }
        // k = 8 stays about 10 % from the many-axle limit (geometric extrapolation).
        let q = changes[3] / changes[2];
        let limit = ry[4] + changes[3] * q / (1.0 - q);
        let gap = (ry[0] - limit) / limit;
        assert!((0.05..0.15).contains(&gap), "k = 8 is {gap} from the limit");
    }
}

#[test]
fn swapping_tracks_mirrors_the_turn() {
    let solver = MwdSolver::new(&table1());
    for (wl, wr) in [
        (5.0, 10.0),
        (1.0, 20.0),
        (-2.0, 7.0),
        (0.0, -15.0),
        (0.01, 0.03),
    ] {
        let a = solver.solve_motion(SprocketSpeeds::new(wl, wr)).unwrap().0;
        let b = solver.solve_motion(SprocketSpeeds::new(wr, wl)).unwrap().0;
        let tol = 1e-9 * a.speed().max(a.yaw_rate.abs());
        assert!((a.forward_speed - b.forward_speed).abs() <= tol);
        assert!((a.lateral_speed + b.lateral_speed).abs() <= tol);
        assert!((a.yaw_rate + b.yaw_rate).abs() <= tol);
    }
}

#[test]
fn driving_backwards_retraces_the_circle() {
    // Negating both tracks: v_x and w_z flip, the centrifugal side slip v_y does not,
    // so R_y is kept and R_x flips (the ICR leads the direction of travel).
    let solver = MwdSolver::new(&table1());
    for (wl, wr) in [(5.0, 10.0), (1.0, 20.0), (-2.0, 7.0), (30.0, 29.0)] {
        let a = solver.solve(SprocketSpeeds::new(wl, wr)).unwrap();
        let b = solver.solve(SprocketSpeeds::new(-wl, -wr)).unwrap();
        assert!(rel(b.icr_y(), a.icr_y()) < 1e-9 || (a.icr_y().abs() < 1e-12));
        assert!((b.motion.lateral_speed - a.motion.lateral_speed).abs() < 1e-12);
        assert!((b.motion.yaw_rate + a.motion.yaw_rate).abs() < 1e-12);
        assert!((b.icr_x() + a.icr_x()).abs() < 1e-9);
    }
}

#[test]
fn equal_speeds_drive_straight_exactly() {
    let v = table1();
    let solver = MwdSolver::new(&v);
    for w in [0.01, 1.0, 20.0, 50.0, -7.5] {
        let t = solver.solve(SprocketSpeeds::new(w, w)).unwrap();
        assert_eq!(t.yaw_rate(), 0.0);
        assert_eq!(t.motion.lateral_speed, 0.0);
        assert!(rel(t.motion.forward_speed, v.sprocket_radius * w) < 1e-12);
        assert!(t.icr_y().is_infinite() && t.path_radius().is_infinite());
        assert!(t
            .wheels
            .iter()
            .all(|w| w.force_x == 0.0 && w.force_y == 0.0));
    }
}

#[test]
fn counter_rotation_pivots_in_place() {
    let v = table1();
    let solver = MwdSolver::new(&v);
    for w in [0.01, 1.0, 10.0, 50.0] {
        let t = solver.solve(SprocketSpeeds::new(-w, w)).unwrap();
        assert_eq!(t.motion.forward_speed, 0.0);
        assert_eq!(t.motion.lateral_speed, 0.0);
        assert_eq!(t.path_radius(), 0.0);
        // Slower than the ideal drive (friction resists the turn), in the same sense.
        let ideal = ddv::yaw_rate(v.gauge, v.sprocket_radius, SprocketSpeeds::new(-w, w));
        assert!(t.yaw_rate() > 0.3 * ideal && t.yaw_rate() < ideal);
        check_physical(&v, &t);
    }
}

#[test]
fn hard_cases_converge_and_balance() {
    let v = table1();
    let solver = MwdSolver::new(&v);
    let cases = [
        (0.0, 10.0),
        (10.0, 0.0),
        (0.0, -10.0),
        (-20.0, -1.0),
        (0.01, 0.02),
        (0.01, 50.0),
        (50.0, 49.99),
        (-50.0, 50.0),
        (50.0, 0.0),
        (3.0, -1.0),
    ];
    for (wl, wr) in cases {
        let t = solver.solve(SprocketSpeeds::new(wl, wr)).unwrap();
        check_physical(&v, &t);
    }
}

#[test]
fn table1_converges_on_a_dense_grid_of_commands() {
    let v = table1();
    let solver = MwdSolver::new(&v);
    let (mut worst, mut iterations) = (0.0f64, 0);
    for i in 0..=100 {
        for j in 0..=100 {
            let s = SprocketSpeeds::new(-50.0 + i as f64, -50.0 + j as f64);
            let t = solver.solve(s).unwrap();
            worst = worst.max(equilibrium_residual(&v, &t));
            iterations = iterations.max(t.iterations);
        }
    }
    assert!(worst < 1e-11, "worst residual {worst}");
    eprintln!("dense grid: worst residual {worst:.2e}, most iterations {iterations}");
    assert!(iterations <= 10, "{iterations} iterations");
}

#[test]
fn friction_turns_slower_and_wider_than_the_ideal_drive() {
    // The paper's eqs. 23–25: R_y > R_ydd and w_z < w_zdd throughout its domain.
    let v = table1();
    let solver = MwdSolver::new(&v);
    for wl in 1..20 {
        for wr in (wl + 1)..=20 {
            let s = SprocketSpeeds::new(wl as f64, wr as f64);
            let t = solver.solve(s).unwrap();
            assert!(t.icr_y() > ddv::icr_y(v.gauge, s));
            assert!(t.yaw_rate() < ddv::yaw_rate(v.gauge, v.sprocket_radius, s));
            assert!(t.icr_x() > 0.0, "centrifugal slip moves the ICR forward");
        }
    }
}

#[test]
fn non_finite_speeds_are_rejected() {
    let solver = MwdSolver::new(&table1());
    for (wl, wr) in [
        (f64::NAN, 1.0),
        (1.0, f64::INFINITY),
        (f64::NEG_INFINITY, 0.0),
    ] {
        assert!(matches!(
            solver.solve(SprocketSpeeds::new(wl, wr)),
            Err(PhysicsError::NonFinite { .. })
        ));
    }
}

#[test]
fn running_out_of_iterations_is_an_error_with_the_residual() {
    let options = SolverOptions {
        max_iterations: 1,
        ..SolverOptions::default()
    };
    let err = MwdSolver::with_options(&table1(), options)
        .solve(SprocketSpeeds::new(1.0, 20.0))
        .unwrap_err();
    match err {
        PhysicsError::NoConvergence {
            residual,
            iterations,
            ..
        } => assert!(residual > 1e-9 && residual.is_finite() && iterations >= 1),
        e => panic!("unexpected {e}"),
    }
}

#[test]
fn at_rest_is_at_rest() {
    let t = MwdSolver::new(&table1())
        .solve(SprocketSpeeds::new(0.0, 0.0))
        .unwrap();
    assert_eq!(t.motion.speed(), 0.0);
    assert_eq!(t.yaw_rate(), 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn table1_converges_everywhere(wl in -50.0f64..50.0, wr in -50.0f64..50.0) {
        let v = table1();
        let t = MwdSolver::new(&v).solve(SprocketSpeeds::new(wl, wr)).unwrap();
        prop_assert!(equilibrium_residual(&v, &t) <= 1e-9);
    }

    #[test]
    fn random_vehicles_converge_or_say_why(
        gauge in 0.2f64..2.0,
        contact in 0.01f64..2.0,
        radius in 0.02f64..0.3,
        axles in 1u32..40,
        weight in 50.0f64..5000.0,
        friction in 0.2f64..1.0,
        wl in -20.0f64..20.0,
        wr in -20.0f64..20.0,
    ) {
        let v = Vehicle {
            gauge,
            contact_length: contact,
            sprocket_radius: radius,
            axles,
            weight,
            friction,
            footprint_length: contact + 0.1,
            footprint_width: gauge + 0.1,
            ..table1()
        };
        prop_assert!(v.validate().is_ok());
        match MwdSolver::new(&v).solve(SprocketSpeeds::new(wl, wr)) {
            Ok(t) => prop_assert!(equilibrium_residual(&v, &t) <= 1e-9),
            Err(PhysicsError::NoConvergence { residual, .. }) => prop_assert!(residual.is_finite()),
            Err(e) => prop_assert!(false, "unexpected {}", e),
        }
    }
}

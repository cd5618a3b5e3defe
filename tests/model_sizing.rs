//! Drive sizing against the three-wheel robot's worked example, the road-load formulas, and
//! the energy balance of a tracked vehicle's steady turn.

mod support;

use trackplan::model::sizing::{size, turning_resistance, SizingError, SizingInputs};
use trackplan::model::{ModelKind, MwdSolver, TurningModel, Vehicle};

fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs()
}

#[test]
fn the_worked_example_gives_the_papers_forces_and_the_drag_its_formula_gives() {
    let inputs = SizingInputs::three_wheel_example();
    let s = size(&inputs).unwrap();
    // The paper: 5.886 N, 11.12 N, 47.46 N (with g = 9.81; standard gravity is 9.80665).
    assert!(close(s.rolling_resistance, 5.886, 1e-3), "{s:?}");
    assert!(close(s.acceleration_force, 11.12, 1e-3), "{s:?}");
    assert!(close(s.grade_force, 47.46, 1e-3), "{s:?}");
    // 0.5 rho A c_d v^2 with the stated 1 m^2 in standard air: about 14.2 N, not 0.26 N.
    let drag = 0.5 * 1.225 * 1.0 * 0.75 * 5.56_f64.powi(2);
    assert!(close(s.drag, drag, 1e-12) && s.drag > 14.0, "{s:?}");
    // With the paper's 0.2596 N of drag (a frontal area that gives it), its total force and
    // its three torques follow (6 inch wheel: r = 0.0762 m).
    let paper = SizingInputs {
        frontal_area: 0.2596 / drag,
        ..inputs
    };
    let p = size(&paper).unwrap();
    assert!(close(p.drag, 0.2596, 1e-9), "{p:?}");
    assert!(close(p.total_force, 64.746, 1e-3), "{p:?}");
    assert!(close(p.cruise.torque, 0.4682, 1e-3), "{p:?}");
    assert!(close(p.grade_climb.torque, 4.0847, 1e-3), "{p:?}");
    assert!(close(p.accelerating.torque, 1.31, 5e-3), "{p:?}");
    // Power is force times speed, and the wheel turns at v / r.
    assert!(close(p.cruise.power, p.cruise.force * 5.56, 1e-12));
    assert!(close(p.wheel_speed, 5.56 / 0.0762, 1e-12));
}

#[test]
fn forces_scale_as_the_formulas_say_and_bad_inputs_are_named() {
    let base = SizingInputs::three_wheel_example();
    let a = size(&base).unwrap();
    let heavier = size(&SizingInputs {
        mass: 2.0 * base.mass,
        ..base
    })
    .unwrap();
    assert!(close(
        heavier.rolling_resistance,
        2.0 * a.rolling_resistance,
        1e-12
    ));
    assert!(close(heavier.grade_force, 2.0 * a.grade_force, 1e-12));
    assert!(close(heavier.drag, a.drag, 1e-12));
    let faster = size(&SizingInputs {
        speed: 2.0 * base.speed,
        ..base
    })
    .unwrap();
    assert!(close(faster.drag, 4.0 * a.drag, 1e-12));
    let level = size(&SizingInputs { grade: 0.0, ..base }).unwrap();
    assert_eq!(level.grade_force, 0.0);
    for (bad, field) in [
        (SizingInputs { mass: 0.0, ..base }, "mass"),
        (
            SizingInputs {
                grade: -0.1,
                ..base
            },
            "grade",
        ),
        (
            SizingInputs {
                wheel_radius: f64::NAN,
                ..base
            },
            "wheel_radius",
        ),
        (
            SizingInputs {
                speed: f64::INFINITY,
                ..base
            },
            "speed",
        ),
    ] {
        match size(&bad) {
            Err(SizingError::Input { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}

#[test]
fn a_steady_turn_costs_exactly_the_friction_power_the_tracks_dissipate() {
    let vehicle = Vehicle::default();
    let model = TurningModel::build(ModelKind::Fitted, &vehicle).unwrap();
    let solver = MwdSolver::new(&vehicle);
    let (mut moments, mut powers) = (Vec::new(), Vec::new());
    for radius in [0.6, 1.0, 2.0, 5.0, 20.0] {
        let t = turning_resistance(&vehicle, &model, radius, 0.5).unwrap();
        assert!(t.sprockets.max_abs() <= vehicle.max_sprocket_speed);
        // In a steady turn the ground forces do no net work on the body, so the sprockets'
        // power is what the contacts dissipate: the sum of -F . v_slip over the wheels.
        let turn = solver.solve(t.sprockets).unwrap();
        let dissipated: f64 = turn
            .wheels
            .iter()
            .map(|w| -(w.force_x * w.slip_x + w.force_y * w.slip_y))
            .sum();
        assert!(dissipated > 0.0);
        assert!(
            close(t.power, dissipated, 1e-6),
            "{radius}: {} vs {dissipated}",
            t.power
        );
        // A left turn: the right (outer) track pushes forward, the left holds back.
        assert!(t.track_forces.1 > 0.0 && t.track_forces.0 < 0.0, "{t:?}");
        // The ground resists turning with at most every wheel's friction sideways at its
        // lever arm, mu N |x| summed.
        let sideways: f64 = turn
            .wheels
            .iter()
            .map(|w| vehicle.friction * w.normal * w.x.abs())
            .sum();
        assert!(
            t.turning_moment > 0.0 && t.turning_moment < sideways,
            "{t:?} vs {sideways}"
        );
        moments.push(t.turning_moment);
        powers.push(t.power);
    }
    // Coulomb friction resists turning with a moment that hardly depends on the radius (a
    // track's classic `mu W l / 4`), so a wider turn at one speed, yawing slower, costs less.
    let (least, most) = (
        moments.iter().copied().fold(f64::MAX, f64::min),
        moments.iter().copied().fold(0.0, f64::max),
    );
    assert!(least > 0.98 * most, "{moments:?}");
    assert!(powers.windows(2).all(|w| w[1] < w[0]), "{powers:?}");
    // Too tight for the fitted model's arcs, or not a radius at all: a clear error.
    assert!(turning_resistance(&vehicle, &model, 0.2, 0.5).is_err());
    assert!(turning_resistance(&vehicle, &model, f64::NAN, 0.5).is_err());
    // Asked faster than the tracks allow at that radius, the turn is costed at the fastest
    // they allow.
    let t = turning_resistance(&vehicle, &model, 1.0, 5.0).unwrap();
    assert!(t.speed < 5.0 && close(t.sprockets.max_abs(), vehicle.max_sprocket_speed, 1e-6));
}

#[cfg(feature = "cli")]
#[test]
fn trackplan_size_prints_the_example_as_json_and_refuses_bad_options() {
    use support::cli::run;
    let (code, out, err) = run(&[
        "size",
        "--mass",
        "20",
        "--rolling-coefficient",
        "0.03",
        "--grade-deg",
        "14",
        "--frontal-area",
        "1",
        "--drag-coefficient",
        "0.75",
        "--wheel-radius",
        "0.0762",
        "--acceleration",
        "0.556",
        "--speed",
        "5.56",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let get = |k: &str| v[k].as_f64().unwrap();
    assert!(close(get("rolling_resistance_n"), 5.886, 1e-3), "{v}");
    assert!(close(get("acceleration_force_n"), 11.12, 1e-3), "{v}");
    assert!(close(get("grade_force_n"), 47.46, 1e-3), "{v}");
    let drag = 0.5 * 1.225 * 0.75 * 5.56_f64.powi(2);
    assert!(close(get("aerodynamic_drag_n"), drag, 1e-9), "{v}");
    assert!(v["turning"]["turning_moment_nm"].as_f64().unwrap() > 0.0);
    for bad in [
        &["size", "--mass", "0"][..],
        &["size", "--grade-deg", "120"],
        &["size", "--speed", "nan"],
        &["size", "--turn-radius", "-1"],
    ] {
        let (code, _, err) = run(bad);
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
    let (code, _, err) = run(&["size", "--turn-radius", "0.1"]);
    assert_ne!(code, 0);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn a_hub_motor_covers_a_case_only_within_its_torque_and_voltage() {
    use trackplan::model::sizing::MotorReach;
    use trackplan::model::Tricycle;
    let t = Tricycle::paper_example();
    let m = &t.motor;
    let reach = MotorReach::of(m);
    // tau = N K_t i_max; the wheel's no-load speed V / (N K_b).
    assert!(close(
        reach.peak_torque,
        m.gear_ratio * m.torque_constant * m.max_current,
        1e-12
    ));
    assert!(close(
        reach.top_wheel_speed,
        m.supply_voltage / (m.gear_ratio * m.back_emf_constant),
        1e-12
    ));
    assert!(reach.covers(m, 0.0, 0.99 * reach.top_wheel_speed));
    assert!(!reach.covers(m, 0.0, 1.01 * reach.top_wheel_speed));
    assert!(reach.covers(m, reach.peak_torque, 0.0));
    assert!(!reach.covers(m, 1.01 * reach.peak_torque, 0.0));
    // At the peak torque the winding drops R_a i_max, which leaves less speed.
    let speed =
        (m.supply_voltage - m.resistance * m.max_current) / (m.gear_ratio * m.back_emf_constant);
    assert!(reach.covers(m, reach.peak_torque, 0.99 * speed));
    assert!(!reach.covers(m, reach.peak_torque, 1.01 * speed));
    // The tricycle's own inputs: its mass, wheel, top speed and drive acceleration.
    let inputs = SizingInputs::for_tricycle(&t);
    assert_eq!((inputs.mass, inputs.wheel_radius), (19.6, 0.0762));
    assert!(close(inputs.speed, 0.0762 * 73.0, 1e-12));
    let s = size(&inputs).unwrap();
    assert!(close(s.rolling_resistance, 0.03 * 19.6 * 9.80665, 1e-12));
    assert!(reach.covers(m, s.grade_climb.torque, s.wheel_speed));
}

#[cfg(feature = "cli")]
#[test]
fn trackplan_size_sizes_a_tricycle_and_checks_its_motor() {
    use support::cli::run;
    let vehicle = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/tricycle.toml");
    let (code, out, err) = run(&["size", "--vehicle", vehicle, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["vehicle_kind"], "tricycle");
    assert_eq!(v["inputs"]["mass_kg"], 19.6);
    let grade = 19.6 * 9.80665 * 14f64.to_radians().sin();
    assert!(
        close(v["grade_force_n"].as_f64().unwrap(), grade, 1e-9),
        "{v}"
    );
    assert!(v["turning"].is_null(), "a tricycle has no track forces");
    assert_eq!(v["motor"]["peak_torque_nm"], 6.25);
    assert_eq!(v["motor"]["covers"]["grade"], true);
    // A 30 degree grade at top speed needs more than the motor's peak torque.
    let (code, out, _) = run(&["size", "--vehicle", vehicle, "--grade-deg", "30", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["grade"]["torque_nm"].as_f64().unwrap() > 6.25);
    assert_eq!(v["motor"]["covers"]["grade"], false);
}

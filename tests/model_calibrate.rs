//! Calibration from driving logs, against an independent oracle: the steady twist of the
//! loaded MWD physics (the simulator's plant) solved on a grid of sprocket speeds and fitted
//! by plain least squares, with no logs, windows or robust weights involved.

mod support;

use nalgebra::{DMatrix, DVector};
use support::logs::{perturbed_logs, routes, routes_of};
use support::SplitMix64;
use trackplan::model::calibrate::{
    calibrate, CalibrateError, Calibration, CalibrationOptions, DrivingLog, LogError, LogSample,
    MAX_LINE_BYTES,
};
use trackplan::model::{
    FitCoefficients, FittedModel, MeasuredTurning, ModelKind, SprocketSpeeds, TurningModel, Vehicle,
};
use trackplan::sim::LoadedMwd;

/// The turning constants of `vehicle` with its centre of mass at `(com_x, 0)` and friction
/// scaled by `friction`: `c1..c4` and the ICR offset by least squares over the steady twist
/// of the geometric centre on every `1 <= slow < fast <= 20` rad/s, left and right, forward
/// and reverse.
fn oracle(vehicle: &Vehicle, com_x: f64, friction: f64) -> (FitCoefficients, f64) {
    let plant = Vehicle {
        friction: vehicle.friction * friction,
        ..vehicle.clone()
    };
    let physics = LoadedMwd::new(&plant, com_x, 0.0);
    let (r, d) = (vehicle.sprocket_radius, vehicle.gauge);
    let mut rows = Vec::new();
    for fast in 2..=20 {
        for slow in 1..fast {
            for (l, rr) in [(slow, fast), (fast, slow)] {
                for sign in [1.0, -1.0] {
                    let s = SprocketSpeeds::new(sign * l as f64, sign * rr as f64);
                    let m = physics.solve(s, None).expect("the plant solves");
                    let (vx, vy) = physics.centre_velocity(m);
                    rows.push((s, vx, vy, m.yaw_rate));
                }
            }
        }
    }
    let lsq = |x: DMatrix<f64>, y: DVector<f64>| {
        x.clone()
            .svd(true, true)
            .solve(&y, 1e-12)
            .expect("least squares")
    };
    let n = rows.len();
    let diff = |s: &SprocketSpeeds| s.right - s.left;
    let sum = |s: &SprocketSpeeds| s.right + s.left;
    let c3 = lsq(
        DMatrix::from_fn(n, 1, |i, _| r * diff(&rows[i].0) / d),
        DVector::from_fn(n, |i, _| rows[i].3),
    )[0];
    let ab = lsq(
        DMatrix::from_fn(n, 2, |i, j| {
            let s = &rows[i].0;
            match j {
                0 => 0.5 * r * sum(s),
                _ => r * diff(s).abs() / d * sum(s).signum(),
            }
        }),
        DVector::from_fn(n, |i, _| rows[i].1),
    );
    let lateral = lsq(
        DMatrix::from_fn(n, 2, |i, j| {
            let s = &rows[i].0;
            match j {
                0 => -rows[i].3,
                _ => -rows[i].1 * diff(s) * diff(s).abs(),
            }
        }),
        DVector::from_fn(n, |i, _| rows[i].2),
    );
    (
        FitCoefficients {
            c1: ab[0] / c3,
            c2: ab[1] / c3,
            c3,
            c4: lateral[1],
        },
        lateral[0],
    )
}

/// The base fit of the default vehicle (c1..c4, no ICR offset).
fn base_constants() -> FitCoefficients {
    match TurningModel::build(ModelKind::Fitted, &Vehicle::default()).unwrap() {
        TurningModel::Fitted(m) => m.coefficients,
        _ => unreachable!(),
    }
}

/// Relative tolerances of c1, c3 and c4 and absolute ones of c2 and the ICR offset (m) when
/// logs are compared with the grid oracle. The loaded plant's own yaw gain varies by 3.6 %
/// and its ICR offset from 0.13 to 0.18 m over the grid (faster turns slip more), so
/// constants weighted the way routes drive differ from the grid's uniform weighting.
const REL_C1: f64 = 0.025;
const REL_C3: f64 = 0.025;
const ABS_C2: f64 = 0.01;
const REL_C4: f64 = 0.15;
const ABS_ICR: f64 = 0.01;

fn assert_close_to(cal: &Calibration, oracle: (FitCoefficients, f64), only_identified: bool) {
    let (c, icr) = oracle;
    let checks = [
        ("c1", c.c1, REL_C1 * c.c1),
        ("c2", c.c2, ABS_C2),
        ("c3", c.c3, REL_C3 * c.c3),
        ("c4", c.c4, REL_C4 * c.c4),
        ("icr_offset", icr, ABS_ICR),
    ];
    for (e, (name, want, tolerance)) in cal.estimates.iter().zip(checks) {
        assert_eq!(e.name, name);
        if only_identified && !e.identified {
            assert_eq!(
                e.value, e.base,
                "{name} not identified keeps the base value"
            );
            continue;
        }
        assert!(e.identified, "{name} is not identified: {e:?}");
        assert!(
            (e.value - want).abs() <= tolerance,
            "{name} = {} against the oracle's {want} (tolerance {tolerance})",
            e.value
        );
    }
}

#[test]
fn logs_of_a_loaded_robot_recover_what_its_physics_implies() {
    let v = Vehicle::default();
    let cal = calibrate(&v, perturbed_logs(), &CalibrationOptions::default()).unwrap();
    eprintln!("{:#?}", cal.estimates);
    assert_close_to(&cal, oracle(&v, 0.1, 0.7), false);
    // The physics explains the logs with the load and friction they were made with.
    let physics = cal.physics.as_ref().expect("the loaded physics solves");
    assert!(physics.com_x.identified && physics.com_y.identified && physics.friction.identified);
    assert!(
        (physics.com_x.value - 0.1).abs() <= 0.01,
        "{:?}",
        physics.com_x
    );
    assert!(physics.com_y.value.abs() <= 0.01, "{:?}", physics.com_y);
    let friction = 0.7 * v.friction;
    assert!(
        (physics.friction.value - friction).abs() <= 0.05 * friction,
        "{:?}",
        physics.friction
    );
    // The base model does not have these constants: the comparison is not vacuous.
    let base = base_constants();
    assert!((base.c3 - cal.turning.c3).abs() > 0.05);
    assert!(cal.turning.icr_offset > 0.1);
    // The calibrated model replays every log within a fifth of the base model's miss.
    for r in &cal.replays {
        assert!(
            r.position_error <= 0.2 * r.base_position_error,
            "{}: {} m calibrated, {} m base",
            r.log,
            r.position_error,
            r.base_position_error
        );
    }
    assert!(cal.residuals.yaw_rate <= 0.2 * cal.base_residuals.yaw_rate);
    assert!(cal.residuals.lateral_speed <= 0.2 * cal.base_residuals.lateral_speed);
    // The written profile parses back to the same turning model.
    let text = cal.vehicle.to_toml_string();
    let back = Vehicle::from_toml_str(&text).unwrap();
    assert_eq!(back.turning, Some(cal.turning));
}

#[test]
fn logs_of_the_nominal_robot_give_back_its_fit() {
    let v = Vehicle::default();
    let cal = calibrate(&v, &routes(0.0, 1.0), &CalibrationOptions::default()).unwrap();
    assert_close_to(&cal, oracle(&v, 0.0, 1.0), false);
    let base = base_constants();
    assert!(
        (cal.turning.c3 - base.c3).abs() <= 0.002 * base.c3,
        "{:?}",
        cal.turning
    );
    assert!(cal.turning.icr_offset.abs() <= 0.002, "{:?}", cal.turning);
    let physics = cal.physics.as_ref().unwrap();
    assert!(physics.com_x.value.abs() <= 0.005 && physics.com_y.value.abs() <= 0.005);
    assert!((physics.friction.value - v.friction).abs() <= 0.05 * v.friction);
}

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut SplitMix64) -> f64 {
    let u = rng.uniform(f64::MIN_POSITIVE, 1.0);
    let v = rng.uniform(0.0, std::f64::consts::TAU);
    (-2.0 * u.ln()).sqrt() * v.cos()
}

/// `logs` with every sample passed through `edit`.
fn edited(logs: &[DrivingLog], mut edit: impl FnMut(&LogSample) -> LogSample) -> Vec<DrivingLog> {
    logs.iter()
        .map(|log| DrivingLog {
            name: log.name.clone(),
            samples: log.samples.iter().map(&mut edit).collect(),
        })
        .collect()
}

/// `logs` with Gaussian pose noise of `sigma` (m, and rad on the heading).
fn noisy(logs: &[DrivingLog], sigma: f64, seed: u64) -> Vec<DrivingLog> {
    let mut rng = SplitMix64::new(seed);
    edited(logs, |s| LogSample {
        x: s.x + sigma * normal(&mut rng),
        y: s.y + sigma * normal(&mut rng),
        yaw: s.yaw + sigma * normal(&mut rng),
        ..*s
    })
}

#[test]
fn noisy_logs_say_what_they_cannot_determine_and_keep_the_base_for_it() {
    let v = Vehicle::default();
    let oracle = oracle(&v, 0.1, 0.7);
    let mut held = 0;
    for sigma in [0.01, 0.05] {
        let logs = noisy(perturbed_logs(), sigma, 7);
        match calibrate(&v, &logs, &CalibrationOptions::default()) {
            Ok(cal) => {
                assert_close_to(&cal, oracle, true);
                // A load centre the noisy logs determine is within three of its standard
                // errors of the truth; one they do not is reported at the centre.
                if let Some(p) = &cal.physics {
                    for (e, want) in [(&p.com_x, 0.1), (&p.com_y, 0.0)] {
                        let ok = match (e.identified, e.std_error) {
                            (true, Some(se)) => (e.value - want).abs() <= 3.0 * se + 0.002,
                            _ => e.value == 0.0,
                        };
                        assert!(ok, "{e:?}");
                    }
                }
                held += cal.estimates.iter().filter(|e| !e.identified).count();
            }
            Err(CalibrateError::NothingIdentified(why)) => {
                held += 5;
                assert!(why.contains("c3"), "{why}");
            }
            Err(e) => panic!("{e}"),
        }
    }
    // Five-centimetre noise over three routes cannot pin everything down.
    assert!(held > 0);
}

#[test]
fn short_logs_are_refused_with_what_they_lack() {
    let short: Vec<DrivingLog> = perturbed_logs()
        .iter()
        .map(|l| DrivingLog {
            name: l.name.clone(),
            samples: l.samples.iter().filter(|s| s.t <= 3.0).cloned().collect(),
        })
        .collect();
    let err = calibrate(&Vehicle::default(), &short, &CalibrationOptions::default()).unwrap_err();
    match &err {
        CalibrateError::TooLittleData { seconds, .. } => assert!(*seconds < 10.0),
        other => panic!("{other}"),
    }
    assert!(err.to_string().contains("drive longer"), "{err}");
}

/// A log generated by integrating the closed forms of `model` over sprocket commands that
/// change every few seconds: arcs of both directions, straights, reverse and pivots.
fn synthetic(model: &FittedModel, seconds: f64, straight_only: bool) -> DrivingLog {
    let mut rng = SplitMix64::new(3);
    let dt = 0.01;
    let (mut x, mut y, mut yaw) = (0.0, 0.0, 0.0);
    let mut samples = Vec::new();
    let mut command = SprocketSpeeds::new(0.0, 0.0);
    let mut next_change = 0.0;
    let mut t = 0.0;
    while t <= seconds {
        if t >= next_change {
            let fast = rng.uniform(3.0, 18.0);
            let sign = if rng.uniform(0.0, 1.0) < 0.2 {
                -1.0
            } else {
                1.0
            };
            command = match (straight_only, rng.uniform(0.0, 1.0)) {
                (true, _) | (false, 0.0..0.2) => SprocketSpeeds::new(sign * fast, sign * fast),
                (false, 0.2..0.3) => SprocketSpeeds::new(-0.3 * fast, 0.3 * fast),
                (false, _) => {
                    let q = rng.uniform(0.1, 0.95);
                    match rng.uniform(0.0, 1.0) < 0.5 {
                        true => SprocketSpeeds::new(sign * q * fast, sign * fast),
                        false => SprocketSpeeds::new(sign * fast, sign * q * fast),
                    }
                }
            };
            next_change = t + rng.uniform(2.0, 5.0);
        }
        samples.push(LogSample {
            t,
            x,
            y,
            yaw,
            left: command.left,
            right: command.right,
        });
        let m = model.motion(command);
        let mid = yaw + 0.5 * dt * m.yaw_rate;
        x += dt * (m.forward_speed * mid.cos() - m.lateral_speed * mid.sin());
        y += dt * (m.forward_speed * mid.sin() + m.lateral_speed * mid.cos());
        yaw += dt * m.yaw_rate;
        t += dt;
    }
    DrivingLog {
        name: "synthetic".into(),
        samples,
    }
}

fn known_model() -> (Vehicle, MeasuredTurning) {
    let v = Vehicle::default();
    let truth = MeasuredTurning {
        c1: 1.45,
        c2: 0.05,
        c3: 0.68,
        c4: 3.5e-4,
        icr_offset: -0.06,
    };
    (v, truth)
}

#[test]
fn logs_of_an_exact_closed_form_robot_return_its_constants() {
    let (v, truth) = known_model();
    let log = synthetic(&FittedModel::measured(&v, &truth), 300.0, false);
    let cal = calibrate(&v, &[log], &CalibrationOptions::default()).unwrap();
    let t = cal.turning;
    for (name, got, want, tol) in [
        ("c1", t.c1, truth.c1, 1e-3 * truth.c1),
        ("c2", t.c2, truth.c2, 1e-3),
        ("c3", t.c3, truth.c3, 1e-3 * truth.c3),
        ("c4", t.c4, truth.c4, 0.02 * truth.c4),
        ("icr_offset", t.icr_offset, truth.icr_offset, 1e-3),
    ] {
        assert!((got - want).abs() <= tol, "{name} = {got}, truth {want}");
    }
    assert!(cal.estimates.iter().all(|e| e.identified));
    let pivot = cal.pivot_yaw_gain.expect("the log pivots");
    assert!((pivot - truth.c3).abs() <= 1e-3, "pivot gain {pivot}");
}

#[test]
fn straight_driving_determines_nothing_and_says_so() {
    let (v, truth) = known_model();
    let log = synthetic(&FittedModel::measured(&v, &truth), 120.0, true);
    let err = calibrate(&v, &[log], &CalibrationOptions::default()).unwrap_err();
    // Straight ahead only c3 c1 shows; neither factor, and nothing of turning, is known.
    match &err {
        CalibrateError::NothingIdentified(why) => {
            for part in ["c2 not excited", "c3 not excited", "icr_offset not excited"] {
                assert!(why.contains(part), "{why}");
            }
        }
        other => panic!("{other}"),
    }
}

fn read(text: &str) -> Result<DrivingLog, LogError> {
    DrivingLog::read("log.csv", text.as_bytes(), 1000)
}

#[test]
fn malformed_logs_are_refused_with_their_line() {
    let header = "t,x,y,yaw,wl,wr\n";
    let cases: [(String, &str); 8] = [
        ("t,x,y,yaw,wl\n0,0,0,0,1\n".into(), "no `wr` column"),
        (
            format!("{header}0,0,0,0,1,x\n"),
            "log.csv:2: wr = `x` is not a number",
        ),
        (
            format!("{header}0,0,0,NaN,1,1\n"),
            "log.csv:2: yaw = NaN is not finite",
        ),
        (
            format!("{header}0,0,0,0,1,1\n0,0,0,0,1,1\n"),
            "log.csv:3: t = 0 does not increase",
        ),
        (
            format!("{header}0,0,0,0,1\n"),
            "log.csv:2: 5 fields where the header has 6",
        ),
        (
            format!("{header}{}\n", "1".repeat(MAX_LINE_BYTES + 10)),
            "longer than",
        ),
        ("".into(), "no `t` column"),
        (
            (header.to_string() + "0,0,0,0,1,1\n")
                + &(1..1100)
                    .map(|i| format!("{i},0,0,0,1,1\n"))
                    .collect::<String>(),
            "more than",
        ),
    ];
    for (text, expected) in cases {
        let err = read(&text).unwrap_err().to_string();
        assert!(err.contains(expected), "{err:?} should say {expected:?}");
    }
    // Comments, blank lines, extra columns and CRLF are fine.
    let ok = read("# a log\r\nx,t,y,yaw,extra,wl,wr\r\n\r\n1,0.5,2,3,9,4,5\r\n").unwrap();
    assert_eq!(
        ok.samples,
        vec![LogSample {
            t: 0.5,
            x: 1.0,
            y: 2.0,
            yaw: 3.0,
            left: 4.0,
            right: 5.0
        }]
    );
}

#[test]
fn bad_options_and_log_counts_are_refused() {
    let v = Vehicle::default();
    let logs = perturbed_logs();
    assert!(matches!(
        calibrate(&v, &[], &CalibrationOptions::default()),
        Err(CalibrateError::LogCount(0))
    ));
    for window in [0.0, -1.0, f64::NAN, 11.0] {
        let options = CalibrationOptions {
            window,
            ..CalibrationOptions::default()
        };
        assert!(matches!(
            calibrate(&v, logs, &options),
            Err(CalibrateError::Options(_))
        ));
    }
    let options = CalibrationOptions {
        min_sprocket_speed: f64::INFINITY,
        ..CalibrationOptions::default()
    };
    assert!(matches!(
        calibrate(&v, logs, &options),
        Err(CalibrateError::Options(_))
    ));
}

#[test]
fn a_log_in_the_wrong_units_gives_an_implausible_model_not_a_profile() {
    // Sprocket speeds logged in revolutions per minute instead of rad/s (x 9.55).
    let logs = edited(perturbed_logs(), |s| LogSample {
        left: s.left * 9.549,
        right: s.right * 9.549,
        ..*s
    });
    let err = calibrate(&Vehicle::default(), &logs, &CalibrationOptions::default()).unwrap_err();
    assert!(matches!(err, CalibrateError::Implausible(_)), "{err}");
    assert!(err.to_string().contains("units"), "{err}");
}

/// A robot whose tracks touch the ground over 0.55 m instead of its profile's 0.7 m turns more
/// readily; the physics fit measures the contact, and finds no load shift.
#[test]
fn shorter_tracks_are_measured_as_such() {
    let base = Vehicle::default();
    let plant = Vehicle {
        contact_length: 0.55,
        ..Vehicle::default()
    };
    let cal = calibrate(
        &base,
        &routes_of(&plant, 0.0, 1.0),
        &CalibrationOptions::default(),
    )
    .unwrap();
    let physics = cal.physics.as_ref().unwrap();
    assert!(physics.contact_length.identified, "{physics:?}");
    assert!(
        (physics.contact_length.value - 0.55).abs() <= 0.01,
        "{physics:?}"
    );
    assert!(physics.com_x.value.abs() <= 0.01 && physics.com_y.value.abs() <= 0.01);
    // Shorter tracks skid less: the yaw gain rises toward the ideal drive's 1, as the grid
    // fit of that plant's own physics says.
    let (truth, icr) = oracle(&plant, 0.0, 1.0);
    assert!(truth.c3 > base_constants().c3 + 0.05);
    assert_close_to(&cal, (truth, icr), false);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Whatever a log holds (wild coordinates, sprocket speeds far beyond any limit, uneven
    /// rates, jumps), calibration answers with a profile that validates or a typed error,
    /// never a panic.
    #[test]
    fn any_log_gives_a_valid_profile_or_an_error(
        seed in 0u64..u64::MAX,
        rows in 0usize..3000,
        scale in proptest::sample::select(vec![1e-3, 1.0, 1e3, 1e150, 1e300]),
    ) {
        let mut rng = SplitMix64::new(seed);
        let mut t = 0.0;
        let mut log = DrivingLog::new("fuzz");
        for _ in 0..rows {
            t += rng.uniform(1e-4, 0.2);
            let sample = LogSample {
                t,
                x: scale * rng.uniform(-1.0, 1.0),
                y: scale * rng.uniform(-1.0, 1.0),
                yaw: rng.uniform(-10.0, 10.0),
                left: rng.uniform(-1.0, 1.0) * scale.min(1e6),
                right: rng.uniform(-1.0, 1.0) * scale.min(1e6),
            };
            log.push(sample).unwrap();
        }
        let v = Vehicle::default();
        if let Ok(cal) = calibrate(&v, &[log], &CalibrationOptions::default()) {
            proptest::prop_assert!(cal.vehicle.validate().is_ok());
        }
    }
}

/// The facts the tolerances above and docs/model.md rest on. A 0.1 m forward load raises
/// `c3` from 0.617 to about 0.70 and lowers `c1` from 1.62 to about 1.43; friction x0.7
/// raises `c4` from 2.8e-4 to about 4.0e-4. On the loaded plant with both, the local yaw gain
/// `w_z / w_zdd` varies by about 3.6 % and the ICR offset grows from 0.13 m at walking speed
/// to 0.18 m in the fastest tight turns, so no single constant fits it exactly.
#[test]
fn a_load_shift_changes_the_constants_and_makes_them_speed_dependent() {
    let v = Vehicle::default();
    let (nominal, _) = oracle(&v, 0.0, 1.0);
    let (loaded, icr) = oracle(&v, 0.1, 1.0);
    let (slippery, _) = oracle(&v, 0.0, 0.7);
    assert!((nominal.c3 - 0.617).abs() < 0.003 && (nominal.c1 - 1.62).abs() < 0.01);
    assert!((loaded.c3 - 0.70).abs() < 0.01 && (loaded.c1 - 1.43).abs() < 0.015);
    assert!((icr - 0.126).abs() < 0.002, "{icr}");
    assert!((nominal.c4 - 2.8e-4).abs() < 0.05e-4 && (slippery.c4 - 4.0e-4).abs() < 0.1e-4);

    let plant = Vehicle {
        friction: 0.7 * v.friction,
        ..v.clone()
    };
    let physics = LoadedMwd::new(&plant, 0.1, 0.0);
    let (mut gains, mut offsets) = (Vec::new(), Vec::new());
    for fast in [5.0, 10.0, 20.0] {
        for ratio in [0.05, 0.2, 0.4, 0.6, 0.8, 0.95] {
            let s = SprocketSpeeds::new(ratio * fast, fast);
            let m = physics.solve(s, None).unwrap();
            let (_, vy) = physics.centre_velocity(m);
            let ideal = v.sprocket_radius * (s.right - s.left) / v.gauge;
            gains.push(m.yaw_rate / ideal);
            offsets.push((fast, ratio, -vy / m.yaw_rate));
        }
    }
    let (lo, hi) = gains.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &g| {
        (lo.min(g), hi.max(g))
    });
    let spread = hi / lo - 1.0;
    assert!((0.03..0.045).contains(&spread), "yaw gain spread {spread}");
    for (fast, ratio, x0) in offsets {
        if fast == 5.0 {
            assert!((0.12..0.135).contains(&x0), "{fast} {ratio}: {x0}");
        }
        if fast == 20.0 && ratio == 0.05 {
            assert!((0.17..0.19).contains(&x0), "{x0}");
        }
    }
}

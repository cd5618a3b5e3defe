//! The turning models: round trips, accuracy against the physics solver, domains and errors.

use proptest::prelude::*;
use std::sync::OnceLock;
use trackplan::model::{
    ddv, ModelError, ModelKind, MwdSolver, SprocketSpeeds, TurningModel, Vehicle,
};

/// Ideal, Fitted and Physics for Table 1, built once for the whole file.
fn models() -> &'static [TurningModel] {
    static MODELS: OnceLock<Vec<TurningModel>> = OnceLock::new();
    MODELS.get_or_init(|| {
        let v = Vehicle::default();
        ModelKind::ALL
            .iter()
            .map(|&k| TurningModel::build(k, &v).unwrap())
            .collect()
    })
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Same-direction commands inside every model's domain: slow/fast ratio >= 1/20.
fn in_domain() -> impl Strategy<Value = SprocketSpeeds> {
    (0.05f64..1.0, 0.5f64..20.0, any::<bool>(), any::<bool>()).prop_map(|(q, fast, swap, back)| {
        let s = SprocketSpeeds::new(q * fast, fast);
        let s = if swap { s.mirrored() } else { s };
        if back {
            s.reversed()
        } else {
            s
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn inverse_of_forward_is_identity(s in in_domain()) {
        for m in models() {
            let f = m.forward(s).unwrap();
            let back = m.inverse(f.curvature(), f.forward_speed).unwrap();
            prop_assert!((back.left - s.left).abs() < 1e-9 * s.max_abs(), "{} {:?} -> {:?}", m.kind(), s, back);
            prop_assert!((back.right - s.right).abs() < 1e-9 * s.max_abs(), "{} {:?} -> {:?}", m.kind(), s, back);
        }
    }

    #[test]
    fn forward_of_inverse_hits_the_wanted_arc(kappa in -2.2f64..2.2, speed in -0.9f64..0.9) {
        prop_assume!(speed.abs() > 1e-3);
        for m in models() {
            match m.inverse(kappa, speed) {
                Ok(s) => {
                    let f = m.forward(s).unwrap();
                    prop_assert!((f.forward_speed - speed).abs() < 1e-9);
                    prop_assert!((f.curvature() - kappa).abs() < 1e-8 * (1.0 + kappa.abs()));
                }
                Err(ModelError::SprocketLimit { .. }) => {}
                Err(e) => prop_assert!(false, "{}: {}", m.kind(), e),
            }
        }
    }

    #[test]
    fn the_physics_table_is_closer_to_the_solver_than_the_fit(q in 0.05f64..0.95, fast in 1.0f64..20.0) {
        let v = Vehicle::default();
        let s = SprocketSpeeds::new(q * fast, fast);
        let (truth, _) = MwdSolver::new(&v).solve_motion(s).unwrap();
        let ms = models();
        let table = ms[2].forward(s).unwrap();
        let fitted = ms[1].forward(s).unwrap();
        prop_assert!(rel(table.icr_y(), truth.icr_y()) < 2e-4);
        prop_assert!(rel(table.yaw_rate, truth.yaw_rate) < 2e-4);
        prop_assert!(rel(fitted.icr_y(), truth.icr_y()) < 0.02);
        prop_assert!(rel(fitted.yaw_rate, truth.yaw_rate) < 0.01);
    }
}

#[test]
fn the_table_is_closer_on_aggregate() {
    let v = Vehicle::default();
    let solver = MwdSolver::new(&v);
    let ms = models();
    let (mut e_table, mut e_fit) = (0.0f64, 0.0f64);
    for wl in 1..20 {
        for wr in (wl + 1)..=20 {
            let s = SprocketSpeeds::new(wl as f64 + 0.37, wr as f64);
            if s.left >= s.right {
                continue;
            }
            let (t, _) = solver.solve_motion(s).unwrap();
            e_table = e_table.max(rel(ms[2].forward(s).unwrap().icr_y(), t.icr_y()));
            e_fit = e_fit.max(rel(ms[1].forward(s).unwrap().icr_y(), t.icr_y()));
        }
    }
    assert!(e_table < e_fit / 10.0, "table {e_table} fit {e_fit}");
}

#[test]
fn ideal_model_is_the_ddv_closed_form() {
    let v = Vehicle::default();
    let m = &models()[0];
    let s = SprocketSpeeds::new(4.0, 9.0);
    let f = m.forward(s).unwrap();
    assert_eq!(f.icr_y(), ddv::icr_y(v.gauge, s));
    assert_eq!(f.yaw_rate, ddv::yaw_rate(v.gauge, v.sprocket_radius, s));
    assert_eq!(m.max_curvature(), 2.0 / v.gauge);
}

#[test]
fn fitted_model_is_symmetric_under_mirror_and_reversal() {
    let m = &models()[1];
    let s = SprocketSpeeds::new(3.0, 11.0);
    let a = m.forward(s).unwrap();
    let b = m.forward(s.mirrored()).unwrap();
    let c = m.forward(s.reversed()).unwrap();
    assert!((a.icr_y() + b.icr_y()).abs() < 1e-12 && (a.yaw_rate + b.yaw_rate).abs() < 1e-15);
    assert!((a.side_slip() + b.side_slip()).abs() < 1e-15);
    assert!((a.icr_y() - c.icr_y()).abs() < 1e-12 && (a.yaw_rate + c.yaw_rate).abs() < 1e-15);
    assert!((a.side_slip() + c.side_slip()).abs() < 1e-15);
}

#[test]
fn fitted_arc_limit_is_the_edge_of_the_fit_data() {
    // At the largest curvature the slow/fast ratio is exactly the fit grid's 1/20.
    let m = &models()[1];
    let s = m.inverse(m.max_curvature(), 0.5).unwrap();
    assert!((s.left / s.right - 1.0 / 20.0).abs() < 1e-12);
    let tighter = m.inverse(m.max_curvature() * 1.01, 0.5);
    assert!(matches!(
        tighter,
        Err(ModelError::NeedsCounterRotation { .. })
    ));
}

#[test]
fn physics_arc_limit_is_one_track_stopped_at_every_speed() {
    let v = Vehicle::default();
    let m = &models()[2];
    let solver = MwdSolver::new(&v);
    // One stopped track gives at most this curvature at every speed, and reaches it at one.
    let mut closest = f64::INFINITY;
    for w in [0.5, 2.0, 5.0, 10.0, 15.0, 20.0] {
        let (stopped, _) = solver.solve_motion(SprocketSpeeds::new(0.0, w)).unwrap();
        assert!(stopped.curvature() >= m.max_curvature() * (1.0 - 1e-3));
        closest = closest.min(rel(stopped.curvature(), m.max_curvature()));
        // So the inverse at the limit never needs counter-rotation.
        let s = m
            .inverse(-m.max_curvature(), v.sprocket_radius * w * 0.4)
            .unwrap();
        assert!(s.right >= -1e-6 * s.left, "{s:?}");
    }
    assert!(closest < 5e-3);
}

#[test]
fn pivots_turn_at_the_requested_rate() {
    let v = Vehicle::default();
    let solver = MwdSolver::new(&v);
    let ms = models();
    for yaw_rate in [0.3, -1.0, 1.5] {
        let table = ms[2].pivot(yaw_rate).unwrap();
        let got = solver.solve_motion(table).unwrap().0.yaw_rate;
        assert!(
            rel(got, yaw_rate) < 1e-3,
            "table pivot: {got} vs {yaw_rate}"
        );
        assert_eq!(table.left, -table.right);
        // The fitted yaw gain c3 carries over to pivots within a few percent.
        let fitted = ms[1].pivot(yaw_rate).unwrap();
        let got = solver.solve_motion(fitted).unwrap().0.yaw_rate;
        assert!(
            rel(got, yaw_rate) < 0.03,
            "fitted pivot: {got} vs {yaw_rate}"
        );
        // The ideal drive pivots about 60 % faster than the real vehicle does.
        let ideal = ms[0].pivot(yaw_rate).unwrap();
        let got = solver.solve_motion(ideal).unwrap().0.yaw_rate;
        assert!(rel(yaw_rate, got) > 0.5);
    }
}

#[test]
fn requests_outside_the_domain_say_why() {
    for m in models() {
        assert!(matches!(
            m.inverse(10.0, 0.5),
            Err(ModelError::NeedsCounterRotation { .. })
        ));
        assert!(matches!(
            m.inverse(0.0, 5.0),
            Err(ModelError::SprocketLimit { .. })
        ));
        assert!(matches!(
            m.pivot(100.0),
            Err(ModelError::SprocketLimit { .. })
        ));
        assert!(matches!(
            m.forward(SprocketSpeeds::new(25.0, 1.0)),
            Err(ModelError::SprocketLimit { .. })
        ));
        for bad in [f64::NAN, f64::INFINITY] {
            assert!(matches!(
                m.inverse(bad, 0.5),
                Err(ModelError::NonFinite { .. })
            ));
            assert!(matches!(
                m.inverse(0.5, bad),
                Err(ModelError::NonFinite { .. })
            ));
            assert!(matches!(m.pivot(bad), Err(ModelError::NonFinite { .. })));
            assert!(matches!(
                m.forward(SprocketSpeeds::new(bad, 1.0)),
                Err(ModelError::NonFinite { .. })
            ));
        }
    }
    let fitted = &models()[1];
    for s in [
        SprocketSpeeds::new(-3.0, 5.0),
        SprocketSpeeds::new(0.5, 15.0),
    ] {
        assert!(matches!(
            fitted.forward(s),
            Err(ModelError::OutsideDomain { .. })
        ));
    }
    assert!(matches!(
        "dubins".parse::<ModelKind>(),
        Err(ModelError::UnknownKind(_))
    ));
}

#[test]
fn straight_requests_give_equal_tracks() {
    for m in models() {
        let s = m.inverse(0.0, 0.5).unwrap();
        assert!((s.left - s.right).abs() < 1e-9, "{}: {s:?}", m.kind());
        let back = m.inverse(0.0, -0.5).unwrap();
        assert!((back.left + s.left).abs() < 1e-9);
    }
}

/// A profile's measured `[turning]` table replaces the fit: its constants are the model's,
/// and the ICR offset is where the body turns about, so that point slides nowhere.
#[test]
fn measured_constants_replace_the_fit_and_place_the_icr() {
    let measured = trackplan::model::MeasuredTurning {
        c1: 1.45,
        c2: 0.05,
        c3: 0.68,
        c4: 3.5e-4,
        icr_offset: 0.12,
    };
    let v = Vehicle {
        turning: Some(measured),
        ..Vehicle::default()
    };
    let TurningModel::Fitted(m) = TurningModel::build(ModelKind::Fitted, &v).unwrap() else {
        panic!("a fitted model");
    };
    assert_eq!(
        (
            m.coefficients.c1,
            m.coefficients.c2,
            m.coefficients.c3,
            m.coefficients.c4
        ),
        (1.45, 0.05, 0.68, 3.5e-4)
    );
    let plain = trackplan::model::FittedModel {
        icr_offset: 0.0,
        ..m
    };
    for s in [
        SprocketSpeeds::new(5.0, 12.0),
        SprocketSpeeds::new(-9.0, -3.0),
        SprocketSpeeds::new(10.0, 10.0),
    ] {
        let (with, without) = (m.forward(s).unwrap(), plain.forward(s).unwrap());
        assert_eq!(with.yaw_rate, without.yaw_rate);
        assert_eq!(with.forward_speed, without.forward_speed);
        // v_y(p) = v_y(0) + w_z p_x: the dynamic slip alone is left at p_x = icr_offset.
        let at_icr = with.lateral_speed + with.yaw_rate * measured.icr_offset;
        assert!((at_icr - without.lateral_speed).abs() < 1e-12);
    }
    // A pivot turns about the ICR: the body origin circles it.
    let pivot = m.motion(SprocketSpeeds::new(-6.0, 6.0));
    assert_eq!(pivot.forward_speed, 0.0);
    assert!((pivot.lateral_speed + 0.12 * pivot.yaw_rate).abs() < 1e-15);
    // The physics table is the profile's physics, which the measured table does not change.
    let physics = TurningModel::build(ModelKind::Physics, &v).unwrap();
    let unmeasured = TurningModel::build(ModelKind::Physics, &Vehicle::default()).unwrap();
    let s = SprocketSpeeds::new(5.0, 12.0);
    assert_eq!(physics.forward(s).unwrap(), unmeasured.forward(s).unwrap());
}

//! The fit of c1..c4 against the paper's Table 1 figures and against limits the fit must
//! reproduce on its own (a single-axle vehicle is the ideal drive: c1 = c3 = 1, c2 = c4 = 0).

use trackplan::model::{
    ddv, fit, FitCoefficients, FitError, FitGrid, MwdSolver, SprocketSpeeds, Vehicle,
};

#[test]
fn table1_fit_matches_the_paper_where_the_paper_is_firm() {
    let report = fit(&Vehicle::default(), &FitGrid::default()).unwrap();
    let c = report.coefficients;
    assert_eq!(report.points, 190);
    assert!((1.55..=1.65).contains(&c.c1), "c1 = {}", c.c1);
    assert!((0.60..=0.66).contains(&c.c3), "c3 = {}", c.c3);
    // c4: the paper's 0.000263 matches alpha in radians; ours within 20 %.
    assert!(
        (c.c4 / FitCoefficients::PAPER.c4 - 1.0).abs() < 0.2,
        "c4 = {}",
        c.c4
    );
    assert!((c.c4_deg() - c.c4.to_degrees()).abs() < 1e-15);
    // The physics makes R_y proportional to R_ydd: the offset is a few millimetres.
    assert!(c.c2.abs() < 0.02, "c2 = {}", c.c2);
    assert!(report.max_rel_err_ry < 0.02 && report.max_rel_err_wz < 0.01);
    assert!(report.rms_rel_err_ry <= report.max_rel_err_ry);
    assert!(report.max_residual < 1e-9);
}

#[test]
fn the_papers_c2_does_not_follow_from_the_physics() {
    // At the tightest turn of the domain (w_l = 1, w_r = 20) the paper's c1 = 1.60, c2 = 0.50
    // predict R_y = 0.94 m; the solved physics gives about 0.44 m, i.e. 1.6 R_ydd with no offset.
    let v = Vehicle::default();
    let s = SprocketSpeeds::new(1.0, 20.0);
    let physics = MwdSolver::new(&v).solve(s).unwrap().icr_y();
    let ideal = ddv::icr_y(v.gauge, s);
    let p = FitCoefficients::PAPER;
    let paper = p.c1 * ideal + p.c2;
    assert!(
        (paper - physics) / physics > 1.0,
        "paper {paper} vs physics {physics}"
    );
    assert!((p.c1 * ideal - physics).abs() / physics < 0.02);
}

#[test]
fn a_single_axle_vehicle_fits_the_ideal_drive() {
    let v = Vehicle {
        axles: 1,
        ..Vehicle::default()
    };
    let c = fit(&v, &FitGrid::default()).unwrap().coefficients;
    assert!((c.c1 - 1.0).abs() < 1e-6, "c1 = {}", c.c1);
    assert!(c.c2.abs() < 1e-6, "c2 = {}", c.c2);
    assert!((c.c3 - 1.0).abs() < 1e-6, "c3 = {}", c.c3);
    assert!(c.c4.abs() < 1e-8, "c4 = {}", c.c4);
}

#[test]
fn a_finer_grid_gives_the_same_coefficients() {
    let coarse = fit(&Vehicle::default(), &FitGrid::default()).unwrap();
    let fine = fit(
        &Vehicle::default(),
        &FitGrid {
            step: 0.25,
            ..FitGrid::default()
        },
    )
    .unwrap();
    assert_eq!(fine.points, 77 * 76 / 2);
    let (a, b) = (coarse.coefficients, fine.coefficients);
    assert!((a.c1 - b.c1).abs() < 0.01 && (a.c3 - b.c3).abs() < 0.01);
}

#[test]
fn invalid_grids_are_rejected() {
    let v = Vehicle::default();
    let bad = [
        FitGrid {
            step: 0.0,
            ..FitGrid::default()
        },
        FitGrid {
            step: -1.0,
            ..FitGrid::default()
        },
        FitGrid {
            step: f64::NAN,
            ..FitGrid::default()
        },
        FitGrid {
            min_speed: 0.0,
            ..FitGrid::default()
        },
        FitGrid {
            min_speed: -1.0,
            ..FitGrid::default()
        },
        FitGrid {
            min_speed: 20.0,
            ..FitGrid::default()
        },
        FitGrid {
            max_speed: f64::INFINITY,
            ..FitGrid::default()
        },
        FitGrid {
            step: 1e-6,
            ..FitGrid::default()
        },
        FitGrid {
            min_speed: 1.0,
            max_speed: 1.5,
            step: 1.0,
        },
    ];
    for g in bad {
        assert!(
            matches!(fit(&v, &g), Err(FitError::InvalidGrid(_))),
            "{g:?} accepted"
        );
    }
}

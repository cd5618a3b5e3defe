//! Dubins and Reeds–Shepp paths checked against facts independent of the solver: numerical
//! integration of the kinematics, closed-form cases, symmetries, and a brute-force search.

mod support;

use proptest::prelude::*;
use std::collections::HashSet;
use std::f64::consts::PI;
use support::{random_pose, SplitMix64};
use trackplan::geometry::{angle_diff, Pose2};
use trackplan::plan::analytic::{
    dubins_all, dubins_shortest, reeds_shepp_all, reeds_shepp_shortest, AnalyticPath,
};

/// End pose by RK4 integration of x' = d cos(yaw), y' = d sin(yaw), yaw' = d * kappa, using
/// only each segment's steering, direction and length (not the closed-form pose code).
fn integrate(path: &AnalyticPath, start: Pose2) -> Pose2 {
    let (mut x, mut y, mut yaw) = (start.x, start.y, start.yaw);
    for segment in path.segments() {
        let d = f64::from(segment.direction);
        let kappa = segment.curvature(path.radius);
        let steps = (segment.length / 2e-3).ceil().max(1.0) as usize;
        let h = segment.length / steps as f64;
        let f = |yaw: f64| (d * yaw.cos(), d * yaw.sin(), d * kappa);
        for _ in 0..steps {
            let k1 = f(yaw);
            let k2 = f(yaw + 0.5 * h * k1.2);
            let k3 = f(yaw + 0.5 * h * k2.2);
            let k4 = f(yaw + h * k3.2);
            x += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            y += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
            yaw += h / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2);
        }
    }
    Pose2::new(x, y, yaw)
}

fn assert_reaches(path: &AnalyticPath, start: Pose2, goal: Pose2, tol: f64) {
    let end = integrate(path, start);
    let err = (end.x - goal.x)
        .abs()
        .max((end.y - goal.y).abs())
        .max(angle_diff(end.yaw, goal.yaw).abs() * path.radius);
    assert!(
        err < tol,
        "{path} misses the goal by {err:e}: end {end:?}, goal {goal:?}"
    );
    let closed = path.end_pose(start);
    assert!((closed.x - end.x).abs() < tol && (closed.y - end.y).abs() < tol);
    assert!(path.segments().iter().all(|s| s.length > 0.0));
}

fn pose() -> impl Strategy<Value = Pose2> {
    (-6.0..6.0f64, -6.0..6.0f64, -PI..PI).prop_map(|(x, y, yaw)| Pose2::new(x, y, yaw))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn every_dubins_candidate_reaches_the_goal(a in pose(), b in pose(), r in 0.2..3.0f64) {
        let all = dubins_all(a, b, r);
        for path in all.iter().flatten() {
            assert_reaches(path, a, b, 1e-6);
            prop_assert_eq!(path.reverse_length(), 0.0);
        }
        let shortest = dubins_shortest(a, b, r).unwrap();
        let min = all.iter().flatten().map(|p| p.length()).fold(f64::INFINITY, f64::min);
        prop_assert!((shortest.length() - min).abs() < 1e-9);
    }

    #[test]
    fn every_reeds_shepp_candidate_reaches_the_goal(a in pose(), b in pose(), r in 0.2..3.0f64) {
        let all = reeds_shepp_all(a, b, r);
        prop_assert!(!all.is_empty());
        for path in &all {
            assert_reaches(path, a, b, 1e-6);
        }
        for pair in all.windows(2) {
            prop_assert!(pair[0].length() <= pair[1].length());
        }
        let shortest = reeds_shepp_shortest(a, b, r).unwrap();
        prop_assert!((shortest.length() - all[0].length()).abs() < 1e-9);
    }

    #[test]
    fn reeds_shepp_is_symmetric_and_bounded(a in pose(), b in pose(), r in 0.2..3.0f64) {
        let ab = reeds_shepp_shortest(a, b, r).unwrap().length();
        let ba = reeds_shepp_shortest(b, a, r).unwrap().length();
        prop_assert!((ab - ba).abs() < 1e-9, "d(a,b) {} != d(b,a) {}", ab, ba);
        let dubins = dubins_shortest(a, b, r).unwrap().length();
        prop_assert!(ab <= dubins + 1e-9);
        prop_assert!(ab >= a.position().distance(b.position()) - 1e-9);
    }

    #[test]
    fn length_scales_with_radius(a in pose(), b in pose(), r in 0.2..3.0f64) {
        let scale = |p: Pose2| Pose2::new(p.x * r, p.y * r, p.yaw);
        let rs1 = reeds_shepp_shortest(a, b, 1.0).unwrap().length();
        let rsr = reeds_shepp_shortest(scale(a), scale(b), r).unwrap().length();
        prop_assert!((rsr - r * rs1).abs() < 1e-8 * (1.0 + rsr));
        let d1 = dubins_shortest(a, b, 1.0).unwrap().length();
        let dr = dubins_shortest(scale(a), scale(b), r).unwrap().length();
        prop_assert!((dr - r * d1).abs() < 1e-8 * (1.0 + dr));
    }
}

#[test]
fn straight_ahead_and_straight_back_cost_the_distance() {
    let a = Pose2::new(1.0, 2.0, 0.4);
    let ahead = Pose2::new(1.0 + 3.0 * 0.4f64.cos(), 2.0 + 3.0 * 0.4f64.sin(), 0.4);
    assert!((dubins_shortest(a, ahead, 1.0).unwrap().length() - 3.0).abs() < 1e-9);
    assert!((reeds_shepp_shortest(a, ahead, 1.0).unwrap().length() - 3.0).abs() < 1e-9);
    let back = reeds_shepp_shortest(ahead, a, 1.0).unwrap();
    assert!((back.length() - 3.0).abs() < 1e-9);
    assert!((back.reverse_length() - 3.0).abs() < 1e-9);
}

#[test]
fn a_turn_on_the_circle_costs_radius_times_angle() {
    let r = 2.5;
    for theta in [0.3, 1.0, PI / 2.0, 2.5] {
        // Left circle centred at (0, r): after angle theta the pose is (r sin, r - r cos).
        let goal = Pose2::new(r * theta.sin(), r - r * theta.cos(), theta);
        let start = Pose2::new(0.0, 0.0, 0.0);
        let dubins = dubins_shortest(start, goal, r).unwrap();
        assert!((dubins.length() - r * theta).abs() < 1e-9, "{dubins}");
        let rs = reeds_shepp_shortest(start, goal, r).unwrap();
        assert!((rs.length() - r * theta).abs() < 1e-9, "{rs}");
    }
}

#[test]
fn dubins_u_turn_on_the_spot_is_seven_thirds_pi_r() {
    // (0,0,0) -> (0,0,pi): the left circles are centred at (0, r) and (0, -r), 2r apart, so
    // the LRL middle circle closes an equilateral triangle: arcs pi/3, 5 pi/3, pi/3.
    let r = 1.3;
    let start = Pose2::new(0.0, 0.0, 0.0);
    let goal = Pose2::new(0.0, 0.0, PI);
    let p = dubins_shortest(start, goal, r).unwrap();
    assert!((p.length() - 7.0 * PI / 3.0 * r).abs() < 1e-9, "{p}");
}

#[test]
fn dubins_matches_published_value() {
    // kaarthiksundar/Dubins.jl, test/test1.jl: (0,0,0) -> (5,0,3), r = 1: 8.2725 (atol 1e-3).
    let p = dubins_shortest(Pose2::new(0.0, 0.0, 0.0), Pose2::new(5.0, 0.0, 3.0), 1.0).unwrap();
    assert!((p.length() - 8.2725).abs() < 1e-3, "{p}");
}

#[test]
fn dubins_half_circle_u_turn_is_pi_r() {
    let r = 1.7;
    let p = dubins_shortest(Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.0, 2.0 * r, PI), r).unwrap();
    assert!((p.length() - PI * r).abs() < 1e-9);
}

#[test]
fn reeds_shepp_turn_on_the_spot_is_pi_r() {
    // (0,0,0) -> (0,0,pi): C|C|C through an equilateral triangle of circle centres, three arcs
    // of pi/3 (forward, reverse, forward): length pi r.
    let r = 0.7;
    let p = reeds_shepp_shortest(Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.0, 0.0, PI), r).unwrap();
    assert!((p.length() - PI * r).abs() < 1e-9, "{p}");
    assert_eq!(p.cusps(), 2);
}

#[test]
fn reeds_shepp_matches_published_value() {
    // A public hybrid-A* Reeds–Shepp gtest (qcraft planner, `ReedsSheppTest.GeneralTest`):
    // (0,0,0) -> (11.8, 7.0, -pi/2) with max curvature 0.17 1/m: 20.00896 m (eps 1e-5).
    let p = reeds_shepp_shortest(
        Pose2::new(0.0, 0.0, 0.0),
        Pose2::new(11.8, 7.0, -PI / 2.0),
        1.0 / 0.17,
    )
    .unwrap();
    assert!((p.length() - 20.00896).abs() < 1e-5, "{p}");
}

#[test]
fn pure_reverse_has_no_cusp() {
    let back =
        reeds_shepp_shortest(Pose2::new(0.0, 0.0, 0.0), Pose2::new(-2.0, 0.0, 0.0), 1.0).unwrap();
    assert!((back.length() - 2.0).abs() < 1e-9);
    assert_eq!(back.cusps(), 0);
}

#[test]
fn all_48_reeds_shepp_words_occur() {
    let mut rng = SplitMix64::new(7);
    let mut words = HashSet::new();
    let mut optimal = HashSet::new();
    for _ in 0..40_000 {
        let goal = random_pose(&mut rng, 4.0);
        let all = reeds_shepp_all(Pose2::new(0.0, 0.0, 0.0), goal, 1.0);
        for p in &all {
            words.insert(p.word.as_str().to_string());
        }
        optimal.insert(all[0].word.as_str().to_string());
    }
    let mut sorted: Vec<_> = words.iter().cloned().collect();
    sorted.sort();
    assert_eq!(words.len(), 48, "words seen: {sorted:?}");
    eprintln!("{} of 48 words were optimal somewhere", optimal.len());
}

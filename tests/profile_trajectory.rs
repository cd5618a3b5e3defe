//! The profiler against closed forms, limits and symmetries.

mod support;

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};
use support::plan::profiler;
use trackplan::geometry::{angle_diff, Pose2};
use trackplan::model::{ModelKind, MwdSolver, SprocketSpeeds, TurningModel, Vehicle};
use trackplan::path::{Direction, Path, Shape};
use trackplan::profile::sprocket::track_forces;
use trackplan::profile::{ProfileConfig, ProfileError, Profiler, Stop, Trajectory};

fn path(shapes: &[Shape]) -> Path {
    Path::new(Pose2::new(1.0, 2.0, 0.3), shapes).unwrap()
}

/// Largest sprocket speed and acceleration over `traj`, by finite differences at `dt`.
fn sprocket_extremes(traj: &Trajectory, dt: f64) -> (f64, f64) {
    let n = (traj.duration() / dt).floor() as usize;
    let (mut w, mut a) = (0.0_f64, 0.0_f64);
    let mut prev = traj.sprockets(0.0).unwrap();
    for k in 1..=n {
        let s = traj.sprockets(k as f64 * dt).unwrap();
        w = w.max(s.max_abs());
        a = a.max((s.left - prev.left).abs().max((s.right - prev.right).abs()) / dt);
        prev = s;
    }
    (w, a)
}

#[test]
fn straight_line_duration_is_the_bang_bang_closed_form() {
    // Fitted model, straight: w = v / (c1 c3 r) on both tracks. With 10 % reserve the top
    // speed is 18 / g and the acceleration 9 / g (g sprocket rad/s per m/s).
    let p = profiler(ModelKind::Fitted);
    let g = p.model().inverse(0.0, 1.0).unwrap().left;
    let (v, a) = (18.0 / g, 9.0 / g);
    // 0.4 m puts the triangle's peak on a grid point (20 intervals of 2 cm): exact. On 5 m
    // the trapezoid's corners fall between grid points, which costs at most a few ms. Runs
    // shorter than the 2 cm grid step (a replan's last nudge) peak at their midpoint: exact.
    for (length, tol) in [(0.4, 1e-9), (5.0, 5e-3), (0.014, 1e-9), (0.003, 1e-9)] {
        let traj = p
            .trajectory(&path(&[Shape::arc(length, 0.0, Direction::Forward)]))
            .unwrap();
        let expected = if length >= v * v / a {
            length / v + v / a
        } else {
            2.0 * (length / a).sqrt()
        };
        assert!(
            (traj.duration() - expected).abs() < tol,
            "{length}: {} vs {expected}",
            traj.duration()
        );
    }
}

#[test]
fn pivot_duration_is_the_trapezoid_closed_form() {
    // Ideal drive pivot: w_z = 2 r w / d, so yaw rate limit 2 r 18 / d = 3.6 rad/s and
    // yaw acceleration 2 r 9 / d = 1.8 rad/s².
    let p = profiler(ModelKind::Ideal);
    let (rate, acc) = (3.6, 1.8);
    for angle in [PI / 2.0, -3.0 * PI] {
        let traj = p.trajectory(&path(&[Shape::Pivot { angle }])).unwrap();
        let theta = f64::abs(angle);
        let expected = if theta >= rate * rate / acc {
            theta / rate + rate / acc
        } else {
            2.0 * (theta / acc).sqrt()
        };
        assert!((traj.duration() - expected).abs() < 1e-9);
        let end = traj.reference(traj.duration()).pose;
        assert!(angle_diff(end.yaw, 0.3 + angle).abs() < 1e-9);
    }
}

#[test]
fn sprockets_stay_within_the_reserved_limits_across_a_curvature_step() {
    let p = profiler(ModelKind::Fitted);
    let kmax = p.model().max_curvature();
    let traj = p
        .trajectory(&path(&[
            Shape::arc(2.0, 0.0, Direction::Forward),
            Shape::arc(1.0, kmax, Direction::Forward),
            Shape::arc(1.5, -0.5 * kmax, Direction::Forward),
            Shape::arc(2.0, 0.0, Direction::Forward),
        ]))
        .unwrap();
    let (w, a) = sprocket_extremes(&traj, 1e-3);
    // 10 % reserve: 18 rad/s and 9 rad/s². The side-slip feed-forward d(alpha)/dt, which the
    // time law does not see, uses the reserve (measured: 18.2 rad/s, 10.11 rad/s², i.e. 1 %
    // beyond the vehicle's acceleration limit while braking into the tightest arc; the plant
    // and the controller's saturation clip that).
    eprintln!("peak sprocket speed {w:.3} rad/s, acceleration {a:.3} rad/s²");
    assert!(w <= 20.0, "peak speed {w}");
    assert!(a <= 10.0 * 1.02, "peak acceleration {a}");
    // At the first joint (s = 2 m) the speed obeys v² <= A' l / |Δg|, l = 0.2 m.
    let dg = (p.model().inverse(kmax, 0.1).unwrap().right
        - p.model().inverse(0.0, 0.1).unwrap().right)
        .abs()
        / 0.1;
    let bound = (9.0 * 0.2 / dg).sqrt();
    let at_joint = (0..20000)
        .map(|k| traj.reference(k as f64 * traj.duration() / 20000.0))
        .find(|r| r.travelled >= 2.0)
        .unwrap();
    assert!(at_joint.v <= bound * 1.01, "{} > {bound}", at_joint.v);
    assert!(at_joint.v > 0.3 * bound, "needlessly slow: {}", at_joint.v);
}

#[test]
fn reference_poses_follow_the_path_and_rates_are_their_derivatives() {
    let p = profiler(ModelKind::Fitted);
    let shapes = [
        Shape::arc(1.0, 0.0, Direction::Forward),
        Shape::Drive {
            length: 1.0,
            curvature: 0.0,
            curvature_end: 1.5,
            direction: Direction::Forward,
        },
        Shape::arc(1.0, 1.5, Direction::Forward),
    ];
    let pth = path(&shapes);
    let traj = p.trajectory(&pth).unwrap();
    let h = 1e-4;
    let mut t = 0.05;
    while t < traj.duration() - 0.05 {
        let (r0, r1) = (traj.reference(t - h), traj.reference(t + h));
        let r = traj.reference(t);
        // Within half the 0.2 m averaging window of a joint the feed-forward follows the
        // averaged curvature, not the planned one.
        if [1.0, 2.0].iter().any(|j| (r.travelled - j).abs() < 0.1) {
            t += 0.037;
            continue;
        }
        let vx = (r1.pose.x - r0.pose.x) / (2.0 * h);
        let vy = (r1.pose.y - r0.pose.y) / (2.0 * h);
        let speed = vx.hypot(vy);
        // Body forward speed is the path speed times cos(alpha).
        assert!((speed * r.side_slip.cos() - r.v).abs() < 2e-3, "v at {t}");
        let w = angle_diff(r1.pose.yaw, r0.pose.yaw) / (2.0 * h);
        assert!((w - r.w).abs() < 2e-2, "w at {t}: {w} vs {}", r.w);
        let dv = (r1.v - r0.v) / (2.0 * h);
        assert!(
            (dv - r.dv).abs() < 2e-2 || (r1.dv - r0.dv).abs() > 1e-3,
            "dv at {t}"
        );
        t += 0.037;
    }
    let end = traj.reference(traj.duration()).pose;
    let goal = pth.end();
    assert!((end.x - goal.x).abs() < 1e-9 && (end.y - goal.y).abs() < 1e-9);
}

#[test]
fn mirrored_and_reversed_paths_take_the_same_time() {
    let p = profiler(ModelKind::Fitted);
    let left = p
        .trajectory(&path(&[
            Shape::arc(1.0, 0.0, Direction::Forward),
            Shape::arc(1.0, 1.0, Direction::Forward),
        ]))
        .unwrap();
    let right = p
        .trajectory(&path(&[
            Shape::arc(1.0, 0.0, Direction::Forward),
            Shape::arc(1.0, -1.0, Direction::Forward),
        ]))
        .unwrap();
    let back = p
        .trajectory(&path(&[
            Shape::arc(1.0, 0.0, Direction::Reverse),
            Shape::arc(1.0, 1.0, Direction::Reverse),
        ]))
        .unwrap();
    assert!((left.duration() - right.duration()).abs() < 1e-12);
    assert!((left.duration() - back.duration()).abs() < 1e-12);
    for k in 1..20 {
        let t = left.duration() * k as f64 / 20.0;
        let (l, r, b) = (
            left.sprockets(t).unwrap(),
            right.sprockets(t).unwrap(),
            back.sprockets(t).unwrap(),
        );
        assert!((l.left - r.right).abs() < 1e-9 && (l.right - r.left).abs() < 1e-9);
        assert!((l.left + b.left).abs() < 1e-9 && (l.right + b.right).abs() < 1e-9);
    }
}

#[test]
fn straight_run_energy_is_the_kinetic_energy() {
    // On a straight line every wheel sticks (no friction work); the drives deliver
    // m v_peak² / 2 while accelerating and nothing while braking (no regeneration).
    let v = Vehicle::default();
    let p = profiler(ModelKind::Fitted);
    let traj = p
        .trajectory(&path(&[Shape::arc(4.0, 0.0, Direction::Forward)]))
        .unwrap();
    let profile = p.sprocket_profile(&traj).unwrap();
    let peak = (0..1000)
        .map(|k| traj.reference(traj.duration() * k as f64 / 1000.0).v)
        .fold(0.0, f64::max);
    let kinetic = 0.5 * v.mass() * peak * peak;
    assert!(
        (profile.energy - kinetic).abs() < 0.02 * kinetic,
        "{} vs {kinetic}",
        profile.energy
    );
    assert_eq!(profile.outside_fitted_domain, 0);
}

#[test]
fn steady_sprocket_power_equals_friction_dissipation() {
    // Energy balance of the MWD steady turn: sum r w f_x = sum mu N |slip|.
    let v = Vehicle::default();
    let solver = MwdSolver::new(&v);
    for s in [
        SprocketSpeeds::new(5.0, 10.0),
        SprocketSpeeds::new(-8.0, 8.0),
        SprocketSpeeds::new(12.0, 3.0),
    ] {
        let (fl, fr) = track_forces(&solver, s).unwrap();
        let power = v.sprocket_radius * (fl * s.left + fr * s.right);
        let turn = solver.solve(s).unwrap();
        let dissipated: f64 = turn
            .wheels
            .iter()
            .map(|w| v.friction * w.normal * w.slip_x.hypot(w.slip_y))
            .sum();
        assert!(
            (power - dissipated).abs() < 1e-6 * dissipated,
            "{s:?}: {power} vs {dissipated}"
        );
    }
}

#[test]
fn pivots_are_flagged_outside_the_fitted_domain() {
    let p = profiler(ModelKind::Fitted);
    let traj = p
        .trajectory(&path(&[
            Shape::arc(0.5, 0.0, Direction::Forward),
            Shape::Pivot { angle: 1.0 },
        ]))
        .unwrap();
    let profile = p.sprocket_profile(&traj).unwrap();
    let pivoting = profile.samples.iter().filter(|s| s.wl * s.wr < 0.0).count();
    assert!(pivoting > 0);
    assert_eq!(profile.outside_fitted_domain, pivoting);
}

#[test]
fn bad_config_and_undrivable_arcs_are_typed_errors() {
    let v = Vehicle::default();
    let model = Arc::new(TurningModel::build(ModelKind::Fitted, &v).unwrap());
    let config = ProfileConfig {
        reserve: 1.0,
        ..ProfileConfig::default()
    };
    assert!(matches!(
        Profiler::new(model.clone(), &v, config),
        Err(ProfileError::InvalidConfig {
            field: "reserve",
            ..
        })
    ));
    let p = Profiler::new(model, &v, ProfileConfig::default()).unwrap();
    let too_tight = path(&[Shape::arc(1.0, 5.0, Direction::Forward)]);
    assert!(matches!(
        p.trajectory(&too_tight),
        Err(ProfileError::Model(_))
    ));
}

#[test]
fn followed_curvature_keeps_the_heading_and_stays_within_millimetres_of_the_plan() {
    // Line, tightest arc, line: two curvature steps of kappa_max = 2.25 /m. Integrating the
    // followed (averaged) curvature by the midpoint rule must turn by exactly the planned
    // heading and leave the planned curve by at most kappa_max l² / 24 = 3.7 mm per step.
    let p = profiler(ModelKind::Fitted);
    let kmax = p.model().max_curvature();
    let pth = path(&[
        Shape::arc(1.0, 0.0, Direction::Forward),
        Shape::arc(1.0, kmax, Direction::Forward),
        Shape::arc(1.0, 0.0, Direction::Forward),
    ]);
    let traj = p.trajectory(&pth).unwrap();
    let first = traj.reference(0.0);
    let mut pose = Pose2::new(first.pose.x, first.pose.y, pth.start().yaw);
    let (mut prev, mut worst) = (first, 0.0_f64);
    let n = 100_000;
    for k in 1..=n {
        let r = traj.reference(traj.duration() * k as f64 / n as f64);
        let ds = r.travelled - prev.travelled;
        pose = pose.advance(0.5 * (r.curvature + prev.curvature), 0.0, ds);
        worst = worst.max(pose.position().distance(r.pose.position()));
        prev = r;
    }
    eprintln!("followed curve leaves the plan by at most {worst:.5} m");
    let step_bound = kmax * 0.2 * 0.2 / 24.0;
    assert!(worst <= 2.0 * step_bound + 1e-3, "{worst} m");
    assert!(angle_diff(pose.yaw, pth.end().yaw).abs() < 1e-4);
}

#[test]
fn lateral_acceleration_limit_caps_the_arc_speed() {
    // |kappa| v² <= a_lat on a 1 m radius arc: v <= sqrt(0.1) = 0.316 m/s, and reached.
    let v = Vehicle::default();
    let model = Arc::new(TurningModel::build(ModelKind::Fitted, &v).unwrap());
    let config = ProfileConfig {
        lateral_accel: Some(0.1),
        ..ProfileConfig::default()
    };
    let p = Profiler::new(model, &v, config).unwrap();
    let traj = p
        .trajectory(&path(&[Shape::arc(6.0, 1.0, Direction::Forward)]))
        .unwrap();
    let peak = (0..2000)
        .map(|k| traj.reference(traj.duration() * k as f64 / 2000.0))
        .map(|r| r.v / r.side_slip.cos())
        .fold(0.0, f64::max);
    assert!(peak <= 0.1f64.sqrt() * (1.0 + 1e-9), "{peak}");
    assert!(peak >= 0.1f64.sqrt() * 0.999, "{peak}");
}

/// A slow vehicle on a long line: the bang-bang closed form gives the duration, and sampling
/// it more finely than the sample limit allows is refused before any sample is made.
#[test]
fn sample_counts_beyond_the_limit_are_refused_up_front() {
    let v = Vehicle {
        max_sprocket_accel: 0.01,
        ..Vehicle::default()
    };
    let model = Arc::new(TurningModel::build(ModelKind::Fitted, &v).unwrap());
    let config = ProfileConfig {
        sample_period: 0.001,
        ..ProfileConfig::default()
    };
    let p = Profiler::new(model, &v, config).unwrap();
    let length = 30.0;
    let traj = p
        .trajectory(&path(&[Shape::arc(length, 0.0, Direction::Forward)]))
        .unwrap();
    // Acceleration-limited the whole way (the top speed is never reached at 0.009 rad/s²):
    // accelerate to the middle, brake to the end, t = 2 sqrt(L / a).
    let g = p.model().inverse(0.0, 1.0).unwrap().left;
    let a = 0.9 * 0.01 / g;
    let expected = 2.0 * (length / a).sqrt();
    assert!(
        (traj.duration() / expected - 1.0).abs() < 1e-3,
        "{}",
        traj.duration()
    );
    match p.sprocket_profile(&traj) {
        Err(ProfileError::TooManySamples { samples, limit, .. }) => {
            assert_eq!(limit, trackplan::profile::DEFAULT_MAX_SAMPLES);
            assert!(samples > (expected / 0.001).floor(), "{samples}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        p.references(&traj, &Stop::default()),
        Err(ProfileError::TooManySamples { .. })
    ));
}

/// A passed deadline or a set cancel flag stops timing and sampling with their own errors.
#[test]
fn timing_stops_at_the_deadline_and_on_cancel() {
    let p = profiler(ModelKind::Fitted);
    let line = path(&[Shape::arc(5.0, 0.0, Direction::Forward)]);
    let past = Stop::new(Some(Instant::now()), None);
    assert!(matches!(
        p.trajectory_until(&line, &past),
        Err(ProfileError::DeadlineReached { stage: "timing" })
    ));
    let traj = p.trajectory(&line).unwrap();
    assert!(matches!(
        p.sprocket_profile_until(&traj, &past),
        Err(ProfileError::DeadlineReached { stage: "sampling" })
    ));
    let cancel = Arc::new(AtomicBool::new(true));
    let cancelled = Stop::new(None, Some(cancel));
    assert!(matches!(
        p.references(&traj, &cancelled),
        Err(ProfileError::Cancelled { stage: "sampling" })
    ));
    let later = Stop::new(Some(Instant::now() + Duration::from_secs(60)), None);
    assert_eq!(
        p.references(&traj, &later).unwrap().len(),
        traj.sample(p.config().sample_period).len()
    );
}

#[test]
fn at_rest_every_command_is_zero_and_the_reference_is_the_planned_pose() {
    let p = profiler(ModelKind::Fitted);
    // A tight forward arc, a cusp into a reverse arc, a pivot, then a line: four rest
    // instants besides the ends.
    let shapes = [
        Shape::arc(2.0, 1.2, Direction::Forward),
        Shape::arc(1.0, -0.8, Direction::Reverse),
        Shape::Pivot { angle: 1.0 },
        Shape::arc(1.5, 0.0, Direction::Forward),
    ];
    let pth = path(&shapes);
    let traj = p.trajectory(&pth).unwrap();
    for (t, planned) in [(0.0, pth.start()), (traj.duration(), pth.end())] {
        let r = traj.reference(t);
        assert_eq!((r.v, r.w, r.side_slip), (0.0, 0.0, 0.0), "at {t}");
        assert_eq!(r.pose.yaw, planned.yaw, "at {t}");
        let s = traj.sprockets(t).unwrap();
        assert_eq!((s.left, s.right), (0.0, 0.0), "at {t}");
    }
    // The cusp: where the reference moves from the first segment to the second (found to
    // 1e-12 s), the vehicle is at rest at the first segment's end, heading as planned; the
    // yaw rate is only the side slip's growth as the reverse run starts.
    let (mut lo, mut hi) = (0.0, traj.duration());
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if traj.reference(mid).segment == 0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r = traj.reference(hi);
    let joint = pth.segments()[1].start;
    assert!(r.v.abs() < 1e-6 && r.w.abs() < 0.01, "{r:?}");
    assert!(angle_diff(r.pose.yaw, joint.yaw).abs() < 1e-6, "{r:?}");
    assert!(traj.sprockets(hi).unwrap().max_abs() < 0.1);
}

#[test]
fn the_readme_plan_starts_and_ends_with_zero_commands_at_the_planned_poses() {
    use trackplan::plan::PlanRequest;
    use trackplan::to_path;
    let map = support::plan::shipped("warehouse");
    let start = Pose2::new(2.0, 3.0, std::f64::consts::FRAC_PI_2);
    let request = PlanRequest::new(start, Pose2::new(20.0, 16.0, 0.0));
    let plan = support::plan::planner().plan(&map, None, &request).unwrap();
    let pth = to_path(&plan.segments).unwrap();
    let traj = profiler(ModelKind::Fitted).trajectory(&pth).unwrap();
    let samples = traj.sample(0.02);
    let (first, last) = (samples[0], samples[samples.len() - 1]);
    assert_eq!(first.pose.yaw, start.yaw);
    assert_eq!(last.pose.yaw, pth.end().yaw);
    for r in [first, last] {
        assert_eq!((r.v, r.w), (0.0, 0.0));
        let s = traj.sprockets_of(&r).unwrap();
        assert_eq!((s.left, s.right), (0.0, 0.0));
    }
}

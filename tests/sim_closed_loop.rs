//! The proof that the arcs come from the turning model: the README example planned,
//! profiled and driven on the MWD physics, open loop and closed loop, nominal and perturbed.

mod support;

use std::sync::OnceLock;
use support::default_checker;
use support::plan::{new_planner, profiler};
use trackplan::geometry::Pose2;
use trackplan::map::MapHandle;
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::segment::to_path;
use trackplan::plan::PlanRequest;
use trackplan::profile::Trajectory;
use trackplan::sim::{replay_open_loop, simulate, Perturbations, SimConfig};

fn map() -> MapHandle {
    support::plan::shipped("warehouse")
}

/// The README example (warehouse (2, 3, pi/2) to (20, 16, 0), tracked) planned and profiled
/// with `kind`.
#[allow(clippy::approx_constant)] // the README's request, verbatim
fn readme_trajectory(map: &MapHandle, kind: ModelKind) -> Trajectory {
    let planner = new_planner(kind);
    let mut req = PlanRequest::new(Pose2::new(2.0, 3.0, 1.5708), Pose2::new(20.0, 16.0, 0.0));
    // Tests run in parallel on a shared machine: the budget is not what is tested here.
    req.time_budget = std::time::Duration::from_secs(20);
    let plan = planner.plan(map, None, &req).unwrap();
    let path = to_path(&plan.segments).unwrap();
    profiler(kind).trajectory(&path).unwrap()
}

/// The fitted-model trajectory, planned once for every test of this file.
fn fitted(map: &MapHandle) -> &'static Trajectory {
    static CELL: OnceLock<Trajectory> = OnceLock::new();
    CELL.get_or_init(|| readme_trajectory(map, ModelKind::Fitted))
}

#[test]
fn open_loop_replay_ends_near_the_goal_only_with_the_slip_aware_models() {
    let v = Vehicle::default();
    let map = map();
    let miss = |kind| {
        let planned;
        let traj = if kind == ModelKind::Fitted {
            fitted(&map)
        } else {
            planned = readme_trajectory(&map, kind);
            &planned
        };
        let r = replay_open_loop(traj, &v, 0.02, 0.01).unwrap();
        assert_eq!(r.physics_failures, 0);
        let length = traj.path().length();
        eprintln!(
            "{kind}: open-loop miss {:.4} m over {length:.2} m ({:.3} %)",
            r.final_position_error_m,
            100.0 * r.final_position_error_m / length
        );
        (r.final_position_error_m, length)
    };
    let (fitted, length) = miss(ModelKind::Fitted);
    let (ideal, _) = miss(ModelKind::Ideal);
    let (physics, physics_length) = miss(ModelKind::Physics);
    assert!(fitted <= 0.03 * length, "fitted misses {fitted} m");
    assert!(
        fitted <= 0.1 * ideal,
        "fitted {fitted} m vs ideal {ideal} m"
    );
    assert!(
        physics <= 0.005 * physics_length,
        "physics misses {physics} m"
    );
}

#[test]
fn closed_loop_nominal_tracks_within_five_centimetres() {
    let v = Vehicle::default();
    let map = map();
    let traj = fitted(&map);
    let r = simulate(
        traj,
        &v,
        Some(&default_checker(&map)),
        &SimConfig::default(),
    )
    .unwrap();
    eprintln!("nominal: {r:?}");
    assert!(r.max_cross_track_m <= 0.05, "{}", r.max_cross_track_m);
    assert!(
        r.final_position_error_m <= 0.05,
        "{}",
        r.final_position_error_m
    );
    assert_eq!(r.collision_free, Some(true));
    assert_eq!(r.physics_failures, 0);
}

#[test]
fn closed_loop_perturbed_recovers_after_three_seconds() {
    // Centre of mass 0.1 m forward, friction -30 %, sprocket radius +3 %, start 0.2 m and
    // 10 degrees off.
    let v = Vehicle::default();
    let map = map();
    let traj = fitted(&map);
    let config = SimConfig {
        perturbations: Perturbations::reference_case(),
        ..SimConfig::default()
    };
    let r = simulate(traj, &v, None, &config).unwrap();
    eprintln!("perturbed: {r:?}");
    assert!(
        r.max_cross_track_after_3s_m <= 0.2,
        "{}",
        r.max_cross_track_after_3s_m
    );
    assert!(
        r.final_position_error_m <= 0.1,
        "{}",
        r.final_position_error_m
    );
    assert_eq!(r.physics_failures, 0);
}

#[test]
fn noise_is_seeded() {
    let v = Vehicle::default();
    let map = map();
    let traj = fitted(&map);
    let config = |seed| SimConfig {
        perturbations: Perturbations {
            noise: 0.01,
            ..Perturbations::default()
        },
        seed,
        settle: 0.0,
        ..SimConfig::default()
    };
    let a = simulate(traj, &v, None, &config(7)).unwrap();
    let b = simulate(traj, &v, None, &config(7)).unwrap();
    let c = simulate(traj, &v, None, &config(8)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.rms_cross_track_m, c.rms_cross_track_m);
}

#[test]
fn closed_loop_tracks_cusps_reverse_arcs_and_pivots() {
    // No map: forward, a pivot, a left arc, a cusp, a reverse arc and a final pivot.
    use std::f64::consts::FRAC_PI_2;
    use trackplan::path::{Direction, Path, Shape};
    let v = Vehicle::default();
    let p = profiler(ModelKind::Fitted);
    let path = Path::new(
        Pose2::new(0.0, 0.0, 0.0),
        &[
            Shape::arc(2.0, 0.0, Direction::Forward),
            Shape::Pivot { angle: FRAC_PI_2 },
            Shape::arc(1.5, 1.0, Direction::Forward),
            Shape::arc(1.5, -0.8, Direction::Reverse),
            Shape::Pivot { angle: -1.0 },
        ],
    )
    .unwrap();
    let traj = p.trajectory(&path).unwrap();
    assert_eq!(traj.stops(), 4);
    let r = simulate(&traj, &v, None, &SimConfig::default()).unwrap();
    eprintln!("cusps and pivots: {r:?}");
    assert!(r.max_cross_track_m <= 0.05, "{}", r.max_cross_track_m);
    assert!(
        r.final_position_error_m <= 0.05,
        "{}",
        r.final_position_error_m
    );
    assert!(
        r.final_heading_error_rad <= 0.02,
        "{}",
        r.final_heading_error_rad
    );
}

//! The budget rules, over many plans and budgets from 1 to 100 ms: every answer comes within
//! the budget plus 1 ms, a timeout never before 0.9 x the budget, and an answer whose later
//! stages the deadline cut short is still a valid path (checked pose by pose, independently of
//! the planner's swept checks).
//!
//! The plans run one at a time (a lock serialises the tests of this file), since the rules are
//! about the planner's own time, not about waiting for a core.

mod support;

use std::f64::consts::FRAC_PI_2;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use support::plan::{assert_valid, planner, shipped};
use trackplan::geometry::Pose2;
use trackplan::map::MapHandle;
use trackplan::plan::{PlanError, PlanRequest, StageOutcome};

static SERIAL: Mutex<()> = Mutex::new(());

const BUDGETS_MS: [u64; 10] = [1, 2, 3, 5, 8, 13, 21, 34, 55, 100];

/// What one budget sweep saw.
#[derive(Default, Debug)]
struct Tally {
    plans: usize,
    timeouts: usize,
    /// Paths answered with a stage stopped at the deadline.
    anytime: usize,
}

/// Plans `request` once and checks the rules; `None` when the time rule was broken (the caller
/// retries once: a busy machine can delay any thread).
fn check_once(map: &MapHandle, request: &PlanRequest, tally: &mut Tally) -> Option<()> {
    let budget = request.time_budget;
    let began = Instant::now();
    let answer = planner().plan(map, None, request);
    let wall = began.elapsed();
    if wall > budget + Duration::from_millis(1) {
        return None;
    }
    match answer {
        Ok(plan) => {
            assert_valid(map, request, &plan);
            let stopped = plan
                .stats
                .stages
                .named()
                .iter()
                .any(|(_, s)| s.outcome == StageOutcome::Stopped);
            let skipped = plan.stats.stages.smooth.outcome == StageOutcome::Skipped;
            tally.anytime += usize::from(stopped || skipped);
        }
        Err(PlanError::Timeout { .. }) => {
            assert!(
                wall >= budget.mul_f64(0.9),
                "timeout after {wall:?} with a {budget:?} budget: before 0.9 x the budget"
            );
            tally.timeouts += 1;
        }
        Err(e) => panic!("{request:?}: {e}"),
    }
    tally.plans += 1;
    Some(())
}

fn sweep(map: &MapHandle, pairs: &[(Pose2, Pose2)], tally: &mut Tally) {
    planner().prepare(map);
    for &(start, goal) in pairs {
        for ms in BUDGETS_MS {
            let mut request = PlanRequest::new(start, goal);
            request.time_budget = Duration::from_millis(ms);
            if check_once(map, &request, tally).is_none() {
                let began = Instant::now();
                let again = check_once(map, &request, tally);
                assert!(
                    again.is_some(),
                    "{start:?} -> {goal:?} with {ms} ms answered after {:?} twice",
                    began.elapsed()
                );
            }
        }
    }
}

#[test]
fn shipped_maps_answer_within_the_budget() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut tally = Tally::default();
    let warehouse = [
        (Pose2::new(2.0, 3.0, FRAC_PI_2), Pose2::new(20.0, 16.0, 0.0)),
        (Pose2::new(2.0, 3.0, FRAC_PI_2), Pose2::new(6.0, 16.0, 0.0)),
    ];
    sweep(&shipped("warehouse"), &warehouse, &mut tally);
    let yard = [(Pose2::new(2.0, 2.0, 0.0), Pose2::new(27.0, 27.0, 3.0))];
    sweep(&shipped("yard"), &yard, &mut tally);
    println!("{tally:?}");
    // The sweep reaches both sides of each rule: budgets too small for any path, and paths
    // whose later stages the deadline cut short.
    assert!(tally.timeouts > 0 && tally.anytime > 0, "{tally:?}");
    assert!(tally.plans > tally.timeouts, "{tally:?}");
}

#[test]
fn nav2_pairs_answer_within_the_budget_and_all_plan_in_100_ms() {
    let Some(nav2) = support::data::nav2(20) else {
        return;
    };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (map, pairs) = (nav2.map, &nav2.pairs[..10]);
    let mut tally = Tally::default();
    sweep(&map, &pairs[..4], &mut tally);
    println!("{tally:?}");
    assert!(tally.timeouts > 0 && tally.anytime > 0, "{tally:?}");
    // Cold plans on this map take 19 ms on average and 56 ms at the 95th percentile
    // (docs/benchmarks.md): 100 ms leaves room for a busy machine.
    for &(start, goal) in pairs {
        let mut request = PlanRequest::new(start, goal);
        request.time_budget = Duration::from_millis(100);
        let plan = planner()
            .plan(&map, None, &request)
            .unwrap_or_else(|e| panic!("{start:?} -> {goal:?} with 100 ms: {e}"));
        assert_valid(&map, &request, &plan);
    }
}

//! Dubins shortest length against an independent brute-force search over CSC and CCC paths.
//!
//! CSC paths are parameterised by the heading `h` of the straight piece (the arcs then follow
//! from the end headings); CCC paths by the first arc angle `t`. A fine scan finds every root
//! of the closure condition, bisection refines it, and each found path is re-checked by
//! driving its arcs. The solver's six-word minimum must equal the brute-force minimum.

mod support;

use std::f64::consts::{PI, TAU};
use support::{random_pose, SplitMix64};
use trackplan::geometry::Pose2;
use trackplan::plan::analytic::dubins_shortest;

/// Drives an arc of angle `a >= 0` (rad) on a circle of radius `r`, turning `k` (+1 left,
/// -1 right), forward (`d = 1`) or backward (`d = -1`).
fn arc(p: Pose2, k: f64, a: f64, r: f64, d: f64) -> Pose2 {
    let yaw = p.yaw + d * k * a;
    Pose2::new(
        p.x + r * k * (yaw.sin() - p.yaw.sin()),
        p.y - r * k * (yaw.cos() - p.yaw.cos()),
        yaw,
    )
}

fn turn(a: f64) -> f64 {
    a.rem_euclid(TAU)
}

/// Roots of `f` on `[0, 2 pi)` by scanning `n` cells and bisecting sign changes.
fn roots(f: impl Fn(f64) -> f64, n: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let step = TAU / n as f64;
    for i in 0..n {
        let (mut lo, mut hi) = (i as f64 * step, (i + 1) as f64 * step);
        let (flo, fhi) = (f(lo), f(hi));
        if !(flo.is_finite() && fhi.is_finite()) || flo.signum() == fhi.signum() {
            continue;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid).signum() == flo.signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        out.push(0.5 * (lo + hi));
    }
    out
}

fn brute_force(start: Pose2, goal: Pose2, r: f64) -> f64 {
    let mut best = f64::INFINITY;
    let reached = |p: Pose2| {
        (p.x - goal.x).abs() < 1e-6
            && (p.y - goal.y).abs() < 1e-6
            && (turn(p.yaw - goal.yaw + PI) - PI).abs() < 1e-6
    };
    for k1 in [1.0, -1.0] {
        for k2 in [1.0, -1.0] {
            // CSC with straight heading h.
            let ends = |h: f64| {
                let t = turn(k1 * (h - start.yaw));
                let v = turn(k2 * (goal.yaw - h));
                let a = arc(start, k1, t, r, 1.0);
                let b = arc(goal, k2, v, r, -1.0);
                (t, v, a, b)
            };
            let cross = |h: f64| {
                let (_, _, a, b) = ends(h);
                h.cos() * (b.y - a.y) - h.sin() * (b.x - a.x)
            };
            for h in roots(cross, 4000) {
                let (t, v, a, b) = ends(h);
                let u = h.cos() * (b.x - a.x) + h.sin() * (b.y - a.y);
                let straight_end = Pose2::new(a.x + u * h.cos(), a.y + u * h.sin(), a.yaw);
                if u >= 0.0 && reached(arc(straight_end, k2, v, r, 1.0)) {
                    best = best.min(r * (t + v) + u);
                }
            }
        }
        // CCC turning k1, -k1, k1, with first arc t.
        let goal_centre = (
            goal.x - r * k1 * goal.yaw.sin(),
            goal.y + r * k1 * goal.yaw.cos(),
        );
        let middle = |t: f64| {
            let a = arc(start, k1, t, r, 1.0);
            (a, (a.x + r * k1 * a.yaw.sin(), a.y - r * k1 * a.yaw.cos()))
        };
        let gap = |t: f64| {
            let (_, m) = middle(t);
            (m.0 - goal_centre.0).hypot(m.1 - goal_centre.1) - 2.0 * r
        };
        for t in roots(gap, 4000) {
            let (a, m) = middle(t);
            let tangency = (0.5 * (m.0 + goal_centre.0), 0.5 * (m.1 + goal_centre.1));
            let angle_a = (a.y - m.1).atan2(a.x - m.0);
            let angle_t = (tangency.1 - m.1).atan2(tangency.0 - m.0);
            let u = turn(-k1 * (angle_t - angle_a));
            let b = arc(a, -k1, u, r, 1.0);
            let v = turn(k1 * (goal.yaw - b.yaw));
            if reached(arc(b, k1, v, r, 1.0)) {
                best = best.min(r * (t + u + v));
            }
        }
    }
    best
}

#[test]
fn dubins_shortest_equals_brute_force_minimum() {
    let mut rng = SplitMix64::new(3);
    for _ in 0..300 {
        let r = rng.uniform(0.3, 2.3);
        let start = random_pose(&mut rng, 2.0);
        let goal = random_pose(&mut rng, 2.0);
        let solver = dubins_shortest(start, goal, r).unwrap().length();
        let brute = brute_force(start, goal, r);
        assert!(
            (solver - brute).abs() < 1e-6,
            "solver {solver} vs brute force {brute} for {start:?} -> {goal:?}, r {r}"
        );
    }
}

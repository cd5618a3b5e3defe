//! TOPP-RA against a brute-force dynamic programme on small cases, with sprocket constraints
//! written here from the ideal-drive closed form (docs/model.md), independent of the profiler.

use trackplan::profile::topp::{duration, solve, HalfPlane, ToppProblem};

/// Ideal drive: `w_l = v (1 - kappa d / 2) / r`, `w_r = v (1 + kappa d / 2) / r`.
fn ideal_gains(kappa: f64) -> [f64; 2] {
    let (d, r) = (0.5, 0.05);
    [(1.0 - 0.5 * kappa * d) / r, (1.0 + 0.5 * kappa * d) / r]
}

/// `|dw_j/dt| = |g_j a + (dg_j/ds) u| <= acc` at both ends of every interval and
/// `|g_j| v <= w_max` at every point, for a curvature profile sampled on `s`.
fn sprocket_problem(s: &[f64], kappa: &[f64], w_max: f64, acc: f64) -> ToppProblem {
    let n = s.len();
    let g: Vec<[f64; 2]> = kappa.iter().map(|&k| ideal_gains(k)).collect();
    let mut u_max: Vec<f64> = g
        .iter()
        .map(|g| (w_max / g[0].abs().max(g[1].abs())).powi(2))
        .collect();
    u_max[0] = 0.0;
    u_max[n - 1] = 0.0;
    let mut problem = ToppProblem::new(u_max);
    for i in 0..n - 1 {
        let ds = s[i + 1] - s[i];
        let mut planes = Vec::new();
        for (&g0, &g1) in g[i].iter().zip(&g[i + 1]) {
            let slope = (g1 - g0) / ds;
            // a = (u' - u) / (2 ds)
            for (p, q) in [
                (-g0 / (2.0 * ds) + slope, g0 / (2.0 * ds)),
                (-g1 / (2.0 * ds), g1 / (2.0 * ds) + slope),
            ] {
                planes.push(HalfPlane { p, q, c: acc });
                planes.push(HalfPlane {
                    p: -p,
                    q: -q,
                    c: acc,
                });
            }
        }
        problem.push_interval(&planes);
    }
    problem
}

fn feasible(planes: &[HalfPlane], u0: f64, u1: f64) -> bool {
    planes
        .iter()
        .all(|h| h.p * u0 + h.q * u1 <= h.c * (1.0 + 1e-9) + 1e-12)
}

/// Minimum time over `levels` squared-speed values per point (each point's own range), by
/// dynamic programming over every feasible transition.
fn brute_force(problem: &ToppProblem, ds: &[f64], levels: usize) -> f64 {
    let n = problem.u_max.len();
    let grid = |i: usize| -> Vec<f64> {
        if problem.u_max[i] <= 0.0 {
            vec![0.0]
        } else {
            (0..=levels)
                .map(|k| problem.u_max[i] * k as f64 / levels as f64)
                .collect()
        }
    };
    let mut values = grid(0);
    let mut best: Vec<f64> = vec![0.0; values.len()];
    for (i, &d) in ds.iter().enumerate().take(n - 1) {
        let planes = problem.interval(i);
        let next = grid(i + 1);
        let mut next_best = vec![f64::INFINITY; next.len()];
        for (a, &u0) in values.iter().enumerate() {
            if !best[a].is_finite() {
                continue;
            }
            for (b, &u1) in next.iter().enumerate() {
                let v = u0.sqrt() + u1.sqrt();
                if v > 0.0 && feasible(planes, u0, u1) {
                    let t = best[a] + 2.0 * d / v;
                    if t < next_best[b] {
                        next_best[b] = t;
                    }
                }
            }
        }
        values = next;
        best = next_best;
    }
    best[0]
}

/// Line, a curvature ramp of `ramp` m up to `kappa`, and the arc.
fn line_ramp_arc(n: usize, length: f64, ramp: f64, kappa: f64) -> (Vec<f64>, Vec<f64>) {
    let s: Vec<f64> = (0..=n).map(|i| length * i as f64 / n as f64).collect();
    let mid = 0.5 * length;
    let k = s
        .iter()
        .map(|&x| kappa * ((x - (mid - 0.5 * ramp)) / ramp).clamp(0.0, 1.0))
        .collect();
    (s, k)
}

fn check(n: usize, length: f64, ramp: f64, kappa: f64) {
    let (s, k) = line_ramp_arc(n, length, ramp, kappa);
    let problem = sprocket_problem(&s, &k, 18.0, 9.0);
    let ds: Vec<f64> = s.windows(2).map(|w| w[1] - w[0]).collect();
    let u = solve(&problem);
    for i in 0..problem.intervals() {
        assert!(
            feasible(problem.interval(i), u[i], u[i + 1]),
            "interval {i} violated"
        );
        assert!(u[i] <= problem.u_max[i] * (1.0 + 1e-9) + 1e-15);
    }
    let t_topp = duration(&ds, &u);
    let t_dp = brute_force(&problem, &ds, 400);
    // The DP searches a subset of TOPP-RA's continuous feasible set: never faster, and
    // close on a fine grid.
    assert!(t_dp >= t_topp * (1.0 - 1e-9), "dp {t_dp} < topp {t_topp}");
    assert!(t_dp <= t_topp * 1.03, "dp {t_dp} vs topp {t_topp}");
}

#[test]
fn toppra_is_no_slower_than_brute_force_on_a_line_to_arc_step() {
    check(24, 2.4, 0.2, 2.0);
}

#[test]
fn toppra_is_no_slower_than_brute_force_on_a_gentle_arc() {
    check(20, 3.0, 1.0, 0.5);
}

#[test]
fn toppra_is_no_slower_than_brute_force_on_a_reverse_curvature_ramp() {
    check(16, 1.6, 0.4, -1.5);
}

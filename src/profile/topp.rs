//! Time-optimal path parameterisation by reachability analysis (TOPP-RA; Pham & Pham, 2018),
//! on a grid along the path, for constraints linear in `u = v²`.
//!
//! On grid points `s_0 < ... < s_N` the squared speed `u_i = v_i²` is the unknown; between two
//! points the path acceleration `a_i = (u_{i+1} - u_i) / (2 Δs_i)` is constant, so `u` is
//! linear in `s` and `Δt_i = 2 Δs_i / (v_i + v_{i+1})`. Every constraint of an interval is a
//! half-plane `p u_i + q u_{i+1} <= c` (sprocket accelerations are linear in `(u, a)`, see
//! `timing.rs`), and every point has a box `0 <= u_i <= u_max_i` (speed limits).
//!
//! 1. Backward pass: the controllable sets `K_i`, the `u_i` from which rest at the end is
//!    reachable, are intervals; `K_N = {0}` and `K_i` is the projection onto `u_i` of the
//!    interval's half-planes intersected with `u_{i+1} in K_{i+1}`, computed exactly by
//!    Fourier–Motzkin elimination of `u_{i+1}`.
//! 2. Forward pass: from `u_0 = 0` (or the start's `u_0` when the path begins in motion, which
//!    must lie in `K_0`), take the largest `u_{i+1} in K_{i+1}` the interval allows.
//!
//! The greedy forward pass over controllable sets is time-optimal for the discretised problem
//! (tested against a brute-force dynamic programme in `tests/profile_topp.rs`). `u = 0` is
//! always controllable, so a feasible answer always exists.
//!
//! **Advanced API**: the solver [`crate::Profiler`] runs, public for the tests that check it
//! against closed forms.

/// One half-plane `p u_i + q u_{i+1} <= c` of an interval (units of `u`: m²/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// Coefficient of `u_i`.
    pub p: f64,
    /// Coefficient of `u_{i+1}`.
    pub q: f64,
    /// Right-hand side.
    pub c: f64,
}

/// The discretised problem: `N + 1` points and `N` intervals, the half-planes of all intervals
/// stored back to back (no allocation per interval).
#[derive(Debug, Clone, Default)]
pub struct ToppProblem {
    /// Upper bound on `u_i = v_i²` at every grid point (m²/s²).
    pub u_max: Vec<f64>,
    planes: Vec<HalfPlane>,
    /// End of each interval's planes in `planes`.
    ends: Vec<usize>,
}

impl ToppProblem {
    /// A problem over grid points with these squared-speed bounds and no intervals yet.
    pub fn new(u_max: Vec<f64>) -> Self {
        let n = u_max.len();
        Self {
            u_max,
            planes: Vec::with_capacity(8 * n),
            ends: Vec::with_capacity(n),
        }
    }

    /// Appends the next interval's half-planes (at most 15 are used).
    pub fn push_interval(&mut self, planes: &[HalfPlane]) {
        self.planes.extend_from_slice(planes);
        self.ends.push(self.planes.len());
    }

    /// The half-planes of interval `i`.
    pub fn interval(&self, i: usize) -> &[HalfPlane] {
        let start = if i == 0 { 0 } else { self.ends[i - 1] };
        &self.planes[start..self.ends[i]]
    }

    /// Number of intervals pushed.
    pub fn intervals(&self) -> usize {
        self.ends.len()
    }
}

/// Relative slack of the forward pass's feasibility test, for round-off; the backward pass is
/// exact, so this only absorbs the last few ulps.
const SLACK: f64 = 1e-9;

/// Largest `u'` in `[lo, hi]` with every half-plane satisfied at `u_i = u`, or `None`.
fn best_next(planes: &[HalfPlane], u: f64, lo: f64, hi: f64) -> Option<f64> {
    let (mut low, mut high) = (lo, hi);
    for h in planes {
        let rhs = h.c - h.p * u;
        if h.q > 0.0 {
            high = high.min(rhs / h.q);
        } else if h.q < 0.0 {
            low = low.max(rhs / h.q);
        } else if rhs < -SLACK * (1.0 + h.c.abs()) {
            return None;
        }
    }
    (low <= high + SLACK * (1.0 + high.abs())).then_some(high.max(low).min(hi))
}

/// The interval of `u_i` in `[0, u_max]` from which some `u_{i+1}` in `[lo, hi]` satisfies
/// every half-plane (Fourier–Motzkin elimination of `u_{i+1}`).
fn controllable(planes: &[HalfPlane], u_max: f64, lo: f64, hi: f64) -> (f64, f64) {
    // Bounds on u' as lines in u: u' <= (c - p u) / q for q > 0, u' >= ... for q < 0,
    // plus u' <= hi and u' >= lo. Each (lower, upper) pair gives lower(u) <= upper(u).
    let mut uppers: [(f64, f64); 16] = [(0.0, 0.0); 16]; // (slope, intercept)
    let mut lowers: [(f64, f64); 16] = [(0.0, 0.0); 16];
    let (mut nu, mut nl) = (1, 1);
    uppers[0] = (0.0, hi);
    lowers[0] = (0.0, lo);
    let (mut u_lo, mut u_hi) = (0.0_f64, u_max);
    for h in planes {
        if h.q > 0.0 && nu < uppers.len() {
            uppers[nu] = (-h.p / h.q, h.c / h.q);
            nu += 1;
        } else if h.q < 0.0 && nl < lowers.len() {
            lowers[nl] = (-h.p / h.q, h.c / h.q);
            nl += 1;
        } else if h.q == 0.0 {
            // p u <= c directly.
            restrict(&mut u_lo, &mut u_hi, h.p, h.c);
        }
    }
    for &(ls, li) in &lowers[..nl] {
        for &(us, ui) in &uppers[..nu] {
            // ls u + li <= us u + ui  <=>  (ls - us) u <= ui - li.
            restrict(&mut u_lo, &mut u_hi, ls - us, ui - li);
        }
    }
    (u_lo, u_hi)
}

/// Intersects `[lo, hi]` with `{u : a u <= b}`.
fn restrict(lo: &mut f64, hi: &mut f64, a: f64, b: f64) {
    if a > 0.0 {
        *hi = hi.min(b / a);
    } else if a < 0.0 {
        *lo = lo.max(b / a);
    } else if b < 0.0 {
        *hi = -1.0; // infeasible; 0 is always controllable so this does not happen
    }
}

/// Solves the problem: `u_i` at every grid point, rest (`u = 0`) at both ends.
pub fn solve(problem: &ToppProblem) -> Vec<f64> {
    solve_from(problem, 0.0).unwrap_or_else(|| vec![0.0; problem.u_max.len()])
}

/// Solves the problem from the squared speed `u0` (m²/s²) at the first point to rest at the
/// last: `None` when rest at the end is not reachable from `u0` (`u0` is outside the first
/// controllable set, e.g. the path is shorter than the stopping distance), or when `u0`
/// exceeds the first point's bound.
pub fn solve_from(problem: &ToppProblem, u0: f64) -> Option<Vec<f64>> {
    let n = problem.u_max.len();
    if n == 0 {
        return Some(Vec::new());
    }
    // Backward pass: controllable sets.
    let mut sets = vec![(0.0, 0.0); n];
    for i in (0..n - 1).rev() {
        let (lo, hi) = sets[i + 1];
        let (a, b) = controllable(problem.interval(i), problem.u_max[i].max(0.0), lo, hi);
        sets[i] = if b >= a { (a.max(0.0), b) } else { (0.0, 0.0) };
    }
    if u0 > sets[0].1 * (1.0 + SLACK) + SLACK {
        return None;
    }
    // Forward pass: greedy largest reachable.
    let mut u = vec![0.0; n];
    u[0] = u0.max(0.0);
    for i in 0..n - 1 {
        let (lo, hi) = sets[i + 1];
        u[i + 1] = best_next(problem.interval(i), u[i], lo, hi)
            .unwrap_or(lo)
            .clamp(0.0, hi.max(0.0));
    }
    Some(u)
}

/// Travel time (s) over grid spacing `ds` (m) for squared speeds `u` (m²/s²): the sum of
/// `2 Δs / (v_i + v_{i+1})`; infinite if an interval has both ends at rest.
pub fn duration(ds: &[f64], u: &[f64]) -> f64 {
    ds.iter()
        .zip(u.windows(2))
        .map(|(d, w)| 2.0 * d / (w[0].max(0.0).sqrt() + w[1].max(0.0).sqrt()))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Straight line, acceleration limit `a` only: `|a_i| <= A` is `|u' - u| <= 2 A ds`.
    fn straight(n: usize, ds: f64, accel: f64, u_max: f64) -> ToppProblem {
        let c = 2.0 * accel * ds;
        let mut p = ToppProblem::new(vec![u_max; n + 1]);
        for _ in 0..n {
            p.push_interval(&[
                HalfPlane { p: -1.0, q: 1.0, c },
                HalfPlane { p: 1.0, q: -1.0, c },
            ]);
        }
        p
    }

    #[test]
    fn triangle_profile_matches_bang_bang() {
        // 2 m at 0.5 m/s², no speed limit: t = 2 sqrt(L / a) = 4 s, exactly (u is linear in s).
        let p = straight(200, 0.01, 0.5, 1e9);
        let u = solve(&p);
        let t = duration(&[0.01; 200], &u);
        assert!((t - 4.0).abs() < 1e-9, "{t}");
    }

    #[test]
    fn moving_start_brakes_like_the_closed_form() {
        // From 1 m/s at 0.5 m/s² the stopping distance is v² / 2a = 1 m, taking v / a = 2 s.
        let p = straight(100, 0.01, 0.5, 1.0);
        let u = solve_from(&p, 1.0).expect("exactly the stopping distance");
        assert_eq!(u[0], 1.0);
        let t = duration(&[0.01; 100], &u);
        assert!((t - 2.0).abs() < 1e-6, "{t}");
        // A hair faster cannot stop within the metre.
        assert!(solve_from(&p, 1.01).is_none());
        // On 2 m it brakes as late as it may: 1 m at speed then 1 m braking, 1 + 2 = 3 s.
        let p = straight(200, 0.01, 0.5, 1.0);
        let t = duration(&[0.01; 200], &solve_from(&p, 1.0).unwrap());
        assert!((t - 3.0).abs() < 1e-6, "{t}");
    }

    #[test]
    fn trapezoid_profile_matches_bang_bang() {
        // 2 m at 0.5 m/s², top speed 0.5 m/s: t = L / v + v / a = 4 + 1 = 5 s.
        let p = straight(200, 0.01, 0.5, 0.25);
        let u = solve(&p);
        let t = duration(&[0.01; 200], &u);
        assert!((t - 5.0).abs() < 1e-9, "{t}");
    }
}

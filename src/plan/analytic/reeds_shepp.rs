//! Reeds–Shepp paths (forward and reverse): the 48 words of Reeds & Shepp (1990),
//! "Optimal paths for a car that goes both forwards and backwards", Pacific J. Math. 145(2),
//! organised as in OMPL's `ReedsSheppStateSpace` (formulas 8.1–8.11 of the paper, with OMPL's
//! corrections of the paper's typos in 8.3/8.4 and 8.11).
//!
//! The problem is solved in the start's body frame scaled to unit radius. A handful of base
//! formulas solve one word each ("L+S+L+", "L+R-L", ...); the other words come from two
//! symmetries of the normalised goal `(x, y, phi)`:
//!
//! - timeflip `(-x, y, -phi)`: drive the same word with every direction flipped;
//! - reflect `(x, -y, -phi)`: swap Left and Right;
//! - and, for some families, "backwards": solve the goal-to-start problem and reverse the word.
//!
//! Signed normalised lengths: negative means reverse. Word families (`|` marks a cusp):
//! CSC (8 words), C|C|C, C|CC, CC|C (4 each), CC|CC and C|CC|C (4 each),
//! C|C[pi/2]SC and CSC[pi/2]|C (8 each), C|C[pi/2]SC[pi/2]|C (4): 48 in all.
//!
//! Invalid input (radius not finite and positive, or a non-finite pose) gives no path.

use super::dubins::normalized_goal;
use super::path::{AnalyticPath, Steering};
use crate::geometry::{wrap_angle, Pose2};
use std::f64::consts::{FRAC_PI_2, PI};

/// Tolerance for "non-negative" in the validity tests (normalised units), as in OMPL.
const ZERO: f64 = 10.0 * f64::EPSILON;

/// One candidate word in normalised units; `lengths[..count]` are signed arc lengths / radius.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    family: &'static str,
    steerings: [Steering; 5],
    lengths: [f64; 5],
    count: usize,
}

impl Candidate {
    fn new(family: &'static str, steerings: &[Steering], lengths: &[f64]) -> Self {
        let mut s = [Steering::Straight; 5];
        let mut l = [0.0; 5];
        s[..steerings.len()].copy_from_slice(steerings);
        l[..lengths.len()].copy_from_slice(lengths);
        Self {
            family,
            steerings: s,
            lengths: l,
            count: lengths.len(),
        }
    }

    fn total_length(&self) -> f64 {
        self.lengths[..self.count].iter().map(|l| l.abs()).sum()
    }

    fn into_path(self, radius: f64) -> AnalyticPath {
        AnalyticPath::from_normalized(
            self.family,
            &self.steerings[..self.count],
            &self.lengths[..self.count],
            radius,
        )
    }
}

fn polar(x: f64, y: f64) -> (f64, f64) {
    (x.hypot(y), y.atan2(x))
}

/// Helper of formulas 8.7 and 8.8 (`tau` and `omega` in the paper).
fn tau_omega(u: f64, v: f64, xi: f64, eta: f64, phi: f64) -> (f64, f64) {
    let delta = wrap_angle(u - v);
    let a = u.sin() - delta.sin();
    let b = u.cos() - delta.cos() - 1.0;
    let t1 = (eta * a - xi * b).atan2(xi * a + eta * b);
    let t2 = 2.0 * (delta.cos() - v.cos() - u.cos()) + 3.0;
    let tau = if t2 < 0.0 {
        wrap_angle(t1 + PI)
    } else {
        wrap_angle(t1)
    };
    let omega = wrap_angle(tau - u + v - phi);
    (tau, omega)
}

/// Formula 8.1: L+S+L+.
fn lp_sp_lp(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (u, t) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    if t >= -ZERO {
        let v = wrap_angle(phi - t);
        if v >= -ZERO {
            return Some([t, u, v]);
        }
    }
    None
}

/// Formula 8.2: L+S+R+.
fn lp_sp_rp(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (u1, t1) = polar(x + phi.sin(), y - 1.0 - phi.cos());
    let u1 = u1 * u1;
    if u1 >= 4.0 {
        let u = (u1 - 4.0).sqrt();
        let theta = 2.0f64.atan2(u);
        let t = wrap_angle(t1 + theta);
        let v = wrap_angle(t - phi);
        if t >= -ZERO && v >= -ZERO {
            return Some([t, u, v]);
        }
    }
    None
}

/// Formulas 8.3/8.4 (corrected): L+R-L, with `t >= 0`, `u <= 0`, `v` of either sign.
fn lp_rm_l(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (u1, theta) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    if u1 <= 4.0 {
        let u = -2.0 * (0.25 * u1).asin();
        let t = wrap_angle(theta + 0.5 * u + PI);
        let v = wrap_angle(phi - t + u);
        if t >= -ZERO && u <= ZERO {
            return Some([t, u, v]);
        }
    }
    None
}

/// Formula 8.7: L+R+(u) L-(u) R-.
fn lp_rup_lum_rm(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (xi, eta) = (x + phi.sin(), y - 1.0 - phi.cos());
    let rho = 0.25 * (2.0 + xi.hypot(eta));
    if rho <= 1.0 {
        let u = rho.acos();
        let (t, v) = tau_omega(u, -u, xi, eta, phi);
        if t >= -ZERO && v <= ZERO {
            return Some([t, u, v]);
        }
    }
    None
}

/// Formula 8.8: L+R-(u) L-(u) R+.
fn lp_rum_lum_rp(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (xi, eta) = (x + phi.sin(), y - 1.0 - phi.cos());
    let rho = (20.0 - xi * xi - eta * eta) / 16.0;
    if (0.0..=1.0).contains(&rho) {
        let u = -rho.acos();
        if u >= -0.5 * PI {
            let (t, v) = tau_omega(u, u, xi, eta, phi);
            if t >= -ZERO && v >= -ZERO {
                return Some([t, u, v]);
            }
        }
    }
    None
}

/// Formula 8.9: L+R-(pi/2) S- L-.
fn lp_rm_sm_lm(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (rho, theta) = polar(x - phi.sin(), y - 1.0 + phi.cos());
    if rho >= 2.0 {
        let r = (rho * rho - 4.0).sqrt();
        let u = 2.0 - r;
        let t = wrap_angle(theta + r.atan2(-2.0));
        let v = wrap_angle(phi - 0.5 * PI - t);
        if t >= -ZERO && u <= ZERO && v <= ZERO {
            return Some([t, u, v]);
        }
    }
    None
}

/// Formula 8.10: L+R-(pi/2) S- R-.
fn lp_rm_sm_rm(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (xi, eta) = (x + phi.sin(), y - 1.0 - phi.cos());
    let (rho, theta) = polar(-eta, xi);
    if rho >= 2.0 {
        let t = theta;
        let u = 2.0 - rho;
        let v = wrap_angle(t + 0.5 * PI - phi);
        if t >= -ZERO && u <= ZERO && v <= ZERO {
            return Some([t, u, v]);
        }
    }
    None
}

/// Formula 8.11 (corrected): L+R-(pi/2) S- L-(pi/2) R+.
fn lp_rm_s_lm_rp(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (xi, eta) = (x + phi.sin(), y - 1.0 - phi.cos());
    let (rho, _) = polar(xi, eta);
    if rho >= 2.0 {
        let u = 4.0 - (rho * rho - 4.0).sqrt();
        if u <= ZERO {
            let t = wrap_angle(((4.0 - u) * xi - 2.0 * eta).atan2(-2.0 * xi + (u - 4.0) * eta));
            let v = wrap_angle(t - phi);
            if t >= -ZERO && v >= -ZERO {
                return Some([t, u, v]);
            }
        }
    }
    None
}

use Steering::{Left as L, Right as R, Straight as S};

/// A base formula: normalised goal `(x, y, phi)` to unsigned-convention lengths `(t, u, v)`.
type Formula = fn(f64, f64, f64) -> Option<[f64; 3]>;

/// Calls `emit` with every valid candidate for the normalised goal `(x, y, phi)`.
fn for_each_candidate(x: f64, y: f64, phi: f64, mut emit: impl FnMut(Candidate)) {
    // The four symmetric variants: (goal transform, flip directions, mirror steering).
    let variants = |x: f64, y: f64, phi: f64| {
        [
            ((x, y, phi), false, false),
            ((-x, y, -phi), true, false),
            ((x, -y, -phi), false, true),
            ((-x, -y, phi), true, true),
        ]
    };
    let steer = |s: &[Steering], mirror: bool| -> [Steering; 5] {
        let mut out = [S; 5];
        for (o, &st) in out.iter_mut().zip(s) {
            *o = if mirror { st.mirrored() } else { st };
        }
        out
    };
    let sign = |flip: bool| if flip { -1.0 } else { 1.0 };
    let mut push = |family: &'static str, s: [Steering; 5], lengths: &[f64]| {
        emit(Candidate::new(family, &s[..lengths.len()], lengths));
    };

    // CSC: 8 words.
    let csc: [(Formula, [Steering; 3]); 2] = [(lp_sp_lp, [L, S, L]), (lp_sp_rp, [L, S, R])];
    for (formula, word) in csc {
        for ((gx, gy, gphi), flip, mirror) in variants(x, y, phi) {
            if let Some([t, u, v]) = formula(gx, gy, gphi) {
                let k = sign(flip);
                push("CSC", steer(&word, mirror), &[k * t, k * u, k * v]);
            }
        }
    }

    // CCC: C|C|C, C|CC, and (backwards) CC|C: 12 words.
    let (xb, yb) = (x * phi.cos() + y * phi.sin(), x * phi.sin() - y * phi.cos());
    for ((gx, gy, gphi), flip, mirror) in variants(x, y, phi) {
        if let Some([t, u, v]) = lp_rm_l(gx, gy, gphi) {
            let k = sign(flip);
            let family = if v >= 0.0 { "C|C|C" } else { "C|CC" };
            push(family, steer(&[L, R, L], mirror), &[k * t, k * u, k * v]);
        }
    }
    for ((gx, gy, gphi), flip, mirror) in variants(xb, yb, phi) {
        if let Some([t, u, v]) = lp_rm_l(gx, gy, gphi) {
            let k = sign(flip);
            let family = if v >= 0.0 { "C|C|C" } else { "CC|C" };
            push(family, steer(&[L, R, L], mirror), &[k * v, k * u, k * t]);
        }
    }

    // CCCC: CC|CC and C|CC|C, 8 words.
    for ((gx, gy, gphi), flip, mirror) in variants(x, y, phi) {
        let k = sign(flip);
        if let Some([t, u, v]) = lp_rup_lum_rm(gx, gy, gphi) {
            push(
                "CC|CC",
                steer(&[L, R, L, R], mirror),
                &[k * t, k * u, -k * u, k * v],
            );
        }
        if let Some([t, u, v]) = lp_rum_lum_rp(gx, gy, gphi) {
            push(
                "C|CC|C",
                steer(&[L, R, L, R], mirror),
                &[k * t, k * u, k * u, k * v],
            );
        }
    }

    // CCSC: C|C[pi/2]SC and, backwards, CSC[pi/2]|C, 16 words.
    for ((gx, gy, gphi), flip, mirror) in variants(x, y, phi) {
        let k = sign(flip);
        if let Some([t, u, v]) = lp_rm_sm_lm(gx, gy, gphi) {
            let lengths = [k * t, -k * FRAC_PI_2, k * u, k * v];
            push("C|C[pi/2]SC", steer(&[L, R, S, L], mirror), &lengths);
        }
        if let Some([t, u, v]) = lp_rm_sm_rm(gx, gy, gphi) {
            let lengths = [k * t, -k * FRAC_PI_2, k * u, k * v];
            push("C|C[pi/2]SC", steer(&[L, R, S, R], mirror), &lengths);
        }
    }
    for ((gx, gy, gphi), flip, mirror) in variants(xb, yb, phi) {
        let k = sign(flip);
        if let Some([t, u, v]) = lp_rm_sm_lm(gx, gy, gphi) {
            let lengths = [k * v, k * u, -k * FRAC_PI_2, k * t];
            push("CSC[pi/2]|C", steer(&[L, S, R, L], mirror), &lengths);
        }
        if let Some([t, u, v]) = lp_rm_sm_rm(gx, gy, gphi) {
            let lengths = [k * v, k * u, -k * FRAC_PI_2, k * t];
            push("CSC[pi/2]|C", steer(&[R, S, R, L], mirror), &lengths);
        }
    }

    // CCSCC: C|C[pi/2]SC[pi/2]|C, 4 words.
    for ((gx, gy, gphi), flip, mirror) in variants(x, y, phi) {
        let k = sign(flip);
        if let Some([t, u, v]) = lp_rm_s_lm_rp(gx, gy, gphi) {
            let lengths = [k * t, -k * FRAC_PI_2, k * u, -k * FRAC_PI_2, k * v];
            push(
                "C|C[pi/2]SC[pi/2]|C",
                steer(&[L, R, S, L, R], mirror),
                &lengths,
            );
        }
    }
}

/// Every valid Reeds–Shepp candidate from `start` to `goal` on circles of `radius` metres,
/// sorted by length (shortest first). Empty for invalid input. Different words may give the
/// same geometric path (e.g. when a segment has zero length); all are kept.
pub fn reeds_shepp_all(start: Pose2, goal: Pose2, radius: f64) -> Vec<AnalyticPath> {
    let Some((x, y, phi)) = normalized_goal(start, goal, radius) else {
        return Vec::new();
    };
    let mut candidates = Vec::with_capacity(48);
    for_each_candidate(x, y, phi, |c| candidates.push(c.into_path(radius)));
    candidates.sort_by(|a, b| a.length().total_cmp(&b.length()));
    candidates
}

/// The shortest Reeds–Shepp path from `start` to `goal` with turning `radius` metres, or
/// `None` for invalid input (radius not finite and positive, or a non-finite pose).
/// Allocation-free.
pub fn reeds_shepp_shortest(start: Pose2, goal: Pose2, radius: f64) -> Option<AnalyticPath> {
    let (x, y, phi) = normalized_goal(start, goal, radius)?;
    shortest_candidate(x, y, phi).map(|c| c.into_path(radius))
}

fn shortest_candidate(x: f64, y: f64, phi: f64) -> Option<Candidate> {
    let mut best: Option<Candidate> = None;
    for_each_candidate(x, y, phi, |c| {
        let better = match &best {
            None => true,
            Some(b) => b.total_length() > c.total_length(),
        };
        if better {
            best = Some(c);
        }
    });
    best
}

/// Length (in radii) of the shortest Reeds–Shepp path to the normalised goal `(x, y, phi)`.
pub(crate) fn shortest_normalized_length(x: f64, y: f64, phi: f64) -> f64 {
    shortest_candidate(x, y, phi).map_or(f64::INFINITY, |c| c.total_length())
}

//! What the physics explains: the load centre, the friction coefficient and the track contact
//! length with which the loaded MWD model ([`LoadedMwd`]) reproduces the logs' twists.
//!
//! Levenberg-Marquardt on `(ln mu, c_x, c_y, b)` over at most [`MAX_SAMPLES`] observations spread
//! evenly through the logs, with Huber weights recomputed each round and a forward-difference
//! Jacobian (four physics solves per sample and round). Yaw-rate residuals are scaled by half
//! the gauge, so all three components are speeds at the tracks (m/s).

use super::{Estimate, Observation, TwistResiduals};
use crate::model::loaded::LoadedMwd;
use crate::model::motion::BodyMotion;
use crate::model::vehicle::Vehicle;
use nalgebra::{DMatrix, DVector, Matrix4, Vector4};
use serde::Serialize;

/// The most observations the physics fit uses: it solves the physics for each, every round.
pub const MAX_SAMPLES: usize = 400;

/// Rounds at most.
const MAX_ROUNDS: usize = 30;

/// Standard-error tolerances: friction (relative), load-centre offsets and contact length (m).
const FRICTION_TOLERANCE: f64 = 0.1;
const COM_TOLERANCE: f64 = 0.01;
const CONTACT_TOLERANCE: f64 = 0.01;

/// The physics fit's answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhysicsFit {
    /// Effective Coulomb friction coefficient `mu` (dimensionless).
    pub friction: Estimate,
    /// Centre of mass ahead of the geometric centre, body x (m).
    pub com_x: Estimate,
    /// Centre of mass left of the geometric centre, body y (m).
    pub com_y: Estimate,
    /// Track contact length `b`: first to last axle (m).
    pub contact_length: Estimate,
    /// The loaded physics' twist residuals with these values over the samples it used.
    pub residuals: TwistResiduals,
    /// The samples it used.
    pub samples: usize,
}

/// The model's twist residuals `(v_x, v_y, w_z d/2)` (m/s) for
/// `theta = (ln mu, c_x, c_y, b)`; `None` where the physics does not solve.
fn residuals(base: &Vehicle, theta: &Vector4<f64>, obs: &[&Observation]) -> Vec<Option<[f64; 3]>> {
    let vehicle = Vehicle {
        friction: theta[0].exp(),
        contact_length: theta[3],
        ..base.clone()
    };
    let physics = LoadedMwd::new(&vehicle, theta[1], theta[2]);
    let half = 0.5 * base.gauge;
    let mut guess: Option<BodyMotion> = None;
    obs.iter()
        .map(|o| {
            let m = physics.solve(o.sprockets, guess)?;
            guess = Some(m);
            let (vx, vy) = physics.centre_velocity(m);
            Some([
                vx - o.twist.forward_speed,
                vy - o.twist.lateral_speed,
                half * (m.yaw_rate - o.twist.yaw_rate),
            ])
        })
        .collect()
}

/// Huber weights (1.345 robust standard deviations) of the residual vectors.
fn weights(r: &[Option<[f64; 3]>]) -> Vec<f64> {
    let mut norms: Vec<f64> = r
        .iter()
        .flatten()
        .map(|v| v.iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect();
    if norms.is_empty() {
        return vec![0.0; r.len()];
    }
    let mid = norms.len() / 2;
    let scale = 1.4826 * *norms.select_nth_unstable_by(mid, f64::total_cmp).1;
    r.iter()
        .map(|v| match v {
            None => 0.0,
            Some(v) => {
                let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                if scale == 0.0 || n <= 1.345 * scale {
                    1.0
                } else {
                    1.345 * scale / n
                }
            }
        })
        .collect()
}

fn cost(r: &[Option<[f64; 3]>], w: &[f64]) -> f64 {
    r.iter()
        .zip(w)
        .map(|(v, w)| v.map_or(0.0, |v| w * v.iter().map(|x| x * x).sum::<f64>()))
        .sum()
}

/// Fits the friction, the load centre and the contact length of `base` to `obs`; `None` when the physics does
/// not solve for most samples or the fit does not settle.
pub(super) fn explain(base: &Vehicle, obs: &[Observation], correlation: f64) -> Option<PhysicsFit> {
    let stride = obs.len().div_ceil(MAX_SAMPLES).max(1);
    let used: Vec<&Observation> = obs.iter().step_by(stride).collect();
    // Samples `stride` apart share fewer rows than neighbours do.
    let correlation = (correlation / stride as f64).max(1.0);
    let n = used.len();
    let limits = [
        (0.01f64.ln(), 10f64.ln()),
        (-0.5 * base.contact_length, 0.5 * base.contact_length),
        (-0.5 * base.gauge, 0.5 * base.gauge),
        (0.1 * base.contact_length, base.footprint_length),
    ];
    let clamp = |t: Vector4<f64>| Vector4::from_fn(|i, _| t[i].clamp(limits[i].0, limits[i].1));
    let mut theta = Vector4::new(base.friction.ln(), 0.0, 0.0, base.contact_length);
    let mut r = residuals(base, &theta, &used);
    let mut w = weights(&r);
    let mut lambda = 1e-3;
    let steps = [1e-4; 4];
    let mut normal = Matrix4::zeros();
    for _ in 0..MAX_ROUNDS {
        // Forward-difference Jacobian, rows per sample and component.
        let columns: Vec<Vec<Option<[f64; 3]>>> = (0..4)
            .map(|k| {
                let mut t = theta;
                t[k] += steps[k];
                residuals(base, &t, &used)
            })
            .collect();
        let mut j = DMatrix::zeros(3 * n, 4);
        let mut rv = DVector::zeros(3 * n);
        let mut wv = DVector::zeros(3 * n);
        for i in 0..n {
            let Some(ri) = r[i] else { continue };
            for c in 0..3 {
                rv[3 * i + c] = ri[c];
                wv[3 * i + c] = w[i];
                for (k, col) in columns.iter().enumerate() {
                    let moved = col[i].map_or(ri[c], |v| v[c]);
                    j[(3 * i + c, k)] = (moved - ri[c]) / steps[k];
                }
            }
        }
        let jw = DMatrix::from_fn(3 * n, 4, |i, k| j[(i, k)] * wv[i]);
        let jtj = jw.transpose() * &j;
        normal = Matrix4::from_fn(|a, b| jtj[(a, b)]);
        let gradient = j.transpose() * rv.component_mul(&wv);
        let g = Vector4::from_fn(|i, _| gradient[i]);
        let before = cost(&r, &w);
        let mut improved = false;
        for _ in 0..10 {
            let damped = normal + Matrix4::from_diagonal(&normal.diagonal()) * lambda;
            let Some(step) = damped.lu().solve(&(-g)) else {
                lambda *= 10.0;
                continue;
            };
            let trial = clamp(theta + step);
            let tr = residuals(base, &trial, &used);
            if cost(&tr, &w) < before {
                let change = (trial - theta).amax();
                theta = trial;
                r = tr;
                lambda = (lambda * 0.3).max(1e-9);
                improved = change > 1e-7;
                break;
            }
            lambda *= 10.0;
        }
        w = weights(&r);
        if !improved {
            break;
        }
    }
    let solved = r.iter().flatten().count();
    if solved * 2 < n {
        return None;
    }
    let weight_sum: f64 = w.iter().sum::<f64>() * 3.0;
    let sigma2 = cost(&r, &w) / (weight_sum - 4.0).max(1.0);
    let covariance = normal.try_inverse()?;
    let se = |k: usize| {
        (sigma2 * covariance[(k, k)] * correlation.max(1.0))
            .max(0.0)
            .sqrt()
    };
    let friction = theta[0].exp();
    let estimate = |name, unit, value: f64, base: f64, se: f64, tolerance: f64| Estimate {
        name,
        unit,
        value: if se <= tolerance { value } else { base },
        base,
        std_error: Some(se),
        tolerance,
        identified: se <= tolerance,
    };
    let rms = |c: usize| {
        let (sum, count) = r
            .iter()
            .flatten()
            .fold((0.0, 0), |(s, k), v| (s + v[c] * v[c], k + 1));
        (sum / count.max(1) as f64).sqrt()
    };
    Some(PhysicsFit {
        friction: estimate(
            "friction",
            "",
            friction,
            base.friction,
            friction * se(0),
            FRICTION_TOLERANCE * base.friction,
        ),
        com_x: estimate("com_x", "m", theta[1], 0.0, se(1), COM_TOLERANCE),
        com_y: estimate("com_y", "m", theta[2], 0.0, se(2), COM_TOLERANCE),
        contact_length: estimate(
            "contact_length",
            "m",
            theta[3],
            base.contact_length,
            se(3),
            CONTACT_TOLERANCE,
        ),
        residuals: TwistResiduals {
            forward_speed: rms(0),
            lateral_speed: rms(1),
            yaw_rate: rms(2) / (0.5 * base.gauge),
        },
        samples: n,
    })
}

//! The `Physics` turning model: a dense table of MWD solutions, interpolated.
//!
//! Commands are stored in polar form, `(w_l, w_r) = rho (cos theta, sin theta)`, holding the
//! twist per unit `rho`. Without mass the MWD equations are homogeneous (the twist scales with
//! `rho` at fixed `theta`), so the table needs many `theta` nodes but few `rho` nodes, and
//! the stored values stay finite for straight motion and pivots. Nodes sit exactly on the
//! straight (`theta = pi/4, -3pi/4`) and pivot (`3pi/4, -pi/4`) rays, where the physics is
//! exactly symmetric. Forward is bilinear interpolation; inverse is Newton's method on it.

use super::kind::{check_limit, ModelError};
use super::motion::{BodyMotion, SprocketSpeeds};
use super::physics::MwdSolver;
use super::vehicle::Vehicle;
use std::f64::consts::PI;

/// Heading nodes over the full circle (a multiple of 8 so the special rays are nodes).
pub(crate) const THETA_NODES: usize = 720;
/// Magnitude nodes from 0 to `sqrt(2) * max_sprocket_speed`.
pub(crate) const RHO_NODES: usize = 17;

/// The interpolated MWD model.
#[derive(Debug, Clone)]
pub struct PhysicsTable {
    gauge: f64,
    sprocket_radius: f64,
    max_sprocket_speed: f64,
    /// Curvature with one track stopped (1/m), the smallest over speeds: the tightest
    /// same-direction arc at any speed.
    max_curvature: f64,
    rho_max: f64,
    /// `[theta][rho] -> (v_x, v_y, w_z) / rho`.
    values: Vec<[f64; 3]>,
}

impl PhysicsTable {
    /// Solves `THETA_NODES x RHO_NODES` steady turns for `vehicle` (tens of milliseconds).
    pub fn new(vehicle: &Vehicle) -> Result<Self, ModelError> {
        let solver = MwdSolver::new(vehicle);
        let limit = vehicle.max_sprocket_speed;
        let rho_max = std::f64::consts::SQRT_2 * limit;
        let mut values = Vec::with_capacity(THETA_NODES * RHO_NODES);
        for i in 0..THETA_NODES {
            let theta = theta_of(i);
            for j in 0..RHO_NODES {
                // rho = 0 is the massless limit; a tiny magnitude stands in for it.
                let rho = (rho_max * j as f64 / (RHO_NODES - 1) as f64).max(1e-6 * limit);
                let s = SprocketSpeeds::new(rho * theta.cos(), rho * theta.sin());
                let (m, _) = solver.solve_motion(s)?;
                values.push([
                    m.forward_speed / rho,
                    m.lateral_speed / rho,
                    m.yaw_rate / rho,
                ]);
            }
        }
        let mut table = Self {
            gauge: vehicle.gauge,
            sprocket_radius: vehicle.sprocket_radius,
            max_sprocket_speed: limit,
            max_curvature: 0.0,
            rho_max,
            values,
        };
        // Tightest same-direction arc: one track stopped. Its curvature changes a little with
        // speed (centrifugal slip); the smallest over all speeds is reachable at every speed.
        table.max_curvature = (1..=64)
            .map(|i| {
                let w = limit * i as f64 / 64.0;
                table
                    .forward(SprocketSpeeds::new(0.0, w))
                    .map(|m| m.curvature())
            })
            .try_fold(f64::INFINITY, |acc, c| c.map(|c| acc.min(c)))?;
        Ok(table)
    }

    /// The vehicle's sprocket limit (rad/s).
    pub fn max_sprocket_speed(&self) -> f64 {
        self.max_sprocket_speed
    }

    /// Interpolated body motion for `s`.
    pub fn forward(&self, s: SprocketSpeeds) -> Result<BodyMotion, ModelError> {
        check_limit(s, self.max_sprocket_speed)?;
        let rho = s.left.hypot(s.right);
        if rho == 0.0 {
            return Ok(BodyMotion::default());
        }
        let theta = s.right.atan2(s.left);
        let t = (theta + PI) / (2.0 * PI) * THETA_NODES as f64;
        let i0 = (t.floor() as usize) % THETA_NODES;
        let i1 = (i0 + 1) % THETA_NODES;
        let ft = t - t.floor();
        let r = (rho / self.rho_max * (RHO_NODES - 1) as f64).min((RHO_NODES - 1) as f64);
        let j0 = (r.floor() as usize).min(RHO_NODES - 2);
        let fr = r - j0 as f64;
        let at = |i: usize, j: usize| &self.values[i * RHO_NODES + j];
        let mut out = [0.0; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let a = at(i0, j0)[c] * (1.0 - fr) + at(i0, j0 + 1)[c] * fr;
            let b = at(i1, j0)[c] * (1.0 - fr) + at(i1, j0 + 1)[c] * fr;
            *o = rho * (a * (1.0 - ft) + b * ft);
        }
        Ok(BodyMotion {
            forward_speed: out[0],
            lateral_speed: out[1],
            yaw_rate: out[2],
        })
    }

    /// Sprockets for curvature `kappa` (1/m) at forward speed `speed` (m/s): Newton's method
    /// on `(v_x - speed, w_z - kappa speed)` started from the ideal-drive answer.
    pub fn inverse(&self, curvature: f64, speed: f64) -> Result<SprocketSpeeds, ModelError> {
        if speed == 0.0 {
            return Ok(SprocketSpeeds::default());
        }
        let target = [speed, curvature * speed];
        // Ideal drive, with the yaw rate slowed by the pivot gain, as the first guess.
        let gain = self.pivot_gain(1.0) * self.gauge / (2.0 * self.sprocket_radius);
        let half = 0.5 * curvature * self.gauge / gain.clamp(0.05, 1.0);
        let w = speed / self.sprocket_radius;
        let guess = SprocketSpeeds::new(w * (1.0 - half), w * (1.0 + half));
        self.newton(target, |m| [m.forward_speed, m.yaw_rate], guess)
    }

    /// Counter-rotating sprockets `(-w, w)` for a pivot at `yaw_rate` (rad/s).
    pub fn pivot(&self, yaw_rate: f64) -> Result<SprocketSpeeds, ModelError> {
        if yaw_rate == 0.0 {
            return Ok(SprocketSpeeds::default());
        }
        // On the pivot ray w_z is rho times a slowly varying gain: a 1D fixed point.
        let mut w = yaw_rate.abs() / self.pivot_gain(1.0);
        for _ in 0..50 {
            let next = yaw_rate.abs() / self.pivot_gain(w);
            if (next - w).abs() <= 1e-13 * next {
                w = next;
                break;
            }
            w = next;
        }
        let w = w * yaw_rate.signum();
        check_limit(SprocketSpeeds::new(-w, w), self.max_sprocket_speed)
    }

    /// `w_z / w` on the pivot ray at right sprocket speed `w` (rad/s per rad/s).
    fn pivot_gain(&self, w: f64) -> f64 {
        let w = w.min(self.max_sprocket_speed);
        self.forward(SprocketSpeeds::new(-w, w))
            .map(|m| m.yaw_rate / w)
            .unwrap_or(f64::NAN)
    }

    /// Largest same-direction arc curvature at every speed (1/m): one track stopped.
    pub fn max_curvature(&self) -> f64 {
        self.max_curvature
    }

    fn newton(
        &self,
        target: [f64; 2],
        outputs: impl Fn(&BodyMotion) -> [f64; 2],
        mut s: SprocketSpeeds,
    ) -> Result<SprocketSpeeds, ModelError> {
        let eval = |s: SprocketSpeeds| -> [f64; 2] {
            // Evaluate past the limit too, so Newton can cross it; the limit is checked last.
            let m = self.forward_unchecked(s);
            let o = outputs(&m);
            [o[0] - target[0], o[1] - target[1]]
        };
        let scale = target[0].abs() + target[1].abs();
        let mut residual = f64::INFINITY;
        for _ in 0..60 {
            let f = eval(s);
            residual = (f[0].abs() + f[1].abs()) / scale;
            if residual <= 1e-13 {
                break;
            }
            let h = 1e-7 * (1.0 + s.max_abs());
            let fl = eval(SprocketSpeeds::new(s.left + h, s.right));
            let fr = eval(SprocketSpeeds::new(s.left, s.right + h));
            let (a, b) = ((fl[0] - f[0]) / h, (fr[0] - f[0]) / h);
            let (c, d) = ((fl[1] - f[1]) / h, (fr[1] - f[1]) / h);
            let det = a * d - b * c;
            if det == 0.0 || !det.is_finite() {
                break;
            }
            s = SprocketSpeeds::new(
                s.left - (d * f[0] - b * f[1]) / det,
                s.right - (-c * f[0] + a * f[1]) / det,
            );
        }
        let f = eval(s);
        residual = residual.min((f[0].abs() + f[1].abs()) / scale);
        if residual.is_nan() || residual > 1e-9 || !s.is_finite() {
            return Err(ModelError::NoInverse {
                curvature: target[1] / target[0],
                speed: target[0],
                residual,
            });
        }
        check_limit(s, self.max_sprocket_speed)
    }

    /// Interpolation without the limit check (extrapolates along `rho` past the table).
    fn forward_unchecked(&self, s: SprocketSpeeds) -> BodyMotion {
        let clamp = self.max_sprocket_speed / s.max_abs().max(self.max_sprocket_speed);
        let inside = SprocketSpeeds::new(s.left * clamp, s.right * clamp);
        let m = self.forward(inside).unwrap_or_default();
        BodyMotion {
            forward_speed: m.forward_speed / clamp,
            lateral_speed: m.lateral_speed / clamp,
            yaw_rate: m.yaw_rate / clamp,
        }
    }
}

fn theta_of(i: usize) -> f64 {
    -PI + 2.0 * PI * i as f64 / THETA_NODES as f64
}

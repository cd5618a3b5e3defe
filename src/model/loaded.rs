//! The MWD steady turn with uneven axle loads: a centre of mass away from the geometric centre.
//!
//! `MwdSolver` carries `W / 2k` on every wheel and puts the centre of mass at
//! the geometric centre. A centre-of-mass offset `(c_x, c_y)` changes both: the moment
//! balance is about the centre of mass, so wheels sit at `(x_i - c_x, y_i - c_y)`, and the
//! loads follow the usual linear (rigid body on an elastic ground) distribution
//! `N_i = W/2k + W c_x x_i / sum x² + W c_y y_i / sum y²`, which keeps `sum N = W` and puts
//! the load centre at the centre of mass. This solver is the same three equilibrium
//! equations (docs/model.md) with per-wheel loads: `sum f_x + m v_y w_z = 0`,
//! `sum f_y - m v_x w_z = 0`, `sum (x f_y - y f_x) = 0`, friction
//! `f = -mu N s / sqrt(|s|² + eps²)` with a stick zone `eps` of 1e-6 of the fastest track
//! speed, solved by Newton's method warm-started from the previous step, else from the
//! uniform-load answer of `MwdSolver` (tested equal to `MwdSolver` without an offset). With
//! no offset it is `MwdSolver`'s answer itself.

use super::motion::{BodyMotion, SprocketSpeeds};
use super::physics::MwdSolver;
use super::vehicle::Vehicle;
use nalgebra::{Matrix3, Vector3};

/// One wheel: position relative to the centre of mass (m), side, normal load (N).
#[derive(Debug, Clone, Copy)]
struct Wheel {
    x: f64,
    y: f64,
    left: bool,
    normal: f64,
}

/// MWD steady-turn solver with per-wheel loads and a centre-of-mass offset.
#[derive(Debug, Clone)]
pub struct LoadedMwd {
    wheels: Vec<Wheel>,
    mass: f64,
    friction: f64,
    radius: f64,
    /// `mu W` (N), the residual scale.
    force_scale: f64,
    /// Centre-of-mass offset in the body frame (m).
    com: (f64, f64),
    /// The same vehicle with uniform loads: the answer without an offset, and the first
    /// guess with one.
    uniform: MwdSolver,
}

impl LoadedMwd {
    /// A solver for `vehicle` with its centre of mass at body `(com_x, com_y)` (m) from the
    /// geometric centre. Loads are clamped at zero (an offset that large tips the vehicle).
    pub fn new(vehicle: &Vehicle, com_x: f64, com_y: f64) -> Self {
        let uniform = MwdSolver::new(vehicle);
        // The same axles as the uniform-load solver's.
        let xs = uniform.wheel_positions();
        let k = xs.len();
        let half = 0.5 * vehicle.gauge;
        let sum_x2: f64 = 2.0 * xs.iter().map(|x| x * x).sum::<f64>();
        let sum_y2 = 2.0 * k as f64 * half * half;
        let w = vehicle.weight;
        let mut wheels = Vec::with_capacity(2 * k);
        for (left, y) in [(true, half), (false, -half)] {
            for &x in xs {
                let mut n = w / (2 * k) as f64 + w * com_y * y / sum_y2;
                if sum_x2 > 0.0 {
                    n += w * com_x * x / sum_x2;
                }
                wheels.push(Wheel {
                    x: x - com_x,
                    y: y - com_y,
                    left,
                    normal: n.max(0.0),
                });
            }
        }
        Self {
            wheels,
            mass: vehicle.mass(),
            friction: vehicle.friction,
            radius: vehicle.sprocket_radius,
            force_scale: vehicle.friction * vehicle.weight,
            com: (com_x, com_y),
            uniform,
        }
    }

    /// Residual and Jacobian of the equilibrium at twist `z = (v_x, v_y, w_z)`.
    fn eval(&self, z: Vector3<f64>, s: SprocketSpeeds, eps: f64) -> (Vector3<f64>, Matrix3<f64>) {
        let (vx, vy, wz) = (z[0], z[1], z[2]);
        let mut f = Vector3::new(self.mass * vy * wz, -self.mass * vx * wz, 0.0);
        let mut j = Matrix3::new(
            0.0,
            self.mass * wz,
            self.mass * vy,
            -self.mass * wz,
            0.0,
            -self.mass * vx,
            0.0,
            0.0,
            0.0,
        );
        for w in &self.wheels {
            let track = self.radius * if w.left { s.left } else { s.right };
            let sx = vx - wz * w.y - track;
            let sy = vy + wz * w.x;
            let n = (sx * sx + sy * sy + eps * eps).sqrt();
            let k = -self.friction * w.normal / n;
            let (fx, fy) = (k * sx, k * sy);
            f[0] += fx;
            f[1] += fy;
            f[2] += w.x * fy - w.y * fx;
            // d f / d s = k (I - s s^T / n²); d s / d z = [[1, 0, -y], [0, 1, x]].
            let (a, bb, c) = (
                k * (1.0 - sx * sx / (n * n)),
                -k * sx * sy / (n * n),
                k * (1.0 - sy * sy / (n * n)),
            );
            let dfx = [a, bb, -a * w.y + bb * w.x];
            let dfy = [bb, c, -bb * w.y + c * w.x];
            for col in 0..3 {
                j[(0, col)] += dfx[col];
                j[(1, col)] += dfy[col];
                j[(2, col)] += w.x * dfy[col] - w.y * dfx[col];
            }
        }
        (f, j)
    }

    /// Newton with a backtracking line search from `z`; `None` if it stalls.
    fn newton(&self, mut z: Vector3<f64>, s: SprocketSpeeds, eps: f64) -> Option<Vector3<f64>> {
        let tol = 1e-10 * self.force_scale;
        let (mut f, mut j) = self.eval(z, s, eps);
        for _ in 0..30 {
            if f.amax() <= tol {
                return Some(z);
            }
            let step = j.lu().solve(&(-f))?;
            let norm = f.norm_squared();
            let mut t = 1.0;
            loop {
                let trial = z + step * t;
                let (tf, tj) = self.eval(trial, s, eps);
                if tf.norm_squared() < norm * (1.0 - 1e-4 * t) {
                    z = trial;
                    f = tf;
                    j = tj;
                    break;
                }
                t *= 0.5;
                if t < 1e-6 {
                    return (f.amax() <= 1e3 * tol).then_some(z);
                }
            }
        }
        (f.amax() <= 1e3 * tol).then_some(z)
    }

    /// The steady twist at the centre of mass for sprocket speeds `s`. Without an offset this
    /// is `MwdSolver`'s answer; with one, Newton starts from `guess` (the previous step), else
    /// from the uniform-load answer, else a continuation in the stick zone runs. `None` only
    /// if no equilibrium is found.
    pub fn solve(&self, s: SprocketSpeeds, guess: Option<BodyMotion>) -> Option<BodyMotion> {
        let uniform = self.uniform.solve_motion(s).ok().map(|(m, _)| m);
        if self.com == (0.0, 0.0) {
            return uniform;
        }
        let speed = self.radius * s.max_abs();
        if speed == 0.0 {
            return Some(BodyMotion::default());
        }
        let eps = 1e-6 * speed;
        let to_z = |m: BodyMotion| Vector3::new(m.forward_speed, m.lateral_speed, m.yaw_rate);
        let from_z = |z: Vector3<f64>| BodyMotion {
            forward_speed: z[0],
            lateral_speed: z[1],
            yaw_rate: z[2],
        };
        for start in [guess, uniform].into_iter().flatten() {
            if let Some(z) = self.newton(to_z(start), s, eps) {
                return Some(from_z(z));
            }
        }
        self.continuation(to_z(uniform?), s, speed).map(from_z)
    }

    /// Newton on a stick zone narrowed from 1 % of `speed` down to the final 1e-6.
    fn continuation(
        &self,
        mut z: Vector3<f64>,
        s: SprocketSpeeds,
        speed: f64,
    ) -> Option<Vector3<f64>> {
        let eps = 1e-6 * speed;
        let mut width = 1e-2 * speed;
        while width > eps {
            z = self.newton(z, s, width)?;
            width *= 0.1;
        }
        self.newton(z, s, eps)
    }

    /// The same equilibrium solved by this solver's own Newton iteration even without an
    /// offset (for testing it against `MwdSolver`).
    pub fn solve_loaded(&self, s: SprocketSpeeds) -> Option<BodyMotion> {
        let speed = self.radius * s.max_abs();
        let guess = self.uniform.solve_motion(s).ok()?.0;
        if speed == 0.0 {
            return Some(guess);
        }
        let z = Vector3::new(guess.forward_speed, guess.lateral_speed, guess.yaw_rate);
        // Perturb the start so the iteration, not the guess, finds the answer.
        let z = self
            .newton(z * 1.05, s, 1e-6 * speed)
            .or_else(|| self.continuation(z * 1.05, s, speed))?;
        Some(BodyMotion {
            forward_speed: z[0],
            lateral_speed: z[1],
            yaw_rate: z[2],
        })
    }

    /// Velocity of the geometric centre `(v_x, v_y)` in the body frame (m/s) for a twist at
    /// the centre of mass: `v_gc = v_cm + w x (-c)`.
    pub fn centre_velocity(&self, m: BodyMotion) -> (f64, f64) {
        (
            m.forward_speed + m.yaw_rate * self.com.1,
            m.lateral_speed - m.yaw_rate * self.com.0,
        )
    }
}

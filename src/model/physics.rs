//! The Multiple-Wheels-Drive (MWD) steady-turning physics (docs/model.md; paper eqs. 3–9).
//!
//! Each track is `k` driven wheels spread evenly over the contact length, each carrying
//! `W / 2k` and sliding with Coulomb friction `f = -mu N s / |s|` (eq. 3). The unknowns are
//! solved as the body twist `(v_x, v_y, w_z)` at the centre of mass rather than the paper's
//! ICR `(R_x, R_y)`, because the twist stays finite for straight motion (`R_y -> inf`) and
//! pivots (`R_y = 0`): `R_x = -v_y / w_z`, `R_y = v_x / w_z`.
//!
//! Equilibrium (eqs. 7–9), with `m R_x w_z² = -m v_y w_z` and `m R_y w_z² = m v_x w_z`:
//! `sum f_x + m v_y w_z = 0`, `sum f_y - m v_x w_z = 0`, `sum (x f_y - y f_x) = 0`.
//!
//! Robustness where `fsolve` is not: the Coulomb law is not differentiable at zero slip
//! (straight motion, `k = 1`, `b -> 0`), and short tracks really do have sticking wheels
//! (for `b` below about 0.08 m on Table 1 the wheel at the ICR sticks and carries the
//! balancing force). We give the law a stick zone of width `stick_speed` (default 1e-8 of
//! the fastest track speed): inside it the force grows linearly with slip and stays below
//! `mu N`, which is what Coulomb friction allows a sticking wheel; outside it the law is
//! Coulomb's to within `(stick_speed / |s|)² / 2`. Newton works on the deviation from the
//! ideal-drive twist so that sticking wheels' tiny slips are computed without cancellation;
//! much narrower zones would still put a sticking wheel's force below double precision. Newton's method with an analytic
//! Jacobian and a backtracking line search solves it; if that stalls, a continuation from a
//! wide stick zone down to the final one does. Non-convergence is an error with the residual.

use super::motion::{BodyMotion, SprocketSpeeds};
use super::vehicle::Vehicle;
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// A stalled line search is still a solution when the residual is below this (relative).
const STALL_ACCEPT: f64 = 5e-10;

/// Which track a wheel belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Left track, body `y = +d/2`, driven at `w_l`.
    Left,
    /// Right track, body `y = -d/2`, driven at `w_r`.
    Right,
}

/// Friction acting on one wheel in the steady turn, body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelForce {
    /// Track of the wheel.
    pub side: Side,
    /// Wheel contact point, body x (m).
    pub x: f64,
    /// Wheel contact point, body y (m).
    pub y: f64,
    /// Normal load `N_i = W / 2k` (N).
    pub normal: f64,
    /// Slip velocity of the contact point against the ground, body x (m/s), eq. 4.
    pub slip_x: f64,
    /// Slip velocity, body y (m/s).
    pub slip_y: f64,
    /// Friction force on the vehicle, body x (N), eq. 3.
    pub force_x: f64,
    /// Friction force on the vehicle, body y (N).
    pub force_y: f64,
}

/// The solved steady turn for one pair of sprocket speeds.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyTurn {
    /// The input.
    pub sprockets: SprocketSpeeds,
    /// Body twist at the centre of mass.
    pub motion: BodyMotion,
    /// Largest equilibrium residual, relative to `mu W` (forces) and `mu W L` (moment, with
    /// `L` half the wheel-base diagonal).
    pub residual: f64,
    /// Newton iterations used (summed over continuation stages).
    pub iterations: usize,
    /// Per-wheel friction: left track first, front to back order of `x` ascending.
    pub wheels: Vec<WheelForce>,
}

impl SteadyTurn {
    /// ICR body x `R_x` (m).
    pub fn icr_x(&self) -> f64 {
        self.motion.icr_x()
    }
    /// ICR body y `R_y` (m); infinite for straight motion.
    pub fn icr_y(&self) -> f64 {
        self.motion.icr_y()
    }
    /// Path radius of the centre of mass `R` (m), eq. 10.
    pub fn path_radius(&self) -> f64 {
        self.motion.path_radius()
    }
    /// Side-slip angle `alpha` (rad), eq. 11.
    pub fn side_slip(&self) -> f64 {
        self.motion.side_slip()
    }
    /// Yaw rate `w_z` (rad/s).
    pub fn yaw_rate(&self) -> f64 {
        self.motion.yaw_rate
    }
    /// Sum of the ground forces along body x on each track `(left, right)` (N): what each
    /// track's sprocket pushes with in the steady turn.
    pub fn track_forces(&self) -> (f64, f64) {
        self.wheels
            .iter()
            .fold((0.0, 0.0), |(l, r), w| match w.side {
                Side::Left => (l + w.force_x, r),
                Side::Right => (l, r + w.force_x),
            })
    }
}

/// Why a physics solve failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PhysicsError {
    /// A sprocket speed was NaN or infinite.
    #[error("sprocket speeds must be finite, got w_l = {left}, w_r = {right}")]
    NonFinite {
        /// `w_l` as given (rad/s).
        left: f64,
        /// `w_r` as given (rad/s).
        right: f64,
    },
    /// No steady turn was found (e.g. centripetal force beyond what friction can supply).
    #[error(
        "no steady turn found for w_l = {left} rad/s, w_r = {right} rad/s: residual {residual:.3e} after {iterations} iterations"
    )]
    NoConvergence {
        /// `w_l` (rad/s).
        left: f64,
        /// `w_r` (rad/s).
        right: f64,
        /// Best relative residual reached.
        residual: f64,
        /// Iterations spent.
        iterations: usize,
    },
}

/// Tuning of the solver; the defaults meet the 1e-9 relative residual with margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Converged when every relative residual is below this.
    pub tolerance: f64,
    /// Newton iterations per continuation stage.
    pub max_iterations: usize,
    /// Stick-zone width relative to the fastest track speed (dimensionless).
    pub stick_speed: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 60,
            stick_speed: 1e-8,
        }
    }
}

/// A solver bound to one vehicle; cheap to call many times.
#[derive(Debug, Clone)]
pub struct MwdSolver {
    gauge: f64,
    sprocket_radius: f64,
    mass: f64,
    weight: f64,
    /// `mu W` (N): the friction the whole vehicle can supply.
    friction_force: f64,
    /// Half the wheel-base diagonal (m): the length scale of the scaled problem.
    length_scale: f64,
    /// Wheel x positions `x_i` (m), shared by both tracks.
    wheel_x: Vec<f64>,
    /// Wheel x positions divided by the length scale.
    wheel_x_scaled: Vec<f64>,
    options: SolverOptions,
    /// First-guess factor on the ideal yaw rate (measured at construction).
    yaw_gain: f64,
}

/// Scaled twist: `(v_x / V, v_y / V, w_z L / V)` with `V` the fastest track speed.
type Scaled = Vector3<f64>;

impl MwdSolver {
    /// A solver for `vehicle` with default options.
    pub fn new(vehicle: &Vehicle) -> Self {
        Self::with_options(vehicle, SolverOptions::default())
    }

    /// A solver for `vehicle` with explicit options.
    pub fn with_options(vehicle: &Vehicle, options: SolverOptions) -> Self {
        let k = vehicle.axles.max(1) as usize;
        let b = vehicle.contact_length;
        // Wheels at x_i = -b/2 + i b/(k-1); a single axle sits at the centre.
        let wheel_x: Vec<f64> = if k == 1 {
            vec![0.0]
        } else {
            (0..k)
                .map(|i| -0.5 * b + b * i as f64 / (k - 1) as f64)
                .collect()
        };
        let length_scale = 0.5 * vehicle.gauge.hypot(b);
        let mut solver = Self {
            gauge: vehicle.gauge,
            sprocket_radius: vehicle.sprocket_radius,
            mass: vehicle.mass(),
            weight: vehicle.weight,
            friction_force: vehicle.friction * vehicle.weight,
            length_scale,
            wheel_x_scaled: wheel_x.iter().map(|x| x / length_scale).collect(),
            wheel_x,
            options,
            yaw_gain: 1.0,
        };
        // Friction makes the vehicle turn slower than the ideal drive by a nearly constant
        // factor (the paper's c3); measuring it once makes a much better first guess.
        if let Ok((m, _)) = solver.solve_motion(SprocketSpeeds::new(0.5, 1.0)) {
            let ideal = super::ddv::yaw_rate(
                solver.gauge,
                solver.sprocket_radius,
                SprocketSpeeds::new(0.5, 1.0),
            );
            let gain = m.yaw_rate / ideal;
            if gain.is_finite() && gain > 0.05 && gain <= 1.0 {
                solver.yaw_gain = gain;
            }
        }
        solver
    }

    /// Solves the steady turn and reports per-wheel forces.
    pub fn solve(&self, sprockets: SprocketSpeeds) -> Result<SteadyTurn, PhysicsError> {
        let mut wheels = Vec::with_capacity(2 * self.wheel_x.len());
        let (motion, residual, iterations) = self.solve_inner(sprockets, Some(&mut wheels))?;
        Ok(SteadyTurn {
            sprockets,
            motion,
            residual,
            iterations,
            wheels,
        })
    }

    /// Solves the steady turn, returning only the body twist and the relative residual.
    /// Allocation-free; this is what the fit and the lookup table call.
    pub fn solve_motion(
        &self,
        sprockets: SprocketSpeeds,
    ) -> Result<(BodyMotion, f64), PhysicsError> {
        self.solve_inner(sprockets, None).map(|(m, r, _)| (m, r))
    }

    /// Returns (motion, residual, iterations); fills `wheels` when given.
    fn solve_inner(
        &self,
        s: SprocketSpeeds,
        wheels: Option<&mut Vec<WheelForce>>,
    ) -> Result<(BodyMotion, f64, usize), PhysicsError> {
        if !s.is_finite() {
            return Err(PhysicsError::NonFinite {
                left: s.left,
                right: s.right,
            });
        }
        let w_max = s.max_abs();
        if w_max == 0.0 {
            if let Some(out) = wheels {
                self.push_wheels(out, |_, _| (0.0, 0.0, 0.0, 0.0));
            }
            return Ok((BodyMotion::default(), 0.0, 0));
        }
        let speed = self.sprocket_radius * w_max;
        let l = self.length_scale;
        let (left, right) = (s.left / w_max, s.right / w_max);
        let half_gauge = 0.5 * self.gauge / l;
        // Newton works on the deviation from the ideal-drive twist (eqs. 12–14): near it the
        // slips are tiny, and computing them as small differences of small numbers keeps a
        // sticking wheel's force accurate (the force is slip / stick width).
        let base = Scaled::new(0.5 * (left + right), 0.0, (right - left) * l / self.gauge);
        let p = Problem {
            solver: self,
            base,
            base_slip: [
                base[0] - base[2] * half_gauge - left,
                base[0] + base[2] * half_gauge - right,
            ],
            half_gauge,
            centripetal: self.mass * speed * speed / (self.friction_force * l),
        };
        // Ideal drive, slowed by the measured yaw gain, as the first guess.
        let guess = Scaled::new(0.0, 0.0, (self.yaw_gain - 1.0) * base[2]);
        let eps = self.options.stick_speed;
        let mut total = 0;
        let direct = self.newton(&p, guess, eps);
        total += direct.iterations;
        let mut best = direct;
        if !best.converged {
            // Continuation: a wide stick zone is smooth and easy; narrow it step by step.
            let mut z = guess;
            let mut width = 1e-2;
            let mut ok = true;
            while width > eps {
                let stage = self.newton(&p, z, width);
                total += stage.iterations;
                if !stage.converged {
                    ok = false;
                    break;
                }
                z = stage.z;
                width *= 1e-2;
            }
            if ok {
                let last = self.newton(&p, z, eps);
                total += last.iterations;
                if last.residual < best.residual {
                    best = last;
                }
            }
        }
        if !best.converged {
            return Err(PhysicsError::NoConvergence {
                left: s.left,
                right: s.right,
                residual: best.residual,
                iterations: total,
            });
        }
        // Round-off below the tolerance is not side slip: keep symmetric answers exact
        // (a pivot has v_x = v_y = 0, straight motion w_z = 0).
        let z = (base + best.z).map(|c| if c.abs() < 1e-14 { 0.0 } else { c });
        let motion = BodyMotion {
            forward_speed: speed * z[0],
            lateral_speed: speed * z[1],
            yaw_rate: speed / l * z[2],
        };
        if let Some(out) = wheels {
            let force = self.friction_force;
            self.push_wheels(out, |side, i| {
                let (sx, sy, f) = p.wheel(best.z, eps, side, i);
                (speed * sx, speed * sy, force * f[0], force * f[1])
            });
        }
        Ok((motion, best.residual, total))
    }

    /// Appends every wheel, left track first, with `(slip_x, slip_y, force_x, force_y)` from
    /// `values(side_index, wheel_index)`.
    fn push_wheels(
        &self,
        out: &mut Vec<WheelForce>,
        values: impl Fn(usize, usize) -> (f64, f64, f64, f64),
    ) {
        let normal = 0.5 * self.weight / self.wheel_x.len() as f64;
        for (k, (side, y)) in [
            (Side::Left, 0.5 * self.gauge),
            (Side::Right, -0.5 * self.gauge),
        ]
        .into_iter()
        .enumerate()
        {
            for (i, &x) in self.wheel_x.iter().enumerate() {
                let (slip_x, slip_y, force_x, force_y) = values(k, i);
                out.push(WheelForce {
                    side,
                    x,
                    y,
                    normal,
                    slip_x,
                    slip_y,
                    force_x,
                    force_y,
                });
            }
        }
    }

    /// Newton's method with a backtracking line search on `|F|²`.
    fn newton(&self, p: &Problem, start: Scaled, eps: f64) -> NewtonResult {
        let tol = self.options.tolerance;
        let mut z = start;
        let (mut f, mut jac) = p.eval(z, eps);
        let mut norm2 = f.norm_squared();
        for it in 0..self.options.max_iterations {
            if f.amax() <= tol {
                return NewtonResult::new(z, f.amax(), it, true);
            }
            let Some(step) = jac.lu().solve(&(-f)) else {
                return NewtonResult::new(z, f.amax(), it, false);
            };
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..40 {
                let trial = z + step * t;
                let (tf, tj) = p.eval(trial, eps);
                let tn = tf.norm_squared();
                if tn < norm2 * (1.0 - 1e-4 * t) || tn == 0.0 {
                    z = trial;
                    f = tf;
                    jac = tj;
                    norm2 = tn;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                // Rounding floor: accept if already far below what callers need (1e-9).
                let r = f.amax();
                return NewtonResult::new(z, r, it + 1, r <= STALL_ACCEPT);
            }
        }
        let r = f.amax();
        NewtonResult::new(z, r, self.options.max_iterations, r <= tol)
    }

    /// Wheel x positions `x_i` (m), front to back ascending.
    pub fn wheel_positions(&self) -> &[f64] {
        &self.wheel_x
    }
}

struct NewtonResult {
    z: Scaled,
    residual: f64,
    iterations: usize,
    converged: bool,
}

impl NewtonResult {
    fn new(z: Scaled, residual: f64, iterations: usize, converged: bool) -> Self {
        Self {
            z,
            residual,
            iterations,
            converged,
        }
    }
}

/// One solve in scaled units: speeds / fastest track speed, lengths / `L`, forces / `mu W`.
/// The unknown is the deviation `dz` of the scaled twist from `base`, the ideal drive.
struct Problem<'a> {
    solver: &'a MwdSolver,
    base: Scaled,
    /// Longitudinal slip of the left and right track at `base` (round-off sized).
    base_slip: [f64; 2],
    /// `d / 2L`.
    half_gauge: f64,
    /// `m V² / (mu W L)`: centripetal force scale against friction.
    centripetal: f64,
}

impl Problem<'_> {
    /// Scaled slip `(s_x, s_y)` and force `f / mu W` of wheel `i` on side 0 (left) or 1.
    fn wheel(&self, dz: Scaled, eps: f64, side: usize, i: usize) -> (f64, f64, [f64; 2]) {
        let n = 0.5 / self.solver.wheel_x_scaled.len() as f64;
        let y = if side == 0 {
            self.half_gauge
        } else {
            -self.half_gauge
        };
        let x = self.solver.wheel_x_scaled[i];
        let z = self.base + dz;
        let sx = self.base_slip[side] + dz[0] - dz[2] * y;
        let sy = z[1] + z[2] * x;
        let inv = 1.0 / (sx * sx + sy * sy + eps * eps).sqrt();
        (sx, sy, [-n * sx * inv, -n * sy * inv])
    }

    /// Residual `F(base + dz)` and its Jacobian for stick width `eps`.
    fn eval(&self, dz: Scaled, eps: f64) -> (Vector3<f64>, Matrix3<f64>) {
        let xs = &self.solver.wheel_x_scaled;
        let n = 0.5 / xs.len() as f64;
        let half_gauge = self.half_gauge;
        let z = self.base + dz;
        let eps2 = eps * eps;
        let mut f = Vector3::zeros();
        let mut j = Matrix3::zeros();
        for (y, slip0) in [
            (half_gauge, self.base_slip[0]),
            (-half_gauge, self.base_slip[1]),
        ] {
            // Slip s = (z0 - z2 y - w, z1 + z2 x) (eqs. 4–6); the x part is shared by the side.
            let sx = slip0 + dz[0] - dz[2] * y;
            let sx2 = sx * sx;
            // Per-side sums of forces and of d f / d s = -n (I/rho - s s^T/rho³) moments.
            let (mut fx, mut fy, mut mxfy) = (0.0, 0.0, 0.0);
            let (mut a11, mut a12, mut a22) = (0.0, 0.0, 0.0);
            let (mut xa12, mut xa22, mut xxa22) = (0.0, 0.0, 0.0);
            for &x in xs {
                let sy = z[1] + z[2] * x;
                let inv = 1.0 / (sx2 + sy * sy + eps2).sqrt();
                let inv3 = inv * inv * inv;
                let wfy = sy * inv;
                fx += inv;
                fy += wfy;
                mxfy += x * wfy;
                let d11 = inv - sx2 * inv3;
                let d12 = sx * sy * inv3;
                let d22 = inv - sy * sy * inv3;
                a11 += d11;
                a12 += d12;
                a22 += d22;
                xa12 += x * d12;
                xa22 += x * d22;
                xxa22 += x * x * d22;
            }
            // Undo the factored-out -n (and sx for the x force).
            let (fx, fy, mxfy) = (-n * sx * fx, -n * fy, -n * mxfy);
            let (a11, a12, a22) = (-n * a11, n * a12, -n * a22);
            let (xa12, xa22, xxa22) = (n * xa12, -n * xa22, -n * xxa22);
            f[0] += fx;
            f[1] += fy;
            f[2] += mxfy - y * fx;
            // Columns: d s / d z = [[1, 0, -y], [0, 1, x]].
            j[(0, 0)] += a11;
            j[(0, 1)] += a12;
            j[(0, 2)] += -y * a11 + xa12;
            j[(1, 0)] += a12;
            j[(1, 1)] += a22;
            j[(1, 2)] += -y * a12 + xa22;
            j[(2, 0)] += xa12 - y * a11;
            j[(2, 1)] += xa22 - y * a12;
            j[(2, 2)] += xxa22 - 2.0 * y * xa12 + y * y * a11;
        }
        let c = self.centripetal;
        f[0] += c * z[1] * z[2];
        j[(0, 1)] += c * z[2];
        j[(0, 2)] += c * z[1];
        f[1] -= c * z[0] * z[2];
        j[(1, 0)] -= c * z[2];
        j[(1, 2)] -= c * z[0];
        (f, j)
    }
}

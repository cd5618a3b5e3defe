//! Fitting the closed-form turning model (docs/model.md; paper eqs. 21, 22, 27) to the
//! MWD physics by linear least squares over a grid of sprocket speeds.

use super::ddv;
use super::motion::SprocketSpeeds;
use super::physics::{MwdSolver, PhysicsError};
use super::vehicle::Vehicle;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The sweep: every `w_l < w_r` on `min_speed, min_speed + step, ..., max_speed` (rad/s).
/// The paper's domain is `1 <= w_l < w_r <= 20` with (implicitly) 1 rad/s steps: 190 points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitGrid {
    /// Slowest sprocket speed in the sweep (rad/s, > 0).
    pub min_speed: f64,
    /// Fastest sprocket speed in the sweep (rad/s).
    pub max_speed: f64,
    /// Grid spacing (rad/s, > 0).
    pub step: f64,
}

impl Default for FitGrid {
    fn default() -> Self {
        Self {
            min_speed: 1.0,
            max_speed: 20.0,
            step: 1.0,
        }
    }
}

/// The fitted coefficients: `R_y = c1 R_ydd + c2 sgn(R_ydd)`, `w_z = c3 w_zdd`,
/// `alpha = c4 v²` with `v = w_r - w_l`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitCoefficients {
    /// Gain on the ideal ICR distance (dimensionless, > 1 physically), eq. 21.
    pub c1: f64,
    /// Offset of the ICR distance (m, > 0 physically), eq. 21.
    pub c2: f64,
    /// Gain on the ideal yaw rate (dimensionless, < 1 physically), eq. 22.
    pub c3: f64,
    /// Side-slip coefficient (rad·s²/rad², i.e. rad per (rad/s)²), eq. 27.
    pub c4: f64,
}

impl FitCoefficients {
    /// The paper's published values for Table 1 (eq. 26 and §VII).
    pub const PAPER: FitCoefficients = FitCoefficients {
        c1: 1.60,
        c2: 0.50,
        c3: 0.63,
        c4: 0.000263,
    };

    /// `c4` expressed in degrees per (rad/s)².
    pub fn c4_deg(&self) -> f64 {
        self.c4.to_degrees()
    }
}

/// A fit and how well it matches the physics on its own grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The coefficients.
    pub coefficients: FitCoefficients,
    /// The grid swept.
    pub grid: FitGrid,
    /// Number of `(w_l, w_r)` points solved and fitted.
    pub points: usize,
    /// Largest relative error of the fitted `R_y` against the physics.
    pub max_rel_err_ry: f64,
    /// Root-mean-square relative error of the fitted `R_y`.
    pub rms_rel_err_ry: f64,
    /// Largest relative error of the fitted `w_z`.
    pub max_rel_err_wz: f64,
    /// Root-mean-square relative error of the fitted `w_z`.
    pub rms_rel_err_wz: f64,
    /// Largest absolute error of the fitted side slip (rad).
    pub max_abs_err_alpha: f64,
    /// Largest equilibrium residual among the physics solves (relative).
    pub max_residual: f64,
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FitError {
    /// The grid bounds are not finite, not positive, or give fewer than 3 points.
    #[error("invalid fit grid: {0}")]
    InvalidGrid(String),
    /// A grid point did not solve.
    #[error("physics solve failed during the fit: {0}")]
    Physics(#[from] PhysicsError),
}

/// One solved grid point.
#[derive(Debug, Clone, Copy)]
struct Sample {
    ry_dd: f64,
    wz_dd: f64,
    v: f64,
    ry: f64,
    wz: f64,
    alpha: f64,
}

impl FitGrid {
    /// The smallest slow/fast sprocket ratio the sweep covers (dimensionless, in [0, 1)).
    pub fn min_ratio(&self) -> f64 {
        (self.min_speed / self.max_speed).clamp(0.0, 0.999)
    }

    /// Checks the grid and lists its `(w_l, w_r)` points, `w_l < w_r`.
    pub fn points(&self) -> Result<Vec<SprocketSpeeds>, FitError> {
        let ok = self.min_speed.is_finite()
            && self.max_speed.is_finite()
            && self.step.is_finite()
            && self.min_speed > 0.0
            && self.step > 0.0
            && self.max_speed > self.min_speed;
        if !ok {
            return Err(FitError::InvalidGrid(format!(
                "need 0 < min_speed < max_speed and step > 0, got min {} max {} step {}",
                self.min_speed, self.max_speed, self.step
            )));
        }
        let count = ((self.max_speed - self.min_speed) / self.step + 1e-9).floor() + 1.0;
        if count > 2001.0 {
            return Err(FitError::InvalidGrid(format!(
                "{count:.0} speeds per axis is more than 2001"
            )));
        }
        let n = count as usize;
        let speeds: Vec<f64> = (0..n)
            .map(|i| self.min_speed + self.step * i as f64)
            .collect();
        let mut pts = Vec::with_capacity(n * (n - 1) / 2);
        for (i, &wl) in speeds.iter().enumerate() {
            for &wr in &speeds[i + 1..] {
                pts.push(SprocketSpeeds::new(wl, wr));
            }
        }
        if pts.len() < 3 {
            return Err(FitError::InvalidGrid(format!(
                "only {} points; need at least 3",
                pts.len()
            )));
        }
        Ok(pts)
    }
}

/// Sweeps the physics over `grid` and fits `c1..c4` by linear least squares.
///
/// `R_y` is fitted to minimise the squared *relative* error `sum ((c1 R_ydd + c2 - R_y) / R_y)²`
/// (a weighted linear least squares problem), because the planner cares about curvature, and a
/// plain absolute fit would be dominated by the nearly straight points whose `R_y` is large.
/// `w_z = c3 w_zdd` is fitted through the origin on relative error the same way, and
/// `alpha = c4 v²` through the origin on absolute error.
pub fn fit(vehicle: &Vehicle, grid: &FitGrid) -> Result<FitReport, FitError> {
    let solver = MwdSolver::new(vehicle);
    let points = grid.points()?;
    let mut samples = Vec::with_capacity(points.len());
    let mut max_residual = 0.0f64;
    for s in &points {
        let (m, residual) = solver.solve_motion(*s)?;
        max_residual = max_residual.max(residual);
        samples.push(Sample {
            ry_dd: ddv::icr_y(vehicle.gauge, *s),
            wz_dd: ddv::yaw_rate(vehicle.gauge, vehicle.sprocket_radius, *s),
            v: s.right - s.left,
            ry: m.icr_y(),
            wz: m.yaw_rate,
            alpha: m.side_slip(),
        });
    }
    let n = samples.len();
    // R_y: rows [R_ydd / R_y, 1 / R_y] c = 1.
    let a = DMatrix::from_fn(n, 2, |i, j| {
        let s = &samples[i];
        if j == 0 {
            s.ry_dd / s.ry
        } else {
            1.0 / s.ry
        }
    });
    let rhs = DVector::from_element(n, 1.0);
    let sol = a
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| FitError::InvalidGrid(e.to_string()))?;
    let (c1, c2) = (sol[0], sol[1]);
    // w_z: relative least squares through the origin, minimise sum (c3 w_zdd / w_z - 1)².
    let c3 = ratio_fit(samples.iter().map(|s| (s.wz_dd / s.wz, 1.0)));
    // alpha: plain least squares through the origin (alpha > 0 on this domain: the ICR is
    // ahead of the centre); relative weighting would be dominated by the tiny near-straight
    // slips.
    let c4 = ratio_fit(samples.iter().map(|s| (s.v * s.v, s.alpha)));
    let coefficients = FitCoefficients { c1, c2, c3, c4 };
    let (mut max_ry, mut sum_ry, mut max_wz, mut sum_wz, mut max_alpha) =
        (0.0f64, 0.0, 0.0f64, 0.0, 0.0f64);
    for s in &samples {
        let ery = ((c1 * s.ry_dd + c2) - s.ry).abs() / s.ry.abs();
        let ewz = (c3 * s.wz_dd - s.wz).abs() / s.wz.abs();
        max_ry = max_ry.max(ery);
        max_wz = max_wz.max(ewz);
        sum_ry += ery * ery;
        sum_wz += ewz * ewz;
        max_alpha = max_alpha.max((c4 * s.v * s.v - s.alpha).abs());
    }
    Ok(FitReport {
        coefficients,
        grid: *grid,
        points: n,
        max_rel_err_ry: max_ry,
        rms_rel_err_ry: (sum_ry / n as f64).sqrt(),
        max_rel_err_wz: max_wz,
        rms_rel_err_wz: (sum_wz / n as f64).sqrt(),
        max_abs_err_alpha: max_alpha,
        max_residual,
    })
}

/// Least squares for `c` in `c x_i = y_i`: `c = sum x y / sum x²`.
fn ratio_fit(pairs: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (mut xy, mut xx) = (0.0, 0.0);
    for (x, y) in pairs {
        xy += x * y;
        xx += x * x;
    }
    xy / xx
}

//! Robust linear least squares: Huber's M-estimator by iteratively reweighted least squares.
//!
//! nalgebra solves each weighted step; no crate in the chosen set offers an M-estimator, and
//! it is twenty lines. Residuals within `HUBER_K` robust standard deviations (the median
//! absolute residual scaled to a normal's) count fully, larger ones with weight
//! `HUBER_K s / |r|`, so a log's glitches (a localisation jump, a wheel spinning on a kerb)
//! pull the fit linearly instead of quadratically.

use nalgebra::{DMatrix, DVector};

/// Huber's tuning constant: 95 % efficiency on normal residuals.
const HUBER_K: f64 = 1.345;

/// Reweighting rounds at most; the fit settles in a handful.
const MAX_ROUNDS: usize = 50;

/// A robust fit of `y = X theta`.
#[derive(Debug, Clone)]
pub(crate) struct RobustFit {
    /// The parameters.
    pub theta: DVector<f64>,
    /// Their standard errors, inflated by the given correlation factor.
    pub std_error: Vec<f64>,
    /// Rows given weight below one (outliers by Huber's rule).
    pub downweighted: usize,
}

/// Fits `y = X theta` robustly. `correlation` (>= 1) is how many rows carry the same
/// information (overlapping windows): the standard errors grow by its square root. `None`
/// when the columns are not independent over the rows (a parameter the rows do not excite).
pub(crate) fn huber(x: &DMatrix<f64>, y: &DVector<f64>, correlation: f64) -> Option<RobustFit> {
    let (n, p) = x.shape();
    if n <= p {
        return None;
    }
    let mut weights = DVector::from_element(n, 1.0);
    let mut theta = solve(x, y, &weights)?;
    let mut scale = 0.0;
    for _ in 0..MAX_ROUNDS {
        let r = y - x * &theta;
        scale = robust_scale(&r);
        if scale == 0.0 {
            break;
        }
        for (w, ri) in weights.iter_mut().zip(r.iter()) {
            let z = ri.abs() / (HUBER_K * scale);
            *w = if z <= 1.0 { 1.0 } else { 1.0 / z };
        }
        let next = solve(x, y, &weights)?;
        let change = (&next - &theta).amax();
        theta = next;
        if change <= 1e-12 * theta.amax().max(1e-12) {
            break;
        }
    }
    let r = y - x * &theta;
    let weighted: f64 = r.iter().zip(weights.iter()).map(|(r, w)| w * r * r).sum();
    let weight_sum: f64 = weights.iter().sum();
    let sigma2 = weighted / (weight_sum - p as f64).max(1.0);
    let normal = weighted_normal(x, &weights);
    let inverse = normal.try_inverse()?;
    let std_error = (0..p)
        .map(|j| {
            (sigma2 * inverse[(j, j)] * correlation.max(1.0))
                .max(0.0)
                .sqrt()
        })
        .collect();
    let downweighted = if scale == 0.0 {
        0
    } else {
        weights.iter().filter(|&&w| w < 1.0).count()
    };
    Some(RobustFit {
        theta,
        std_error,
        downweighted,
    })
}

fn weighted_normal(x: &DMatrix<f64>, w: &DVector<f64>) -> DMatrix<f64> {
    let p = x.ncols();
    let mut m = DMatrix::zeros(p, p);
    for (i, row) in x.row_iter().enumerate() {
        m += w[i] * row.transpose() * row;
    }
    m
}

/// Weighted least squares through the normal equations, refused when they are
/// ill-conditioned (relative to the columns' own scale).
fn solve(x: &DMatrix<f64>, y: &DVector<f64>, w: &DVector<f64>) -> Option<DVector<f64>> {
    let p = x.ncols();
    let normal = weighted_normal(x, w);
    // Scale the columns to unit diagonal so the condition test is about collinearity, not
    // units.
    let d: Vec<f64> = (0..p).map(|j| normal[(j, j)].sqrt()).collect();
    if d.iter().any(|&v| v.is_nan() || v <= 0.0 || v.is_infinite()) {
        return None;
    }
    let scaled = DMatrix::from_fn(p, p, |i, j| normal[(i, j)] / (d[i] * d[j]));
    let eigen = scaled.clone().symmetric_eigen();
    let (lo, hi) = eigen
        .eigenvalues
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
            (lo.min(e), hi.max(e))
        });
    if lo.is_nan() || lo <= 1e-8 * hi {
        return None;
    }
    let mut rhs = DVector::zeros(p);
    for (i, row) in x.row_iter().enumerate() {
        rhs += w[i] * y[i] * row.transpose();
    }
    let scaled_rhs = DVector::from_fn(p, |i, _| rhs[i] / d[i]);
    let z = scaled.cholesky()?.solve(&scaled_rhs);
    Some(DVector::from_fn(p, |i, _| z[i] / d[i]))
}

/// The median absolute residual as a normal standard deviation (`1.4826 MAD` about zero).
fn robust_scale(r: &DVector<f64>) -> f64 {
    let mut a: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    let mid = a.len() / 2;
    let (_, median, _) = a.select_nth_unstable_by(mid, f64::total_cmp);
    1.4826 * *median
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line with one wild point: least squares is pulled away, Huber is not.
    #[test]
    fn an_outlier_barely_moves_the_fit() {
        let n = 101;
        let x = DMatrix::from_fn(n, 2, |i, j| if j == 0 { 1.0 } else { i as f64 / 10.0 });
        let mut y = DVector::from_fn(n, |i, _| 2.0 + 0.5 * (i as f64 / 10.0));
        // Deterministic small noise so the scale is not zero.
        for i in 0..n {
            y[i] += 0.01 * ((i * 7919 % 13) as f64 - 6.0) / 6.0;
        }
        y[50] += 100.0;
        let fit = huber(&x, &y, 1.0).unwrap();
        assert!((fit.theta[0] - 2.0).abs() < 0.01, "{}", fit.theta[0]);
        assert!((fit.theta[1] - 0.5).abs() < 0.002, "{}", fit.theta[1]);
        assert!(fit.downweighted >= 1);
        let plain = solve(&x, &y, &DVector::from_element(n, 1.0)).unwrap();
        assert!((plain[0] - 2.0).abs() > 0.5);
    }

    #[test]
    fn collinear_columns_are_refused() {
        let x = DMatrix::from_fn(20, 2, |i, j| (i as f64 + 1.0) * (j as f64 + 1.0));
        let y = DVector::from_fn(20, |i, _| i as f64);
        assert!(huber(&x, &y, 1.0).is_none());
    }
}

//! Side slip for footprint checks: how far the body heading turns from the path heading on a
//! curve, as a table over signed curvature per driving direction.
//!
//! The map layer knows nothing of turning models; the planner fills the table from its model
//! (the steady side slip at the speed it plans for each curvature) and hands it to the
//! [`super::CollisionChecker`], which then checks the footprint at the body heading.

/// Body heading minus path heading (rad) over signed curvature, for forward and reverse
/// driving: linear between samples equally spaced over `[-max_curvature, max_curvature]`,
/// clamped beyond.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipCurve {
    max_curvature: f64,
    forward: Vec<f64>,
    reverse: Vec<f64>,
    max_slope: f64,
}

impl SlipCurve {
    /// Samples `slip(curvature, direction)` (rad; `direction` +1 forward, -1 reverse) at
    /// `samples` (>= 2) curvatures over `[-max_curvature, max_curvature]` (1/m, > 0).
    /// Returns `None` when a sample is not finite or the arguments are out of range.
    pub fn sample(
        max_curvature: f64,
        samples: usize,
        mut slip: impl FnMut(f64, i8) -> Option<f64>,
    ) -> Option<Self> {
        if !(max_curvature.is_finite() && max_curvature > 0.0) || samples < 2 {
            return None;
        }
        let step = 2.0 * max_curvature / (samples - 1) as f64;
        let mut table = |dir: i8| -> Option<Vec<f64>> {
            (0..samples)
                .map(|i| {
                    let k = (-max_curvature + step * i as f64).clamp(-max_curvature, max_curvature);
                    slip(k, dir).filter(|b| b.is_finite())
                })
                .collect()
        };
        let forward = table(1)?;
        let reverse = table(-1)?;
        let max_slope = forward
            .windows(2)
            .chain(reverse.windows(2))
            .map(|w| (w[1] - w[0]).abs() / step)
            .fold(0.0, f64::max);
        Some(Self {
            max_curvature,
            forward,
            reverse,
            max_slope,
        })
    }

    /// Body heading minus path heading (rad) at signed `curvature` (1/m) driving in
    /// `direction` (+1 forward, otherwise reverse).
    #[inline]
    pub fn at(&self, curvature: f64, direction: i8) -> f64 {
        let table = if direction >= 0 {
            &self.forward
        } else {
            &self.reverse
        };
        let n = table.len() - 1;
        let f = ((curvature / self.max_curvature + 1.0) * 0.5 * n as f64).clamp(0.0, n as f64);
        if f.is_nan() {
            return 0.0;
        }
        let i = (f as usize).min(n - 1);
        let t = f - i as f64;
        table[i] + t * (table[i + 1] - table[i])
    }

    /// Largest |d slip / d curvature| between samples (rad m).
    pub fn max_slope(&self) -> f64 {
        self.max_slope
    }

    /// Largest |slip| in the table (rad).
    pub fn max_abs(&self) -> f64 {
        self.forward
            .iter()
            .chain(&self.reverse)
            .fold(0.0, |m, b| m.max(b.abs()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_linearly_and_clamps() {
        let s = SlipCurve::sample(2.0, 5, |k, d| Some(f64::from(d) * 0.1 * k * k)).unwrap();
        // Samples at -2, -1, 0, 1, 2: exact there, linear between, clamped beyond.
        assert!((s.at(1.0, 1) - 0.1).abs() < 1e-12);
        assert!((s.at(1.5, 1) - 0.25).abs() < 1e-12);
        assert!((s.at(-2.0, -1) + 0.4).abs() < 1e-12);
        assert!((s.at(7.0, 1) - 0.4).abs() < 1e-12);
        assert!((s.max_slope() - 0.3).abs() < 1e-12);
        assert!((s.max_abs() - 0.4).abs() < 1e-12);
        assert!(SlipCurve::sample(2.0, 5, |_, _| Some(f64::NAN)).is_none());
    }
}

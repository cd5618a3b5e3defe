//! A histogram of values (such as planning times), as SVG.
//!
//! The bins are equal, from 0 to the largest value, and there are at most
//! [`MAX_BINS`]: about the square root of the count, so a hundred plans get ten bins.

use super::{VizError, FONT};
use plotters::prelude::*;

/// Canvas size (px).
const SIZE: (u32, u32) = (800, 450);
/// The most bins drawn.
pub const MAX_BINS: usize = 40;

/// Counts of `values` (all finite and `>= 0`) in `bins` equal bins over `0..=max`.
pub fn bin_counts(values: &[f64], bins: usize) -> (f64, Vec<usize>) {
    let max = values.iter().copied().fold(0.0, f64::max);
    let width = if max > 0.0 { max / bins as f64 } else { 1.0 };
    let mut counts = vec![0; bins.max(1)];
    for &v in values {
        let k = ((v / width) as usize).min(counts.len() - 1);
        counts[k] += 1;
    }
    (width, counts)
}

/// The histogram of `values` under `title`, with `x_desc` naming the values and their unit.
pub fn histogram_svg(title: &str, x_desc: &str, values: &[f64]) -> Result<String, VizError> {
    if values.is_empty() {
        return Err(VizError::Empty { what: "the values" });
    }
    if values.iter().any(|v| !v.is_finite() || *v < 0.0) {
        return Err(VizError::NonFinite {
            what: "a histogram value (finite and >= 0)",
        });
    }
    let bins = ((values.len() as f64).sqrt().ceil() as usize).clamp(1, MAX_BINS);
    let (width, counts) = bin_counts(values, bins);
    let top = counts.iter().copied().max().unwrap_or(1) as f64;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(VizError::drawing)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..width * bins as f64, 0.0..1.1 * top)
            .map_err(VizError::drawing)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .x_desc(x_desc)
            .y_desc("count")
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style((FONT, 12))
            .draw()
            .map_err(VizError::drawing)?;
        let fill = RGBColor(31, 119, 180).filled();
        let edge = WHITE.stroke_width(1);
        let bars = counts.iter().enumerate().filter(|(_, &n)| n > 0);
        chart
            .draw_series(bars.flat_map(|(k, &n)| {
                let corners = [(k as f64 * width, 0.0), ((k + 1) as f64 * width, n as f64)];
                [Rectangle::new(corners, fill), Rectangle::new(corners, edge)]
            }))
            .map_err(VizError::drawing)?;
        root.present().map_err(VizError::drawing)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_lands_in_one_bin_and_the_largest_in_the_last() {
        let values = [0.0, 0.5, 1.0, 2.5, 9.99, 10.0];
        let (width, counts) = bin_counts(&values, 4);
        assert_eq!(width, 2.5);
        assert_eq!(counts, vec![3, 1, 0, 2]);
        assert_eq!(counts.iter().sum::<usize>(), values.len());
    }
}

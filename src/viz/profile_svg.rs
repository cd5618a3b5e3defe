//! Sprocket commands and body speed over time, with the vehicle's limits, as SVG.
//!
//! The upper chart shows the left and right sprocket speeds (rad/s) of a
//! [`SprocketProfile`] with the vehicle's `±max_sprocket_speed` as dashed lines; the lower
//! chart shows the body's forward speed (m/s, negative backing up) of the tracking
//! references with `±max_track_speed`, the speed of a track whose sprocket is at its limit.
//! Both share the time axis (s).

use super::{VizError, FONT};
use crate::model::Vehicle;
use crate::profile::{Reference, SprocketProfile};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Canvas size (px).
const SIZE: (u32, u32) = (900, 600);
const LEFT: RGBColor = RGBColor(31, 119, 180);
const RIGHT: RGBColor = RGBColor(255, 127, 14);
const SPEED: RGBColor = RGBColor(44, 160, 44);
const LIMIT: RGBColor = RGBColor(214, 39, 40);

/// One curve: its legend label, colour and `(t, value)` points.
type Curve<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

/// One chart: its title, y label, y limit (drawn at plus and minus) and curves.
struct Panel<'a> {
    title: &'a str,
    y_desc: &'a str,
    limit: f64,
    curves: Vec<Curve<'a>>,
}

/// The profile picture: sprocket speeds of `profile` and body speed of `reference` against
/// the limits of `vehicle`, under `title`.
pub fn profile_svg(
    title: &str,
    profile: &SprocketProfile,
    reference: &[Reference],
    vehicle: &Vehicle,
) -> Result<String, VizError> {
    if profile.samples.is_empty() || reference.is_empty() {
        return Err(VizError::Empty {
            what: "the profile",
        });
    }
    let sprockets = Panel {
        title: "sprocket speed commands",
        y_desc: "sprocket speed (rad/s)",
        limit: vehicle.max_sprocket_speed,
        curves: vec![
            (
                "left",
                LEFT,
                profile.samples.iter().map(|s| (s.t, s.wl)).collect(),
            ),
            (
                "right",
                RIGHT,
                profile.samples.iter().map(|s| (s.t, s.wr)).collect(),
            ),
        ],
    };
    let speed = Panel {
        title: "body speed",
        y_desc: "speed (m/s)",
        limit: vehicle.max_track_speed(),
        curves: vec![("v", SPEED, reference.iter().map(|r| (r.t, r.v)).collect())],
    };
    let duration = profile.duration.max(reference[reference.len() - 1].t);
    let all = sprockets.curves.iter().chain(&speed.curves);
    if !(duration.is_finite() && sprockets.limit.is_finite() && speed.limit.is_finite())
        || all
            .flat_map(|c| &c.2)
            .any(|&(t, y)| !(t.is_finite() && y.is_finite()))
    {
        return Err(VizError::NonFinite {
            what: "the profile",
        });
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(VizError::drawing)?;
        let (top, body) = root.split_vertically(32);
        top.draw(&Text::new(
            title.to_string(),
            (70, 8),
            (FONT, 16).into_font(),
        ))
        .map_err(VizError::drawing)?;
        let (upper, lower) = body.split_vertically((SIZE.1 - 32) / 2);
        draw_panel(&upper, &sprockets, duration)?;
        draw_panel(&lower, &speed, duration)?;
        root.present().map_err(VizError::drawing)?;
    }
    Ok(svg)
}

fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    panel: &Panel,
    duration: f64,
) -> Result<(), VizError> {
    let peak = panel
        .curves
        .iter()
        .flat_map(|c| c.2.iter().map(|p| p.1.abs()))
        .fold(panel.limit, f64::max);
    let y = 1.1 * peak.max(1e-6);
    let mut chart = ChartBuilder::on(area)
        .caption(panel.title, (FONT, 14))
        .margin(8)
        .margin_right(20)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..duration.max(1e-6), -y..y)
        .map_err(VizError::drawing)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc("time (s)")
        .y_desc(panel.y_desc)
        .label_style((FONT, 12))
        .draw()
        .map_err(VizError::drawing)?;
    for (label, colour, points) in &panel.curves {
        let style = colour.stroke_width(2);
        chart
            .draw_series(LineSeries::new(points.iter().copied(), style))
            .map_err(VizError::drawing)?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    }
    let limit = LIMIT.stroke_width(1);
    for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
        let line = [(0.0, sign * panel.limit), (duration, sign * panel.limit)];
        let drawn = chart
            .draw_series(DashedLineSeries::new(line, 8, 5, limit))
            .map_err(VizError::drawing)?;
        if k == 0 {
            drawn
                .label(format!("limit ±{:.2}", panel.limit))
                .legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + 18, y)], 5, 3, limit)
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 12))
        .draw()
        .map_err(VizError::drawing)
}

//! A timed plan's actuator commands over time, with the vehicle's limits, as SVG: two charts
//! on one time axis (s), limits as dashed lines.
//!
//! For a tracked vehicle ([`profile_svg`]) the upper chart shows the left and right sprocket
//! speeds (rad/s) of a [`SprocketProfile`] with `±max_sprocket_speed`; the lower one the
//! body's forward speed (m/s, negative backing up) of the tracking references with
//! `±max_track_speed`, the speed of a track whose sprocket is at its limit. For a tricycle
//! ([`steering_profile_svg`]) the upper chart shows the steering angle (rad) with
//! `±max_steering_angle`, the lower one the drive wheel's speed (rad/s) with
//! `±max_drive_speed`.

use super::{VizError, FONT};
use crate::model::{Tricycle, Vehicle, VehicleProfile};
use crate::profile::{ActuatorProfile, Reference, SprocketProfile, SteerProfile};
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

/// The picture of a timed plan's `profile` for `vehicle`, of the kind the two share, titled
/// with its duration, peaks against the limits and energy; `reference` gives a tracked
/// vehicle's body speed. Fails when the profile's kind is not the vehicle's.
pub fn actuator_profile_svg(
    profile: &ActuatorProfile,
    reference: &[Reference],
    vehicle: &VehicleProfile,
) -> Result<String, VizError> {
    match (profile, vehicle) {
        (ActuatorProfile::Sprockets(p), VehicleProfile::Tracked(v)) => {
            let title = format!(
                "{:.2} s, peak sprocket {:.2} rad/s (limit {:.2}), {:.0} J",
                p.duration, p.peak_sprocket_speed, v.max_sprocket_speed, p.energy
            );
            profile_svg(&title, p, reference, v)
        }
        (ActuatorProfile::Steering(p), VehicleProfile::Tricycle(v)) => {
            let title = format!(
                "{:.2} s, peak steering rate {:.2} rad/s (limit {:.2}), peak drive {:.2} rad/s (limit {:.2}), {:.0} J",
                p.duration,
                p.peak_steering_rate,
                v.max_steering_rate,
                p.peak_drive_speed,
                v.max_drive_speed,
                p.energy
            );
            steering_profile_svg(&title, p, v)
        }
        _ => Err(VizError::KindMismatch),
    }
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
    two_panels(title, &sprockets, &speed, duration)
}

/// The steering picture: steering angle and drive-wheel speed of `profile` against the limits
/// of `tricycle`, under `title`.
pub fn steering_profile_svg(
    title: &str,
    profile: &SteerProfile,
    tricycle: &Tricycle,
) -> Result<String, VizError> {
    if profile.samples.is_empty() {
        return Err(VizError::Empty {
            what: "the profile",
        });
    }
    let steering = Panel {
        title: "steering angle",
        y_desc: "steering angle (rad)",
        limit: tricycle.max_steering_angle,
        curves: vec![(
            "gamma",
            LEFT,
            profile
                .samples
                .iter()
                .map(|s| (s.t, s.steering_angle))
                .collect(),
        )],
    };
    let drive = Panel {
        title: "drive wheel speed",
        y_desc: "drive wheel speed (rad/s)",
        limit: tricycle.max_drive_speed,
        curves: vec![(
            "w_s",
            SPEED,
            profile
                .samples
                .iter()
                .map(|s| (s.t, s.drive_speed))
                .collect(),
        )],
    };
    two_panels(title, &steering, &drive, profile.duration)
}

/// `upper` above `lower` over `[0, duration]` s under `title`; non-finite input is refused.
fn two_panels(
    title: &str,
    upper: &Panel,
    lower: &Panel,
    duration: f64,
) -> Result<String, VizError> {
    let all = upper.curves.iter().chain(&lower.curves);
    if !(duration.is_finite() && upper.limit.is_finite() && lower.limit.is_finite())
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
        let (upper_area, lower_area) = body.split_vertically((SIZE.1 - 32) / 2);
        draw_panel(&upper_area, upper, duration)?;
        draw_panel(&lower_area, lower, duration)?;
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

//! A map with planned paths, footprints and simulated traces, as SVG.
//!
//! The map is drawn in blocks of `k x k` cells, with `k` the smallest whole number that keeps
//! the longer side within [`MapPicture::max_side_px`] blocks; a block is drawn blocked when
//! any of its cells blocks motion (occupied, or unknown unless unknown is free), so the
//! picture never shows free space where the planner saw an obstacle. Blocked blocks of one
//! row are merged into one rectangle, so the file grows with the obstacles' outline, not
//! with the map's area.
//!
//! A plan is drawn segment by segment, coloured by kind ([`super::kind_colour`]), solid
//! forward and dashed in reverse; pivots are rings. The footprint outline is drawn about every
//! [`MapPicture::outline_every`] metres of travel (at the body heading of the plan's dense
//! poses, side slip included), at both ends, at every cusp and before and after every pivot.
//!
//! [`MapPicture::frame`] says where the map lies in the picture's pixels, so a page showing
//! the SVG can turn clicks into world coordinates.

use super::{kind_colour, kind_name, VizError, FONT};
use crate::geometry::{Point2, Pose2};
use crate::map::{CollisionChecker, Footprint, OccupancyGrid};
use crate::plan::{PlanResult, Segment, SegmentKind};
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Pixels above the plot for the title.
const TITLE_PX: u32 = 32;
/// Pixels left of the plot for the y labels.
const LEFT_PX: u32 = 56;
/// Pixels below the plot for the x labels.
const BOTTOM_PX: u32 = 44;
/// Pixels right of the plot.
const RIGHT_PX: u32 = 16;
/// Pixels right of that for the legend.
const LEGEND_PX: u32 = 140;
/// The most pixels a block is drawn on a side.
const MAX_BLOCK_PX: f64 = 20.0;
/// Sampling step along drives when drawing them (m).
const DRAW_STEP: f64 = 0.05;
/// The colour of a simulated robot's trace: black, over the coloured plan.
pub const TRACE_COLOUR: RGBColor = RGBColor(0, 0, 0);
/// The colour of sensor points.
const POINT_COLOUR: RGBColor = RGBColor(140, 86, 75);
/// Line width of traces (px): thinner than the plan, so the plan shows where they part.
const TRACE_WIDTH: u32 = 1;
/// Length of the heading arrows at the start and the goal (m).
const ARROW: f64 = 0.6;

/// The pose of a path where its footprint is nearest an obstacle, and that distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClearancePoint {
    /// The pose (m, rad).
    pub pose: Pose2,
    /// The footprint's exact distance to the nearest obstacle there (m).
    pub clearance: f64,
}

/// The pose of `poses` whose footprint is nearest an obstacle, by exact clearance (distances
/// beyond `cap` m are not searched and count as `cap`); `None` for no poses.
pub fn min_clearance_point(
    checker: &CollisionChecker,
    poses: &[Pose2],
    cap: f64,
) -> Option<ClearancePoint> {
    poses
        .iter()
        .map(|&pose| ClearancePoint {
            pose,
            clearance: checker.exact_clearance(pose, cap).0,
        })
        .min_by(|a, b| a.clearance.total_cmp(&b.clearance))
}

/// One plan to draw.
#[derive(Debug, Clone, Copy)]
pub struct PlanLayer<'a> {
    /// The plan's segments.
    pub segments: &'a [Segment],
    /// Its dense poses (body heading, side slip included), for the footprint outlines.
    pub poses: &'a [Pose2],
    /// Where the plan keeps the least clearance, marked with its value.
    pub min_clearance: Option<ClearancePoint>,
}

/// A polyline to draw over the map, such as a simulated robot's trace.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceLayer {
    /// Legend text.
    pub label: String,
    /// The points (m).
    pub points: Vec<Point2>,
    /// Line colour.
    pub colour: RGBColor,
}

/// Where a picture's map lies in its pixels, so a page that shows the SVG can turn a click
/// into world coordinates. Pixels count from the picture's top-left corner, x right and y
/// down; the world's y is up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotFrame {
    /// The whole picture's width (px).
    pub width_px: u32,
    /// The whole picture's height (px).
    pub height_px: u32,
    /// The map area's left edge (px).
    pub left_px: u32,
    /// The map area's top edge (px).
    pub top_px: u32,
    /// The map area's width (px).
    pub plot_width_px: u32,
    /// The map area's height (px).
    pub plot_height_px: u32,
    /// The world x at the map area's left edge (m).
    pub x_min: f64,
    /// The world x at its right edge (m).
    pub x_max: f64,
    /// The world y at its bottom edge (m).
    pub y_min: f64,
    /// The world y at its top edge (m).
    pub y_max: f64,
}

impl PlotFrame {
    /// The pixel (x right, y down) where the world point `p` (m) is drawn.
    pub fn to_px(&self, p: Point2) -> (f64, f64) {
        let u = (p.x - self.x_min) / (self.x_max - self.x_min);
        let v = (self.y_max - p.y) / (self.y_max - self.y_min);
        (
            f64::from(self.left_px) + u * f64::from(self.plot_width_px),
            f64::from(self.top_px) + v * f64::from(self.plot_height_px),
        )
    }

    /// The world point (m) drawn at the pixel `(x, y)` (x right, y down).
    pub fn to_world(&self, (x, y): (f64, f64)) -> Point2 {
        let u = (x - f64::from(self.left_px)) / f64::from(self.plot_width_px.max(1));
        let v = (y - f64::from(self.top_px)) / f64::from(self.plot_height_px.max(1));
        Point2::new(
            self.x_min + u * (self.x_max - self.x_min),
            self.y_max - v * (self.y_max - self.y_min),
        )
    }
}

/// The map picture of one plan on `grid` from `start` to `goal`: the plan with its
/// footprints and the pose of least clearance (by `checker`, the plan's own with its sensor
/// points, searched up to the plan's `min_clearance + slack` m), and the sensor points the
/// plan avoided.
pub fn plan_picture<'a>(
    (grid, checker): (&'a OccupancyGrid, &CollisionChecker),
    footprint: &'a Footprint,
    points: Vec<Point2>,
    (start, goal): (Pose2, Pose2),
    plan: &'a PlanResult,
    slack: f64,
) -> MapPicture<'a> {
    let mut picture = MapPicture::new(grid, footprint);
    picture.points = points;
    picture.start = Some(start);
    picture.goal = Some(goal);
    picture.plans.push(PlanLayer {
        segments: &plan.segments,
        poses: &plan.poses,
        min_clearance: min_clearance_point(checker, &plan.poses, plan.stats.min_clearance + slack),
    });
    picture
}

/// What one map picture shows.
#[derive(Debug, Clone)]
pub struct MapPicture<'a> {
    /// The map.
    pub grid: &'a OccupancyGrid,
    /// The vehicle's footprint, for the outlines.
    pub footprint: &'a Footprint,
    /// Title above the map.
    pub title: String,
    /// Start pose, drawn as a green dot with a heading arrow.
    pub start: Option<Pose2>,
    /// Goal pose, drawn as a red dot with a heading arrow.
    pub goal: Option<Pose2>,
    /// Plans, drawn in order.
    pub plans: Vec<PlanLayer<'a>>,
    /// Traces, drawn over the plans.
    pub traces: Vec<TraceLayer>,
    /// Sensor points the plan avoided (m), drawn as small dots.
    pub points: Vec<Point2>,
    /// Longest side of the drawn map (px); the map is downsampled to fit.
    pub max_side_px: u32,
    /// Travel between footprint outlines (m).
    pub outline_every: f64,
}

impl<'a> MapPicture<'a> {
    /// A picture of `grid` alone, at most 1000 px on a side, outlines every metre.
    pub fn new(grid: &'a OccupancyGrid, footprint: &'a Footprint) -> Self {
        Self {
            grid,
            footprint,
            title: String::new(),
            start: None,
            goal: None,
            plans: Vec::new(),
            traces: Vec::new(),
            points: Vec::new(),
            max_side_px: 1000,
            outline_every: 1.0,
        }
    }

    /// Where [`Self::to_svg`] draws the map in its pixels.
    pub fn frame(&self) -> PlotFrame {
        let blocks = Blocks::of(self.grid, self.max_side_px.max(1));
        let plot_w = (f64::from(blocks.cols) * blocks.px).round() as u32;
        let plot_h = (f64::from(blocks.rows) * blocks.px).round() as u32;
        let (x0, y0) = (self.grid.origin().x, self.grid.origin().y);
        PlotFrame {
            width_px: plot_w + LEFT_PX + RIGHT_PX + LEGEND_PX,
            height_px: plot_h + TITLE_PX + BOTTOM_PX,
            left_px: LEFT_PX,
            top_px: TITLE_PX,
            plot_width_px: plot_w,
            plot_height_px: plot_h,
            x_min: x0,
            x_max: x0 + blocks.width_m(),
            y_min: y0,
            y_max: y0 + blocks.height_m(),
        }
    }

    /// The picture as an SVG document.
    pub fn to_svg(&self) -> Result<String, VizError> {
        if !(self.outline_every.is_finite() && self.outline_every > 0.0) {
            return Err(VizError::NonFinite {
                what: "the outline spacing",
            });
        }
        let blocks = Blocks::of(self.grid, self.max_side_px.max(1));
        let frame = self.frame();
        let size = (frame.width_px, frame.height_px);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
            root.fill(&WHITE).map_err(VizError::drawing)?;
            let (top, body) = root.split_vertically(TITLE_PX);
            top.draw(&Text::new(
                self.title.clone(),
                (LEFT_PX as i32, 8),
                (FONT, 14).into_font(),
            ))
            .map_err(VizError::drawing)?;
            let (body, legend) = body.split_horizontally(size.0 - LEGEND_PX);
            draw_legend(&legend, &self.legend())?;
            let (x0, x1, y0, y1) = (frame.x_min, frame.x_max, frame.y_min, frame.y_max);
            let mut chart = ChartBuilder::on(&body)
                .margin_right(RIGHT_PX)
                .x_label_area_size(BOTTOM_PX)
                .y_label_area_size(LEFT_PX)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(VizError::drawing)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x (m)")
                .y_desc("y (m)")
                .label_style((FONT, 12))
                .draw()
                .map_err(VizError::drawing)?;
            self.draw_map(&mut chart, &blocks)?;
            self.draw_layers(&mut chart)?;
            root.present().map_err(VizError::drawing)?;
        }
        Ok(svg)
    }

    fn draw_map(&self, chart: &mut Chart<'_, '_>, blocks: &Blocks) -> Result<(), VizError> {
        let grey = RGBColor(60, 60, 60).filled();
        let runs = blocks.blocked_runs(self.grid);
        chart
            .draw_series(runs.into_iter().map(|(a, b)| Rectangle::new([a, b], grey)))
            .map_err(VizError::drawing)?;
        // The map's own border, where the blocks may overhang it.
        let (x0, y0) = (self.grid.origin().x, self.grid.origin().y);
        let (w, h) = self.grid.extent();
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x0, y0), (x0 + w, y0 + h)],
                BLACK.stroke_width(1),
            )))
            .map_err(VizError::drawing)?;
        Ok(())
    }

    fn draw_layers(&self, chart: &mut Chart<'_, '_>) -> Result<(), VizError> {
        let dot = POINT_COLOUR.filled();
        chart
            .draw_series(self.points.iter().map(|p| Circle::new((p.x, p.y), 2, dot)))
            .map_err(VizError::drawing)?;
        for plan in &self.plans {
            self.draw_outlines(chart, plan)?;
            draw_segments(chart, plan.segments)?;
        }
        for trace in &self.traces {
            let style = trace.colour.stroke_width(TRACE_WIDTH);
            chart
                .draw_series(LineSeries::new(
                    trace.points.iter().map(|p| (p.x, p.y)),
                    style,
                ))
                .map_err(VizError::drawing)?;
        }
        for plan in &self.plans {
            if let Some(m) = plan.min_clearance {
                self.draw_clearance(chart, m)?;
            }
        }
        let ends = [(self.start, GREEN, "start"), (self.goal, RED, "goal")];
        for (pose, colour, name) in ends {
            if let Some(p) = pose {
                draw_end(chart, p, colour, name)?;
            }
        }
        for plan in &self.plans {
            draw_pivots(chart, plan.segments)?;
        }
        Ok(())
    }

    /// The legend's entries: the traces, then the kinds and the reverse dashes if a plan is
    /// drawn.
    fn legend(&self) -> Vec<(String, ShapeStyle, bool)> {
        let mut entries: Vec<(String, ShapeStyle, bool)> = self
            .traces
            .iter()
            .map(|t| (t.label.clone(), t.colour.stroke_width(TRACE_WIDTH), false))
            .collect();
        if !self.points.is_empty() {
            entries.push(("sensor points".into(), POINT_COLOUR.stroke_width(3), false));
        }
        if !self.plans.is_empty() {
            let kinds = [
                SegmentKind::Line,
                SegmentKind::Arc,
                SegmentKind::Transition,
                SegmentKind::Pivot,
            ];
            for kind in kinds {
                entries.push((
                    kind_name(kind).into(),
                    kind_colour(kind).stroke_width(3),
                    false,
                ));
            }
            let grey = RGBColor(90, 90, 90).stroke_width(3);
            entries.push(("reverse".into(), grey, true));
            let outline = RGBColor(120, 120, 120).stroke_width(1);
            entries.push(("footprint".into(), outline, false));
        }
        entries
    }

    /// Footprint outlines along one plan.
    fn draw_outlines(&self, chart: &mut Chart<'_, '_>, plan: &PlanLayer) -> Result<(), VizError> {
        let mut at = outline_poses(plan.poses, self.outline_every);
        at.extend(stop_poses(plan.segments));
        let style = RGBColor(120, 120, 120).stroke_width(1);
        chart
            .draw_series(at.into_iter().map(|p| outline(self.footprint, p, style)))
            .map_err(VizError::drawing)?;
        Ok(())
    }

    fn draw_clearance(&self, chart: &mut Chart<'_, '_>, m: ClearancePoint) -> Result<(), VizError> {
        let purple = RGBColor(148, 0, 211);
        chart
            .draw_series([outline(self.footprint, m.pose, purple.stroke_width(2))])
            .map_err(VizError::drawing)?;
        let at = (m.pose.x, m.pose.y);
        chart
            .draw_series([EmptyElement::at(at)
                + Circle::new((0, 0), 4, purple.filled())
                + Text::new(
                    format!("min clearance {:.3} m", m.clearance),
                    (8, -18),
                    (FONT, 13).into_font().color(&purple),
                )])
            .map_err(VizError::drawing)?;
        Ok(())
    }
}

/// The chart every map element is drawn on.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The drawn map's blocks: `k x k` cells each, `px` pixels on a side (at most
/// [`MAX_BLOCK_PX`], so a small map is not blown up into a few huge cells).
struct Blocks {
    k: usize,
    cols: u32,
    rows: u32,
    px: f64,
    resolution: f64,
    origin: Point2,
}

impl Blocks {
    fn of(grid: &OccupancyGrid, max_side: u32) -> Self {
        let longest = grid.width().max(grid.height()).max(1);
        let k = longest.div_ceil(max_side as usize).max(1);
        let cols = grid.width().div_ceil(k).max(1) as u32;
        let rows = grid.height().div_ceil(k).max(1) as u32;
        let px = (f64::from(max_side) / f64::from(cols.max(rows))).min(MAX_BLOCK_PX);
        Self {
            k,
            cols,
            rows,
            px,
            resolution: grid.resolution(),
            origin: grid.origin(),
        }
    }

    fn side_m(&self) -> f64 {
        self.k as f64 * self.resolution
    }

    fn width_m(&self) -> f64 {
        f64::from(self.cols) * self.side_m()
    }

    fn height_m(&self) -> f64 {
        f64::from(self.rows) * self.side_m()
    }

    fn blocked(&self, grid: &OccupancyGrid, bi: usize, bj: usize) -> bool {
        let (i0, j0) = (bi * self.k, bj * self.k);
        let (i1, j1) = (
            (i0 + self.k).min(grid.width()),
            (j0 + self.k).min(grid.height()),
        );
        (j0..j1).any(|j| (i0..i1).any(|i| grid.is_blocked(i as i64, j as i64)))
    }

    /// Rectangles (lower-left, upper-right corners, m) of each row's runs of blocked blocks.
    fn blocked_runs(&self, grid: &OccupancyGrid) -> Vec<((f64, f64), (f64, f64))> {
        let side = self.side_m();
        let mut runs = Vec::new();
        for bj in 0..self.rows as usize {
            let y0 = self.origin.y + bj as f64 * side;
            let mut start = None;
            for bi in 0..=self.cols as usize {
                let blocked = bi < self.cols as usize && self.blocked(grid, bi, bj);
                match (blocked, start) {
                    (true, None) => start = Some(bi),
                    (false, Some(s)) => {
                        let x0 = self.origin.x + s as f64 * side;
                        let x1 = self.origin.x + bi as f64 * side;
                        runs.push(((x0, y0), (x1, y0 + side)));
                        start = None;
                    }
                    _ => {}
                }
            }
        }
        runs
    }
}

/// Poses about every `every` m of travel along `poses`, and the last one.
fn outline_poses(poses: &[Pose2], every: f64) -> Vec<Pose2> {
    let mut out = Vec::new();
    let mut next = 0.0;
    let mut travelled = 0.0;
    for (k, p) in poses.iter().enumerate() {
        if k > 0 {
            travelled += p.position().distance(poses[k - 1].position());
        }
        // Round-off in the running sum must not skip a pose that lies on the spacing.
        if travelled >= next - 1e-9 {
            out.push(*p);
            next = travelled + every;
        }
    }
    out.extend(poses.last());
    out
}

/// Where the robot stops: before and after every pivot, and at every cusp.
fn stop_poses(segments: &[Segment]) -> Vec<Pose2> {
    let mut out = Vec::new();
    for (k, s) in segments.iter().enumerate() {
        if s.is_pivot() {
            out.push(s.start);
            out.push(s.end());
        } else if let Some(prev) = k.checked_sub(1).map(|i| &segments[i]) {
            if !prev.is_pivot() && prev.direction() != s.direction() {
                out.push(s.start);
            }
        }
    }
    out
}

fn outline(footprint: &Footprint, pose: Pose2, style: ShapeStyle) -> PathElement<(f64, f64)> {
    let c = footprint.corners(pose);
    let ring: Vec<(f64, f64)> = c.iter().chain(&c[..1]).map(|p| (p.x, p.y)).collect();
    PathElement::new(ring, style)
}

/// Each segment sampled and drawn in its kind's colour, dashed in reverse.
fn draw_segments(chart: &mut Chart<'_, '_>, segments: &[Segment]) -> Result<(), VizError> {
    for s in segments {
        let colour = kind_colour(s.kind());
        if s.is_pivot() {
            continue; // drawn over the ends by draw_pivots
        }
        let n = (s.length() / DRAW_STEP).ceil().max(1.0) as usize;
        let points: Vec<(f64, f64)> = (0..=n)
            .map(|i| s.pose_at(s.length() * i as f64 / n as f64))
            .map(|p| (p.x, p.y))
            .collect();
        let style = colour.stroke_width(3);
        if s.direction() < 0 {
            chart
                .draw_series(DashedLineSeries::new(points, 6, 4, style))
                .map_err(VizError::drawing)?;
        } else {
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(VizError::drawing)?;
        }
    }
    Ok(())
}

/// Pivots as rings, so the start and goal dots beneath them stay visible.
fn draw_pivots(chart: &mut Chart<'_, '_>, segments: &[Segment]) -> Result<(), VizError> {
    let style = kind_colour(SegmentKind::Pivot).stroke_width(2);
    let pivots = segments.iter().filter(|s| s.is_pivot());
    chart
        .draw_series(pivots.map(|s| Circle::new((s.start.x, s.start.y), 8, style)))
        .map_err(VizError::drawing)?;
    Ok(())
}

fn draw_end(
    chart: &mut Chart<'_, '_>,
    p: Pose2,
    colour: RGBColor,
    name: &str,
) -> Result<(), VizError> {
    let tip = (p.x + ARROW * p.yaw.cos(), p.y + ARROW * p.yaw.sin());
    chart
        .draw_series([PathElement::new(
            vec![(p.x, p.y), tip],
            colour.stroke_width(2),
        )])
        .map_err(VizError::drawing)?;
    chart
        .draw_series([EmptyElement::at((p.x, p.y))
            + Circle::new((0, 0), 5, colour.filled())
            + Text::new(name.to_string(), (7, 4), (FONT, 13).into_font())])
        .map_err(VizError::drawing)?;
    Ok(())
}

/// The legend in its own strip right of the map: a line sample and the label per entry.
fn draw_legend(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    entries: &[(String, ShapeStyle, bool)],
) -> Result<(), VizError> {
    for (k, (label, style, dashed)) in entries.iter().enumerate() {
        let y = 24 + 20 * k as i32;
        let line = vec![(6, y), (30, y)];
        if *dashed {
            area.draw(&DashedPathElement::new(line, 6, 4, *style))
        } else {
            area.draw(&PathElement::new(line, *style))
        }
        .map_err(VizError::drawing)?;
        area.draw(&Text::new(
            label.clone(),
            (36, y - 7),
            (FONT, 12).into_font(),
        ))
        .map_err(VizError::drawing)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Cell, MapLimits};

    #[test]
    fn one_occupied_cell_blocks_its_whole_block() {
        let mut grid = OccupancyGrid::filled(
            3000,
            10,
            0.05,
            Pose2::default(),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap();
        grid.set(7, 2, Cell::Occupied);
        let blocks = Blocks::of(&grid, 1000);
        assert_eq!((blocks.k, blocks.cols, blocks.rows), (3, 1000, 4));
        let runs = blocks.blocked_runs(&grid);
        // Cell (7, 2) lies in block (2, 0): x from 6 to 9 cells, y from 0 to 3 cells.
        assert_eq!(runs.len(), 1);
        let ((x0, y0), (x1, y1)) = runs[0];
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(x0, 0.30) && close(x1, 0.45) && close(y0, 0.0) && close(y1, 0.15));
    }

    #[test]
    fn the_frame_puts_a_pose_where_the_picture_draws_it() {
        let grid = OccupancyGrid::filled(
            300,
            200,
            0.05,
            Pose2::new(-2.0, 1.0, 0.0),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap();
        let footprint = Footprint::from_vehicle(&crate::model::Vehicle::default()).unwrap();
        let mut picture = MapPicture::new(&grid, &footprint);
        let start = Pose2::new(3.0, 7.5, 0.0);
        picture.start = Some(start);
        let svg = picture.to_svg().unwrap();
        let frame = picture.frame();
        assert!(svg.contains(&format!(
            "width=\"{}\" height=\"{}\"",
            frame.width_px, frame.height_px
        )));
        // The start dot: the only filled circle of radius 5.
        let dot = svg.find("r=\"5\"").expect("the start dot");
        let tag = &svg[svg[..dot].rfind('<').unwrap()..dot];
        let number = |name: &str| -> f64 {
            let from = tag.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
            tag[from..from + tag[from..].find('"').unwrap()]
                .parse()
                .unwrap()
        };
        let (px, py) = frame.to_px(start.position());
        assert!((number("cx") - px).abs() <= 1.0, "{tag} vs {px}");
        assert!((number("cy") - py).abs() <= 1.0, "{tag} vs {py}");
        let back = frame.to_world((px, py));
        assert!(back.distance(start.position()) < 1e-9);
    }

    #[test]
    fn outlines_come_every_metre_and_at_the_end() {
        let poses: Vec<Pose2> = (0..=50)
            .map(|i| Pose2::new(0.1 * i as f64, 0.0, 0.0))
            .collect();
        let at = outline_poses(&poses, 1.0);
        let xs: Vec<f64> = at.iter().map(|p| p.x).collect();
        assert_eq!(xs.len(), 7); // 0, 1, ..., 5 and the end again
        for (k, x) in xs.iter().take(6).enumerate() {
            assert!((x - k as f64).abs() < 1e-9, "{xs:?}");
        }
    }
}

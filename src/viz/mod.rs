//! Pictures as SVG (feature `viz`): a map with planned paths and simulated traces
//! ([`map_svg`]), sprocket, steering and speed profiles over time ([`profile_svg`]), and the
//! planning time histogram of a benchmark ([`histogram_svg`]).
//!
//! Every picture is drawn with `plotters` on its SVG backend and returned as a `String`.
//! Text is written as SVG `<text>` elements that the viewer renders, so no font library is
//! needed to draw; plotters only estimates label widths for its layout. World coordinates
//! are metres with x right and y up, as everywhere in the crate.

pub mod histogram_svg;
pub mod map_svg;
pub mod profile_svg;

pub use histogram_svg::histogram_svg;
pub use map_svg::{
    min_clearance_point, plan_picture, ClearancePoint, MapPicture, PlanLayer, PlotFrame, TraceLayer,
};
pub use profile_svg::{actuator_profile_svg, profile_svg, steering_profile_svg};

use crate::plan::SegmentKind;
use plotters::style::RGBColor;
use thiserror::Error;

/// Why a picture could not be drawn.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VizError {
    /// Nothing to draw: a profile without samples or a histogram without values.
    #[error("nothing to draw: {what} is empty")]
    Empty {
        /// What was empty.
        what: &'static str,
    },
    /// A value to draw is NaN or infinite.
    #[error("cannot draw {what}: it is not a finite number")]
    NonFinite {
        /// What was not finite.
        what: &'static str,
    },
    /// A profile drawn for a vehicle of the other kind (sprockets for a tricycle, say).
    #[error("cannot draw the profile: it is not of the vehicle's kind")]
    KindMismatch,
    /// The plotting library failed (it reports layout and backend errors as text).
    #[error("drawing failed: {0}")]
    Drawing(String),
}

impl VizError {
    /// Wraps any plotters error.
    pub(crate) fn drawing(e: impl std::fmt::Display) -> Self {
        VizError::Drawing(e.to_string())
    }
}

/// The colour a segment kind is drawn in, the same in every picture.
pub fn kind_colour(kind: SegmentKind) -> RGBColor {
    match kind {
        SegmentKind::Line => RGBColor(31, 119, 180),
        SegmentKind::Arc => RGBColor(44, 160, 44),
        SegmentKind::Transition => RGBColor(255, 127, 14),
        SegmentKind::Pivot => RGBColor(214, 39, 40),
    }
}

/// The lower-case name of a segment kind, as in the JSON output.
pub fn kind_name(kind: SegmentKind) -> &'static str {
    match kind {
        SegmentKind::Line => "line",
        SegmentKind::Arc => "arc",
        SegmentKind::Transition => "transition",
        SegmentKind::Pivot => "pivot",
    }
}

/// The font family of every label: the viewer's sans-serif face.
pub(crate) const FONT: &str = "sans-serif";

//! A small dependency-free SVG writer: stacked line-plot panels and heat maps.
//!
//! Output is deterministic (same input → same bytes): coordinates are written with two
//! fixed decimals, element order follows input order, and no timestamps or random ids are
//! used. Colours: Okabe–Ito (colour-blind friendly) for series, a viridis approximation for
//! heat maps.
//!
//! Modules: `ticks` (tick sets, label format, linear scales), `writer` (elements, escaping,
//! caption and axes), `line_plot` and `heat_map`.

mod heat_map;
mod line_plot;
mod ticks;
mod writer;

pub use heat_map::{heat_map, viridis};
pub use line_plot::line_plot;
pub use ticks::{format_tick, nice_ticks, nice_ticks_within};

/// One line of a panel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Data points `(x, y)`; a non-finite coordinate breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Draw dashed instead of solid.
    pub dashed: bool,
    /// Draw a marker (circle) at every point and no line: isolated points such as baselines.
    pub markers: bool,
}

/// One plot panel (axes, lines, legend).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title above the axes.
    pub title: String,
    /// x axis label, with units, e.g. `"t (s)"`.
    pub x_label: String,
    /// y axis label, with units.
    pub y_label: String,
    /// The lines, drawn in order with palette colours `PALETTE[i % 8]`.
    pub series: Vec<Series>,
    /// optional horizontal band to shade (y_lo, y_hi), e.g. the 5% tolerance band
    pub band: Option<(f64, f64)>,
    /// optional fixed y range
    pub y_range: Option<(f64, f64)>,
}

/// Okabe–Ito palette, reordered so that the first colours read well on white (yellow last).
pub(crate) const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

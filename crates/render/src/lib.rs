//! Pictures of the maps, values in and text or bytes out (the `hybridmap` binary writes
//! them): the planar and hybrid grids as images, the topological map over its grid and a
//! plane map's room outline as SVG, and `report.html`, one self-contained page of a whole
//! hybrid run.

mod colours;
mod map_svg;
mod outline_svg;
mod report;
mod report_maps;
mod topology_svg;

pub use colours::{label_colour, room_colour};
pub use map_svg::{MapCanvas, PATH_COLOUR, ROUTE_COLOUR, tick_step_m};
pub use outline_svg::outline_svg;
pub use report::report_html;
pub use topology_svg::{map_image, topology_svg, topology_svg_over};

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// An image could not be encoded.
    #[error("cannot encode an image: {0}")]
    Image(String),
    /// Text could not be formatted.
    #[error(transparent)]
    Format(#[from] std::fmt::Error),
}

/// `text` with the characters HTML and SVG reserve escaped.
pub(crate) fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// An example route the report shows on both grids.
#[derive(Debug, Clone)]
pub struct ExampleRoute {
    /// What the start and the goal are, for the caption.
    pub between: String,
    /// On the planar grid alone, then on the hybrid grid.
    pub planar: ExampleLeg,
    /// See `planar`.
    pub hybrid: ExampleLeg,
}

/// The example route on one grid.
#[derive(Debug, Clone)]
pub enum ExampleLeg {
    /// A route: its path (map frame), length in metres, planning time in milliseconds, and
    /// whether it collides with the true world (unknown without a truth).
    Found {
        /// The path.
        path: Vec<hybridmap_geometry::Point2>,
        /// Metres.
        length_m: f64,
        /// Milliseconds.
        time_ms: f64,
        /// Against the truth.
        collides: Option<bool>,
    },
    /// No route, and why.
    None(String),
}

impl ExampleLeg {
    /// One line on it.
    pub fn describe(&self) -> String {
        match self {
            ExampleLeg::Found {
                length_m,
                time_ms,
                collides,
                ..
            } => format!(
                "{length_m:.2} m, planned in {time_ms:.2} ms{}",
                match collides {
                    Some(true) => ", collides with the true world",
                    Some(false) => ", clear of the true world",
                    None => "",
                }
            ),
            ExampleLeg::None(why) => format!("no route: {why}"),
        }
    }
}

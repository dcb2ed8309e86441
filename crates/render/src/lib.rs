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
pub use map_svg::{MapCanvas, PATH_COLOUR, tick_step_m};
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

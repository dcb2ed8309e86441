//! Maps drawn in metres: the frame that turns map coordinates into SVG units (one unit per
//! grid cell, y down as in the image), with a margin for metric axes, the axes themselves,
//! a scale bar, and the robot's path with its numbered scan stops.

use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_geometry::{Point2, Pose2};
use std::fmt::Write as _;

/// The colour of the robot's path and its stops.
pub const PATH_COLOUR: &str = "rgb(0,150,160)";

/// The colour of a planned route.
pub const ROUTE_COLOUR: &str = "rgb(200,0,200)";

/// The drawing frame of one map.
#[derive(Debug, Clone)]
pub struct MapCanvas {
    /// Columns and rows of the map.
    width: f64,
    height: f64,
    resolution_m: f64,
    origin: Pose2,
    map_from_world: Pose2,
    /// Size of the axis labels, SVG units; strokes and margins follow it.
    font: f64,
    left: f64,
    bottom: f64,
    pad: f64,
}

/// A round step for ticks over `extent_m`: 1, 2 or 5 times a power of ten, at most about
/// eight ticks.
pub fn tick_step_m(extent_m: f64) -> f64 {
    let raw = (extent_m / 8.0).max(1e-3);
    let decade = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|k| k * decade)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * decade)
}

/// A number of metres as a tick shows it: no trailing zeros.
fn metres(v: f64) -> String {
    let t = format!("{v:.2}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" { "0".into() } else { t.into() }
}

impl MapCanvas {
    /// The canvas of `map`.
    pub fn of(map: &OccupancyMap) -> MapCanvas {
        let (width, height) = (map.width.max(1) as f64, map.height.max(1) as f64);
        let font = (width.max(height) / 38.0).max(6.0);
        MapCanvas {
            width,
            height,
            resolution_m: map.resolution_m,
            origin: map.origin,
            map_from_world: map.origin.inverse(),
            font,
            left: 3.6 * font,
            bottom: 3.4 * font,
            pad: 0.8 * font,
        }
    }

    /// The width of a line, SVG units.
    pub fn stroke(&self) -> f64 {
        self.font / 8.0
    }

    /// Where a map-frame point is drawn.
    pub fn to_svg(&self, p: Point2) -> (f64, f64) {
        let local = self.map_from_world.transform_point(p);
        (
            self.left + local.x / self.resolution_m,
            self.pad + self.height - local.y / self.resolution_m,
        )
    }

    /// The opening `<svg>` tag, sized to the map and its margins, titled `title`.
    pub fn open(&self, title: &str) -> String {
        let (w, h) = (
            self.left + self.width + self.pad,
            self.pad + self.height + self.bottom,
        );
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w:.0} {h:.0}\" \
             width=\"{w:.0}\" height=\"{h:.0}\"><title>{}</title>\
             <rect width=\"{w:.0}\" height=\"{h:.0}\" fill=\"white\"/>\n",
            crate::escape(title)
        )
    }

    /// The map's image (a data URI or a PNG's base64 with its prefix) over the cells.
    pub fn image(&self, href: &str) -> String {
        format!(
            "<image x=\"{:.1}\" y=\"{:.1}\" width=\"{}\" height=\"{}\" href=\"{href}\" \
             preserveAspectRatio=\"none\" style=\"image-rendering:pixelated\"/>\n",
            self.left, self.pad, self.width, self.height
        )
    }

    /// A frame around the map, ticks and labels in metres (the map frame's x along the
    /// bottom, y up the left), and a scale bar under it.
    pub fn axes(&self) -> String {
        let res = self.resolution_m;
        let (w_m, h_m) = (self.width * res, self.height * res);
        let step = tick_step_m(w_m.max(h_m));
        let (x0, y0) = (self.left, self.pad);
        let (x1, y1) = (x0 + self.width, y0 + self.height);
        let (f, sw) = (self.font, self.stroke());
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<rect x=\"{x0:.1}\" y=\"{y0:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" \
             stroke=\"rgb(90,90,90)\" stroke-width=\"{sw:.2}\"/>",
            self.width, self.height
        );
        // Grid-aligned ticks: the map frame's coordinate of each column and row edge.
        let (ox, oy) = (self.origin.x, self.origin.y);
        let style =
            format!("font-size=\"{f:.1}\" font-family=\"sans-serif\" fill=\"rgb(60,60,60)\"");
        let mut v = (ox / step).ceil() * step;
        while v <= ox + w_m + 1e-9 {
            let x = x0 + (v - ox) / res;
            let _ = writeln!(
                s,
                "<line x1=\"{x:.1}\" y1=\"{y1:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"rgb(90,90,90)\" \
                 stroke-width=\"{sw:.2}\"/><text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\" {style}>{}</text>",
                y1 + 0.4 * f,
                y1 + 1.4 * f,
                metres(v)
            );
            v += step;
        }
        let mut v = (oy / step).ceil() * step;
        while v <= oy + h_m + 1e-9 {
            let y = y1 - (v - oy) / res;
            let _ = writeln!(
                s,
                "<line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{x0:.1}\" y2=\"{y:.1}\" stroke=\"rgb(90,90,90)\" \
                 stroke-width=\"{sw:.2}\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" {style}>{}</text>",
                x0 - 0.4 * f,
                x0 - 0.6 * f,
                y + 0.35 * f,
                metres(v)
            );
            v += step;
        }
        let _ = writeln!(
            s,
            "<text x=\"{x1:.1}\" y=\"{:.1}\" text-anchor=\"end\" {style}>x, y in metres</text>",
            y1 + 2.9 * f
        );
        s.push_str(&self.scale_bar(step));
        s
    }

    /// A bar `length_m` long under the map's lower left corner, below the tick labels,
    /// where it hides nothing of the map.
    fn scale_bar(&self, length_m: f64) -> String {
        let f = self.font;
        let len = length_m / self.resolution_m;
        let (x0, y) = (self.left, self.pad + self.height + 2.3 * f);
        format!(
            "<rect x=\"{x0:.1}\" y=\"{y:.1}\" width=\"{len:.1}\" height=\"{:.1}\" fill=\"black\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"{f:.1}\" font-family=\"sans-serif\">{} m</text>\n",
            0.4 * f,
            x0 + len + 0.5 * f,
            y + 0.6 * f,
            metres(length_m)
        )
    }

    /// Map-frame points as an SVG `points` list.
    pub fn points(&self, path: &[Point2]) -> String {
        path.iter()
            .map(|&p| {
                let (x, y) = self.to_svg(p);
                format!("{x:.1},{y:.1}")
            })
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// A planned route: a thick line from a ring at its start to a disc at its goal.
    pub fn route(&self, path: &[Point2]) -> String {
        let sw = self.stroke();
        let mut s = format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{ROUTE_COLOUR}\" stroke-width=\"{:.2}\" \
             stroke-linejoin=\"round\" stroke-linecap=\"round\"/>\n",
            self.points(path),
            3.0 * sw
        );
        if let (Some(&a), Some(&b)) = (path.first(), path.last()) {
            let ((ax, ay), (bx, by)) = (self.to_svg(a), self.to_svg(b));
            let _ = writeln!(
                s,
                "<circle cx=\"{ax:.1}\" cy=\"{ay:.1}\" r=\"{:.1}\" fill=\"white\" stroke=\"{ROUTE_COLOUR}\" \
                 stroke-width=\"{:.2}\"/><circle cx=\"{bx:.1}\" cy=\"{by:.1}\" r=\"{:.1}\" fill=\"{ROUTE_COLOUR}\"/>",
                0.5 * self.font,
                2.0 * sw,
                0.5 * self.font
            );
        }
        s
    }

    /// The robot's path as a line and its scan stops as numbered discs.
    pub fn path(&self, path: &[Point2], stops: &[(usize, Point2)]) -> String {
        let (f, sw) = (self.font, self.stroke());
        let mut s = String::new();
        if path.len() > 1 {
            let _ = writeln!(
                s,
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{PATH_COLOUR}\" stroke-width=\"{:.2}\" \
                 stroke-opacity=\"0.8\" stroke-linejoin=\"round\"/>",
                self.points(path),
                2.0 * sw
            );
        }
        for &(index, p) in stops {
            let (x, y) = self.to_svg(p);
            let _ = writeln!(
                s,
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{:.1}\" fill=\"{PATH_COLOUR}\" stroke=\"white\" \
                 stroke-width=\"{sw:.2}\"/><text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\" \
                 font-size=\"{:.1}\" font-family=\"sans-serif\" font-weight=\"bold\" fill=\"white\">{index}</text>",
                0.75 * f,
                y + 0.3 * f,
                0.85 * f
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_few() {
        for (extent, step) in [
            (0.3, 0.05),
            (7.0, 1.0),
            (12.0, 2.0),
            (40.0, 5.0),
            (113.0, 20.0),
        ] {
            assert!(
                (tick_step_m(extent) - step).abs() < 1e-12,
                "{extent}: {}",
                tick_step_m(extent)
            );
            assert!(extent / tick_step_m(extent) <= 8.0 + 1e-9);
        }
        assert_eq!(metres(2.50), "2.5");
        assert_eq!(metres(-0.0), "0");
        assert_eq!(metres(10.0), "10");
    }

    #[test]
    fn a_point_lands_on_its_cell_and_the_axes_label_the_map_frame() {
        let map = OccupancyMap {
            width: 200,
            height: 100,
            resolution_m: 0.05,
            origin: Pose2::new(-3.0, -1.0, 0.0),
            cells: vec![0; 200 * 100],
        };
        let c = MapCanvas::of(&map);
        // The map frame's origin is 3 m right and 1 m up of the lower-left corner.
        let (x, y) = c.to_svg(Point2::origin());
        assert!((x - (c.left + 60.0)).abs() < 1e-9 && (y - (c.pad + 80.0)).abs() < 1e-9);
        let axes = c.axes();
        // 10 x 5 m: ticks every 2 m, x from -3 to 7 m, y from -1 to 4 m.
        for label in [">-2<", ">0<", ">6<", ">2<", ">4<", ">2 m<"] {
            assert!(axes.contains(label), "{label} missing");
        }
    }
}

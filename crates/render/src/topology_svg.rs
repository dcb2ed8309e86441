//! The topological map drawn over its grid, as SVG.

use crate::RenderError;
use crate::colours::room_colour;
use crate::map_svg::MapCanvas;
use base64::Engine;
use hybridmap_formats::map_server::{OccupancyMap, png_bytes};
use hybridmap_geometry::Point2;
use hybridmap_topology::graph::TopologicalMap;
use std::fmt::Write as _;

/// An SVG of the graph drawn over the map: the map image, the rooms' outlines tinted, the
/// doors in red, and the graph's nodes and edges, with metric axes and a scale bar. One SVG
/// unit is one map cell; y points down as in the image.
pub fn topology_svg(map: &OccupancyMap, topo: &TopologicalMap) -> Result<String, RenderError> {
    topology_svg_over(map, &map_image(map)?, topo)
}

/// The map as the PNG [`topology_svg_over`] draws on, base64-encoded: it needs only the
/// map, so it can be made while the rooms are found.
pub fn map_image(map: &OccupancyMap) -> Result<String, RenderError> {
    let png = png_bytes(map).map_err(RenderError::Image)?;
    Ok(base64::engine::general_purpose::STANDARD.encode(&png))
}

/// [`topology_svg`] over the map image `b64` from [`map_image`].
pub fn topology_svg_over(
    map: &OccupancyMap,
    b64: &str,
    topo: &TopologicalMap,
) -> Result<String, RenderError> {
    let canvas = MapCanvas::of(map);
    let mut s = canvas.open("rooms and doors");
    s.push_str(&canvas.image(&format!("data:image/png;base64,{b64}")));
    s.push_str(&topology_overlay(&canvas, topo)?);
    s.push_str(&canvas.axes());
    writeln!(s, "</svg>")?;
    Ok(s)
}

/// The rooms (tinted outlines, dashed rectangles), the doors (red) and the graph (blue, a
/// numbered node per room) on `canvas`.
pub(crate) fn topology_overlay(
    canvas: &MapCanvas,
    topo: &TopologicalMap,
) -> Result<String, RenderError> {
    let to_svg = |p: Point2| canvas.to_svg(p);
    let points = |vertices: &[Point2]| canvas.points(vertices);
    let mut s = String::new();
    let stroke = canvas.stroke();
    for r in &topo.rooms {
        let (cr, cg, cb) = room_colour(r.id);
        writeln!(
            s,
            r#"<polygon points="{}" fill="rgb({cr},{cg},{cb})" fill-opacity="0.35" stroke="rgb({cr},{cg},{cb})" stroke-width="{stroke:.2}"/>"#,
            points(&r.polygon.vertices)
        )?;
        if r.is_rectangular {
            writeln!(
                s,
                r#"<polygon points="{}" fill="none" stroke="rgb(40,40,40)" stroke-dasharray="{:.1}" stroke-width="{:.2}"/>"#,
                points(&r.rectangle.polygon().vertices),
                3.0 * stroke,
                stroke * 0.6
            )?;
        }
    }
    let centroid_of = |id: u32| {
        topo.rooms
            .iter()
            .find(|r| r.id == id)
            .map(|r| to_svg(r.centroid))
    };
    for d in &topo.doors {
        let (ax, ay) = to_svg(d.segment.a);
        let (bx, by) = to_svg(d.segment.b);
        let (mx, my) = ((ax + bx) / 2.0, (ay + by) / 2.0);
        for room in d.rooms {
            if let Some((cx, cy)) = centroid_of(room) {
                writeln!(
                    s,
                    r#"<line x1="{cx:.1}" y1="{cy:.1}" x2="{mx:.1}" y2="{my:.1}" stroke="{GRAPH_COLOUR}" stroke-width="{stroke:.2}"/>"#
                )?;
            }
        }
        writeln!(
            s,
            r#"<line x1="{ax:.1}" y1="{ay:.1}" x2="{bx:.1}" y2="{by:.1}" stroke="{DOOR_COLOUR}" stroke-width="{:.2}"/>"#,
            2.0 * stroke
        )?;
    }
    for r in &topo.rooms {
        let (cx, cy) = to_svg(r.centroid);
        writeln!(
            s,
            r#"<circle cx="{cx:.1}" cy="{cy:.1}" r="{:.1}" fill="{GRAPH_COLOUR}"/><text x="{cx:.1}" y="{:.1}" font-size="{:.1}" font-family="sans-serif" text-anchor="middle" fill="white">{}</text>"#,
            5.0 * stroke,
            cy + 2.0 * stroke,
            5.5 * stroke,
            r.id
        )?;
    }
    Ok(s)
}

/// The colour of the doors.
pub const DOOR_COLOUR: &str = "rgb(220,30,30)";
/// The colour of the graph's nodes and edges.
pub const GRAPH_COLOUR: &str = "rgb(30,60,160)";

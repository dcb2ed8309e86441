//! The figures of `report.html`: the two grids with the robot's path and stops, the two
//! topological maps with one room numbering, each stop's planes on one common scale, and
//! the legends that name every colour they use.

use crate::RenderError;
use crate::colours::label_colour;
use crate::escape;
use crate::map_svg::{MapCanvas, PATH_COLOUR, ROUTE_COLOUR, tick_step_m};
use crate::topology_svg::{DOOR_COLOUR, GRAPH_COLOUR, map_image, topology_overlay};
use crate::{ExampleLeg, ExampleRoute};
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_geometry::Point2;
use hybridmap_pipeline::HybridRun;
use hybridmap_planes::{PlaneLabel, PlaneMap};
use hybridmap_topology::graph::TopologicalMap;
use std::fmt::Write as _;

/// What a legend shows beside a label.
pub(crate) enum Swatch {
    /// A filled square.
    Fill(String),
    /// A line.
    Line(String),
    /// A dashed line.
    Dashed(String),
    /// A disc.
    Disc(String),
}

/// A legend: each swatch and its label kept on one line together.
pub(crate) fn legend(items: &[(Swatch, &str)]) -> String {
    let mut s = String::from("<p class=\"key\">");
    for (swatch, label) in items {
        let style = match swatch {
            Swatch::Fill(c) => format!("background:{c}"),
            Swatch::Line(c) => format!("height:0.25em;border:none;background:{c}"),
            Swatch::Dashed(c) => format!("height:0;border:none;border-top:0.15em dashed {c}"),
            Swatch::Disc(c) => format!("border-radius:50%;background:{c}"),
        };
        let _ = write!(
            s,
            "<span class=\"item\"><span class=\"sw\" style=\"{style}\"></span>{}</span>",
            escape(label)
        );
    }
    s.push_str("</p>\n");
    s
}

/// The cells of an occupancy grid as a legend names them.
fn cell_items() -> Vec<(Swatch, &'static str)> {
    vec![
        (Swatch::Fill("rgb(254,254,254)".into()), "free"),
        (Swatch::Fill("rgb(0,0,0)".into()), "occupied"),
        (Swatch::Fill("rgb(205,205,205)".into()), "unknown"),
    ]
}

/// The robot's path and stops as a legend names them.
fn path_items() -> Vec<(Swatch, &'static str)> {
    vec![
        (Swatch::Line(PATH_COLOUR.into()), "robot's path (SLAM)"),
        (Swatch::Disc(PATH_COLOUR.into()), "scan stop, numbered"),
    ]
}

/// Every `step`-th position of the SLAM trajectory (at most about 2,000), and the last.
fn path_points(run: &HybridRun) -> Vec<Point2> {
    let t = &run.slam.trajectory;
    let step = t.len().div_ceil(2000).max(1);
    let mut pts: Vec<Point2> = t
        .iter()
        .step_by(step)
        .map(|(_, p)| p.translation())
        .collect();
    if let Some((_, last)) = t.last() {
        pts.push(last.translation());
    }
    pts
}

/// The scan stops: their indices and positions.
fn stop_points(run: &HybridRun) -> Vec<(usize, Point2)> {
    run.stops
        .iter()
        .map(|s| (s.index, s.pose.translation()))
        .collect()
}

/// One grid as a figure: its image, the path and the stops, the example route if any, axes
/// and a scale bar.
fn grid_figure(
    run: &HybridRun,
    map: &OccupancyMap,
    png_uri: &str,
    title: &str,
    route: Option<&ExampleLeg>,
) -> String {
    let canvas = MapCanvas::of(map);
    let mut s = canvas.open(title);
    s.push_str(&canvas.image(png_uri));
    s.push_str(&canvas.path(&path_points(run), &stop_points(run)));
    if let Some(ExampleLeg::Found { path, .. }) = route {
        s.push_str(&canvas.route(path));
    }
    s.push_str(&canvas.axes());
    s.push_str("</svg>");
    s
}

/// The planar and the hybrid grid side by side, each with its legend.
pub(crate) fn grid_maps(
    s: &mut String,
    run: &HybridRun,
    (planar_png, hybrid_png): (&str, &str),
    example: Option<&ExampleRoute>,
) {
    s.push_str("<h2>Grid maps</h2>\n");
    if let Some(e) = example {
        let _ = writeln!(
            s,
            "<p>An example route, {}, for a robot of radius 0.3 m: on the planar grid alone {}; \
             on the hybrid grid {}.</p>",
            escape(&e.between),
            escape(&e.planar.describe()),
            escape(&e.hybrid.describe())
        );
    }
    s.push_str("<div class=\"pair\">\n");
    let path_items = || {
        let mut items = path_items();
        if example.is_some() {
            items.push((Swatch::Line(ROUTE_COLOUR.into()), "example route"));
        }
        items
    };
    let mut items = cell_items();
    items.extend(path_items());
    let _ = writeln!(
        s,
        "<figure>{}<figcaption>The planar SLAM grid ({} x {} cells of {} m){}</figcaption></figure>",
        grid_figure(
            run,
            &run.map_2d,
            planar_png,
            "planar grid",
            example.map(|e| &e.planar)
        ),
        run.map_2d.width,
        run.map_2d.height,
        run.map_2d.resolution_m,
        legend(&items)
    );
    let mut items = cell_items();
    items.extend([
        (Swatch::Fill("rgb(220,30,30)".into()), "3D walls"),
        (
            Swatch::Fill("rgb(240,150,30)".into()),
            "3D obstacles (table tops, shelves)",
        ),
        (
            Swatch::Fill("rgb(120,190,240)".into()),
            "rejected: seen through",
        ),
    ]);
    items.extend(path_items());
    let _ = writeln!(
        s,
        "<figure>{}<figcaption>The hybrid grid: the planar grid with what the 3D scans add{}</figcaption></figure>\n</div>",
        grid_figure(
            run,
            &run.map_2d,
            hybrid_png,
            "hybrid grid",
            example.map(|e| &e.hybrid)
        ),
        legend(&items)
    );
}

/// For each room of `topology_2d`, the id it is shown with: that of the hybrid room it
/// overlaps most (rectangle IoU at least 0.3, best pairs first, one to one), else a new id
/// after the hybrid map's.
pub(crate) fn shown_ids_2d(
    topology_2d: &TopologicalMap,
    topology: &TopologicalMap,
) -> Vec<(u32, u32)> {
    let mut pairs = Vec::new();
    for a in &topology_2d.rooms {
        let ra = a.rectangle.polygon();
        for b in &topology.rooms {
            let iou = ra.iou_with_convex(&b.rectangle.polygon());
            if iou >= 0.3 {
                pairs.push((iou, a.id, b.id));
            }
        }
    }
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut shown: Vec<(u32, Option<u32>)> =
        topology_2d.rooms.iter().map(|r| (r.id, None)).collect();
    let mut taken: Vec<u32> = Vec::new();
    for (_, a, b) in pairs {
        let Some(entry) = shown.iter_mut().find(|(id, _)| *id == a) else {
            continue;
        };
        if entry.1.is_none() && !taken.contains(&b) {
            entry.1 = Some(b);
            taken.push(b);
        }
    }
    let mut next = topology.rooms.iter().map(|r| r.id).max().unwrap_or(0);
    shown
        .into_iter()
        .map(|(id, m)| {
            (
                id,
                m.unwrap_or_else(|| {
                    next += 1;
                    next
                }),
            )
        })
        .collect()
}

/// `topology` with its rooms renumbered by `shown` (`(id, shown id)`).
fn renumbered(topology: &TopologicalMap, shown: &[(u32, u32)]) -> TopologicalMap {
    let id = |old: u32| {
        shown
            .iter()
            .find(|(a, _)| *a == old)
            .map_or(old, |(_, b)| *b)
    };
    let mut t = topology.clone();
    for r in &mut t.rooms {
        r.id = id(r.id);
    }
    for d in &mut t.doors {
        d.rooms = d.rooms.map(id);
    }
    t
}

/// The topology on its grid as a figure.
fn topology_figure(
    map: &OccupancyMap,
    topo: &TopologicalMap,
    title: &str,
) -> Result<String, RenderError> {
    let canvas = MapCanvas::of(map);
    let mut s = canvas.open(title);
    s.push_str(&canvas.image(&format!("data:image/png;base64,{}", map_image(map)?)));
    s.push_str(&topology_overlay(&canvas, topo)?);
    s.push_str(&canvas.axes());
    s.push_str("</svg>");
    Ok(s)
}

/// The 2D-only and the hybrid topological maps side by side, a room shown with the same id
/// and colour in both.
pub(crate) fn topological_maps(
    s: &mut String,
    run: &HybridRun,
    shown_2d: &[(u32, u32)],
) -> Result<(), RenderError> {
    s.push_str("<h2>Topological maps</h2>\n<div class=\"pair\">\n");
    let mut items = vec![
        (
            Swatch::Fill("rgb(150,200,120)".into()),
            "a room (one colour each)",
        ),
        (Swatch::Dashed("rgb(40,40,40)".into()), "its rectangle"),
        (Swatch::Line(DOOR_COLOUR.into()), "door"),
        (Swatch::Disc(GRAPH_COLOUR.into()), "room node, by id"),
        (Swatch::Line(GRAPH_COLOUR.into()), "graph edge"),
    ];
    items.extend(cell_items());
    let key = legend(&items);
    let _ = writeln!(
        s,
        "<figure>{}<figcaption>2D alone: the rooms of the planar grid (a room the hybrid map \
         also has keeps its id and colour){key}</figcaption></figure>",
        topology_figure(
            &run.map_2d,
            &renumbered(&run.topology_2d, shown_2d),
            "rooms, 2D alone"
        )?
    );
    let _ = write!(
        s,
        "<figure>{}<figcaption>Hybrid: the rooms of the planar grid with the 3D walls, \
         rectangles refined by them; occupied cells include the 3D obstacles (table tops, \
         shelves){key}</figcaption></figure>\n</div>\n",
        topology_figure(&run.map_hybrid, &run.topology, "rooms, hybrid")?
    );
    Ok(())
}

/// Bounds `(x0, y0, x1, y1)` of a stop's plane outlines and its position.
fn plane_bounds(planes: &PlaneMap, at: Point2) -> (f64, f64, f64, f64) {
    let mut b = (at.x, at.y, at.x, at.y);
    for p in &planes.planes {
        for v in &p.hull {
            b = (b.0.min(v.x), b.1.min(v.y), b.2.max(v.x), b.3.max(v.y));
        }
    }
    b
}

/// A stop's planes from above, coloured by label, on `metres_across` per tile of `size`
/// pixels (the same for every stop), its position marked.
fn planes_svg(planes: &PlaneMap, at: (usize, Point2), metres_across: f64, size: f64) -> String {
    let (x0, y0, x1, y1) = plane_bounds(planes, at.1);
    let scale = (size - 10.0) / metres_across.max(1e-3);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let to = |x: f64, y: f64| (size / 2.0 + (x - cx) * scale, size / 2.0 - (y - cy) * scale);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size}" viewBox="0 0 {size} {size}"><title>stop {}</title><rect width="{size}" height="{size}" fill="white" stroke="rgb(204,204,204)"/>"#,
        at.0
    );
    // Horizontal planes as filled areas below, vertical ones as lines on top.
    let mut order: Vec<&hybridmap_planes::DetectedPlane> = planes.planes.iter().collect();
    order.sort_by_key(|p| p.plane.normal.z.abs() < 0.7);
    for p in order {
        let [r, g, b] = label_colour(p.label);
        let pts: Vec<String> = p
            .hull
            .iter()
            .map(|v| {
                let (x, y) = to(v.x, v.y);
                format!("{x:.1},{y:.1}")
            })
            .collect();
        let paint = if p.plane.normal.z.abs() >= 0.7 {
            format!(
                r#"fill="rgb({r},{g},{b})" fill-opacity="0.45" stroke="rgb({r},{g},{b})" stroke-width="0.5""#
            )
        } else {
            format!(r#"fill="none" stroke="rgb({r},{g},{b})" stroke-width="2""#)
        };
        let _ = write!(s, r#"<polygon points="{}" {paint}/>"#, pts.join(" "));
    }
    let (sx, sy) = to(at.1.x, at.1.y);
    let _ = write!(
        s,
        r#"<circle cx="{sx:.1}" cy="{sy:.1}" r="8" fill="{PATH_COLOUR}" stroke="white"/><text x="{sx:.1}" y="{:.1}" text-anchor="middle" font-size="10" font-family="sans-serif" font-weight="bold" fill="white">{}</text>"#,
        sy + 3.5,
        at.0
    );
    let bar_m = tick_step_m(metres_across);
    let len = bar_m * scale;
    let _ = write!(
        s,
        r#"<rect x="{:.1}" y="{:.1}" width="{len:.1}" height="3" fill="black"/><text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="10" font-family="sans-serif">{bar_m} m</text></svg>"#,
        size - 8.0 - len,
        size - 10.0,
        size - 8.0 - len / 2.0,
        size - 14.0
    );
    s
}

/// Each stop's planes from above on one common scale, with the labels' key.
pub(crate) fn stop_planes(s: &mut String, run: &HybridRun) {
    s.push_str("<h2>Planes of each stop, from above</h2>\n");
    let mut items: Vec<(Swatch, &str)> = PlaneLabel::ALL
        .iter()
        .map(|&l| {
            let [r, g, b] = label_colour(l);
            (Swatch::Fill(format!("rgb({r},{g},{b})")), l.as_str())
        })
        .collect();
    items.push((Swatch::Disc(PATH_COLOUR.into()), "the stop"));
    let across = run
        .stops
        .iter()
        .map(|st| {
            let (x0, y0, x1, y1) = plane_bounds(&st.planes, st.pose.translation());
            (x1 - x0).max(y1 - y0)
        })
        .fold(1.0, f64::max);
    let _ = writeln!(
        s,
        "<p>Every tile spans {across:.1} m, the widest stop's view; the bar in its corner is \
         to scale.</p>{}<div class=\"stops\">",
        legend(&items)
    );
    for stop in &run.stops {
        let title = format!(
            "stop {} at ({:.2}, {:.2}), {} planes",
            stop.index,
            stop.pose.x,
            stop.pose.y,
            stop.planes.planes.len()
        );
        let _ = writeln!(
            s,
            "<figure>{}<figcaption>{}</figcaption></figure>",
            planes_svg(
                &stop.planes,
                (stop.index, stop.pose.translation()),
                across,
                260.0
            ),
            escape(&title)
        );
    }
    s.push_str("</div>\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_topology::graph::Room;
    use hybridmap_topology::room_shape::RoomRectangle;

    fn room(id: u32, x: f64, y: f64) -> Room {
        let rectangle = RoomRectangle {
            center: Point2::new(x, y),
            yaw: 0.0,
            width: 4.0,
            depth: 3.0,
        };
        Room {
            id,
            polygon: rectangle.polygon(),
            rectangle,
            is_rectangular: true,
            area_m2: 12.0,
            centroid: Point2::new(x, y),
        }
    }

    #[test]
    fn a_2d_room_takes_the_id_of_the_hybrid_room_it_overlaps_and_others_new_ones() {
        let hybrid = TopologicalMap {
            rooms: vec![room(1, 0.0, 0.0), room(2, 10.0, 0.0)],
            doors: Vec::new(),
        };
        // 2D room 1 is hybrid room 2 moved by 0.2 m, room 2 is hybrid room 1, room 3 is
        // neither.
        let planar = TopologicalMap {
            rooms: vec![room(1, 10.2, 0.0), room(2, 0.0, 0.1), room(3, 30.0, 0.0)],
            doors: Vec::new(),
        };
        assert_eq!(shown_ids_2d(&planar, &hybrid), vec![(1, 2), (2, 1), (3, 3)]);
    }

    #[test]
    fn every_swatch_stays_on_one_line_with_its_label() {
        let html = legend(&[
            (Swatch::Fill("red".into()), "3D walls"),
            (Swatch::Line("blue".into()), "robot's path"),
            (Swatch::Disc("teal".into()), "stop"),
        ]);
        let items: Vec<&str> = html.split("<span class=\"item\">").skip(1).collect();
        assert_eq!(items.len(), 3, "{html}");
        for (item, label) in items.iter().zip(["3D walls", "robot's path", "stop"]) {
            assert!(item.starts_with("<span class=\"sw\""), "{item}");
            assert!(item.contains(&format!("></span>{label}</span>")), "{item}");
        }
    }
}

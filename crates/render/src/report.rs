//! `report.html`: one self-contained page (images embedded as data URIs, no script) that
//! shows the planar grid beside the hybrid grid, the topological graphs over them, each
//! stop's planes from above, and, for a simulated run, the errors against the truth and the
//! time of each stage.

use crate::RenderError;
use crate::colours::label_colour;
use crate::topology_svg::topology_svg;
use base64::Engine;
use hybridmap_eval::MapEvaluation;
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_fusion::HybridGrid;
use hybridmap_pipeline::HybridRun;
use hybridmap_planes::PlaneMap;
use std::fmt::Write as _;

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn png_data_uri(width: usize, height: usize, rgb: Vec<u8>) -> Result<String, RenderError> {
    let mut png = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut png);
    image::ImageEncoder::write_image(
        encoder,
        &rgb,
        width as u32,
        height as u32,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| RenderError::Image(e.to_string()))?;
    Ok(format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&png)
    ))
}

/// The planar grid as an image: free white, occupied black, unknown grey; top row first.
fn grid_rgb(map: &OccupancyMap) -> Vec<u8> {
    let mut rgb = Vec::with_capacity(map.width * map.height * 3);
    for row in (0..map.height).rev() {
        for col in 0..map.width {
            let c = match map.cells[row * map.width + col] {
                v if v < 0 => [205, 205, 205],
                v if v >= 65 => [0, 0, 0],
                _ => [254, 254, 254],
            };
            rgb.extend_from_slice(&c);
        }
    }
    rgb
}

/// The hybrid grid: as the planar one, 3D walls red, other cells the 3D samples added
/// orange, rejected ones (seen through from other stops) light blue.
fn hybrid_rgb(grid: &HybridGrid) -> Vec<u8> {
    let (w, h) = (grid.frame.width, grid.frame.height);
    let mut rgb = Vec::with_capacity(w * h * 3);
    for row in (0..h).rev() {
        for col in 0..w {
            let i = row * w + col;
            let c = if grid.wall[i] && grid.added[i] {
                [220, 30, 30]
            } else if grid.added[i] {
                [240, 150, 30]
            } else if grid.rejected[i] {
                [120, 190, 240]
            } else {
                match grid.cells[i] {
                    v if v < 0 => [205, 205, 205],
                    v if v >= 65 => [0, 0, 0],
                    _ => [254, 254, 254],
                }
            };
            rgb.extend_from_slice(&c);
        }
    }
    rgb
}

/// A stop's planes seen from above, coloured by label, in a `size`-pixel square.
fn planes_svg(planes: &PlaneMap, title: &str, size: f64) -> String {
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for p in &planes.planes {
        for v in &p.hull {
            xs.push(v.x);
            ys.push(v.y);
        }
    }
    let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1, y0, y1) = if xs.is_empty() {
        (-1.0, 1.0, -1.0, 1.0)
    } else {
        (lo(&xs), hi(&xs), lo(&ys), hi(&ys))
    };
    let scale = (size - 10.0) / (x1 - x0).max(y1 - y0).max(1e-3);
    let to = |x: f64, y: f64| (5.0 + (x - x0) * scale, 5.0 + (y1 - y) * scale);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{size}" height="{size}" viewBox="0 0 {size} {size}"><title>{}</title><rect width="{size}" height="{size}" fill="white" stroke="rgb(204,204,204)"/>"#,
        escape(title)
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
        if p.plane.normal.z.abs() >= 0.7 {
            let _ = write!(
                s,
                r#"<polygon points="{}" fill="rgb({r},{g},{b})" fill-opacity="0.45" stroke="rgb({r},{g},{b})" stroke-width="0.5"/>"#,
                pts.join(" ")
            );
        } else {
            let _ = write!(
                s,
                r#"<polygon points="{}" fill="none" stroke="rgb({r},{g},{b})" stroke-width="2"/>"#,
                pts.join(" ")
            );
        }
    }
    s.push_str("</svg>");
    s
}

fn row(s: &mut String, cells: &[String]) {
    s.push_str("<tr>");
    for c in cells {
        let _ = write!(s, "<td>{c}</td>");
    }
    s.push_str("</tr>\n");
}

/// The figures against the truth, 2D alone beside hybrid, and each room's IoU.
fn evaluation_table(s: &mut String, e: &MapEvaluation) {
    s.push_str("<h2>Against the truth</h2>\n<table>\n<tr><th>measure</th><th>2D alone</th><th>hybrid</th><th>target</th></tr>\n");
    topology_rows(s, e);
    feature_rows(s, e);
    s.push_str("</table>\n<h3>Rooms</h3>\n<table>\n<tr><th>room</th><th>IoU 2D alone</th><th>IoU hybrid</th></tr>\n");
    for (a, b) in e.topology_2d.rooms.iter().zip(&e.topology.rooms) {
        row(
            s,
            &[
                escape(&a.name),
                format!("{:.3}", a.iou),
                format!("{:.3}", b.iou),
            ],
        );
    }
    s.push_str("</table>\n");
}

/// The rows of the pose, the rooms, the doors and the rectangles.
fn topology_rows(s: &mut String, e: &MapEvaluation) {
    row(
        s,
        &[
            "pose ATE RMSE / heading RMSE".into(),
            "".into(),
            format!(
                "{:.3} m / {:.2}&deg;",
                e.pose.ate_rmse_m, e.pose.rotation_rmse_deg
            ),
            "&le; 0.03 m".into(),
        ],
    );
    let rooms = |t: &hybridmap_eval::TopologyScores| {
        format!(
            "{} of {} ({} extra)",
            t.rooms_found,
            t.rooms.len(),
            t.extra_rooms
        )
    };
    let doors = |t: &hybridmap_eval::TopologyScores| {
        format!(
            "{} of {} ({} extra)",
            t.doors_found,
            t.doors.len(),
            t.extra_doors
        )
    };
    row(
        s,
        &[
            "rooms found".into(),
            rooms(&e.topology_2d),
            rooms(&e.topology),
            "all".into(),
        ],
    );
    row(
        s,
        &[
            "doors found".into(),
            doors(&e.topology_2d),
            doors(&e.topology),
            "all".into(),
        ],
    );
    row(
        s,
        &[
            "room rectangle IoU, min / mean".into(),
            format!(
                "{:.3} / {:.3}",
                e.topology_2d.min_iou, e.topology_2d.mean_iou
            ),
            format!("{:.3} / {:.3}", e.topology.min_iou, e.topology.mean_iou),
            "&ge; 0.9".into(),
        ],
    );
}

/// The rows of the walls, the table tops, the planes and the people.
fn feature_rows(s: &mut String, e: &MapEvaluation) {
    row(
        s,
        &[
            format!(
                "wall recall by length (at {} m)",
                hybridmap_eval::map::WALL_CUT_M
            ),
            format!(
                "{:.1} % of {:.1} m",
                100.0 * e.walls_2d.recall,
                e.walls_2d.true_m
            ),
            format!("{:.1} % of {:.1} m", 100.0 * e.walls.recall, e.walls.true_m),
            "&ge; 95 %".into(),
        ],
    );
    row(
        s,
        &[
            "table tops found, max height error".into(),
            "-".into(),
            format!(
                "{} of {} ({} of {} observable; {} extra), {:.3} m",
                e.tables.found,
                e.tables.true_tables,
                e.tables.observable_found,
                e.tables.observable,
                e.tables.extra,
                e.tables.max_height_error_m
            ),
            "&le; 0.03 m".into(),
        ],
    );
    row(
        s,
        &[
            "planes: precision / recall, label accuracy".into(),
            "-".into(),
            format!(
                "{:.3} / {:.3}, {:.4}",
                e.planes.detection.precision, e.planes.detection.recall, e.planes.label_accuracy
            ),
            "".into(),
        ],
    );
    row(
        s,
        &[
            "people: cells seen in / left as obstacles".into(),
            "-".into(),
            format!("{} / {}", e.people.cells, e.people.left_in_hybrid),
            "0 left".into(),
        ],
    );
}

/// The report of a pipeline run.
pub fn report_html(
    run_name: &str,
    run: &HybridRun,
    evaluation: Option<&MapEvaluation>,
) -> Result<String, RenderError> {
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>hybridmap: {name}</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; color: #222; }}
.pair {{ display: flex; flex-wrap: wrap; gap: 1em; }}
.pair figure {{ margin: 0; flex: 1 1 45%; min-width: 300px; }}
.pair img, .pair svg {{ width: 100%; height: auto; image-rendering: pixelated; border: 1px solid #ccc; }}
.stops {{ display: flex; flex-wrap: wrap; gap: 0.5em; }}
.stops figure {{ margin: 0; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1em; }}
td, th {{ border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: left; }}
.key span {{ display: inline-block; width: 0.9em; height: 0.9em; margin: 0 0.3em 0 1em; vertical-align: middle; }}
</style></head><body>
<h1>hybridmap: {name}</h1>
"#,
        name = escape(run_name)
    );
    let _ = writeln!(
        s,
        "<p>{} scans, {} stops, {} rooms and {} doors (2D alone: {} and {}), {} 3D walls, {} places.</p>",
        run.slam.stats.scans,
        run.stops.len(),
        run.topology.rooms.len(),
        run.topology.doors.len(),
        run.topology_2d.rooms.len(),
        run.topology_2d.doors.len(),
        run.walls.len(),
        run.places.len()
    );
    if let Some(e) = evaluation {
        evaluation_table(&mut s, e);
    }
    grid_maps(&mut s, run)?;
    topological_maps(&mut s, run)?;
    stop_planes(&mut s, run);
    places_table(&mut s, run);
    timing_table(&mut s, run);
    s.push_str("</body></html>\n");
    Ok(s)
}

/// The planar and the hybrid grid side by side.
fn grid_maps(s: &mut String, run: &HybridRun) -> Result<(), RenderError> {
    s.push_str("<h2>Grid maps</h2>\n<div class=\"pair\">\n");
    let (w, h) = (run.map_2d.width, run.map_2d.height);
    let _ = writeln!(
        s,
        "<figure><img alt=\"planar grid\" src=\"{}\"><figcaption>The planar SLAM grid ({} x {} cells of {} m)</figcaption></figure>",
        png_data_uri(w, h, grid_rgb(&run.map_2d))?,
        w,
        h,
        run.map_2d.resolution_m
    );
    let _ = write!(
        s,
        "<figure><img alt=\"hybrid grid\" src=\"{}\"><figcaption>The hybrid grid<span class=\"key\"><span style=\"background:rgb(220,30,30)\"></span>3D walls<span style=\"background:rgb(240,150,30)\"></span>3D obstacles<span style=\"background:rgb(120,190,240)\"></span>rejected (seen through)</span></figcaption></figure>\n</div>\n",
        png_data_uri(w, h, hybrid_rgb(&run.hybrid))?
    );
    Ok(())
}

/// The 2D-only and the hybrid topological maps side by side.
fn topological_maps(s: &mut String, run: &HybridRun) -> Result<(), RenderError> {
    s.push_str("<h2>Topological maps</h2>\n<div class=\"pair\">\n");
    let _ = writeln!(
        s,
        "<figure>{}<figcaption>2D alone: rooms (filled), rectangles (dashed), doors (red), the graph (blue)</figcaption></figure>",
        topology_svg(&run.map_2d, &run.topology_2d)?
    );
    let _ = write!(
        s,
        "<figure>{}<figcaption>Hybrid: rectangles refined by the 3D walls</figcaption></figure>\n</div>\n",
        topology_svg(&run.map_hybrid, &run.topology)?
    );
    Ok(())
}

/// Each stop's planes from above, with the labels' key.
fn stop_planes(s: &mut String, run: &HybridRun) {
    s.push_str("<h2>Planes of each stop, from above</h2>\n<p class=\"key\">");
    for label in [
        hybridmap_planes::PlaneLabel::Floor,
        hybridmap_planes::PlaneLabel::Ceiling,
        hybridmap_planes::PlaneLabel::Wall,
        hybridmap_planes::PlaneLabel::WallCandidate,
        hybridmap_planes::PlaneLabel::Table,
        hybridmap_planes::PlaneLabel::Shelf,
        hybridmap_planes::PlaneLabel::Other,
    ] {
        let [r, g, b] = label_colour(label);
        let _ = write!(
            s,
            "<span style=\"background:rgb({r},{g},{b})\"></span>{}",
            label.as_str()
        );
    }
    s.push_str("</p>\n<div class=\"stops\">\n");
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
            planes_svg(&stop.planes, &title, 260.0),
            escape(&title)
        );
    }
    s.push_str("</div>\n");
}

/// The table tops and shelves.
fn places_table(s: &mut String, run: &HybridRun) {
    s.push_str("<h2>Places</h2>\n<table>\n<tr><th>kind</th><th>room</th><th>height</th><th>area</th><th>center</th></tr>\n");
    for p in &run.places {
        row(
            s,
            &[
                format!("{:?}", p.kind),
                p.room.map_or("-".into(), |r| r.to_string()),
                format!("{:.3} m", p.height_m),
                format!("{:.2} m&sup2;", p.area_m2),
                format!("({:.2}, {:.2})", p.centroid.x, p.centroid.y),
            ],
        );
    }
    s.push_str("</table>\n");
}

/// The wall time of each stage.
fn timing_table(s: &mut String, run: &HybridRun) {
    s.push_str("<h2>Time per stage</h2>\n<table>\n<tr><th>stage</th><th>seconds</th></tr>\n");
    for (name, secs) in &run.stage_s {
        row(s, &[(*name).into(), format!("{secs:.3}")]);
    }
    let total: f64 = run.stage_s.iter().map(|(_, t)| t).sum();
    row(s, &["total".into(), format!("{total:.3}")]);
    s.push_str("</table>\n");
}

//! `report.html`: one self-contained page (images embedded as data URIs, no script) that
//! shows the planar grid beside the hybrid grid, the topological graphs over them, each
//! stop's planes from above, and, for a simulated run, the errors against the truth and the
//! time of each stage.

use crate::report_maps::{grid_maps, shown_ids_2d, stop_planes, topological_maps};
use crate::{RenderError, escape};
use base64::Engine;
use hybridmap_eval::MapEvaluation;
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_fusion::HybridGrid;
use hybridmap_pipeline::HybridRun;
use std::fmt::Write as _;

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

fn row(s: &mut String, cells: &[String]) {
    s.push_str("<tr>");
    for c in cells {
        let _ = write!(s, "<td>{c}</td>");
    }
    s.push_str("</tr>\n");
}

/// The figures against the truth, 2D alone beside hybrid, and each true room with the
/// rooms it was matched to, by the ids the maps show.
fn evaluation_table(s: &mut String, e: &MapEvaluation, shown_2d: &[(u32, u32)]) {
    s.push_str("<h2>Against the truth</h2>\n<table>\n<tr><th>measure</th><th>2D alone</th><th>hybrid</th><th>target</th></tr>\n");
    topology_rows(s, e);
    feature_rows(s, e);
    s.push_str("</table>\n<h3>Rooms</h3>\n<table>\n<tr><th>true room</th><th>2D alone: room</th><th>IoU</th><th>hybrid: room</th><th>IoU</th></tr>\n");
    let shown = |id: Option<u32>| match id {
        Some(id) => {
            let shown = shown_2d
                .iter()
                .find(|(a, _)| *a == id)
                .map_or(id, |(_, b)| *b);
            shown.to_string()
        }
        None => "none".into(),
    };
    for (a, b) in e.topology_2d.rooms.iter().zip(&e.topology.rooms) {
        row(
            s,
            &[
                format!("{} ({})", escape(&a.name), a.truth_id),
                shown(a.found_id),
                format!("{:.3}", a.iou),
                b.found_id.map_or("none".into(), |id| id.to_string()),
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
    example: Option<&crate::ExampleRoute>,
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
.key {{ margin: 0.3em 0; line-height: 1.6; }}
.key .item {{ white-space: nowrap; display: inline-block; margin-right: 1.1em; }}
.key .sw {{ display: inline-block; width: 1em; height: 0.9em; margin-right: 0.35em; vertical-align: middle; border: 1px solid #999; box-sizing: border-box; }}
figcaption {{ font-size: 0.9em; margin-top: 0.2em; }}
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
    let shown_2d = shown_ids_2d(&run.topology_2d, &run.topology);
    if let Some(e) = evaluation {
        evaluation_table(&mut s, e, &shown_2d);
    }
    let (w, h) = (run.map_2d.width, run.map_2d.height);
    grid_maps(
        &mut s,
        run,
        (
            &png_data_uri(w, h, grid_rgb(&run.map_2d))?,
            &png_data_uri(w, h, hybrid_rgb(&run.hybrid))?,
        ),
        example,
    );
    topological_maps(&mut s, run, &shown_2d)?;
    stop_planes(&mut s, run);
    places_table(&mut s, run, evaluation);
    timing_table(&mut s, run);
    s.push_str("</body></html>\n");
    Ok(s)
}

/// The table tops and shelves, by room (as the hybrid map numbers them, with the true
/// room's name it was matched to where the truth is known), then height.
fn places_table(s: &mut String, run: &HybridRun, evaluation: Option<&MapEvaluation>) {
    let name_of = |id: u32| {
        evaluation
            .and_then(|e| e.topology.rooms.iter().find(|r| r.found_id == Some(id)))
            .map_or(id.to_string(), |r| format!("{id} ({})", escape(&r.name)))
    };
    s.push_str("<h2>Places</h2>\n<table>\n<tr><th>room</th><th>kind</th><th>height</th><th>area</th><th>center</th></tr>\n");
    let mut places: Vec<&hybridmap_fusion::Place> = run.places.iter().collect();
    places.sort_by(|a, b| {
        (a.room.is_none(), a.room)
            .cmp(&(b.room.is_none(), b.room))
            .then(a.height_m.total_cmp(&b.height_m))
    });
    for p in places {
        row(
            s,
            &[
                p.room.map_or("none".into(), name_of),
                format!("{:?}", p.kind),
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

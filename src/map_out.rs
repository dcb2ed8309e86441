//! What `hybridmap map` writes, staged in a directory beside `OUT` and moved into place
//! when complete:
//!
//! ```text
//! OUT/
//!   map_2d.pgm, .yaml, .png       the planar SLAM grid (map_server, trinary)
//!   map_hybrid.pgm, .yaml, .png   the hybrid grid: 3D obstacles and wall cells occupied
//!   trajectory.tum                the SLAM path, one pose per front scan
//!   planes/stop_NNNN.json         each stop's planes, map frame (as `hybridmap planes`)
//!   planes/merged.json            the planes of all stops together
//!   rooms.png                     16-bit room ids of the hybrid map
//!   rooms_preview.png             the same rooms in colour, for a person to look at
//!   rooms_2d.png                  16-bit room ids of the planar grid alone
//!   topology.json                 rooms (with their places), doors, the fused 3D walls
//!   topology_2d.json              rooms and doors of the planar grid alone
//!   topology.geojson              the rooms and doors as a nav2 Route Server graph
//!   evaluation.json               scores against the truth (simulated runs)
//!   report.html                   the self-contained report
//! ```

use crate::planes_out::PlanesJson;
use crate::topology_out::{rooms_png, route_graph_geojson, topology_json, write_rooms_png};
use anyhow::{Context, Result};
use hybridmap_eval::MapEvaluation;
use hybridmap_formats::map_server::{write_map, write_png};
use hybridmap_formats::tum::{StampedPose, write_tum};
use hybridmap_formats::write_atomically;
use hybridmap_formats::write_bytes_atomically;
use hybridmap_nav::RouteMap;
use hybridmap_pipeline::HybridRun;
use serde_json::{Value, json};
use std::path::Path;

fn round_mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// `topology.json` of the hybrid map: the graph, each room's places, the 3D walls.
pub fn hybrid_topology_json(run: &HybridRun) -> Value {
    let mut value = topology_json(&run.map_hybrid, &run.topology, None);
    if let Some(rooms) = value.get_mut("rooms").and_then(Value::as_array_mut) {
        for room in rooms {
            let id = room.get("id").and_then(Value::as_u64);
            let places: Vec<Value> = run
                .places
                .iter()
                .filter(|p| p.room.map(u64::from) == id)
                .map(|p| {
                    json!({
                        "kind": p.kind,
                        "height_m": round_mm(p.height_m),
                        "area_m2": round_mm(p.area_m2),
                        "centroid": [round_mm(p.centroid.x), round_mm(p.centroid.y)],
                        "outline": p.outline.vertices.iter()
                            .map(|v| [round_mm(v.x), round_mm(v.y)]).collect::<Vec<_>>(),
                    })
                })
                .collect();
            if let Some(obj) = room.as_object_mut() {
                obj.insert("places".into(), Value::Array(places));
            }
        }
    }
    let walls: Vec<Value> = run
        .walls
        .iter()
        .map(|w| {
            json!({
                "segment": [[round_mm(w.segment.a.x), round_mm(w.segment.a.y)],
                            [round_mm(w.segment.b.x), round_mm(w.segment.b.y)]],
                "normal": [round_mm(w.normal.x), round_mm(w.normal.y)],
                "candidate": w.candidate,
                "stops": w.stops,
            })
        })
        .collect();
    if let Some(obj) = value.as_object_mut() {
        obj.insert("walls_3d".into(), Value::Array(walls));
        let unplaced: Vec<Value> = run
            .places
            .iter()
            .filter(|p| p.room.is_none())
            .map(|p| {
                json!({"kind": p.kind, "height_m": round_mm(p.height_m),
                            "centroid": [round_mm(p.centroid.x), round_mm(p.centroid.y)]})
            })
            .collect();
        obj.insert("places_outside_rooms".into(), Value::Array(unplaced));
    }
    value
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(std::io::Error::other)?;
        w.write_all(b"\n")
    })?;
    Ok(())
}

/// What `map` writes beside the run itself: its evaluation against the truth, if any, the
/// report, and the routes on its hybrid grid the route graph is computed with.
pub struct Extras<'a> {
    /// Scores against the truth.
    pub evaluation: Option<&'a MapEvaluation>,
    /// `report.html`.
    pub report_html: &'a str,
    /// Routes on the hybrid grid.
    pub routes: &'a RouteMap,
}

/// Writes every output into `out` (which must not exist unless `replace`), as a whole
/// ([`hybridmap_formats::out_dir::write_whole`]).
pub fn write_outputs(out: &Path, replace: bool, run: &HybridRun, extras: &Extras) -> Result<()> {
    hybridmap_formats::out_dir::write_whole(out, replace, |staging| {
        std::fs::create_dir_all(staging.join("planes"))
            .with_context(|| format!("cannot create {}", staging.display()))?;
        write_all(staging, run, extras)
    })
}

/// The hybrid map's rooms and doors as a nav2 route graph, its edge costs the travel
/// distances `routes` (on the hybrid grid) finds.
fn route_graph(run: &HybridRun, routes: &RouteMap) -> Value {
    let mut centers = Vec::new();
    let mut edges = Vec::new();
    for room in &run.topology.rooms {
        let center = routes.room_goal(room.id).unwrap_or(room.centroid);
        centers.push((room.id, center));
        for (door, cost) in routes.room_door_costs(room.id) {
            edges.push((room.id, door, cost));
        }
    }
    route_graph_geojson(&run.topology, &centers, &edges)
}

fn write_all(dir: &Path, run: &HybridRun, extras: &Extras) -> Result<()> {
    let Extras {
        evaluation,
        report_html,
        routes,
    } = *extras;
    write_map(&dir.join("map_2d.yaml"), &run.map_2d)?;
    write_png(&dir.join("map_2d.png"), &run.map_2d)?;
    write_map(&dir.join("map_hybrid.yaml"), &run.map_hybrid)?;
    write_png(&dir.join("map_hybrid.png"), &run.map_hybrid)?;
    let poses: Vec<StampedPose> = run
        .slam
        .trajectory
        .iter()
        .map(|(t, p)| StampedPose::from_planar(*t, *p))
        .collect();
    write_tum(&dir.join("trajectory.tum"), &poses)?;
    for s in &run.stops {
        write_json(
            &dir.join(format!("planes/stop_{:04}.json", s.index)),
            &PlanesJson::of(&s.planes),
        )?;
    }
    write_json(
        &dir.join("planes/merged.json"),
        &PlanesJson::of(&run.merged_planes),
    )?;
    write_rooms_png(&dir.join("rooms.png"), &run.segmentation)?;
    let rooms_2d = dir.join("rooms_2d.png");
    write_bytes_atomically(&rooms_2d, &rooms_png(&rooms_2d, &run.segmentation_2d)?)?;
    write_json(&dir.join("topology.geojson"), &route_graph(run, routes))?;
    write_json(&dir.join("topology.json"), &hybrid_topology_json(run))?;
    write_json(
        &dir.join("topology_2d.json"),
        &topology_json(&run.map_2d, &run.topology_2d, None),
    )?;
    if let Some(e) = evaluation {
        write_json(&dir.join("evaluation.json"), e)?;
    }
    write_atomically(&dir.join("report.html"), |w| {
        w.write_all(report_html.as_bytes())
    })?;
    Ok(())
}

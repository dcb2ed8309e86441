//! A map directory (what `hybridmap map` writes) read for routes, and routes as JSON.

use crate::topology_out::{read_topology_json, topology_of_file};
use anyhow::{Context, Result, bail};
use hybridmap_formats::label_image::read_label_png;
use hybridmap_formats::map_server::read_map;
use hybridmap_geometry::Point2;
use hybridmap_nav::{Route, RouteMap, Traversable};
use serde_json::{Value, json};
use std::path::Path;

/// Which grid of a map directory routes are planned on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Grid {
    /// The hybrid grid (`map_hybrid.yaml`, `topology.json`, `rooms.png`).
    Hybrid,
    /// The planar SLAM grid alone (`map_2d.yaml`, `topology_2d.json`, `rooms_2d.png`).
    #[value(name = "2d")]
    Planar,
}

impl Grid {
    /// The map, topology and room label files of this grid.
    pub fn files(self) -> [&'static str; 3] {
        match self {
            Grid::Hybrid => ["map_hybrid.yaml", "topology.json", "rooms.png"],
            Grid::Planar => ["map_2d.yaml", "topology_2d.json", "rooms_2d.png"],
        }
    }
}

/// Reads a map directory's grid, rooms and doors, ready for routes of a robot of
/// `radius_m` that keep `margin_m` more from obstacles.
pub fn load_route_map(dir: &Path, grid: Grid, radius_m: f64, margin_m: f64) -> Result<RouteMap> {
    if !(radius_m.is_finite() && radius_m > 0.0 && radius_m <= 5.0) {
        bail!("the robot's radius must be more than 0 and at most 5 m, not {radius_m} m");
    }
    if !(margin_m.is_finite() && (0.0..=1.0).contains(&margin_m)) {
        bail!("the margin must be from 0 to 1 m, not {margin_m} m");
    }
    let [map_file, topology_file, labels_file] = grid.files().map(|f| dir.join(f));
    for f in [&map_file, &topology_file, &labels_file] {
        if !f.is_file() {
            bail!(
                "{}: no such file; MAP_DIR must be what `hybridmap map` writes",
                f.display()
            );
        }
    }
    let map = read_map(&map_file)?;
    let topology = topology_of_file(&read_topology_json(&topology_file)?);
    let (w, h, labels) = read_label_png(&labels_file)
        .with_context(|| format!("cannot read the room labels {}", labels_file.display()))?;
    if (w, h) != (map.width, map.height) {
        bail!(
            "{}: {w} x {h} labels for the map {} of {} x {} cells",
            labels_file.display(),
            map_file.display(),
            map.width,
            map.height
        );
    }
    // The label image's rows are top first; the map's row 0 is at the bottom.
    let labels: Vec<u32> = (0..h)
        .rev()
        .flat_map(|r| labels[r * w..(r + 1) * w].iter().copied())
        .collect();
    Ok(RouteMap::new(
        Traversable::of(&map, radius_m, margin_m),
        labels,
        topology,
    ))
}

fn xy(p: Point2) -> [f64; 2] {
    [
        (p.x * 1000.0).round() / 1000.0,
        (p.y * 1000.0).round() / 1000.0,
    ]
}

/// A route as `hybridmap route` writes it.
pub fn route_json(from: Point2, to: Point2, route: &Route, time_ms: f64) -> Value {
    json!({
        "from": xy(from),
        "to": xy(to),
        "rooms": route.rooms,
        "doors": route.doors,
        "path": route.path.iter().map(|&p| xy(p)).collect::<Vec<_>>(),
        "length_m": (route.length_m * 1000.0).round() / 1000.0,
        "time_ms": (time_ms * 1000.0).round() / 1000.0,
    })
}

//! What `hybridmap planes` writes: `planes.json`, `segmented.pcd`, `planes.ply` and
//! `outline.svg` (and `evaluation.json` when scored), into a staging folder that is moved
//! into place only when complete.
//!
//! ```text
//! OUT/
//!   planes.json     planes {id, label, normal, d (n.x = d), centroid, area_m2, points, hull},
//!                   walls_2d (segments; "virtual": true closes a gap), room {center, yaw,
//!                   width, depth}; 2D in the level frame (the input frame when up is +z)
//!   segmented.pcd   every input point in input order: x y z, the fields every input has
//!                   (such as label or intensity), plane (int32, -1 = none)
//!   planes.ply      the points on planes, coloured by label
//!   outline.svg     top view: walls, gaps, the room rectangle
//! ```

use hybridmap_formats::pcd::{PcdEncoding, write_pcd_view};
use hybridmap_formats::ply::{PlyEncoding, write_ply_view};
use hybridmap_formats::{
    Channel, ChannelValues, CloudView, FormatError, ScalarKind, write_atomically,
    write_bytes_atomically,
};
use hybridmap_planes::{PlaneMap, ScanSet};
use hybridmap_render::{label_colour, outline_svg};
use serde::Serialize;
use std::path::Path;

/// The names of the files written, in the order they are written.
pub const OUTPUT_FILES: [&str; 4] = ["planes.json", "segmented.pcd", "planes.ply", "outline.svg"];

/// Why the outputs could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlanesOutError {
    /// A file could not be written.
    #[error(transparent)]
    Format(#[from] FormatError),
    /// The output folder exists, or could not be placed.
    #[error(transparent)]
    OutDir(#[from] hybridmap_formats::out_dir::OutDirError),
}

/// `planes.json`.
#[derive(Debug, Clone, Serialize)]
pub struct PlanesJson {
    /// A note on frames and units.
    pub frame: String,
    /// The up direction used, in the input frame.
    pub up: [f64; 3],
    /// Whether up came from the sensor pose (else estimated from the planes).
    pub up_from_sensor_pose: bool,
    /// Floor height along up, metres.
    pub floor_height_m: Option<f64>,
    /// Ceiling height along up, metres.
    pub ceiling_height_m: Option<f64>,
    /// Input points.
    pub points: usize,
    /// Points on a plane.
    pub points_on_planes: usize,
    /// The planes, largest first.
    pub planes: Vec<PlaneJson>,
    /// Walls and wall candidates in 2D, then the virtual segments closing the gaps.
    pub walls_2d: Vec<WallJson>,
    /// The closed outline around the first scan position, `[x, y]` vertices.
    pub outline: Vec<[f64; 2]>,
    /// The fitted room rectangle.
    pub room: Option<RoomJson>,
}

/// A plane of `planes.json`.
#[derive(Debug, Clone, Serialize)]
pub struct PlaneJson {
    /// Id, the value of `plane` in `segmented.pcd`.
    pub id: usize,
    /// `floor`, `ceiling`, `wall`, `wall_candidate`, `table`, `shelf` or `other`.
    pub label: &'static str,
    /// Unit normal, towards the sensor.
    pub normal: [f64; 3],
    /// Offset: the plane is `normal . x = d`.
    pub d: f64,
    /// Centroid of its points.
    pub centroid: [f64; 3],
    /// Area of its hull, square metres.
    pub area_m2: f64,
    /// Points assigned to it.
    pub points: usize,
    /// The convex hull of its points, a polygon on the plane.
    pub hull: Vec<[f64; 3]>,
}

/// A segment of `walls_2d`.
#[derive(Debug, Clone, Serialize)]
pub struct WallJson {
    /// Start `[x, y]`.
    pub from: [f64; 2],
    /// End `[x, y]`.
    pub to: [f64; 2],
    /// The plane it comes from (`null` for a virtual segment).
    pub plane: Option<usize>,
    /// Whether it closes a gap.
    #[serde(rename = "virtual")]
    pub is_virtual: bool,
}

/// The room rectangle.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RoomJson {
    /// Center `[x, y]`, metres.
    pub center: [f64; 2],
    /// Orientation of the `width` side, radians in `(-pi/4, pi/4]`.
    pub yaw: f64,
    /// Extent along `yaw`, metres.
    pub width: f64,
    /// Extent across, metres.
    pub depth: f64,
}

fn round(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

impl PlanesJson {
    /// The JSON view of a plane map.
    pub fn of(map: &PlaneMap) -> Self {
        let p3 = |p: &hybridmap_geometry::Point3| [round(p.x), round(p.y), round(p.z)];
        let p2 = |p: &hybridmap_geometry::Point2| [round(p.x), round(p.y)];
        PlanesJson {
            frame: "input frame (REP-103, metres); walls_2d, outline and room in the level frame \
                    (the input frame turned so that up is +z: the input frame itself when up \
                    came from the sensor pose)"
                .into(),
            up: [map.up.x, map.up.y, map.up.z].map(round),
            up_from_sensor_pose: map.up_given,
            floor_height_m: map.floor_height_m.map(round),
            ceiling_height_m: map.ceiling_height_m.map(round),
            points: map.point_planes.len(),
            points_on_planes: map.point_planes.iter().filter(|&&p| p >= 0).count(),
            planes: map
                .planes
                .iter()
                .enumerate()
                .map(|(id, p)| PlaneJson {
                    id,
                    label: p.label.as_str(),
                    normal: [p.plane.normal.x, p.plane.normal.y, p.plane.normal.z].map(round),
                    d: round(p.plane.d),
                    centroid: p3(&p.centroid),
                    area_m2: round(p.area_m2),
                    points: p.points,
                    hull: p.hull.iter().map(p3).collect(),
                })
                .collect(),
            walls_2d: map
                .outline
                .segments
                .iter()
                .map(|s| WallJson {
                    from: p2(&s.segment.a),
                    to: p2(&s.segment.b),
                    plane: s.plane,
                    is_virtual: s.plane.is_none(),
                })
                .collect(),
            outline: map.outline.polygon.iter().map(p2).collect(),
            room: map.outline.room.map(|r| RoomJson {
                center: r.center.map(round),
                yaw: round(r.yaw),
                width: round(r.width),
                depth: round(r.depth),
            }),
        }
    }
}

/// What the outputs are made of: the scans, the fields of their points besides x, y and z
/// (one value per point of `set`), and their planes.
#[derive(Debug, Clone, Copy)]
pub struct ScanOutputs<'a> {
    /// The scans.
    pub set: &'a ScanSet,
    /// The input's own per-point fields, kept in `segmented.pcd`.
    pub channels: &'a [Channel],
    /// The planes found.
    pub map: &'a PlaneMap,
}

/// Writes every output file of the planes of `input`, and `evaluation.json` when an
/// evaluation is given, into the folder `out` (which must not exist unless `replace`) as a
/// whole ([`hybridmap_formats::out_dir::write_whole`]): on failure nothing is left behind.
pub fn write_outputs(
    out: &Path,
    replace: bool,
    input: &ScanOutputs<'_>,
    evaluation: Option<&impl Serialize>,
) -> Result<(), PlanesOutError> {
    hybridmap_formats::out_dir::write_whole(out, replace, |dir| {
        write_all(dir, input)?;
        if let Some(e) = evaluation {
            write_atomically(&dir.join("evaluation.json"), |w| {
                serde_json::to_writer_pretty(&mut *w, e).map_err(std::io::Error::other)?;
                w.write_all(b"\n")
            })?;
        }
        Ok(())
    })
}

fn write_all(dir: &Path, input: &ScanOutputs<'_>) -> Result<(), PlanesOutError> {
    let (set, map) = (input.set, input.map);
    // The coloured cloud, whose making takes longest, from the start beside the other
    // three: the writing and syncing of the two clouds overlap.
    let (coloured, rest) = rayon::join(
        || write_coloured(dir, set, map),
        || -> Result<(), PlanesOutError> {
            write_segmented(dir, input)?;
            let json = PlanesJson::of(map);
            write_atomically(&dir.join("planes.json"), |w| {
                serde_json::to_writer_pretty(&mut *w, &json).map_err(std::io::Error::other)?;
                w.write_all(b"\n")
            })?;
            let svg = outline_svg(set, map);
            write_bytes_atomically(&dir.join("outline.svg"), svg.as_bytes())?;
            Ok(())
        },
    );
    coloured.and(rest)
}

/// `segmented.pcd`: every input point with its plane.
fn write_segmented(dir: &Path, input: &ScanOutputs<'_>) -> Result<(), PlanesOutError> {
    // Borrowed as they are: the points, their fields and their planes are written without
    // a copy. An input field named `plane` gives way to the planes found.
    let mut segmented = CloudView::unorganized(&input.set.points);
    for c in input.channels.iter().filter(|c| c.name != "plane") {
        segmented = segmented.with_channel(&c.name, c.kind, ChannelValues::F64(&c.values));
    }
    let segmented = segmented.with_channel(
        "plane",
        ScalarKind::I32,
        ChannelValues::I32(&input.map.point_planes),
    );
    write_pcd_view(&dir.join("segmented.pcd"), &segmented, PcdEncoding::Binary)?;
    Ok(())
}

/// `planes.ply`: the points on planes, coloured by label.
fn write_coloured(dir: &Path, set: &ScanSet, map: &PlaneMap) -> Result<(), PlanesOutError> {
    let mut points: Vec<[f32; 3]> = Vec::new();
    let mut colours: [Vec<u8>; 3] = Default::default();
    for (p, &plane) in set.points.iter().zip(&map.point_planes) {
        if plane >= 0 {
            points.push(*p);
            let c = label_colour(map.planes[plane as usize].label);
            for (channel, v) in colours.iter_mut().zip(c) {
                channel.push(v);
            }
        }
    }
    let mut coloured = CloudView::unorganized(&points);
    for (name, values) in ["red", "green", "blue"].into_iter().zip(&colours) {
        coloured = coloured.with_channel(name, ScalarKind::U8, ChannelValues::U8(values));
    }
    write_ply_view(
        &dir.join("planes.ply"),
        &coloured,
        PlyEncoding::BinaryLittleEndian,
    )?;
    Ok(())
}

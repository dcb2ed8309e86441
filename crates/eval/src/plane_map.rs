//! A plane map scored against a simulated run's truth: the per-point truth of the stops
//! used (`truth/sweeps/NNNN.pcd`, channel `label` = surface id) and the world's surfaces and
//! rooms (`truth/world.json`), loaded by the caller.

use crate::planes::{
    Detection, LabelAccuracy, Mismatch, RectangleErrors, TruthPlanes, detection, mismatches,
    normalize_yaw, rectangle_errors, true_room_rectangle,
};
use crate::truth::WorldTruth;
use hybridmap_geometry::{Point2, Polygon2, Pose2};
use hybridmap_planes::{PlaneLabel, PlaneMap, RoomRectangle};
use hybridmap_world::{SurfaceLabel, SurfaceLabel as L};
use serde::Serialize;

/// Planes of at least this many points count in the detection scores.
pub const MIN_POINTS: usize = 400;
/// Overlap that makes a correct detection.
pub const OVERLAP: f64 = 0.8;

/// The truth of the stops a plane map was made from.
#[derive(Debug, Clone)]
pub struct StopTruth {
    /// The world.
    pub world: WorldTruth,
    /// Per point, in input order: the surface hit (-1 for none).
    pub surfaces: Vec<i32>,
    /// The room of the first stop and its free rectangle, in the world frame.
    pub room: Option<(u32, RoomRectangle)>,
    /// `world_from_input` for the first stop: maps the plane map's frame to the world's.
    pub world_from_input: Pose2,
}

/// What `evaluation.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// Planes counted: at least this many points.
    pub min_points: usize,
    /// Hoover et al.: correct detections, precision and recall.
    pub detection: Detection,
    /// The counted truth planes not detected, each with the found plane it overlaps most.
    pub missed: Vec<MissedPlane>,
    /// The counted found planes that are no correct detection.
    pub spurious: Vec<Mismatch>,
    /// Label accuracy on floor, ceiling, wall and table points.
    pub labels: LabelAccuracy,
    /// `labels`, all four classes together.
    pub label_accuracy: f64,
    /// The room the first stop stood in.
    pub room: Option<u32>,
    /// The true free rectangle of that room.
    pub room_truth: Option<RoomRectangle>,
    /// The rectangle found, in the world frame.
    pub room_found: Option<RoomRectangle>,
    /// How far apart they are.
    pub room_errors: Option<RectangleErrors>,
}

/// A truth plane not detected.
#[derive(Debug, Clone, Serialize)]
pub struct MissedPlane {
    /// Its overlap with the found planes.
    #[serde(flatten)]
    pub overlap: Mismatch,
    /// Its label.
    pub label: SurfaceLabel,
    /// The world surfaces it is made of.
    pub surfaces: Vec<u32>,
}

/// The free rectangle of room `id` of the truth: between the faces of its walls.
pub fn room_rectangle(world: &WorldTruth, id: u32) -> Option<RoomRectangle> {
    let room = world.rooms.iter().find(|r| r.id == id)?;
    let outline = Polygon2::new(
        room.polygon
            .iter()
            .map(|p| Point2::new(p[0], p[1]))
            .collect(),
    );
    let walls: Vec<_> = world
        .surfaces
        .iter()
        .filter(|s| s.label == SurfaceLabel::Wall && s.room == Some(id))
        .collect();
    true_room_rectangle(&outline, &walls)
}

/// Scores a plane map against the truth.
pub fn evaluate(map: &PlaneMap, truth: &StopTruth) -> Evaluation {
    let planes = TruthPlanes::new(&truth.world.surfaces);
    let truth_planes = planes.of_points(&truth.surfaces);
    let detection = detection(&map.point_planes, &truth_planes, MIN_POINTS, OVERLAP);
    let (missed, spurious) = mismatches(&map.point_planes, &truth_planes, MIN_POINTS, OVERLAP);
    let missed = missed
        .into_iter()
        .map(|m| MissedPlane {
            overlap: m,
            label: planes.labels[m.id as usize],
            surfaces: (0..planes.of_surface.len() as u32)
                .filter(|&s| planes.of_surface[s as usize] == m.id as usize)
                .collect(),
        })
        .collect();
    let found: Vec<Option<PlaneLabel>> = map
        .point_planes
        .iter()
        .map(|&p| usize::try_from(p).ok().map(|p| map.planes[p].label))
        .collect();
    let truth_labels: Vec<Option<L>> = truth
        .surfaces
        .iter()
        .map(|&s| {
            usize::try_from(s)
                .ok()
                .and_then(|s| truth.world.surfaces.get(s))
                .map(|s| s.label)
        })
        .collect();
    let labels = LabelAccuracy::new(&found, &truth_labels);
    let room_found = map.outline.room.map(|r| {
        let t = truth.world_from_input;
        let c = t.transform_point(Point2::new(r.center[0], r.center[1]));
        RoomRectangle {
            center: [c.x, c.y],
            yaw: normalize_yaw(r.yaw + t.theta),
            ..r
        }
    });
    let room_truth = truth.room.map(|(_, r)| r);
    Evaluation {
        min_points: MIN_POINTS,
        detection,
        missed,
        spurious,
        label_accuracy: labels.overall(),
        labels,
        room: truth.room.map(|(id, _)| id),
        room_truth,
        room_found,
        room_errors: match (room_found, room_truth) {
            (Some(f), Some(t)) => Some(rectangle_errors(&f, &t)),
            _ => None,
        },
    }
}

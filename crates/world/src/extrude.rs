//! Worlds from floor-plan images: every non-free pixel becomes a solid from floor to ceiling.
//!
//! Solid pixels are merged into rectangles (runs along rows, then equal runs down the rows),
//! each an upright box whose four sides are wall surfaces. The rooms and doors come from a
//! [`PlanLayout`] (the plan's room segmentation) or, without one, the whole image is one
//! room; a furnished variant of the plan adds furniture ([`crate::plan_furniture`]).

use crate::build::{Builder, Door, Furniture, Obstacle, Room, World};
use crate::description::WorldError;
use crate::furniture::parts;
use crate::plan_furniture::plan_furniture;
use crate::surface::SurfaceLabel;
use crate::walls::quad_face;
use hybridmap_geometry::{Point2, Point3, Polygon2, Pose2, Segment2, Vector3};

/// A floor plan: `width x height` grey pixels, top row first; values of at least
/// `free_threshold` are free, all others solid.
#[derive(Debug, Clone, Copy)]
pub struct FloorPlan<'a> {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Pixels, row-major, top row first.
    pub pixels: &'a [u8],
    /// Edge of a pixel, metres.
    pub resolution_m: f64,
    /// Pixels at or above this are free.
    pub free_threshold: u8,
    /// The same plan with furniture drawn in, if any: its pixels solid where `pixels` are
    /// free are furniture.
    pub furnished: Option<&'a [u8]>,
}

/// The most solid rectangles a plan may give: each becomes four wall surfaces, eight
/// triangles and an obstacle (about 1.5 kB), and a furnished office plan gives about two
/// thousand. More is a noisy image (speckle, dithering) that needs thresholding first.
pub const MAX_SOLID_RECTANGLES: usize = 100_000;

/// Solid rectangles of a plan in pixel units: `(col0, row0, col1, row1)`, half-open,
/// rows counted from the bottom; `None` as soon as there are more than `limit`.
fn rectangles(plan: &FloorPlan, limit: usize) -> Option<Vec<(usize, usize, usize, usize)>> {
    let solid = |c: usize, r_from_bottom: usize| {
        let r = plan.height - 1 - r_from_bottom;
        plan.pixels
            .get(r * plan.width + c)
            .is_none_or(|&v| v < plan.free_threshold)
    };
    let mut done: Vec<(usize, usize, usize, usize)> = Vec::new();
    let mut open: Vec<(usize, usize, usize)> = Vec::new(); // (c0, c1, first row)
    for r in 0..=plan.height {
        let mut runs = Vec::new();
        if r < plan.height {
            let mut c = 0;
            while c < plan.width {
                if solid(c, r) {
                    let start = c;
                    while c < plan.width && solid(c, r) {
                        c += 1;
                    }
                    runs.push((start, c));
                } else {
                    c += 1;
                }
            }
        }
        let mut still_open = Vec::new();
        for (c0, c1, r0) in open.drain(..) {
            if let Some(k) = runs.iter().position(|&(a, b)| a == c0 && b == c1) {
                runs.remove(k);
                still_open.push((c0, c1, r0));
            } else {
                done.push((c0, r0, c1, r));
            }
        }
        still_open.extend(runs.into_iter().map(|(a, b)| (a, b, r)));
        open = still_open;
        if done.len() > limit {
            return None;
        }
    }
    Some(done)
}

/// The solid rectangles of a plan once its pixel size, its ceiling and its pixels are
/// checked (see [`world_from_floor_plan`]).
fn checked_rectangles(
    name: &str,
    plan: &FloorPlan,
    ceiling_z_m: f64,
) -> Result<Vec<(usize, usize, usize, usize)>, WorldError> {
    let invalid = |what: &str, message: String| WorldError::Invalid {
        source_name: name.to_string(),
        what: what.to_string(),
        message,
    };
    let res = plan.resolution_m;
    if !(0.001..=100.0).contains(&res) {
        return Err(invalid(
            "resolution",
            format!("a pixel must be from 1 mm to 100 m wide, not {res} m"),
        ));
    }
    // At least 0.5 m, as a room of a world file.
    if !(0.5..=100.0).contains(&ceiling_z_m) {
        return Err(invalid(
            "ceiling",
            format!("the ceiling must be from 0.5 to 100 m high, not {ceiling_z_m} m"),
        ));
    }
    if plan.width == 0 || plan.height == 0 {
        return Err(invalid(
            "pixels",
            format!("an empty plan of {} x {} pixels", plan.width, plan.height),
        ));
    }
    let (w_m, h_m) = (plan.width as f64 * res, plan.height as f64 * res);
    if w_m.max(h_m) > crate::MAX_COORDINATE_M {
        return Err(invalid(
            "resolution",
            format!(
                "{} x {} pixels of {res} m span {w_m} x {h_m} m, more than the {} m a world \
                 may span",
                plan.width,
                plan.height,
                crate::MAX_COORDINATE_M
            ),
        ));
    }
    if plan.width.checked_mul(plan.height) != Some(plan.pixels.len()) {
        return Err(invalid(
            "pixels",
            format!(
                "{} pixels for a plan of {} x {}",
                plan.pixels.len(),
                plan.width,
                plan.height
            ),
        ));
    }
    if let Some(furnished) = plan.furnished {
        if furnished.len() != plan.pixels.len() {
            return Err(invalid(
                "furnished pixels",
                format!(
                    "{} pixels in the furnished plan for a plan of {} x {}",
                    furnished.len(),
                    plan.width,
                    plan.height
                ),
            ));
        }
    }
    rectangles(plan, MAX_SOLID_RECTANGLES).ok_or_else(|| {
        invalid(
            "pixels",
            format!(
                "the plan's solid pixels form more than the {MAX_SOLID_RECTANGLES} rectangles a \
                 world may have: threshold a noisy image into clean walls first"
            ),
        )
    })
}

/// Checks a floor plan as [`world_from_floor_plan`] does, without building its world: for a
/// caller that segments the plan first.
pub fn check_floor_plan(name: &str, plan: &FloorPlan, ceiling_z_m: f64) -> Result<(), WorldError> {
    checked_rectangles(name, plan, ceiling_z_m).map(|_| ())
}

/// The rooms and doors of a floor plan, found by segmenting it (the world crate takes them
/// as given: room segmentation is the topology stage's).
#[derive(Debug, Clone, Default)]
pub struct PlanLayout {
    /// The rooms, ids 1.. in order.
    pub rooms: Vec<PlanRoom>,
    /// The doors between them.
    pub doors: Vec<PlanDoor>,
}

/// A room of a floor plan.
#[derive(Debug, Clone)]
pub struct PlanRoom {
    /// Its name.
    pub name: String,
    /// Its outline in plan, metres.
    pub outline: Polygon2,
}

/// A door of a floor plan: an opening between two rooms.
#[derive(Debug, Clone)]
pub struct PlanDoor {
    /// Across the passage, metres.
    pub segment: Segment2,
    /// Free width, metres.
    pub width_m: f64,
    /// The two rooms' ids.
    pub rooms: [u32; 2],
}

/// Builds the world of a floor plan, `ceiling_z_m` high: every solid pixel is a wall from
/// floor to ceiling, the pixels solid only in `plan.furnished` are furniture
/// ([`plan_furniture`](crate::plan_furniture)). With a `layout`, its rooms each get a scan
/// stop in their most open place; without, the plan is one room the tour covers with
/// waypoints 5 m apart, scanning nowhere. An error when the pixel size is not from 1 mm to
/// 100 m, the ceiling not from 0.5 to 100 m high, the plan is empty, its pixels
/// (or the furnished image's) do not fill it, or it gives more than [`MAX_SOLID_RECTANGLES`].
pub fn world_from_floor_plan(
    name: &str,
    plan: &FloorPlan,
    layout: Option<&PlanLayout>,
    ceiling_z_m: f64,
) -> Result<World, WorldError> {
    let rectangles = checked_rectangles(name, plan, ceiling_z_m)?;
    let res = plan.resolution_m;
    let (w_m, h_m) = (plan.width as f64 * res, plan.height as f64 * res);
    let whole = Polygon2::rectangle(0.0, 0.0, w_m, h_m);
    let rooms: Vec<Room> = match layout {
        Some(layout) => layout
            .rooms
            .iter()
            .enumerate()
            .map(|(i, r)| {
                plan_room(
                    i as u32 + 1,
                    &r.name,
                    "room",
                    r.outline.clone(),
                    ceiling_z_m,
                )
            })
            .collect(),
        None => vec![plan_room(
            1,
            "floor",
            "floor_plan",
            whole.clone(),
            ceiling_z_m,
        )],
    };
    let room_of = |p: &Point2| match layout {
        Some(_) => rooms.iter().find(|r| r.polygon.contains(p)).map(|r| r.id),
        None => Some(1),
    };
    let mut builder = Builder::default();
    for (z, n, label) in [
        (0.0, 1.0, SurfaceLabel::Floor),
        (ceiling_z_m, -1.0, SurfaceLabel::Ceiling),
    ] {
        let c = [
            Point3::new(0.0, 0.0, z),
            Point3::new(w_m, 0.0, z),
            Point3::new(w_m, h_m, z),
            Point3::new(0.0, h_m, z),
        ];
        let room = if layout.is_some() { None } else { Some(1) };
        builder.add(quad_face(c, Vector3::z() * n, label, room), None);
    }
    for (c0, r0, c1, r1) in rectangles {
        let (x0, y0, x1, y1) = (
            c0 as f64 * res,
            r0 as f64 * res,
            c1 as f64 * res,
            r1 as f64 * res,
        );
        let sides = [
            ((x0, y0), (x1, y0), Vector3::new(0.0, -1.0, 0.0)),
            ((x1, y0), (x1, y1), Vector3::new(1.0, 0.0, 0.0)),
            ((x1, y1), (x0, y1), Vector3::new(0.0, 1.0, 0.0)),
            ((x0, y1), (x0, y0), Vector3::new(-1.0, 0.0, 0.0)),
        ];
        for ((ax, ay), (bx, by), normal) in sides {
            // The room a face looks into: the one just in front of its middle.
            let front = Point2::new(
                (ax + bx) / 2.0 + normal.x * res / 2.0,
                (ay + by) / 2.0 + normal.y * res / 2.0,
            );
            let c = [
                Point3::new(ax, ay, 0.0),
                Point3::new(bx, by, 0.0),
                Point3::new(bx, by, ceiling_z_m),
                Point3::new(ax, ay, ceiling_z_m),
            ];
            builder.add(
                quad_face(c, normal, SurfaceLabel::Wall, room_of(&front)),
                None,
            );
        }
        builder.obstacles.push(Obstacle {
            footprint: Polygon2::rectangle(x0, y0, x1, y1),
            z_min_m: 0.0,
            z_max_m: ceiling_z_m,
        });
    }
    let furniture = add_furniture(&mut builder, plan, &room_of, ceiling_z_m);
    let doors = layout.map_or_else(Vec::new, |layout| {
        layout
            .doors
            .iter()
            .enumerate()
            .map(|(i, d)| Door {
                id: i as u32 + 1,
                segment: d.segment,
                width_m: d.width_m,
                height_m: ceiling_z_m,
                is_opening: true,
                rooms: d.rooms,
            })
            .collect()
    });
    Ok(World {
        name: name.to_string(),
        rooms,
        doors,
        surfaces: builder.surfaces,
        triangles: builder.triangles,
        obstacles: builder.obstacles,
        furniture,
        people: Vec::new(),
        start: None,
        tour: Vec::new(),
        coverage_spacing_m: if layout.is_some() { None } else { Some(5.0) },
        from_floor_plan: true,
        floor_z_m: 0.0,
        ceiling_z_m,
    })
}

/// Adds the furniture of a furnished plan (none without a furnished image) to `builder`,
/// each piece in the room `room_of` its center.
fn add_furniture(
    builder: &mut Builder,
    plan: &FloorPlan,
    room_of: &dyn Fn(&Point2) -> Option<u32>,
    ceiling_z_m: f64,
) -> Vec<Furniture> {
    let Some(furnished) = plan.furnished else {
        return Vec::new();
    };
    let pieces = plan_furniture(
        plan.width,
        plan.height,
        plan.pixels,
        furnished,
        plan.resolution_m,
        plan.free_threshold,
    );
    let mut furniture = Vec::new();
    for (i, piece) in pieces.iter().enumerate() {
        let pose = Pose2::new(piece.at[0], piece.at[1], piece.yaw_deg.to_radians());
        let room = room_of(&pose.translation());
        for part in parts(piece, i, ceiling_z_m) {
            builder.add_box(&part, &pose, room, (0.0, ceiling_z_m), i);
        }
        furniture.push(Furniture {
            kind: piece.kind,
            world_from_furniture: pose,
            room,
        });
    }
    furniture
}

/// A room of a plan world, from floor to `ceiling_z_m`, its scan stop left to the tour.
fn plan_room(id: u32, name: &str, kind: &str, polygon: Polygon2, ceiling_z_m: f64) -> Room {
    Room {
        id,
        name: name.to_string(),
        kind: kind.to_string(),
        polygon,
        floor_z_m: 0.0,
        ceiling_z_m,
        scan_stops: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::Point2;

    #[test]
    fn solid_pixels_become_rectangles_covering_them_exactly() {
        // 6 x 4, a frame of solid pixels (0) around free ones (255), and one pillar.
        let mut px = vec![255u8; 24];
        for c in 0..6 {
            px[c] = 0;
            px[18 + c] = 0;
        }
        for r in 0..4 {
            px[r * 6] = 0;
            px[r * 6 + 5] = 0;
        }
        px[6 + 2] = 0;
        let plan = FloorPlan {
            width: 6,
            height: 4,
            pixels: &px,
            resolution_m: 0.5,
            free_threshold: 250,
            furnished: None,
        };
        let rects = rectangles(&plan, 100).expect("few rectangles");
        let area: usize = rects
            .iter()
            .map(|(c0, r0, c1, r1)| (c1 - c0) * (r1 - r0))
            .sum();
        assert_eq!(area, px.iter().filter(|&&v| v < 250).count());
        let world = world_from_floor_plan("test", &plan, None, 2.5).expect("a world");
        assert_eq!(world.surfaces.len(), 2 + 4 * rects.len());
        assert!(world.room_at(&Point2::new(1.0, 1.0)).is_some());
    }

    #[test]
    fn a_speckled_plan_an_absurd_pixel_or_missing_pixels_are_errors() {
        // A checkerboard: one rectangle per solid pixel.
        let side = 460;
        let px: Vec<u8> = (0..side * side)
            .map(|i| {
                if (i / side + i % side) % 2 == 0 {
                    0
                } else {
                    255
                }
            })
            .collect();
        let plan = |resolution_m: f64, pixels: &[u8]| -> Result<World, WorldError> {
            let plan = FloorPlan {
                width: side,
                height: side,
                pixels,
                resolution_m,
                free_threshold: 250,
                furnished: None,
            };
            world_from_floor_plan("speckle", &plan, None, 2.5)
        };
        let e = plan(0.05, &px)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("more than the 100000 rectangles") && e.contains("speckle"),
            "{e}"
        );
        let clean = vec![255u8; side * side];
        assert!(plan(0.05, &clean).is_ok());
        // 1e-4 m pixels; 3 m pixels make a plan 1380 m wide (`bench/fuzz.sh` found a
        // resolution of 35 m for 0.035 making a world of 8 x 4 km, whose tour grid then
        // asked for 11.7 GB).
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e300, 1e-4, 3.0] {
            let e = plan(bad, &clean)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains("resolution"), "{bad}: {e}");
        }
        let e = plan(0.05, &clean[1..])
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("211599 pixels for a plan of 460 x 460"), "{e}");
    }
}

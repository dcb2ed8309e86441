//! Worlds from floor-plan images: every non-free pixel becomes a solid from floor to ceiling.
//!
//! Solid pixels are merged into rectangles (runs along rows, then equal runs down the rows),
//! each an upright box whose four sides are wall surfaces. The whole image is one room. Such a
//! world has no doors or furniture; it serves to drive the robot through real building layouts.

use crate::build::{Obstacle, Room, Triangle, World};
use crate::description::WorldError;
use crate::surface::{Surface, SurfaceLabel};
use crate::walls::{newell_normal, orient, quad_triangles};
use hybridmap_geometry::{Plane, Point3, Polygon2, Vector3};

/// A floor plan: `width x height` grey pixels, top row first; values of at least
/// `free_threshold` are free, all others solid.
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
    if !(ceiling_z_m > 0.0 && ceiling_z_m <= 100.0) {
        return Err(invalid(
            "ceiling",
            format!("the ceiling must be more than 0 and at most 100 m high, not {ceiling_z_m} m"),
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

/// Builds the world of a floor plan, `ceiling_z_m` high. An error when the pixel size is not
/// from 1 mm to 100 m, the ceiling not a positive height of at most 100 m, the plan is empty,
/// its pixels do not fill it, or the plan gives more than [`MAX_SOLID_RECTANGLES`].
pub fn world_from_floor_plan(
    name: &str,
    plan: &FloorPlan,
    ceiling_z_m: f64,
) -> Result<World, WorldError> {
    let rectangles = checked_rectangles(name, plan, ceiling_z_m)?;
    let res = plan.resolution_m;
    let (w_m, h_m) = (plan.width as f64 * res, plan.height as f64 * res);
    let mut surfaces: Vec<Surface> = Vec::new();
    let mut triangles = Vec::new();
    let mut obstacles = Vec::new();
    let mut add =
        |polygon: Vec<Point3>, normal: Vector3, label: SurfaceLabel, tris: Vec<[Point3; 3]>| {
            let id = surfaces.len() as u32;
            let Some(plane) = Plane::from_point_normal(&polygon[0], &normal) else {
                return;
            };
            let polygon = orient(polygon, &normal);
            let area_m2 = newell_normal(&polygon).norm() / 2.0;
            triangles.extend(tris.into_iter().map(|vertices| Triangle {
                vertices,
                surface: id,
            }));
            surfaces.push(Surface {
                id,
                plane,
                polygon,
                label,
                room: Some(1),
                furniture: None,
                area_m2,
            });
        };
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
        add(
            c.to_vec(),
            Vector3::z() * n,
            label,
            quad_triangles(c).to_vec(),
        );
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
            let c = [
                Point3::new(ax, ay, 0.0),
                Point3::new(bx, by, 0.0),
                Point3::new(bx, by, ceiling_z_m),
                Point3::new(ax, ay, ceiling_z_m),
            ];
            add(
                c.to_vec(),
                normal,
                SurfaceLabel::Wall,
                quad_triangles(c).to_vec(),
            );
        }
        obstacles.push(Obstacle {
            footprint: Polygon2::rectangle(x0, y0, x1, y1),
            z_min_m: 0.0,
            z_max_m: ceiling_z_m,
        });
    }
    Ok(World {
        name: name.to_string(),
        rooms: vec![Room {
            id: 1,
            name: "floor".into(),
            kind: "floor_plan".into(),
            polygon: Polygon2::rectangle(0.0, 0.0, w_m, h_m),
            floor_z_m: 0.0,
            ceiling_z_m,
            scan_stops: Vec::new(),
        }],
        doors: Vec::new(),
        surfaces,
        triangles,
        obstacles,
        furniture: Vec::new(),
        people: Vec::new(),
        start: None,
        tour: Vec::new(),
        coverage_spacing_m: Some(5.0),
        floor_z_m: 0.0,
        ceiling_z_m,
    })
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
        };
        let rects = rectangles(&plan, 100).expect("few rectangles");
        let area: usize = rects
            .iter()
            .map(|(c0, r0, c1, r1)| (c1 - c0) * (r1 - r0))
            .sum();
        assert_eq!(area, px.iter().filter(|&&v| v < 250).count());
        let world = world_from_floor_plan("test", &plan, 2.5).expect("a world");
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
            };
            world_from_floor_plan("speckle", &plan, 2.5)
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

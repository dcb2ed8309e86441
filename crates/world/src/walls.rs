//! Walls with doors and openings, cut into the faces each room sees.
//!
//! A wall is a box around its center line, extended by half its thickness at both ends so
//! that walls meeting at a corner close it. Each of its two long faces is cut at every place
//! where what lies in front of it changes: a door edge, a room boundary, another wall. Pieces
//! in front of the same room, not separated by a full-height opening, make one surface.

use crate::surface::SurfaceLabel;
use hybridmap_geometry::{Point2, Point3, Polygon2, Segment2, Vector2, Vector3};

/// A wall ready to be cut: center line (already extended at the ends) and thickness.
#[derive(Debug, Clone, Copy)]
pub struct WallBox {
    /// Center line, extended by half the thickness at both ends.
    pub center: Segment2,
    /// Thickness, metres.
    pub thickness_m: f64,
}

impl WallBox {
    /// The wall's footprint as a rectangle in plan.
    pub fn footprint(&self) -> Polygon2 {
        let n = left_normal(&self.center) * (self.thickness_m / 2.0);
        Polygon2::new(vec![
            self.center.a - n,
            self.center.b - n,
            self.center.b + n,
            self.center.a + n,
        ])
    }
}

/// A gap in a wall, as an interval of the wall's extended center line.
#[derive(Debug, Clone, Copy)]
pub struct Gap {
    /// Start along the center line, metres.
    pub s0: f64,
    /// End along the center line, metres.
    pub s1: f64,
    /// Top of the gap; `None` for a full-height opening.
    pub height_m: Option<f64>,
}

/// A planar face produced from walls, before it gets a surface id.
#[derive(Debug, Clone)]
pub struct Face {
    /// Outline on the plane, counter-clockwise seen from `normal`.
    pub polygon: Vec<Point3>,
    /// Outward unit normal.
    pub normal: Vector3,
    /// Triangles covering the face exactly.
    pub triangles: Vec<[Point3; 3]>,
    /// What the face is.
    pub label: SurfaceLabel,
    /// The room in front of it.
    pub room: Option<u32>,
}

/// Context needed to cut the faces of one wall.
pub struct WallContext<'a> {
    /// All walls, the one being cut included.
    pub walls: &'a [WallBox],
    /// Room polygons with their ids.
    pub rooms: &'a [(u32, Polygon2)],
    /// Bottom and top of every wall.
    pub z_range: (f64, f64),
}

const PROBE_M: f64 = 0.03;

/// An interval `[s0, s1]` of a face: what is in front of it (`None` where another wall
/// covers it, else the room if any), and the bottom of the face (`None` where it is open to
/// the ceiling).
type Piece = (f64, f64, Option<Option<u32>>, Option<f64>);

fn left_normal(s: &Segment2) -> Vector2 {
    let d = s.direction();
    Vector2::new(-d.y, d.x)
}

impl WallContext<'_> {
    fn inside_other_wall(&self, p: &Point2, this: usize) -> bool {
        self.walls
            .iter()
            .enumerate()
            .any(|(i, w)| i != this && w.footprint().contains(p))
    }

    /// What lies in front of a point just outside a wall face: `None` where another wall
    /// covers it, else the room (if any) it is in.
    fn room_at(&self, p: &Point2, this: usize) -> Option<Option<u32>> {
        if self.inside_other_wall(p, this) {
            return None;
        }
        Some(
            self.rooms
                .iter()
                .find(|(_, poly)| poly.contains(p))
                .map(|(id, _)| *id),
        )
    }

    /// Cuts wall `index` with its gaps into faces.
    pub fn faces(&self, index: usize, gaps: &[Gap]) -> Vec<Face> {
        let mut faces = Vec::new();
        for side in [1.0, -1.0] {
            self.long_faces(index, gaps, side, &mut faces);
        }
        // Door jambs, lintel undersides and exposed wall ends.
        self.gap_faces(index, gaps, &mut faces);
        self.end_faces(index, gaps, &mut faces);
        faces
    }

    /// The long faces of wall `index` on one side (`1.0` left, `-1.0` right of its center
    /// line), one per run of pieces in front of the same room.
    fn long_faces(&self, index: usize, gaps: &[Gap], side: f64, faces: &mut Vec<Face>) {
        let wall = self.walls[index];
        let n_left = left_normal(&wall.center);
        let half = wall.thickness_m / 2.0;
        let z1 = self.z_range.1;
        let offset = n_left * (side * half);
        let face_line = Segment2::new(wall.center.a + offset, wall.center.b + offset);
        let cuts = self.cuts(index, gaps, &face_line);
        let pieces = self.pieces(index, gaps, side, &cuts);
        // Runs of pieces with the same room and no full-height opening make one face.
        let mut run: Vec<(f64, f64, f64)> = Vec::new();
        let mut run_room: Option<Option<u32>> = None;
        let flush =
            |run: &mut Vec<(f64, f64, f64)>, room: Option<Option<u32>>, faces: &mut Vec<Face>| {
                if !run.is_empty() {
                    faces.push(wall_face(&face_line, run, z1, side, n_left, room.flatten()));
                    run.clear();
                }
            };
        for &(s0, s1, room, bottom) in &pieces {
            match (room, bottom) {
                (Some(r), Some(b)) => {
                    if run_room != Some(r) {
                        flush(&mut run, run_room, faces);
                        run_room = Some(r);
                    }
                    run.push((s0, s1, b));
                }
                _ => {
                    flush(&mut run, run_room, faces);
                    run_room = None;
                }
            }
        }
        flush(&mut run, run_room, faces);
    }

    /// Breakpoints along a face line of wall `index`, sorted and without duplicates: its
    /// ends, gap edges, crossings with room outlines and other walls.
    fn cuts(&self, index: usize, gaps: &[Gap], face_line: &Segment2) -> Vec<f64> {
        let wall = self.walls[index];
        let length = wall.center.length();
        let dir = wall.center.direction();
        let mut cuts = vec![0.0, length];
        for g in gaps {
            cuts.extend([g.s0, g.s1]);
        }
        let mut boundaries: Vec<Segment2> =
            self.rooms.iter().flat_map(|(_, p)| p.edges()).collect();
        for (i, w) in self.walls.iter().enumerate() {
            if i != index {
                boundaries.extend(w.footprint().edges());
            }
        }
        for e in &boundaries {
            if let Some(s) = e.ray_intersection(&face_line.a, &dir) {
                if s > 0.0 && s < length {
                    cuts.push(s);
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        cuts
    }

    /// Classifies each elementary interval between cuts: room in front and the bottom of
    /// the face.
    fn pieces(&self, index: usize, gaps: &[Gap], side: f64, cuts: &[f64]) -> Vec<Piece> {
        let wall = self.walls[index];
        let dir = wall.center.direction();
        let n_left = left_normal(&wall.center);
        let half = wall.thickness_m / 2.0;
        let (z0, z1) = self.z_range;
        let probe = n_left * (side * (half + PROBE_M));
        let mut pieces: Vec<Piece> = Vec::new();
        for w in cuts.windows(2) {
            let (s0, s1) = (w[0], w[1]);
            let mid = (s0 + s1) / 2.0;
            let room = self.room_at(&(wall.center.a + dir * mid + probe), index);
            let bottom = match gaps.iter().find(|g| g.s0 <= mid && mid <= g.s1) {
                None => Some(z0),
                Some(g) => g.height_m.filter(|h| *h < z1),
            };
            pieces.push((s0, s1, room, bottom));
        }
        pieces
    }

    /// A face across wall `index` at `s` along it, from the floor up to `z_top`.
    fn across(&self, index: usize, s: f64, z_top: f64, outward: Vector3) -> Face {
        let wall = self.walls[index];
        let dir = wall.center.direction();
        let n_left = left_normal(&wall.center);
        let half = wall.thickness_m / 2.0;
        let z0 = self.z_range.0;
        let c = wall.center.a + dir * s;
        let (p, q) = (c - n_left * half, c + n_left * half);
        quad_face(
            [
                Point3::new(p.x, p.y, z0),
                Point3::new(q.x, q.y, z0),
                Point3::new(q.x, q.y, z_top),
                Point3::new(p.x, p.y, z_top),
            ],
            outward,
            SurfaceLabel::Other,
            None,
        )
    }

    /// The jambs of every gap of wall `index` and the undersides of their lintels.
    fn gap_faces(&self, index: usize, gaps: &[Gap], faces: &mut Vec<Face>) {
        let wall = self.walls[index];
        let dir = wall.center.direction();
        let n_left = left_normal(&wall.center);
        let half = wall.thickness_m / 2.0;
        let z1 = self.z_range.1;
        let dir3 = Vector3::new(dir.x, dir.y, 0.0);
        for g in gaps {
            let top = g.height_m.unwrap_or(z1).min(z1);
            faces.push(self.across(index, g.s0, top, dir3));
            faces.push(self.across(index, g.s1, top, -dir3));
            if top < z1 {
                let (a, b) = (wall.center.a + dir * g.s0, wall.center.a + dir * g.s1);
                let (na, nb) = (n_left * half, n_left * -half);
                faces.push(quad_face(
                    [
                        Point3::new(a.x + na.x, a.y + na.y, top),
                        Point3::new(b.x + na.x, b.y + na.y, top),
                        Point3::new(b.x + nb.x, b.y + nb.y, top),
                        Point3::new(a.x + nb.x, a.y + nb.y, top),
                    ],
                    -Vector3::z(),
                    SurfaceLabel::Other,
                    None,
                ));
            }
        }
    }

    /// The ends of wall `index` that no other wall covers and no gap starts at.
    fn end_faces(&self, index: usize, gaps: &[Gap], faces: &mut Vec<Face>) {
        let wall = self.walls[index];
        let length = wall.center.length();
        let dir = wall.center.direction();
        let z1 = self.z_range.1;
        for (s, outward) in [(0.0, -dir), (length, dir)] {
            let probe = wall.center.a + dir * s + outward * PROBE_M;
            if !self.inside_other_wall(&probe, index)
                && !gaps
                    .iter()
                    .any(|g| (g.s0 - s).abs() < 1e-9 || (g.s1 - s).abs() < 1e-9)
            {
                let mut cap = self.across(index, s, z1, Vector3::new(outward.x, outward.y, 0.0));
                cap.room = self.room_at(&probe, index).flatten();
                faces.push(cap);
            }
        }
    }
}

/// One long face of a wall from a run of pieces `(s0, s1, bottom_z)` up to `top_z`.
fn wall_face(
    line: &Segment2,
    run: &[(f64, f64, f64)],
    top_z: f64,
    side: f64,
    n_left: Vector2,
    room: Option<u32>,
) -> Face {
    let dir = line.direction();
    let at = |s: f64, z: f64| {
        let p = line.a + dir * s;
        Point3::new(p.x, p.y, z)
    };
    // Outline in (s, z): along the bottom profile, then back along the top.
    let mut outline: Vec<Point3> = Vec::new();
    for &(s0, s1, b) in run {
        for p in [at(s0, b), at(s1, b)] {
            if outline.last().is_none_or(|q| (q - p).norm() > 1e-9) {
                outline.push(p);
            }
        }
    }
    let (s_start, s_end) = (run[0].0, run[run.len() - 1].1);
    outline.push(at(s_end, top_z));
    outline.push(at(s_start, top_z));
    let normal = Vector3::new(n_left.x, n_left.y, 0.0) * side;
    let triangles = run
        .iter()
        .flat_map(|&(s0, s1, b)| {
            quad_triangles([at(s0, b), at(s1, b), at(s1, top_z), at(s0, top_z)])
        })
        .collect();
    Face {
        polygon: orient(outline, &normal),
        normal,
        triangles,
        label: SurfaceLabel::Wall,
        room,
    }
}

/// The two triangles of a planar quad given in order around it.
pub fn quad_triangles(c: [Point3; 4]) -> [[Point3; 3]; 2] {
    [[c[0], c[1], c[2]], [c[0], c[2], c[3]]]
}

/// A quad face with its outline oriented to `normal`.
pub fn quad_face(
    corners: [Point3; 4],
    normal: Vector3,
    label: SurfaceLabel,
    room: Option<u32>,
) -> Face {
    Face {
        polygon: orient(corners.to_vec(), &normal),
        normal,
        triangles: quad_triangles(corners).to_vec(),
        label,
        room,
    }
}

/// Newell's normal of a 3D polygon (not normalized).
pub fn newell_normal(polygon: &[Point3]) -> Vector3 {
    let n = polygon.len();
    (0..n).fold(Vector3::zeros(), |acc, i| {
        let (p, q) = (polygon[i], polygon[(i + 1) % n]);
        acc + Vector3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        )
    })
}

/// Reverses the outline if needed so that it is counter-clockwise seen from `normal`.
pub fn orient(mut polygon: Vec<Point3>, normal: &Vector3) -> Vec<Point3> {
    if newell_normal(&polygon).dot(normal) < 0.0 {
        polygon.reverse();
    }
    polygon
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_door_cuts_a_u_shaped_face_with_jambs_and_lintel() {
        let walls = [WallBox {
            center: Segment2::new(Point2::new(-0.05, 0.0), Point2::new(4.05, 0.0)),
            thickness_m: 0.1,
        }];
        let rooms = [
            (1, Polygon2::rectangle(0.0, 0.0, 4.0, 3.0)),
            (2, Polygon2::rectangle(0.0, -3.0, 4.0, 0.0)),
        ];
        let ctx = WallContext {
            walls: &walls,
            rooms: &rooms,
            z_range: (0.0, 2.5),
        };
        let faces = ctx.faces(
            0,
            &[Gap {
                s0: 1.55,
                s1: 2.45,
                height_m: Some(2.0),
            }],
        );
        // Each side: the part in front of its room and the two ends outside any room.
        let wall_faces: Vec<_> = faces
            .iter()
            .filter(|f| f.label == SurfaceLabel::Wall && f.room.is_some())
            .collect();
        assert_eq!(wall_faces.len(), 2);
        assert_eq!(
            faces
                .iter()
                .filter(|f| f.label == SurfaceLabel::Wall)
                .count(),
            6
        );
        for f in &wall_faces {
            assert_eq!(f.polygon.len(), 8, "U shape: {:?}", f.polygon);
            let area: f64 = f
                .triangles
                .iter()
                .map(|t| (t[1] - t[0]).cross(&(t[2] - t[0])).norm() / 2.0)
                .sum();
            assert!((area - (4.0 * 2.5 - 0.9 * 2.0)).abs() < 1e-9);
            assert!((newell_normal(&f.polygon).normalize() - f.normal).norm() < 1e-9);
        }
        let front = wall_faces
            .iter()
            .find(|f| f.normal.y > 0.0)
            .expect("a face towards +y");
        assert_eq!(front.room, Some(1));
        // Two jambs, a lintel underside and two free wall ends.
        assert_eq!(faces.len() - 6, 5);
    }

    #[test]
    fn a_full_height_opening_splits_the_faces() {
        let walls = [WallBox {
            center: Segment2::new(Point2::new(0.0, 0.0), Point2::new(6.0, 0.0)),
            thickness_m: 0.1,
        }];
        let rooms = [(1, Polygon2::rectangle(0.0, 0.0, 6.0, 3.0))];
        let ctx = WallContext {
            walls: &walls,
            rooms: &rooms,
            z_range: (0.0, 2.5),
        };
        let faces = ctx.faces(
            0,
            &[Gap {
                s0: 2.0,
                s1: 4.0,
                height_m: None,
            }],
        );
        let walls_up: Vec<_> = faces
            .iter()
            .filter(|f| f.label == SurfaceLabel::Wall && f.room == Some(1))
            .collect();
        assert_eq!(walls_up.len(), 2);
    }
}

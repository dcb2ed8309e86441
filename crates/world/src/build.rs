//! From a world description to surfaces, triangles, rooms, doors and obstacles.

use crate::description::{FurnitureKind, WorldDescription, WorldError};
use crate::furniture::{self, BoxPart};
use crate::surface::{Surface, SurfaceLabel};
use crate::triangulate::triangulate;
use crate::walls::{Face, Gap, WallBox, WallContext, newell_normal, orient, quad_face};
use hybridmap_geometry::{Plane, Point2, Point3, Polygon2, Pose2, Segment2, Vector3};

/// A room of the built world.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    /// Id, starting at 1, in the order of the world file.
    pub id: u32,
    /// Name from the world file.
    pub name: String,
    /// Kind from the world file.
    pub kind: String,
    /// Outline in plan.
    pub polygon: Polygon2,
    /// Floor height, metres.
    pub floor_z_m: f64,
    /// Ceiling height, metres.
    pub ceiling_z_m: f64,
    /// Scan stops given in the world file.
    pub scan_stops: Vec<Point2>,
}

/// A door or opening between two rooms.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    /// Id, starting at 1, in the order of the world file.
    pub id: u32,
    /// The clear gap along the wall's center line.
    pub segment: Segment2,
    /// Clear width, metres.
    pub width_m: f64,
    /// Clear height, metres (the ceiling height for an opening).
    pub height_m: f64,
    /// Whether it is a full-height opening rather than a door.
    pub is_opening: bool,
    /// The two rooms it joins, lower id first.
    pub rooms: [u32; 2],
}

/// One triangle of the world's geometry, tagged with the surface it belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// Corners.
    pub vertices: [Point3; 3],
    /// Id of its surface.
    pub surface: u32,
}

/// A solid's footprint in plan with its vertical extent, for path planning.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Footprint.
    pub footprint: Polygon2,
    /// Bottom, metres.
    pub z_min_m: f64,
    /// Top, metres.
    pub z_max_m: f64,
}

/// A person walking back and forth along a polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    /// The path's waypoints.
    pub path: Vec<Point2>,
    /// Speed, m/s.
    pub speed_m_s: f64,
    /// Walking time at time zero, seconds.
    pub phase_s: f64,
}

impl Person {
    /// Where the person stands at time `t_s`, walking the path and back, over and over.
    pub fn position_at(&self, t_s: f64) -> Point2 {
        let lengths: Vec<f64> = self.path.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        let total: f64 = lengths.iter().sum();
        if total <= 0.0 || self.speed_m_s <= 0.0 {
            return self.path.first().copied().unwrap_or_else(Point2::origin);
        }
        let mut d = ((t_s + self.phase_s) * self.speed_m_s).rem_euclid(2.0 * total);
        if d > total {
            d = 2.0 * total - d;
        }
        for (w, len) in self.path.windows(2).zip(&lengths) {
            if d <= *len {
                return w[0] + (w[1] - w[0]) * (d / len.max(1e-12));
            }
            d -= len;
        }
        *self.path.last().unwrap_or(&Point2::origin())
    }
}

/// A piece of furniture of the built world.
#[derive(Debug, Clone, PartialEq)]
pub struct Furniture {
    /// What it is.
    pub kind: FurnitureKind,
    /// Its pose in plan.
    pub world_from_furniture: Pose2,
    /// The room it stands in.
    pub room: Option<u32>,
}

/// A built world: everything the simulator casts rays against and the truth files export.
#[derive(Debug, Clone)]
pub struct World {
    /// Name.
    pub name: String,
    /// Rooms, ids 1..
    pub rooms: Vec<Room>,
    /// Doors and openings, ids 1..
    pub doors: Vec<Door>,
    /// Planar surfaces; `surfaces[i].id == i`.
    pub surfaces: Vec<Surface>,
    /// The triangles of all surfaces.
    pub triangles: Vec<Triangle>,
    /// Footprints of walls and furniture parts.
    pub obstacles: Vec<Obstacle>,
    /// The furniture.
    pub furniture: Vec<Furniture>,
    /// People who may walk through.
    pub people: Vec<Person>,
    /// Start pose given in the world file.
    pub start: Option<Pose2>,
    /// An explicit tour from the world file: waypoints in order, and whether to scan there.
    pub tour: Vec<(Point2, bool)>,
    /// Where set, the tour covers the free space with waypoints this far apart (no scan
    /// stops) instead of visiting rooms: for worlds made from floor plans.
    pub coverage_spacing_m: Option<f64>,
    /// Made from a floor plan: its obstacles bound the free space (the rooms, segmented from
    /// the plan, need not cover it), and the tour leaves out the rooms it cannot reach
    /// (behind doors too narrow for the robot) instead of failing, as it does for a world
    /// file.
    pub from_floor_plan: bool,
    /// Lowest floor, metres.
    pub floor_z_m: f64,
    /// Highest ceiling, metres.
    pub ceiling_z_m: f64,
}

fn p2(v: [f64; 2]) -> Point2 {
    Point2::new(v[0], v[1])
}

impl World {
    /// Parses and builds a world file's text.
    pub fn from_toml(text: &str, source_name: &str) -> Result<World, WorldError> {
        World::build(
            &WorldDescription::from_toml(text, source_name)?,
            source_name,
        )
    }

    /// Builds the geometry of a description, checking its numbers against physical bounds
    /// ([`check_bounds`](crate::check_bounds)) and the whole for consistency.
    pub fn build(desc: &WorldDescription, source_name: &str) -> Result<World, WorldError> {
        crate::bounds::check_bounds(desc, source_name)?;
        let check = Check { source_name };
        let mut builder = Builder::default();
        let rooms = rooms(desc, &check)?;
        builder.add_floors_and_ceilings(&rooms);
        let (floor_z_m, ceiling_z_m) = z_range(&rooms, &check)?;
        let walls = walls(desc, &check)?;
        let room_polys: Vec<(u32, Polygon2)> =
            rooms.iter().map(|r| (r.id, r.polygon.clone())).collect();
        let (doors, gaps) = doors(desc, &walls, &room_polys, (floor_z_m, ceiling_z_m), &check)?;
        builder.add_walls(
            &WallContext {
                walls: &walls,
                rooms: &room_polys,
                z_range: (floor_z_m, ceiling_z_m),
            },
            &gaps,
        );
        let furniture = furniture(desc, &rooms, &mut builder, &check)?;
        let people = people(desc, &check)?;
        let start = start(desc, &room_polys, &check)?;
        let tour = tour(desc, &room_polys, &check)?;
        Ok(World {
            tour,
            coverage_spacing_m: None,
            from_floor_plan: false,
            name: desc.name.clone(),
            rooms,
            doors,
            surfaces: builder.surfaces,
            triangles: builder.triangles,
            obstacles: builder.obstacles,
            furniture,
            people,
            start,
            floor_z_m,
            ceiling_z_m,
        })
    }

    /// The room containing a point in plan.
    pub fn room_at(&self, p: &Point2) -> Option<&Room> {
        self.rooms.iter().find(|r| r.polygon.contains(p))
    }

    /// The surface of an id.
    pub fn surface(&self, id: u32) -> Option<&Surface> {
        self.surfaces.get(id as usize)
    }
}

/// Makes the errors of one world file.
struct Check<'a> {
    source_name: &'a str,
}

impl Check<'_> {
    fn invalid(&self, what: String, message: String) -> WorldError {
        WorldError::Invalid {
            source_name: self.source_name.to_string(),
            what,
            message,
        }
    }
}

/// The id of the room (of `(id, polygon)`) containing a point, if any.
fn room_at(room_polys: &[(u32, Polygon2)], p: &Point2) -> Option<u32> {
    room_polys
        .iter()
        .find(|(_, poly)| poly.contains(p))
        .map(|(id, _)| *id)
}

/// The rooms of a description, checked, ids 1.. in order.
fn rooms(desc: &WorldDescription, check: &Check) -> Result<Vec<Room>, WorldError> {
    let mut rooms = Vec::new();
    for (i, r) in desc.rooms.iter().enumerate() {
        let polygon = Polygon2::new(r.polygon.iter().copied().map(p2).collect());
        if polygon.vertices.len() < 3 || polygon.area() < 1e-6 {
            return Err(check.invalid(
                format!("rooms[{i}] ({})", r.name),
                "the polygon needs at least 3 vertices and a non-zero area".into(),
            ));
        }
        if rooms.iter().any(|o: &Room| o.name == r.name) {
            return Err(check.invalid(
                format!("rooms[{i}]"),
                format!("the name '{}' is used twice", r.name),
            ));
        }
        let floor_z_m = r.floor_z_m.unwrap_or(desc.floor_z_m);
        let ceiling_z_m = r.ceiling_z_m.unwrap_or(desc.ceiling_z_m);
        if ceiling_z_m <= floor_z_m + 0.5 {
            return Err(check.invalid(
                format!("rooms[{i}] ({})", r.name),
                "the ceiling must be at least 0.5 m above the floor".into(),
            ));
        }
        rooms.push(Room {
            id: i as u32 + 1,
            name: r.name.clone(),
            kind: r.kind.clone(),
            polygon,
            floor_z_m,
            ceiling_z_m,
            scan_stops: r.scan_stops.iter().copied().map(p2).collect(),
        });
    }
    Ok(rooms)
}

/// The lowest floor and the highest ceiling of the rooms; an error without rooms.
fn z_range(rooms: &[Room], check: &Check) -> Result<(f64, f64), WorldError> {
    let floor_z_m = rooms
        .iter()
        .map(|r| r.floor_z_m)
        .fold(f64::INFINITY, f64::min);
    let ceiling_z_m = rooms
        .iter()
        .map(|r| r.ceiling_z_m)
        .fold(f64::NEG_INFINITY, f64::max);
    if rooms.is_empty() {
        return Err(check.invalid("rooms".into(), "a world needs at least one room".into()));
    }
    Ok((floor_z_m, ceiling_z_m))
}

/// The walls of a description as boxes, extended by half their thickness at both ends.
fn walls(desc: &WorldDescription, check: &Check) -> Result<Vec<WallBox>, WorldError> {
    let mut walls = Vec::new();
    for (i, w) in desc.walls.iter().enumerate() {
        let thickness_m = w.thickness_m.unwrap_or(desc.wall_thickness_m);
        let center = Segment2::new(p2(w.from), p2(w.to));
        if center.length() < 1e-6 || thickness_m <= 0.0 {
            return Err(check.invalid(
                format!("walls[{i}]"),
                "a wall needs a non-zero length and thickness".into(),
            ));
        }
        let d = center.direction() * (thickness_m / 2.0);
        walls.push(WallBox {
            center: Segment2::new(center.a - d, center.b + d),
            thickness_m,
        });
    }
    Ok(walls)
}

/// The doors of a description, checked, and the gaps they cut into each wall.
fn doors(
    desc: &WorldDescription,
    walls: &[WallBox],
    room_polys: &[(u32, Polygon2)],
    (floor_z_m, ceiling_z_m): (f64, f64),
    check: &Check,
) -> Result<(Vec<Door>, Vec<Vec<Gap>>), WorldError> {
    let mut gaps: Vec<Vec<Gap>> = vec![Vec::new(); walls.len()];
    let mut doors = Vec::new();
    for (i, d) in desc.doors.iter().enumerate() {
        let what = || format!("doors[{i}] at ({}, {})", d.center[0], d.center[1]);
        let c = p2(d.center);
        let is_opening = match d.kind.as_str() {
            "door" => false,
            "opening" => true,
            other => {
                return Err(check.invalid(
                    what(),
                    format!("kind '{other}' is neither 'door' nor 'opening'"),
                ));
            }
        };
        if d.width_m <= 0.0 || (!is_opening && d.height_m <= 0.0) {
            return Err(check.invalid(what(), "width and height must be positive".into()));
        }
        let wall_index = walls
            .iter()
            .position(|w| w.center.distance_to_point(&c) < 1e-3 + w.thickness_m / 4.0)
            .ok_or_else(|| {
                check.invalid(what(), "the center lies on no wall's center line".into())
            })?;
        let wall = walls[wall_index];
        let s = wall.center.closest_parameter(&c) * wall.center.length();
        let (s0, s1) = (s - d.width_m / 2.0, s + d.width_m / 2.0);
        if s0 < wall.thickness_m || s1 > wall.center.length() - wall.thickness_m {
            return Err(check.invalid(what(), "the gap does not fit inside its wall".into()));
        }
        let height_m = if is_opening {
            None
        } else {
            Some(floor_z_m + d.height_m)
        };
        gaps[wall_index].push(Gap { s0, s1, height_m });
        let dir = wall.center.direction();
        let normal =
            hybridmap_geometry::Vector2::new(-dir.y, dir.x) * (wall.thickness_m / 2.0 + 0.3);
        let sides = [
            room_at(room_polys, &(c + normal)),
            room_at(room_polys, &(c - normal)),
        ];
        let [Some(a), Some(b)] = sides else {
            return Err(check.invalid(
                what(),
                "a door must lead from one room into another; a side lies in no room".into(),
            ));
        };
        if a == b {
            return Err(check.invalid(what(), "both sides lie in the same room".into()));
        }
        doors.push(Door {
            id: i as u32 + 1,
            segment: Segment2::new(wall.center.a + dir * s0, wall.center.a + dir * s1),
            width_m: d.width_m,
            height_m: height_m.unwrap_or(ceiling_z_m) - floor_z_m,
            is_opening,
            rooms: [a.min(b), a.max(b)],
        });
    }
    Ok((doors, gaps))
}

/// The furniture of a description, checked; adds the surfaces and obstacles of its parts.
fn furniture(
    desc: &WorldDescription,
    rooms: &[Room],
    builder: &mut Builder,
    check: &Check,
) -> Result<Vec<Furniture>, WorldError> {
    let mut furniture = Vec::new();
    for (i, f) in desc.furniture.iter().enumerate() {
        let at = p2(f.at);
        let room = rooms.iter().find(|r| r.polygon.contains(&at));
        let Some(room) = room else {
            return Err(check.invalid(
                format!(
                    "furniture[{i}] ({:?} at ({}, {}))",
                    f.kind, f.at[0], f.at[1]
                ),
                "it stands in no room".into(),
            ));
        };
        if let Some(size) = f.size {
            if size.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(check.invalid(
                    format!("furniture[{i}]"),
                    "every size must be positive".into(),
                ));
            }
        }
        let pose = Pose2::new(at.x, at.y, f.yaw_deg.to_radians());
        for part in furniture::parts(f, i, room.ceiling_z_m - room.floor_z_m) {
            builder.add_box(
                &part,
                &pose,
                Some(room.id),
                (room.floor_z_m, room.ceiling_z_m),
                i,
            );
        }
        furniture.push(Furniture {
            kind: f.kind,
            world_from_furniture: pose,
            room: Some(room.id),
        });
    }
    Ok(furniture)
}

/// The people of a description, checked.
fn people(desc: &WorldDescription, check: &Check) -> Result<Vec<Person>, WorldError> {
    let mut people = Vec::new();
    for (i, p) in desc.people.iter().enumerate() {
        if p.path.len() < 2 || p.speed_m_s <= 0.0 {
            return Err(check.invalid(
                format!("people[{i}]"),
                "a person needs a path of at least two points and a positive speed".into(),
            ));
        }
        people.push(Person {
            path: p.path.iter().copied().map(p2).collect(),
            speed_m_s: p.speed_m_s,
            phase_s: p.phase_s,
        });
    }
    Ok(people)
}

/// The start pose of a description, if any, checked to lie in a room.
fn start(
    desc: &WorldDescription,
    room_polys: &[(u32, Polygon2)],
    check: &Check,
) -> Result<Option<Pose2>, WorldError> {
    let start = desc
        .start
        .map(|s| Pose2::new(s[0], s[1], s[2].to_radians()));
    if let Some(s) = start {
        if room_at(room_polys, &s.translation()).is_none() {
            return Err(check.invalid(
                "start".into(),
                format!("({}, {}) lies in no room", s.x, s.y),
            ));
        }
    }
    Ok(start)
}

/// The explicit tour of a description, each waypoint checked to lie in a room.
fn tour(
    desc: &WorldDescription,
    room_polys: &[(u32, Polygon2)],
    check: &Check,
) -> Result<Vec<(Point2, bool)>, WorldError> {
    let mut tour = Vec::new();
    for (i, w) in desc.tour.iter().enumerate() {
        let p = p2(w.at);
        if room_at(room_polys, &p).is_none() {
            return Err(check.invalid(
                format!("tour[{i}]"),
                format!("({}, {}) lies in no room", p.x, p.y),
            ));
        }
        tour.push((p, w.scan));
    }
    Ok(tour)
}

/// Gathers the surfaces, their triangles and the obstacles of a world as they are made.
#[derive(Default)]
pub(crate) struct Builder {
    pub(crate) surfaces: Vec<Surface>,
    pub(crate) triangles: Vec<Triangle>,
    pub(crate) obstacles: Vec<Obstacle>,
}

impl Builder {
    /// Adds the floor and the ceiling of every room.
    fn add_floors_and_ceilings(&mut self, rooms: &[Room]) {
        for room in rooms {
            for (z, normal, label) in [
                (room.floor_z_m, 1.0, SurfaceLabel::Floor),
                (room.ceiling_z_m, -1.0, SurfaceLabel::Ceiling),
            ] {
                let v: Vec<Point3> = room
                    .polygon
                    .vertices
                    .iter()
                    .map(|p| Point3::new(p.x, p.y, z))
                    .collect();
                let triangles = triangulate(&room.polygon.vertices)
                    .into_iter()
                    .map(|t| [v[t[0]], v[t[1]], v[t[2]]])
                    .collect();
                let normal = Vector3::z() * normal;
                self.add(
                    Face {
                        polygon: orient(v, &normal),
                        normal,
                        triangles,
                        label,
                        room: Some(room.id),
                    },
                    None,
                );
            }
        }
    }

    /// Adds the faces of every wall, cut at its gaps, and the obstacles of its solid
    /// stretches between the gaps.
    fn add_walls(&mut self, ctx: &WallContext, gaps: &[Vec<Gap>]) {
        let (floor_z_m, ceiling_z_m) = ctx.z_range;
        for (i, wall) in ctx.walls.iter().enumerate() {
            for face in ctx.faces(i, &gaps[i]) {
                self.add(face, None);
            }
            // Obstacles: the solid stretches between gaps.
            let mut sorted = gaps[i].clone();
            sorted.sort_by(|a, b| a.s0.total_cmp(&b.s0));
            let mut s = 0.0;
            let dir = wall.center.direction();
            let solid = |s0: f64, s1: f64, z_min_m: f64, builder: &mut Builder| {
                if s1 > s0 {
                    let piece = WallBox {
                        center: Segment2::new(wall.center.a + dir * s0, wall.center.a + dir * s1),
                        thickness_m: wall.thickness_m,
                    };
                    builder.obstacles.push(Obstacle {
                        footprint: piece.footprint(),
                        z_min_m,
                        z_max_m: ceiling_z_m,
                    });
                }
            };
            for g in &sorted {
                solid(s, g.s0, floor_z_m, self);
                if let Some(h) = g.height_m {
                    solid(g.s0, g.s1, h, self);
                }
                s = g.s1;
            }
            solid(s, wall.center.length(), floor_z_m, self);
        }
    }

    /// Adds a face as a surface (of the piece of furniture `furniture`, if any); a face of
    /// no area is left out.
    pub(crate) fn add(&mut self, face: Face, furniture: Option<usize>) {
        let id = self.surfaces.len() as u32;
        let Some(plane) = face
            .polygon
            .first()
            .and_then(|p| Plane::from_point_normal(p, &face.normal))
        else {
            return;
        };
        let area_m2 = newell_normal(&face.polygon).norm() / 2.0;
        if area_m2 < 1e-9 {
            return;
        }
        self.triangles
            .extend(face.triangles.iter().map(|&vertices| Triangle {
                vertices,
                surface: id,
            }));
        self.surfaces.push(Surface {
            id,
            plane,
            polygon: face.polygon,
            label: face.label,
            room: face.room,
            furniture,
            area_m2,
        });
    }

    /// Adds the faces and the obstacle of one box of the furniture `index`, standing in
    /// `room` whose floor and ceiling are at `(floor_z_m, ceiling_z_m)`.
    pub(crate) fn add_box(
        &mut self,
        part: &BoxPart,
        world_from_furniture: &Pose2,
        room: Option<u32>,
        (floor_z_m, ceiling_z_m): (f64, f64),
        index: usize,
    ) {
        let [x0, y0, z0] = part.min;
        let [x1, y1, z1] = part.max;
        let (z0, z1) = (z0 + floor_z_m, z1 + floor_z_m);
        let corner = |x: f64, y: f64, z: f64| {
            let p = world_from_furniture.transform_point(Point2::new(x, y));
            Point3::new(p.x, p.y, z)
        };
        let rotate = |x: f64, y: f64| {
            let (s, c) = world_from_furniture.theta.sin_cos();
            Vector3::new(c * x - s * y, s * x + c * y, 0.0)
        };
        let mut faces = vec![
            (
                [
                    corner(x0, y0, z0),
                    corner(x1, y0, z0),
                    corner(x1, y0, z1),
                    corner(x0, y0, z1),
                ],
                rotate(0.0, -1.0),
                part.sides,
            ),
            (
                [
                    corner(x1, y1, z0),
                    corner(x0, y1, z0),
                    corner(x0, y1, z1),
                    corner(x1, y1, z1),
                ],
                rotate(0.0, 1.0),
                part.sides,
            ),
            (
                [
                    corner(x0, y1, z0),
                    corner(x0, y0, z0),
                    corner(x0, y0, z1),
                    corner(x0, y1, z1),
                ],
                rotate(-1.0, 0.0),
                part.sides,
            ),
            (
                [
                    corner(x1, y0, z0),
                    corner(x1, y1, z0),
                    corner(x1, y1, z1),
                    corner(x1, y0, z1),
                ],
                rotate(1.0, 0.0),
                part.sides,
            ),
        ];
        // Faces resting on the floor or touching the ceiling are never seen.
        if z0 > floor_z_m + 1e-9 {
            faces.push((
                [
                    corner(x0, y0, z0),
                    corner(x0, y1, z0),
                    corner(x1, y1, z0),
                    corner(x1, y0, z0),
                ],
                -Vector3::z(),
                SurfaceLabel::Other,
            ));
        }
        if z1 < ceiling_z_m - 1e-9 {
            faces.push((
                [
                    corner(x0, y0, z1),
                    corner(x1, y0, z1),
                    corner(x1, y1, z1),
                    corner(x0, y1, z1),
                ],
                Vector3::z(),
                part.top,
            ));
        }
        for (corners, normal, label) in faces {
            self.add(quad_face(corners, normal, label, room), Some(index));
        }
        self.obstacles.push(Obstacle {
            footprint: Polygon2::new(vec![
                Point2::new(corner(x0, y0, 0.0).x, corner(x0, y0, 0.0).y),
                Point2::new(corner(x1, y0, 0.0).x, corner(x1, y0, 0.0).y),
                Point2::new(corner(x1, y1, 0.0).x, corner(x1, y1, 0.0).y),
                Point2::new(corner(x0, y1, 0.0).x, corner(x0, y1, 0.0).y),
            ]),
            z_min_m: z0,
            z_max_m: z1,
        });
    }
}

//! Room-to-room routes: the door graph of a topological map with the travel cost between
//! each room's doors, computed once on the grid; a query searches the start's room and the
//! goal's room, then the graph, joins the legs and shortens the whole path.

use crate::Traversable;
use crate::grid_path::{self, Search, length_m, smooth};
use hybridmap_geometry::Point2;
use hybridmap_topology::graph::TopologicalMap;
use std::collections::HashMap;

/// Whether a door can be used by the robot, and why not.
#[derive(Debug, Clone, PartialEq)]
pub enum Usable {
    /// The robot fits through.
    Yes,
    /// Narrower than the robot's diameter.
    TooNarrow,
    /// No traversable cell near its middle (the grid is blocked there).
    Blocked,
}

/// A route from one point to another.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// The rooms passed, in order.
    pub rooms: Vec<u32>,
    /// The doors passed, in order (indices into the map's doors).
    pub doors: Vec<usize>,
    /// The path, map frame, from the start to the goal.
    pub path: Vec<Point2>,
    /// Its length, metres.
    pub length_m: f64,
}

/// Why no route was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RouteError {
    /// The point is outside the grid.
    #[error("the {what} ({x:.2}, {y:.2}) is outside the map")]
    OutsideMap {
        /// `start` or `goal`.
        what: &'static str,
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
    },
    /// The point's cell is unknown.
    #[error("the {what} ({x:.2}, {y:.2}) is in unknown space: unknown cells are not free")]
    Unknown {
        /// `start` or `goal`.
        what: &'static str,
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
    },
    /// The point's cell is an obstacle.
    #[error("the {what} ({x:.2}, {y:.2}) is in an obstacle")]
    InObstacle {
        /// `start` or `goal`.
        what: &'static str,
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
    },
    /// The robot does not fit at the point.
    #[error(
        "the {what} ({x:.2}, {y:.2}) is {clearance_m:.2} m from the nearest obstacle or unknown \
         cell: too close for a robot of radius {radius_m} m"
    )]
    TooClose {
        /// `start` or `goal`.
        what: &'static str,
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
        /// The clearance there, metres.
        clearance_m: f64,
        /// The robot's radius, metres.
        radius_m: f64,
    },
    /// The point lies in no room of the map.
    #[error("the {what} ({x:.2}, {y:.2}) lies in no room of the map")]
    NoRoom {
        /// `start` or `goal`.
        what: &'static str,
        /// x, metres.
        x: f64,
        /// y, metres.
        y: f64,
    },
    /// No room of that id.
    #[error("the map has no room {0}")]
    UnknownRoom(u32),
    /// The goal cannot be reached from the start.
    #[error("no route from room {from} to room {to}: {why}")]
    NoRoute {
        /// The start's room.
        from: u32,
        /// The goal's room.
        to: u32,
        /// Which rooms are cut off and why.
        why: String,
    },
}

/// The rooms and doors of a map, ready for routes on one grid for one robot radius.
pub struct RouteMap {
    /// The grid, inflated.
    pub grid: Traversable,
    /// A room id per cell (row 0 at the bottom), 0 where there is none.
    labels: Vec<u32>,
    /// The rooms and doors.
    pub topology: TopologicalMap,
    /// Per door: whether the robot can use it.
    pub usable: Vec<Usable>,
    /// Per door: the traversable cell at its middle, when usable.
    door_cell: Vec<Option<usize>>,
    /// Per room id: its usable doors.
    room_doors: HashMap<u32, Vec<usize>>,
    /// Per cell: 1 + the index of the door whose middle it is near (see [`DOOR_HALO_M`]),
    /// 0 for none.
    door_near: Vec<u32>,
    /// `(room, door)`: the cost of the cheapest path inside the room from the door to each
    /// cell of the room's region.
    fields: HashMap<(u32, usize), Field>,
    /// `(room, door a, door b)` with `a < b`: the cost of the cheapest path inside the
    /// room between the two doors, metres.
    legs: HashMap<(u32, usize, usize), f64>,
    search: Search,
}

/// A route found, before it is shortened: its cost, cells, rooms and doors.
type Candidate = (f64, Vec<usize>, Vec<u32>, Vec<usize>);

/// Costs over a window of the grid (cells outside it cost infinity).
struct Field {
    c0: usize,
    r0: usize,
    w: usize,
    h: usize,
    cost: Vec<f32>,
}

impl Field {
    fn at(&self, grid_width: usize, i: usize) -> f32 {
        let (c, r) = (i % grid_width, i / grid_width);
        if c < self.c0 || r < self.r0 || c >= self.c0 + self.w || r >= self.r0 + self.h {
            return f32::INFINITY;
        }
        self.cost[(r - self.r0) * self.w + (c - self.c0)]
    }
}

/// How far around a door's middle a room's region reaches into the next room, metres
/// beyond the robot's radius: a door's cells belong to one room or the other.
const DOOR_HALO_M: f64 = 0.3;

/// Per cell: 1 + the index of the nearest door (with a cell) whose middle is within the
/// robot's radius plus [`DOOR_HALO_M`], 0 for none.
fn doors_near(
    grid: &Traversable,
    topology: &TopologicalMap,
    door_cell: &[Option<usize>],
) -> Vec<u32> {
    let (w, h) = (grid.width, grid.height);
    let mut out = vec![0u32; w * h];
    let mut best = vec![f64::INFINITY; w * h];
    let halo = grid.radius_m + DOOR_HALO_M;
    let k = (halo / grid.resolution_m).ceil() as i64;
    for (d, door) in topology.doors.iter().enumerate() {
        if door_cell[d].is_none() {
            continue;
        }
        let mid = door.segment.midpoint();
        let Some(center) = grid.cell_of(mid) else {
            continue;
        };
        let (cc, cr) = ((center % w) as i64, (center / w) as i64);
        for dr in -k..=k {
            for dc in -k..=k {
                let (c, r) = (cc + dc, cr + dr);
                if c < 0 || r < 0 || c >= w as i64 || r >= h as i64 {
                    continue;
                }
                let i = r as usize * w + c as usize;
                let dist = (grid.center(i) - mid).norm();
                if dist <= halo && dist < best[i] {
                    best[i] = dist;
                    out[i] = d as u32 + 1;
                }
            }
        }
    }
    out
}

impl RouteMap {
    /// Prepares routes on `grid` (inflated for the robot), whose cells `labels` assigns to
    /// the rooms of `topology`: finds each door's cell and the paths between each room's
    /// doors.
    pub fn new(grid: Traversable, labels: Vec<u32>, topology: TopologicalMap) -> RouteMap {
        let n = grid.width * grid.height;
        let mut usable = Vec::new();
        let mut door_cell = Vec::new();
        for d in &topology.doors {
            let mid = d.segment.midpoint();
            if d.width_m < 2.0 * grid.radius_m {
                usable.push(Usable::TooNarrow);
                door_cell.push(None);
                continue;
            }
            match grid.nearest_ok(mid, d.width_m / 2.0) {
                Some(c) => {
                    usable.push(Usable::Yes);
                    door_cell.push(Some(c));
                }
                None => {
                    usable.push(Usable::Blocked);
                    door_cell.push(None);
                }
            }
        }
        let mut room_doors: HashMap<u32, Vec<usize>> = HashMap::new();
        for r in &topology.rooms {
            room_doors.insert(r.id, Vec::new());
        }
        for (k, d) in topology.doors.iter().enumerate() {
            if door_cell[k].is_some() {
                for room in d.rooms {
                    room_doors.entry(room).or_default().push(k);
                }
            }
        }
        let door_near = doors_near(&grid, &topology, &door_cell);
        let mut map = RouteMap {
            grid,
            labels,
            topology,
            usable,
            door_cell,
            room_doors,
            door_near,
            fields: HashMap::new(),
            legs: HashMap::new(),
            search: Search::new(n),
        };
        map.find_fields();
        map
    }

    /// Whether cell `i` belongs to the region searched inside `room`: the room's cells and
    /// those near the middles of its doors.
    fn in_region(&self, room: u32, i: usize) -> bool {
        self.labels.get(i) == Some(&room)
            || match self.door_near.get(i) {
                Some(&d) if d > 0 => self.topology.doors[d as usize - 1].rooms.contains(&room),
                _ => false,
            }
    }

    /// The bounds `(c0, r0, c1, r1)` (half-open) of every room's region, by room id.
    fn region_bounds(&self) -> HashMap<u32, (usize, usize, usize, usize)> {
        let w = self.grid.width;
        let mut out: HashMap<u32, (usize, usize, usize, usize)> = HashMap::new();
        let mut grow = |room: u32, c: usize, r: usize| {
            let b = out.entry(room).or_insert((c, r, c + 1, r + 1));
            *b = (b.0.min(c), b.1.min(r), b.2.max(c + 1), b.3.max(r + 1));
        };
        for i in 0..self.labels.len() {
            let (c, r) = (i % w, i / w);
            if self.labels[i] != 0 {
                grow(self.labels[i], c, r);
            }
            if self.door_near[i] > 0 {
                for room in self.topology.doors[self.door_near[i] as usize - 1].rooms {
                    grow(room, c, r);
                }
            }
        }
        out
    }

    /// The cost field from every usable door over each of its rooms, and from them the
    /// costs between the doors of each room.
    fn find_fields(&mut self) {
        let bounds = self.region_bounds();
        let w = self.grid.width;
        let mut search = std::mem::replace(&mut self.search, Search::new(0));
        for room in self.topology.rooms.iter().map(|r| r.id).collect::<Vec<_>>() {
            let Some(&(c0, r0, c1, r1)) = bounds.get(&room) else {
                continue;
            };
            for &d in self.room_doors.get(&room).map_or(&[][..], |v| &v[..]) {
                let Some(cell) = self.door_cell[d] else {
                    continue;
                };
                search.run(&self.grid, &|i| self.in_region(room, i), cell, None, &[]);
                let (fw, fh) = (c1 - c0, r1 - r0);
                let mut cost = vec![f32::INFINITY; fw * fh];
                for r in 0..fh {
                    for c in 0..fw {
                        cost[r * fw + c] = search.cost((r0 + r) * w + c0 + c) as f32;
                    }
                }
                self.fields.insert(
                    (room, d),
                    Field {
                        c0,
                        r0,
                        w: fw,
                        h: fh,
                        cost,
                    },
                );
            }
        }
        self.search = search;
        for (room, doors) in &self.room_doors {
            for (k, &a) in doors.iter().enumerate() {
                for &b in &doors[k + 1..] {
                    let (Some(field), Some(cb)) = (self.fields.get(&(*room, a)), self.door_cell[b])
                    else {
                        continue;
                    };
                    let cost = f64::from(field.at(w, cb));
                    if cost.is_finite() {
                        self.legs.insert((*room, a.min(b), a.max(b)), cost);
                    }
                }
            }
        }
    }

    /// The cost from door `d` to cell `i` inside `room` (infinite where it has none).
    fn field_cost(&self, room: u32, d: usize, i: usize) -> f64 {
        self.fields
            .get(&(room, d))
            .map_or(f64::INFINITY, |f| f64::from(f.at(self.grid.width, i)))
    }

    /// The cells from `from` to door `d` inside `room`, down the door's field.
    fn cells_to_door(&self, room: u32, d: usize, from: usize) -> Vec<usize> {
        let Some(field) = self.fields.get(&(room, d)) else {
            return Vec::new();
        };
        let w = self.grid.width;
        grid_path::descend(
            &self.grid,
            &|i| self.in_region(room, i),
            &|i| field.at(w, i),
            from,
        )
    }

    /// The room of a traversable cell: its label, else the nearest label within 1 m.
    fn room_of(&self, cell: usize) -> Option<u32> {
        if self.labels[cell] != 0 {
            return Some(self.labels[cell]);
        }
        let (w, h) = (self.grid.width as i64, self.grid.height as i64);
        let k = (1.0 / self.grid.resolution_m).ceil() as i64;
        let (c, r) = (cell as i64 % w, cell as i64 / w);
        let mut best: Option<(i64, u32)> = None;
        for dr in -k..=k {
            for dc in -k..=k {
                let (cc, rr) = (c + dc, r + dr);
                let d2 = dc * dc + dr * dr;
                if cc < 0 || rr < 0 || cc >= w || rr >= h || d2 > k * k {
                    continue;
                }
                let l = self.labels[(rr * w + cc) as usize];
                if l != 0 && best.is_none_or(|(b, _)| d2 < b) {
                    best = Some((d2, l));
                }
            }
        }
        best.map(|(_, l)| l)
    }

    /// The cell of a query point, checked.
    fn checked_cell(&self, what: &'static str, p: Point2) -> Result<usize, RouteError> {
        let (x, y) = (p.x, p.y);
        let i = self
            .grid
            .cell_of(p)
            .ok_or(RouteError::OutsideMap { what, x, y })?;
        if !self.grid.free[i] {
            return Err(if self.grid.unknown[i] {
                RouteError::Unknown { what, x, y }
            } else {
                RouteError::InObstacle { what, x, y }
            });
        }
        if !self.grid.ok[i] {
            return Err(RouteError::TooClose {
                what,
                x,
                y,
                clearance_m: f64::from(self.grid.clearance_m[i]) - self.grid.resolution_m / 2.0,
                radius_m: self.grid.radius_m,
            });
        }
        Ok(i)
    }

    /// The travel cost from room `id`'s goal ([`RouteMap::room_goal`]) to each of its usable
    /// doors it can reach, metres: the lengths of the edges of a route graph.
    pub fn room_door_costs(&self, id: u32) -> Vec<(usize, f64)> {
        let Some(start) = self.room_goal(id).ok().and_then(|g| self.grid.cell_of(g)) else {
            return Vec::new();
        };
        self.room_doors
            .get(&id)
            .map_or(&[][..], |v| &v[..])
            .iter()
            .map(|&d| (d, self.field_cost(id, d, start)))
            .filter(|(_, c)| c.is_finite())
            .collect()
    }

    /// A goal inside room `id`: its traversable cell nearest to the room's centroid.
    pub fn room_goal(&self, id: u32) -> Result<Point2, RouteError> {
        let room = self
            .topology
            .rooms
            .iter()
            .find(|r| r.id == id)
            .ok_or(RouteError::UnknownRoom(id))?;
        let c = room.centroid;
        (0..self.labels.len())
            .filter(|&i| self.labels[i] == id && self.grid.ok[i])
            .min_by(|&a, &b| {
                (self.grid.center(a) - c)
                    .norm()
                    .total_cmp(&(self.grid.center(b) - c).norm())
            })
            .map(|i| self.grid.center(i))
            .ok_or_else(|| RouteError::NoRoute {
                from: id,
                to: id,
                why: format!("room {id} has no place where the robot fits"),
            })
    }

    /// The route from `from` to `to`: the cheapest of going straight within the room both
    /// are in (when they are) and of going through the door graph.
    pub fn route(&mut self, from: Point2, to: Point2) -> Result<Route, RouteError> {
        let start = self.checked_cell("start", from)?;
        let goal = self.checked_cell("goal", to)?;
        let no_room = |what, p: Point2| RouteError::NoRoom {
            what,
            x: p.x,
            y: p.y,
        };
        let room_a = self.room_of(start).ok_or(no_room("start", from))?;
        let room_b = self.room_of(goal).ok_or(no_room("goal", to))?;
        let mut search = std::mem::replace(&mut self.search, Search::new(0));
        let mut best: Option<Candidate> = None;
        if room_a == room_b {
            search.run(
                &self.grid,
                &|i| self.in_region(room_a, i),
                start,
                Some(goal),
                &[],
            );
            if search.cost(goal).is_finite() {
                best = Some((
                    search.cost(goal),
                    search.path_to(goal),
                    vec![room_a],
                    Vec::new(),
                ));
            }
        }
        let through = self.through_doors((start, room_a), (goal, room_b));
        self.search = search;
        if let Some(t) = through {
            if best.as_ref().is_none_or(|b| t.0 < b.0) {
                best = Some(t);
            }
        }
        let Some((_, cells, rooms, doors)) = best else {
            return Err(RouteError::NoRoute {
                from: room_a,
                to: room_b,
                why: self.why_cut_off(room_a, room_b),
            });
        };
        let mut path = smooth(&self.grid, &cells);
        if let Some(first) = path.first_mut() {
            *first = from;
        }
        if let Some(last) = path.last_mut() {
            *last = to;
        }
        let length_m = length_m(&path);
        Ok(Route {
            rooms,
            doors,
            path,
            length_m,
        })
    }

    /// The cheapest route through at least one door: the costs from the start to its
    /// room's doors and from the goal's room's doors to the goal read off the doors' fields,
    /// the door graph between them searched, the legs walked down the fields.
    fn through_doors(
        &self,
        (start, room_a): (usize, u32),
        (goal, room_b): (usize, u32),
    ) -> Option<Candidate> {
        let doors_of = |room: u32| self.room_doors.get(&room).cloned().unwrap_or_default();
        let first: Vec<(usize, f64)> = doors_of(room_a)
            .into_iter()
            .map(|d| (d, self.field_cost(room_a, d, start)))
            .filter(|(_, c)| c.is_finite())
            .collect();
        let last: HashMap<usize, f64> = doors_of(room_b)
            .into_iter()
            .map(|d| (d, self.field_cost(room_b, d, goal)))
            .filter(|(_, c)| c.is_finite())
            .collect();
        // Dijkstra over doors. Crossing a door costs nothing; going from door x to door y
        // inside a room costs that leg.
        let mut dist: HashMap<usize, f64> = HashMap::new();
        let mut prev: HashMap<usize, (Option<usize>, u32)> = HashMap::new();
        let mut open: Vec<(f64, usize)> = Vec::new();
        for &(d, cost) in &first {
            if dist.get(&d).is_none_or(|&c| cost < c) {
                dist.insert(d, cost);
                prev.insert(d, (None, room_a));
                open.push((cost, d));
            }
        }
        let mut done: Vec<usize> = Vec::new();
        let mut best_end: Option<(f64, usize)> = None;
        while let Some(k) = (0..open.len()).min_by(|&a, &b| open[a].0.total_cmp(&open[b].0)) {
            let (c, d) = open.swap_remove(k);
            if done.contains(&d) || dist.get(&d).is_some_and(|&x| c > x) {
                continue;
            }
            done.push(d);
            if best_end.is_some_and(|(b, _)| c >= b) {
                break;
            }
            if let Some(tail) = last.get(&d) {
                if best_end.is_none_or(|(b, _)| c + tail < b) {
                    best_end = Some((c + tail, d));
                }
            }
            for room in self.topology.doors[d].rooms {
                for &e in self.room_doors.get(&room).map_or(&[][..], |v| &v[..]) {
                    let Some(leg) = self.legs.get(&(room, d.min(e), d.max(e))) else {
                        continue;
                    };
                    let nc = c + leg;
                    if e != d && dist.get(&e).is_none_or(|&x| nc < x) {
                        dist.insert(e, nc);
                        prev.insert(e, (Some(d), room));
                        open.push((nc, e));
                    }
                }
            }
        }
        let (total, end) = best_end?;
        // Walk back: doors from the last to the first, with the room before each.
        let mut doors = vec![end];
        let mut rooms = Vec::new();
        let mut at = end;
        while let Some(&(p, room)) = prev.get(&at) {
            rooms.push(room);
            match p {
                Some(p) => {
                    doors.push(p);
                    at = p;
                }
                None => break,
            }
        }
        doors.reverse();
        rooms.reverse();
        rooms.push(room_b);
        let mut cells = self.cells_to_door(room_a, doors[0], start);
        for (k, pair) in doors.windows(2).enumerate() {
            let from = self.door_cell[pair[0]]?;
            cells.extend(
                self.cells_to_door(rooms[k + 1], pair[1], from)
                    .into_iter()
                    .skip(1),
            );
        }
        let mut tail = self.cells_to_door(room_b, end, goal);
        tail.reverse();
        cells.extend(tail.into_iter().skip(1));
        Some((total, cells, rooms, doors))
    }

    /// Why `to` cannot be reached from `from`: the rooms reachable through usable doors,
    /// and the doors out of them that the robot cannot use.
    fn why_cut_off(&self, from: u32, to: u32) -> String {
        let mut reached = vec![from];
        let mut k = 0;
        while k < reached.len() {
            let room = reached[k];
            for (d, door) in self.topology.doors.iter().enumerate() {
                if self.usable[d] != Usable::Yes || !door.rooms.contains(&room) {
                    continue;
                }
                let other = if door.rooms[0] == room {
                    door.rooms[1]
                } else {
                    door.rooms[0]
                };
                if !reached.contains(&other) {
                    reached.push(other);
                }
            }
            k += 1;
        }
        let mut why = Vec::new();
        for (d, door) in self.topology.doors.iter().enumerate() {
            let inside = reached.contains(&door.rooms[0]) != reached.contains(&door.rooms[1]);
            if !inside {
                continue;
            }
            match self.usable[d] {
                Usable::TooNarrow => why.push(format!(
                    "door {d} (rooms {} and {}) is {:.2} m wide, narrower than the robot's {:.2} m",
                    door.rooms[0],
                    door.rooms[1],
                    door.width_m,
                    2.0 * self.grid.radius_m
                )),
                Usable::Blocked => why.push(format!(
                    "door {d} (rooms {} and {}) has no place where the robot fits",
                    door.rooms[0], door.rooms[1]
                )),
                Usable::Yes => {}
            }
        }
        if reached.contains(&to) {
            format!(
                "the rooms are joined by doors, but no path inside them keeps the robot clear \
                 of obstacles (rooms reached: {reached:?})"
            )
        } else if why.is_empty() {
            format!("room {to} has no door to the rooms reachable from room {from} ({reached:?})")
        } else {
            format!("room {to} is cut off: {}", why.join("; "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_formats::map_server::OccupancyMap;
    use hybridmap_geometry::Pose2;
    use hybridmap_topology::free_space::FreeSpace;
    use hybridmap_topology::graph::{TopologyConfig, topological_map};

    /// Three rooms of 4 x 3 m in a row, 5 cm cells, walls 0.1 m thick, doors `widths` wide
    /// in the two inner walls (centred at y = 1.5 m).
    fn three_rooms(widths: [f64; 2]) -> (OccupancyMap, Vec<u32>, TopologicalMap) {
        let (w, h) = (248, 64);
        let mut cells = vec![0i8; w * h];
        for r in 0..h {
            for c in 0..w {
                let border = r < 2 || r >= h - 2 || c < 2 || c >= w - 2;
                let wall = |x0: usize, width: f64| {
                    let half = (width / 0.05 / 2.0).round() as usize;
                    (x0..x0 + 2).contains(&c) && !(32 - half..32 + half).contains(&r)
                };
                if border || wall(82, widths[0]) || wall(164, widths[1]) {
                    cells[r * w + c] = 100;
                }
            }
        }
        let map = OccupancyMap {
            width: w,
            height: h,
            resolution_m: 0.05,
            origin: Pose2::IDENTITY,
            cells,
        };
        let space = FreeSpace::from_occupancy(w, h, 0.05, Pose2::IDENTITY, &map.cells);
        let (topology, segmentation) = topological_map(&space, &TopologyConfig::default());
        (map, segmentation.labels, topology)
    }

    fn route_map(widths: [f64; 2]) -> RouteMap {
        let (map, labels, topology) = three_rooms(widths);
        assert_eq!(topology.rooms.len(), 3);
        RouteMap::new(Traversable::of(&map, 0.3, 0.0), labels, topology)
    }

    #[test]
    fn a_route_crosses_the_rooms_in_order_through_both_doors_near_the_optimum() {
        let mut map = route_map([1.0, 1.0]);
        let (a, b) = (Point2::new(1.0, 0.6), Point2::new(11.0, 0.6));
        let route = map.route(a, b).expect("a route");
        assert_eq!(route.rooms.len(), 3, "{route:?}");
        assert_eq!(route.doors.len(), 2);
        for w in route.path.windows(2) {
            assert!(map.grid.line_ok(w[0], w[1]), "{w:?}");
        }
        // Up to each door's inflated lower jamb, then down: within a few percent of that.
        let jamb = |x: f64| Point2::new(x, 1.5 - 0.5 + 0.3 + 0.05);
        let optimum =
            (jamb(4.1) - a).norm() + (jamb(8.2) - jamb(4.2)).norm() + (b - jamb(8.3)).norm();
        assert!(
            route.length_m <= optimum * 1.05 && route.length_m >= 9.9,
            "{} vs {optimum}",
            route.length_m
        );
        // And back: the same length.
        let back = map.route(b, a).expect("back");
        assert!((back.length_m - route.length_m).abs() < 0.05);
        // Within one room: a straight line.
        let inside = map.route(a, Point2::new(3.0, 2.4)).expect("inside");
        assert_eq!(inside.path.len(), 2);
        assert_eq!(inside.rooms.len(), 1);
    }

    #[test]
    fn a_door_narrower_than_the_robot_cuts_the_room_behind_it_off() {
        let mut map = route_map([1.0, 0.5]);
        let e = map
            .route(Point2::new(1.0, 1.5), Point2::new(11.0, 1.5))
            .expect_err("no route");
        let text = e.to_string();
        assert!(text.contains("narrower than the robot's 0.60 m"), "{text}");
        // The second room is still reached.
        assert!(
            map.route(Point2::new(1.0, 1.5), Point2::new(6.0, 1.5))
                .is_ok()
        );
    }

    #[test]
    fn points_outside_in_walls_or_too_close_to_them_are_errors_naming_the_point() {
        let mut map = route_map([1.0, 1.0]);
        let ok = Point2::new(1.0, 1.5);
        for (bad, what) in [
            (Point2::new(-1.0, 1.5), "outside the map"),
            (Point2::new(4.12, 0.3), "in an obstacle"),
            (
                Point2::new(3.95, 0.3),
                "too close for a robot of radius 0.3 m",
            ),
        ] {
            let e = map.route(ok, bad).expect_err("an error").to_string();
            assert!(e.contains(what) && e.contains("goal"), "{e}");
            let e = map.route(bad, ok).expect_err("an error").to_string();
            assert!(e.contains(what) && e.contains("start"), "{e}");
        }
    }
}

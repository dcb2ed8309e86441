//! Room-to-room routes: the rooms of a topological map as the inflated grid connects them
//! (components and portals, see [`crate::portals`]) with a cost field from every portal
//! over each of its two components, computed once; a query reads the start's and the
//! goal's costs off the fields, searches the portal graph, walks the legs down the fields
//! and shortens the whole path.

use crate::Traversable;
use crate::grid_path::{self, Search, length_m, smooth};
use crate::portals::{Components, Portal, components, portals};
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
    /// The grid lets the robot through nowhere near its middle (no portal between its two
    /// rooms there).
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
    /// The traversable cells in components, each within one room.
    comps: Components,
    /// Where components touch.
    portals: Vec<Portal>,
    /// Per component: its portals, with the side (0 or 1) the component is on.
    comp_portals: Vec<Vec<(usize, usize)>>,
    /// Per door: the portal it is, if the grid lets the robot through it.
    door_portal: Vec<Option<usize>>,
    /// `(portal, side)`: the cost from the portal's cell on that side over that side's
    /// component.
    fields: HashMap<(usize, usize), Field>,
    /// `(component, portal a, portal b)` with `a < b`: the cost inside the component between
    /// the two portals' cells on its side, metres.
    legs: HashMap<(u32, usize, usize), f64>,
    search: Search,
}

/// A route found, before it is shortened: its cost, cells, and the portals crossed with
/// the side each was crossed to.
type Candidate = (f64, Vec<usize>, Vec<(usize, usize)>);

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

impl RouteMap {
    /// Prepares routes on `grid` (inflated for the robot), whose cells `labels` assigns to
    /// the rooms of `topology`: cuts the rooms into components, finds their portals and the
    /// cost field from every portal over each of its components.
    pub fn new(grid: Traversable, labels: Vec<u32>, topology: TopologicalMap) -> RouteMap {
        let n = grid.width * grid.height;
        let comps = components(&grid, &labels);
        let portals = portals(&grid, &comps);
        let mut comp_portals = vec![Vec::new(); comps.room.len()];
        for (k, p) in portals.iter().enumerate() {
            comp_portals[p.comps[0] as usize].push((k, 0));
            comp_portals[p.comps[1] as usize].push((k, 1));
        }
        let mut usable = Vec::new();
        let mut door_portal = Vec::new();
        for d in &topology.doors {
            let mid = d.segment.midpoint();
            let reach = d.width_m.max(1.0);
            let portal = portals
                .iter()
                .enumerate()
                .filter(|(_, p)| {
                    let rooms = [
                        comps.room[p.comps[0] as usize],
                        comps.room[p.comps[1] as usize],
                    ];
                    rooms.contains(&d.rooms[0]) && rooms.contains(&d.rooms[1])
                })
                .map(|(k, p)| (k, (grid.center(p.cells[0]) - mid).norm()))
                .filter(|&(_, dist)| dist <= reach)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(k, _)| k);
            usable.push(if d.width_m < 2.0 * grid.radius_m {
                Usable::TooNarrow
            } else if portal.is_none() {
                Usable::Blocked
            } else {
                Usable::Yes
            });
            door_portal.push(portal);
        }
        let mut map = RouteMap {
            grid,
            labels,
            topology,
            usable,
            comps,
            portals,
            comp_portals,
            door_portal,
            fields: HashMap::new(),
            legs: HashMap::new(),
            search: Search::new(n),
        };
        map.find_fields();
        map
    }

    /// The cost field from every portal over each of its two components, and from them the
    /// costs between the portals of each component.
    fn find_fields(&mut self) {
        let w = self.grid.width;
        let mut search = std::mem::replace(&mut self.search, Search::new(0));
        for (k, p) in self.portals.iter().enumerate() {
            for side in 0..2 {
                let comp = p.comps[side];
                let (c0, r0, c1, r1) = self.comps.bounds[comp as usize];
                let comp_of = &self.comps.comp;
                search.run(
                    &self.grid,
                    &|i| comp_of[i] == comp,
                    p.cells[side],
                    None,
                    &[],
                );
                let (fw, fh) = (c1 - c0, r1 - r0);
                let mut cost = vec![f32::INFINITY; fw * fh];
                for r in 0..fh {
                    for c in 0..fw {
                        cost[r * fw + c] = search.cost((r0 + r) * w + c0 + c) as f32;
                    }
                }
                self.fields.insert(
                    (k, side),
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
        for (comp, list) in self.comp_portals.iter().enumerate() {
            for (x, &(a, sa)) in list.iter().enumerate() {
                for &(b, sb) in &list[x + 1..] {
                    let cost = self
                        .fields
                        .get(&(b, sb))
                        .map_or(f32::INFINITY, |f| f.at(w, self.portals[a].cells[sa]));
                    if cost.is_finite() {
                        self.legs
                            .insert((comp as u32, a.min(b), a.max(b)), f64::from(cost));
                    }
                }
            }
        }
    }

    /// The cost from portal `k`'s cell on `side` to cell `i` of that side's component.
    fn field_cost(&self, k: usize, side: usize, i: usize) -> f64 {
        self.fields
            .get(&(k, side))
            .map_or(f64::INFINITY, |f| f64::from(f.at(self.grid.width, i)))
    }

    /// The cells from `from` down portal `k`'s field on `side` to the portal's cell.
    fn cells_to_portal(&self, k: usize, side: usize, from: usize) -> Vec<usize> {
        let Some(field) = self.fields.get(&(k, side)) else {
            return Vec::new();
        };
        let w = self.grid.width;
        let comp = self.portals[k].comps[side];
        grid_path::descend(
            &self.grid,
            &|i| self.comps.comp[i] == comp,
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

    /// The travel cost from room `id`'s goal ([`RouteMap::room_goal`]) to each of its doors
    /// the robot can reach it from, metres: the lengths of the edges of a route graph.
    pub fn room_door_costs(&self, id: u32) -> Vec<(usize, f64)> {
        let Some(start) = self.room_goal(id).ok().and_then(|g| self.grid.cell_of(g)) else {
            return Vec::new();
        };
        let comp = self.comps.comp[start];
        (0..self.topology.doors.len())
            .filter_map(|d| {
                let k = self.door_portal[d]?;
                let side = self.portals[k].comps.iter().position(|&c| c == comp)?;
                let cost = self.field_cost(k, side, start);
                cost.is_finite().then_some((d, cost))
            })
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

    /// The route from `from` to `to`: the cheapest of going straight within the component
    /// both are in (when they are) and of going through portals.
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
        let (comp_a, comp_b) = (self.comps.comp[start], self.comps.comp[goal]);
        let mut best: Option<Candidate> = None;
        if comp_a == comp_b {
            let mut search = std::mem::replace(&mut self.search, Search::new(0));
            let comp_of = &self.comps.comp;
            search.run(
                &self.grid,
                &|i| comp_of[i] == comp_a,
                start,
                Some(goal),
                &[],
            );
            if search.cost(goal).is_finite() {
                best = Some((search.cost(goal), search.path_to(goal), Vec::new()));
            }
            self.search = search;
        }
        if let Some(t) = self.through_portals((start, comp_a), (goal, comp_b)) {
            if best.as_ref().is_none_or(|b| t.0 < b.0) {
                best = Some(t);
            }
        }
        let Some((_, cells, crossed)) = best else {
            return Err(RouteError::NoRoute {
                from: room_a,
                to: room_b,
                why: self.why_cut_off(room_a, room_b),
            });
        };
        let mut rooms = vec![room_a];
        let mut doors = Vec::new();
        for &(k, side) in &crossed {
            let r = self.comps.room[self.portals[k].comps[side] as usize];
            if r != 0 && rooms.last() != Some(&r) {
                rooms.push(r);
            }
            if let Some(d) = self.door_portal.iter().position(|&x| x == Some(k)) {
                doors.push(d);
            }
        }
        if rooms.last() != Some(&room_b) {
            rooms.push(room_b);
        }
        rooms.dedup();
        let mut path = smooth(&self.grid, &cells);
        // From the points asked for, not their cells' centers (a path of one cell is the
        // straight line between them).
        if path.len() < 2 {
            path = vec![from, to];
        }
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

    /// The cheapest route through at least one portal: the costs from the start to its
    /// component's portals and from the goal's component's portals to the goal read off
    /// the fields, the portal graph between them searched, the legs walked down the fields.
    fn through_portals(
        &self,
        (start, comp_a): (usize, u32),
        (goal, comp_b): (usize, u32),
    ) -> Option<Candidate> {
        // A state is a portal entered from one side: `(portal, side now on)`.
        let step = |k: usize| {
            (self.grid.center(self.portals[k].cells[0])
                - self.grid.center(self.portals[k].cells[1]))
            .norm()
        };
        let mut dist: HashMap<(usize, usize), f64> = HashMap::new();
        let mut prev: HashMap<(usize, usize), Option<(usize, usize)>> = HashMap::new();
        let mut open: Vec<(f64, (usize, usize))> = Vec::new();
        for &(k, side) in &self.comp_portals[comp_a as usize] {
            let cost = self.field_cost(k, side, start);
            if cost.is_finite() {
                // Crossed to the other side.
                let state = (k, 1 - side);
                let c = cost + step(k);
                if dist.get(&state).is_none_or(|&x| c < x) {
                    dist.insert(state, c);
                    prev.insert(state, None);
                    open.push((c, state));
                }
            }
        }
        let mut done: Vec<(usize, usize)> = Vec::new();
        let mut best_end: Option<(f64, (usize, usize))> = None;
        while let Some(i) = (0..open.len()).min_by(|&a, &b| open[a].0.total_cmp(&open[b].0)) {
            let (c, state) = open.swap_remove(i);
            if done.contains(&state) || dist.get(&state).is_some_and(|&x| c > x) {
                continue;
            }
            done.push(state);
            if best_end.is_some_and(|(b, _)| c >= b) {
                break;
            }
            let (k, side) = state;
            let comp = self.portals[k].comps[side];
            if comp == comp_b {
                let tail = self.field_cost(k, side, goal);
                if tail.is_finite() && best_end.is_none_or(|(b, _)| c + tail < b) {
                    best_end = Some((c + tail, state));
                }
            }
            for &(q, qside) in &self.comp_portals[comp as usize] {
                if q == k {
                    continue;
                }
                let Some(leg) = self.legs.get(&(comp, k.min(q), k.max(q))) else {
                    continue;
                };
                let next = (q, 1 - qside);
                let nc = c + leg + step(q);
                if dist.get(&next).is_none_or(|&x| nc < x) {
                    dist.insert(next, nc);
                    prev.insert(next, Some(state));
                    open.push((nc, next));
                }
            }
        }
        let (total, end) = best_end?;
        let mut states = vec![end];
        while let Some(Some(p)) = prev.get(states.last()?) {
            states.push(*p);
        }
        states.reverse();
        // Cells: the start down to the first portal, across, then each leg, then the goal.
        let (k0, s0) = states[0];
        let mut cells = self.cells_to_portal(k0, 1 - s0, start);
        cells.push(self.portals[k0].cells[s0]);
        for pair in states.windows(2) {
            let ((k, side), (q, qside)) = (pair[0], pair[1]);
            let from = self.portals[k].cells[side];
            cells.extend(self.cells_to_portal(q, 1 - qside, from).into_iter().skip(1));
            cells.push(self.portals[q].cells[qside]);
        }
        let (ke, se) = end;
        let mut tail = self.cells_to_portal(ke, se, goal);
        tail.reverse();
        cells.extend(tail.into_iter().skip(1));
        Some((total, cells, states))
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
        let map = crate::traversable::test_map(w, h, cells);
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
        // To where it stands: nowhere.
        let here = map.route(a, a).expect("here");
        assert_eq!(
            (here.path.len(), here.length_m.to_bits()),
            (2, 0.0f64.to_bits())
        );
    }

    #[test]
    fn a_passage_the_rooms_do_not_name_as_a_door_is_still_taken() {
        // The rooms relabelled: everything left of x = 6 m is room 1, right of it room 2,
        // so room 1 spans the first door and the border between 1 and 2 is no door at all.
        let (map, _, topology) = three_rooms([1.0, 1.0]);
        let labels: Vec<u32> = (0..map.width * map.height)
            .map(|i| if (i % map.width) < 120 { 1 } else { 2 })
            .collect();
        let mut routes = RouteMap::new(Traversable::of(&map, 0.3, 0.0), labels, topology);
        let route = routes
            .route(Point2::new(1.0, 1.5), Point2::new(11.0, 1.5))
            .expect("a route");
        assert_eq!(route.rooms, vec![1, 2]);
        assert!(route.length_m < 10.3, "{}", route.length_m);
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

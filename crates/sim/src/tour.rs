//! The tour: scan stops in every room, the shortest safe paths between them, and the
//! timing of a differential-drive robot that turns in place and drives straight.

mod grid;

use crate::config::MotionConfig;
use grid::{Grid, traversable_components};
use hybridmap_geometry::{Point2, Pose2, angle_diff};
use hybridmap_world::World;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Why no tour could be planned.
#[derive(Debug, thiserror::Error)]
pub enum TourError {
    /// A scan stop (given or chosen) cannot be reached from the start.
    #[error(
        "room '{room}': the scan stop ({x:.2}, {y:.2}) cannot be reached from the start with a robot radius of {radius_m} m"
    )]
    Unreachable {
        /// The room's name.
        room: String,
        /// Stop x.
        x: f64,
        /// Stop y.
        y: f64,
        /// The robot radius used.
        radius_m: f64,
    },
    /// The start, or a room, has no place where the robot fits.
    #[error("{what}: no free place for a robot of radius {radius_m} m near ({x:.2}, {y:.2})")]
    NoRoom {
        /// What needed the place.
        what: String,
        /// Where, x.
        x: f64,
        /// Where, y.
        y: f64,
        /// The robot radius used.
        radius_m: f64,
    },
    /// The world is too large for the planning grid.
    #[error(
        "the world spans {width_m:.0} x {height_m:.0} m: its planning grid of {resolution_m} m \
         cells would hold {cells:.0} cells, more than max_planning_cells = {limit} (a building \
         floor holds a few million)"
    )]
    TooLarge {
        /// Width of the rooms' bounds, metres.
        width_m: f64,
        /// Height of the rooms' bounds, metres.
        height_m: f64,
        /// The grid's cell size, metres.
        resolution_m: f64,
        /// Cells the grid would hold.
        cells: f64,
        /// The most it may hold.
        limit: u64,
    },
}

/// One piece of the robot's motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Turning in place from `from` to the heading `to_theta`.
    Turn {
        /// Pose at the start.
        from: Pose2,
        /// Heading at the end, radians.
        to_theta: f64,
    },
    /// Driving straight from `from` to `to`.
    Drive {
        /// Pose at the start (its heading points at `to`).
        from: Pose2,
        /// Position at the end.
        to: Point2,
    },
    /// Standing still.
    Rest {
        /// The pose.
        pose: Pose2,
    },
    /// Standing still for the 3D scan of stop `stop`.
    Scan {
        /// The pose.
        pose: Pose2,
        /// Index into [`Tour::stops`].
        stop: usize,
    },
}

/// A stop of the tour.
#[derive(Debug, Clone, PartialEq)]
pub struct TourStop {
    /// Where the robot stands (heading as it arrived).
    pub pose: Pose2,
    /// The room, by id.
    pub room: u32,
    /// When the scan starts, seconds.
    pub start_s: f64,
}

/// A timed tour: motions back to back from time zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Tour {
    /// `(start time, duration, motion)`, in order.
    pub motions: Vec<(f64, f64, Motion)>,
    /// The scan stops in the order visited.
    pub stops: Vec<TourStop>,
    /// Total duration, seconds.
    pub duration_s: f64,
    /// Length driven, metres.
    pub length_m: f64,
    /// The rooms left out, each with why (only where the world allows it, see
    /// `World::from_floor_plan`).
    pub skipped_rooms: Vec<String>,
}

impl Tour {
    /// The true pose and the commanded speeds `(tv, rv)` at time `t_s`.
    pub fn state_at(&self, t_s: f64, cfg: &MotionConfig) -> (Pose2, f64, f64) {
        let i = self
            .motions
            .partition_point(|(t0, _, _)| *t0 <= t_s)
            .saturating_sub(1);
        let Some(&(t0, dur, motion)) = self.motions.get(i) else {
            return (Pose2::IDENTITY, 0.0, 0.0);
        };
        let f = if dur > 0.0 {
            ((t_s - t0) / dur).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let moving = f < 1.0;
        match motion {
            Motion::Turn { from, to_theta } => {
                let d = angle_diff(to_theta, from.theta);
                let rv = if moving {
                    cfg.turn_rate_rad_s * d.signum()
                } else {
                    0.0
                };
                (Pose2::new(from.x, from.y, from.theta + f * d), 0.0, rv)
            }
            Motion::Drive { from, to } => {
                let p = from.translation() + (to - from.translation()) * f;
                (
                    Pose2::new(p.x, p.y, from.theta),
                    if moving { cfg.speed_m_s } else { 0.0 },
                    0.0,
                )
            }
            Motion::Scan { pose, .. } | Motion::Rest { pose } => (pose, 0.0, 0.0),
        }
    }
}

#[derive(PartialEq)]
struct Open(f64, usize);
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}

/// Dijkstra's search over traversable cells, cost growing near obstacles. Its buffers are
/// kept from one search to the next and only the cells a search touched are reset: the
/// tour searches once per stop, and a fresh grid-sized buffer per search made the planning
/// of a large floor quadratic in its area.
struct Search {
    cost: Vec<f64>,
    parent: Vec<usize>,
    is_target: Vec<bool>,
    touched: Vec<usize>,
    heap: BinaryHeap<Open>,
}

impl Search {
    fn new(grid: &Grid) -> Self {
        let n = grid.w * grid.h;
        Search {
            cost: vec![f64::INFINITY; n],
            parent: vec![usize::MAX; n],
            is_target: vec![false; n],
            touched: Vec::new(),
            heap: BinaryHeap::new(),
        }
    }

    /// Searches from `start` until every cell as cheap as the cheapest of `targets` is
    /// settled (every cell when `targets` is empty or none can be reached). The targets'
    /// costs are then exact up to that cost, every other target's is higher, and the path
    /// to the cheapest is final: the choice of the nearest stop is that of a full search.
    fn run(&mut self, grid: &Grid, start: usize, cfg: &MotionConfig, targets: &[usize]) {
        for &i in &self.touched {
            self.cost[i] = f64::INFINITY;
            self.parent[i] = usize::MAX;
        }
        self.touched.clear();
        self.heap.clear();
        for &t in targets {
            self.is_target[t] = true;
        }
        self.cost[start] = 0.0;
        self.touched.push(start);
        self.heap.push(Open(0.0, start));
        let want = cfg.robot_radius_m + cfg.preferred_clearance_m;
        let mut reached: Option<f64> = None;
        while let Some(Open(c, i)) = self.heap.pop() {
            if c > self.cost[i] {
                continue;
            }
            if reached.is_some_and(|r| c > r) {
                break;
            }
            if self.is_target[i] && reached.is_none() {
                reached = Some(c);
            }
            let (col, row) = ((i % grid.w) as i64, (i / grid.w) as i64);
            for (dc, dr, len) in [
                (1, 0, 1.0),
                (-1, 0, 1.0),
                (0, 1, 1.0),
                (0, -1, 1.0),
                (1, 1, 2f64.sqrt()),
                (1, -1, 2f64.sqrt()),
                (-1, 1, 2f64.sqrt()),
                (-1, -1, 2f64.sqrt()),
            ] {
                let (c2, r2) = (col + dc, row + dr);
                if c2 < 0 || r2 < 0 || c2 as usize >= grid.w || r2 as usize >= grid.h {
                    continue;
                }
                let j = r2 as usize * grid.w + c2 as usize;
                let clear = grid.clearance_m[j];
                if clear < cfg.robot_radius_m {
                    continue;
                }
                let penalty =
                    1.0 + 4.0 * ((want - clear).max(0.0) / cfg.preferred_clearance_m.max(1e-3));
                let nc = c + len * grid.res * penalty;
                if nc < self.cost[j] {
                    if self.cost[j].is_infinite() {
                        self.touched.push(j);
                    }
                    self.cost[j] = nc;
                    self.parent[j] = i;
                    self.heap.push(Open(nc, j));
                }
            }
        }
        for &t in targets {
            self.is_target[t] = false;
        }
    }
}

/// A full search from `start`: the cost and the parent of every cell.
fn dijkstra(grid: &Grid, start: usize, cfg: &MotionConfig) -> (Vec<f64>, Vec<usize>) {
    let mut search = Search::new(grid);
    search.run(grid, start, cfg, &[]);
    (search.cost, search.parent)
}

/// Shortens a grid path by straight lines that keep at least the clearance the path had.
fn smooth(grid: &Grid, cells: &[usize], cfg: &MotionConfig) -> Vec<Point2> {
    let pts: Vec<Point2> = cells.iter().map(|&i| grid.center(i)).collect();
    let want = cfg.robot_radius_m + cfg.preferred_clearance_m;
    let mut out = vec![pts[0]];
    let mut i = 0;
    while i + 1 < pts.len() {
        let mut best = i + 1;
        let mut path_min = f64::INFINITY;
        for j in i + 1..pts.len() {
            path_min = path_min.min(grid.clearance_m[cells[j]]);
            let need = want.min(path_min - 0.5 * grid.res).max(cfg.robot_radius_m);
            let len = (pts[j] - pts[i]).norm();
            let samples = (len / (grid.res * 0.5)).ceil().max(1.0) as usize;
            let clear = (0..=samples).all(|k| {
                let p = pts[i] + (pts[j] - pts[i]) * (k as f64 / samples as f64);
                grid.cell(&p).is_some_and(|c| grid.clearance_m[c] >= need)
            });
            if clear {
                best = j;
            } else if j > best + 20 {
                break;
            }
        }
        out.push(pts[best]);
        i = best;
    }
    out
}

/// Plans the tour: the world's explicit waypoints in order, or else the scan stops of every
/// room (those the world gives, else the most open place near the room's center), visited
/// nearest first from the start; then back to the start.
pub fn plan_tour(
    world: &World,
    cfg: &MotionConfig,
    scan_duration_s: f64,
) -> Result<Tour, TourError> {
    let grid = Grid::build(world, cfg)?;
    let radius = cfg.robot_radius_m;
    let mut skipped_rooms = Vec::new();
    let mut stops = stops(world, &grid, cfg, &mut skipped_rooms)?;
    if world.from_floor_plan {
        keep_reachable(&grid, world, cfg, &mut stops, &mut skipped_rooms);
    }
    let ordered = !world.tour.is_empty();
    let start_pose = world.start.unwrap_or_else(|| {
        stops
            .first()
            .map_or(Pose2::IDENTITY, |s| Pose2::new(s.at.x, s.at.y, 0.0))
    });
    let no_room = |what: String, p: Point2| TourError::NoRoom {
        what,
        x: p.x,
        y: p.y,
        radius_m: radius,
    };
    let start_cell = grid
        .nearest_traversable(&start_pose.translation(), radius, 0.5)
        .ok_or_else(|| no_room("the start".into(), start_pose.translation()))?;
    let mut stop_cells = Vec::new();
    for Stop { name, at, .. } in &stops {
        stop_cells.push(
            grid.nearest_traversable(at, radius, 0.75)
                .ok_or_else(|| no_room(format!("room '{name}'"), *at))?,
        );
    }

    let mut timeline = Timeline {
        cfg,
        motions: Vec::new(),
        t: 0.0,
        length_m: 0.0,
        pose: start_pose,
    };
    let mut current = start_cell;
    let mut remaining: Vec<usize> = (0..stops.len()).collect();
    let mut tour_stops = Vec::new();
    // A short rest at the start, as a robot waits for its sensors.
    timeline.rest();
    let mut search = Search::new(&grid);
    let mut targets = Vec::new();
    while !remaining.is_empty() {
        // The next stop given, or every stop left for the nearest of them.
        targets.clear();
        let candidates = if ordered {
            &remaining[..1]
        } else {
            &remaining[..]
        };
        targets.extend(candidates.iter().map(|&k| stop_cells[k]));
        search.run(&grid, current, cfg, &targets);
        let (cost, parent) = (&search.cost, &search.parent);
        let (k, next) = next_stop(ordered, &remaining, cost, &stop_cells)
            .ok_or_else(|| no_room("the tour".into(), timeline.pose.translation()))?;
        let target = stop_cells[next];
        if !cost[target].is_finite() {
            let Stop { name, at, .. } = &stops[next];
            return Err(TourError::Unreachable {
                room: name.clone(),
                x: at.x,
                y: at.y,
                radius_m: radius,
            });
        }
        let mut cells = vec![target];
        while let Some(&last) = cells.last() {
            if last == current {
                break;
            }
            cells.push(parent[last]);
        }
        cells.reverse();
        timeline.drive_cells(&grid, &cells);
        if stops[next].scan {
            tour_stops.push(TourStop {
                pose: timeline.pose,
                room: stops[next].room,
                start_s: timeline.t,
            });
            timeline.push(
                Motion::Scan {
                    pose: timeline.pose,
                    stop: tour_stops.len() - 1,
                },
                scan_duration_s,
            );
        }
        current = target;
        remaining.remove(k);
    }
    if cfg.return_to_start && current != start_cell {
        if let Some(cells) = path_back(&grid, current, start_cell, cfg) {
            timeline.drive_cells(&grid, &cells);
        }
    }
    // And a short rest at the end.
    timeline.rest();
    Ok(Tour {
        motions: timeline.motions,
        stops: tour_stops,
        duration_s: timeline.t,
        length_m: timeline.length_m,
        skipped_rooms,
    })
}

/// Keeps the stops the robot can reach from where the most of them can be reached (from the
/// world's start, if it has one), moving the others to `skipped`.
fn keep_reachable(
    grid: &Grid,
    world: &World,
    cfg: &MotionConfig,
    stops: &mut Vec<Stop>,
    skipped: &mut Vec<String>,
) {
    let radius = cfg.robot_radius_m;
    let component = traversable_components(grid, radius);
    let component_of = |p: &Point2, search_m: f64| {
        grid.nearest_traversable(p, radius, search_m)
            .map(|i| component[i])
    };
    let of_stops: Vec<Option<u32>> = stops.iter().map(|s| component_of(&s.at, 0.75)).collect();
    let chosen = match world.start {
        Some(start) => component_of(&start.translation(), 0.5),
        None => {
            let mut counts: Vec<(u32, usize)> = Vec::new();
            for c in of_stops.iter().flatten() {
                match counts.iter_mut().find(|(k, _)| k == c) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((*c, 1)),
                }
            }
            // The most stops; the first such component on a tie.
            counts
                .iter()
                .fold(None, |best: Option<(u32, usize)>, &(c, n)| match best {
                    Some((_, bn)) if bn >= n => best,
                    _ => Some((c, n)),
                })
                .map(|(c, _)| c)
        }
    };
    let mut kept = Vec::new();
    for (stop, c) in stops.drain(..).zip(of_stops) {
        if c.is_some() && c == chosen {
            kept.push(stop);
        } else {
            skipped.push(format!(
                "room '{}': its stop ({:.2}, {:.2}) cannot be reached from the tour's start \
                 by a robot of radius {radius} m",
                stop.name, stop.at.x, stop.at.y
            ));
        }
    }
    *stops = kept;
}

/// A place the tour visits.
struct Stop {
    /// The room's id (0: none).
    room: u32,
    /// The room's name, for errors.
    name: String,
    /// Where.
    at: Point2,
    /// Whether to scan there.
    scan: bool,
}

/// The places to visit: the world's explicit waypoints, or else waypoints covering the free
/// space where the world asks for coverage, or else the scan stops of every room.
/// Rooms left out where the world allows it are added to `skipped`, with why.
fn stops(
    world: &World,
    grid: &Grid,
    cfg: &MotionConfig,
    skipped: &mut Vec<String>,
) -> Result<Vec<Stop>, TourError> {
    let mut stops: Vec<Stop> = Vec::new();
    if !world.tour.is_empty() {
        for (p, scan) in &world.tour {
            let room = world.room_at(p);
            stops.push(Stop {
                room: room.map_or(0, |r| r.id),
                name: room.map_or_else(String::new, |r| r.name.clone()),
                at: *p,
                scan: *scan,
            });
        }
    } else if let Some(spacing) = world.coverage_spacing_m {
        let start = world
            .start
            .map(|p| p.translation())
            .or_else(|| most_open(grid))
            .unwrap_or_else(Point2::origin);
        for p in coverage_stops(grid, &start, spacing, cfg) {
            stops.push(Stop {
                room: world.rooms.first().map_or(0, |r| r.id),
                name: "floor".into(),
                at: p,
                scan: false,
            });
        }
    } else {
        for room in &world.rooms {
            if room.scan_stops.is_empty() {
                match auto_stop(grid, room, cfg.robot_radius_m) {
                    Ok(at) => stops.push(Stop {
                        room: room.id,
                        name: room.name.clone(),
                        at,
                        scan: true,
                    }),
                    Err(e) if world.from_floor_plan => skipped.push(e.to_string()),
                    Err(e) => return Err(e),
                }
            } else {
                stops.extend(room.scan_stops.iter().map(|p| Stop {
                    room: room.id,
                    name: room.name.clone(),
                    at: *p,
                    scan: true,
                }));
            }
        }
    }
    Ok(stops)
}

/// Of the stops not yet visited (indices into the stops), the position in `remaining` and
/// the stop to visit next: an explicit tour (`ordered`) goes in its order; otherwise the
/// nearest stop by the path costs `cost` is next, the lower index on a tie.
fn next_stop(
    ordered: bool,
    remaining: &[usize],
    cost: &[f64],
    stop_cells: &[usize],
) -> Option<(usize, usize)> {
    if ordered {
        return remaining.first().map(|&next| (0, next));
    }
    remaining
        .iter()
        .enumerate()
        .min_by(|a, b| {
            cost[stop_cells[*a.1]]
                .total_cmp(&cost[stop_cells[*b.1]])
                .then(a.1.cmp(b.1))
        })
        .map(|(k, &next)| (k, next))
}

/// The cells of the cheapest path from `from` back to `to`, if `to` can be reached.
fn path_back(grid: &Grid, from: usize, to: usize, cfg: &MotionConfig) -> Option<Vec<usize>> {
    let (_, parent) = dijkstra(grid, from, cfg);
    let mut cells = vec![to];
    while let Some(&last) = cells.last() {
        if last == from || last == usize::MAX {
            break;
        }
        cells.push(parent[last]);
    }
    if cells.last() == Some(&from) {
        cells.reverse();
        Some(cells)
    } else {
        None
    }
}

/// The motions of the tour as they are planned, with the clock, the length driven and the
/// robot's pose after the last of them.
struct Timeline<'a> {
    cfg: &'a MotionConfig,
    motions: Vec<(f64, f64, Motion)>,
    t: f64,
    length_m: f64,
    pose: Pose2,
}

impl Timeline<'_> {
    /// Appends a motion of `dur` seconds.
    fn push(&mut self, m: Motion, dur: f64) {
        self.motions.push((self.t, dur, m));
        self.t += dur;
    }

    /// A short rest of one second where the robot stands.
    fn rest(&mut self) {
        self.push(Motion::Rest { pose: self.pose }, 1.0);
    }

    /// Drives a grid path, smoothed, from where the robot stands.
    fn drive_cells(&mut self, grid: &Grid, cells: &[usize]) {
        let mut path = smooth(grid, cells, self.cfg);
        path[0] = self.pose.translation();
        self.drive_along(&path);
    }

    /// Turns towards and drives to each point of `path` after the first.
    fn drive_along(&mut self, path: &[Point2]) {
        for p in path.iter().skip(1) {
            let d = p - self.pose.translation();
            if d.norm() < 1e-6 {
                continue;
            }
            let heading = d.y.atan2(d.x);
            let turn = angle_diff(heading, self.pose.theta).abs();
            if turn > 1e-6 {
                self.push(
                    Motion::Turn {
                        from: self.pose,
                        to_theta: heading,
                    },
                    turn / self.cfg.turn_rate_rad_s,
                );
            }
            let from = Pose2::new(self.pose.x, self.pose.y, heading);
            self.push(
                Motion::Drive { from, to: *p },
                d.norm() / self.cfg.speed_m_s,
            );
            self.length_m += d.norm();
            self.pose = Pose2::new(p.x, p.y, heading);
        }
    }
}

/// The cell of largest clearance in the whole grid (the first of them).
fn most_open(grid: &Grid) -> Option<Point2> {
    let mut best: Option<usize> = None;
    for (i, c) in grid.clearance_m.iter().enumerate() {
        if best.is_none_or(|b| *c > grid.clearance_m[b]) {
            best = Some(i);
        }
    }
    best.map(|i| grid.center(i))
}

/// Waypoints covering the free space reachable from `start`: one near every point of a
/// square lattice `spacing_m` apart, where the robot fits with room to spare.
fn coverage_stops(grid: &Grid, start: &Point2, spacing_m: f64, cfg: &MotionConfig) -> Vec<Point2> {
    let Some(start_cell) = grid.nearest_traversable(start, cfg.robot_radius_m, 1.0) else {
        return Vec::new();
    };
    let (cost, _) = dijkstra(grid, start_cell, cfg);
    let want = cfg.robot_radius_m + cfg.preferred_clearance_m;
    let step = (spacing_m / grid.res).round().max(1.0) as usize;
    let mut out = Vec::new();
    for r in (step / 2..grid.h).step_by(step) {
        for c in (step / 2..grid.w).step_by(step) {
            let p = grid.center(r * grid.w + c);
            if let Some(i) = grid.nearest_traversable(&p, want, spacing_m / 3.0) {
                if cost[i].is_finite() {
                    out.push(grid.center(i));
                }
            }
        }
    }
    out
}

/// The most open place of a room near its center.
fn auto_stop(grid: &Grid, room: &hybridmap_world::Room, radius: f64) -> Result<Point2, TourError> {
    let centroid = room.polygon.centroid();
    let cells: Vec<usize> = (0..grid.w * grid.h)
        .filter(|&i| room.polygon.contains(&grid.center(i)))
        .collect();
    let max_clear = cells
        .iter()
        .map(|&i| grid.clearance_m[i])
        .fold(0.0, f64::max);
    if max_clear < radius {
        return Err(TourError::NoRoom {
            what: format!("room '{}'", room.name),
            x: centroid.x,
            y: centroid.y,
            radius_m: radius,
        });
    }
    let good = (0.8 * max_clear).max(radius);
    let best = cells
        .iter()
        .filter(|&&i| grid.clearance_m[i] >= good)
        .min_by(|&&a, &&b| {
            (grid.center(a) - centroid)
                .norm()
                .total_cmp(&(grid.center(b) - centroid).norm())
        })
        .copied()
        .unwrap_or(cells[0]);
    Ok(grid.center(best))
}

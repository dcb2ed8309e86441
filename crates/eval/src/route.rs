//! Routes against the truth: random start and goal pairs in the true free space of a
//! simulated world, planned on a map's grids, each path checked against the true
//! obstacles in the robot's height band and compared with the optimal path on the truth.

use crate::truth::WorldTruth;
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_geometry::{Point2, Pose2};
use hybridmap_nav::grid_path::{Search, length_m, smooth};
use hybridmap_nav::{RouteMap, Traversable};
use hybridmap_world::SurfaceLabel;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::time::Instant;

/// The height band a robot sweeps, metres above the floor: walls, furniture bodies, table
/// tops and chair seats in it are obstacles.
pub const ROBOT_BAND_M: (f64, f64) = (0.0, 1.2);

/// Start and goal pairs are at least this far from every true obstacle, metres.
pub const PAIR_CLEARANCE_M: f64 = 0.5;

/// The true obstacles in the robot's height band on a map's grid.
pub struct TrueObstacles {
    /// 100 where a surface in the band lies over a cell, 0 elsewhere.
    pub map: OccupancyMap,
    /// Per cell: the id of a surface over it, `u32::MAX` for none.
    pub surface: Vec<u32>,
}

/// A surface with at least this many points in the sweeps was observed.
pub const OBSERVED_MIN_POINTS: usize = 20;

/// The true obstacles in the robot's height band on the grid of `frame` (its size,
/// resolution and origin, map frame), `map_from_world` placing the world in the map.
pub fn true_obstacles(
    world: &WorldTruth,
    map_from_world: &Pose2,
    frame: &OccupancyMap,
) -> TrueObstacles {
    let (w, h) = (frame.width, frame.height);
    let res = frame.resolution_m;
    let mut cells = vec![0i8; w * h];
    let mut surface = vec![u32::MAX; w * h];
    let grid_from_map = frame.origin.inverse();
    let to_grid = |x: f64, y: f64| {
        let p = grid_from_map.transform_point(map_from_world.transform_point(Point2::new(x, y)));
        (p.x / res, p.y / res)
    };
    let mut mark = |c: f64, r: f64, id: u32| {
        if c >= 0.0 && r >= 0.0 && (c as usize) < w && (r as usize) < h {
            cells[r as usize * w + c as usize] = 100;
            surface[r as usize * w + c as usize] = id;
        }
    };
    for s in &world.surfaces {
        let id = s.id;
        if matches!(s.label, SurfaceLabel::Floor | SurfaceLabel::Ceiling) || s.polygon.len() < 3 {
            continue;
        }
        let (z0, z1) = s
            .polygon
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.z), b.max(p.z))
            });
        // Faces lying on the floor are no obstacle; faces wholly above the band neither.
        if z1 <= ROBOT_BAND_M.0 + 0.02 || z0 > ROBOT_BAND_M.1 {
            continue;
        }
        let pts: Vec<(f64, f64)> = s.polygon.iter().map(|p| to_grid(p.x, p.y)).collect();
        if s.plane.normal.z.abs() > 0.7 {
            // A horizontal face in the band (a table top, a seat): filled.
            let (c0, c1) = pts
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.0), b.max(p.0))
                });
            let (r0, r1) = pts
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.1), b.max(p.1))
                });
            let poly = hybridmap_geometry::Polygon2::new(
                pts.iter().map(|&(c, r)| Point2::new(c, r)).collect(),
            );
            for r in (r0.floor().max(0.0) as usize)..=(r1.ceil().max(0.0) as usize).min(h) {
                for c in (c0.floor().max(0.0) as usize)..=(c1.ceil().max(0.0) as usize).min(w) {
                    if poly.contains(&Point2::new(c as f64 + 0.5, r as f64 + 0.5)) {
                        mark(c as f64, r as f64, id);
                    }
                }
            }
        }
        // Every face's outline, projected where it lies in the band: a vertical face is the
        // segment of its footprint (and not the lintel over a door it is cut around).
        let n_pts = s.polygon.len();
        for k in 0..n_pts {
            let (pa, pb) = (&s.polygon[k], &s.polygon[(k + 1) % n_pts]);
            let (a, b) = (pts[k], pts[(k + 1) % n_pts]);
            let n = ((b.0 - a.0).hypot(b.1 - a.1) * 3.0).ceil().max(1.0) as usize;
            for j in 0..=n {
                let f = j as f64 / n as f64;
                let z = pa.z + (pb.z - pa.z) * f;
                if (ROBOT_BAND_M.0..=ROBOT_BAND_M.1).contains(&z) {
                    mark(a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f, id);
                }
            }
        }
    }
    TrueObstacles {
        map: OccupancyMap {
            width: w,
            height: h,
            resolution_m: res,
            origin: frame.origin,
            cells,
        },
        surface,
    }
}

/// The true world a map's paths are checked against: its obstacles in the robot's band on
/// a fine grid over the map ([`fine_frame`]), made once for any number of paths.
pub struct TruthCheck {
    truth: Traversable,
}

impl TruthCheck {
    /// The check for paths on the grid `frame` (see [`true_obstacles`] for `frame` and
    /// `world_from_map`) of a robot of `radius_m`.
    pub fn new(
        world: &WorldTruth,
        world_from_map: &Pose2,
        frame: &OccupancyMap,
        radius_m: f64,
    ) -> Self {
        let obstacles = true_obstacles(world, &world_from_map.inverse(), &fine_frame(frame));
        TruthCheck {
            truth: Traversable::of(&obstacles.map, radius_m, 0.0),
        }
    }

    /// Whether `path` (map frame), swept by the robot's disc, meets a true obstacle.
    pub fn collides(&self, path: &[Point2]) -> bool {
        collision(&self.truth, path).is_some()
    }
}

/// The cell size collisions are checked at, metres: fine enough that the truth's own
/// rasterization (half a cell) stays well below the map's cell.
pub const COLLISION_RESOLUTION_M: f64 = 0.01;

/// An empty grid over the same area as `frame`, at [`COLLISION_RESOLUTION_M`] (or the
/// frame's own cells where they are finer).
pub fn fine_frame(frame: &OccupancyMap) -> OccupancyMap {
    let res = COLLISION_RESOLUTION_M.min(frame.resolution_m);
    let scale = frame.resolution_m / res;
    let (w, h) = (
        (frame.width as f64 * scale).ceil() as usize,
        (frame.height as f64 * scale).ceil() as usize,
    );
    OccupancyMap {
        width: w,
        height: h,
        resolution_m: res,
        origin: frame.origin,
        cells: Vec::new(),
    }
}

/// How the routes of one grid did.
#[derive(Debug, Clone, Serialize)]
pub struct GridRouteScores {
    /// Pairs planned.
    pub pairs: usize,
    /// Routes found.
    pub found: usize,
    /// Pairs reachable in the truth that the map declared unreachable.
    pub false_blocks: usize,
    /// Found routes whose path, swept by the robot's disc, meets a true obstacle.
    pub colliding: usize,
    /// Of those, the routes that meet an obstacle the sweeps observed (at least
    /// [`OBSERVED_MIN_POINTS`] points on the surface met).
    pub colliding_observed: usize,
    /// Where each colliding route first meets it, world frame.
    pub collisions: Vec<[f64; 2]>,
    /// How deep each colliding route reaches into the obstacle, metres (the radius less
    /// the true clearance, less half a cell for the truth's rasterization).
    pub collision_depths_m: Vec<f64>,
    /// Why each falsely blocked pair had no route.
    pub blocked_because: Vec<String>,
    /// Path length over the optimal length on the truth: median and 95th percentile.
    pub length_ratio_median: f64,
    /// See `length_ratio_median`.
    pub length_ratio_p95: f64,
    /// The five longest detours: `[x0, y0, x1, y1]` (map frame) and the length ratio.
    pub longest_detours: Vec<([f64; 4], f64)>,
    /// Planning time per query, milliseconds: median and maximum.
    pub time_ms_median: f64,
    /// See `time_ms_median`.
    pub time_ms_max: f64,
    /// The whole-building grid A* on the same grid and queries (no graph): median and
    /// maximum milliseconds per query.
    pub astar_ms_median: f64,
    /// See `astar_ms_median`.
    pub astar_ms_max: f64,
}

/// Routes on a map's grids against the truth.
#[derive(Debug, Clone, Serialize)]
pub struct RouteScores {
    /// The robot's radius, metres.
    pub radius_m: f64,
    /// Pairs drawn (each reachable in the truth, in two different true rooms, both ends at
    /// least [`PAIR_CLEARANCE_M`] from true obstacles and from cells the map never saw).
    pub pairs: usize,
    /// Per grid, by name (`hybrid`, `2d`).
    pub grids: Vec<(String, GridRouteScores)>,
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Where a path, swept by the robot's disc (`truth`'s radius), reaches deepest into a true
/// obstacle, and how deep (see [`deepest`]), if it does.
fn collision(truth: &Traversable, path: &[Point2]) -> Option<(Point2, f64)> {
    let (depth, at) = deepest(truth, path);
    (depth > 0.0).then_some((at, depth))
}

/// How deep the robot's disc along `path` reaches into the true obstacles at most (the
/// radius less the true clearance, less half a cell for the truth's rasterization; negative
/// where it stays clear), and where.
fn deepest(truth: &Traversable, path: &[Point2]) -> (f64, Point2) {
    let mut worst = (
        f64::NEG_INFINITY,
        path.first().copied().unwrap_or_else(Point2::origin),
    );
    for w in path.windows(2) {
        let n = ((w[1] - w[0]).norm() / (truth.resolution_m / 2.0))
            .ceil()
            .max(1.0) as usize;
        for k in 0..=n {
            let p = w[0] + (w[1] - w[0]) * (k as f64 / n as f64);
            let clearance = truth
                .cell_of(p)
                .map_or(0.0, |i| f64::from(truth.clearance_m[i]));
            let depth = truth.radius_m - truth.resolution_m / 2.0 - clearance;
            if depth > worst.0 {
                worst = (depth, p);
            }
        }
    }
    worst
}

/// The surface of the true obstacle cell nearest to `p` within `reach_m`.
fn surface_near(
    truth: &Traversable,
    obstacles: &TrueObstacles,
    p: Point2,
    reach_m: f64,
) -> Option<u32> {
    let here = truth.cell_of(p)?;
    let (w, h) = (truth.width as i64, truth.height as i64);
    let k = (reach_m / truth.resolution_m).ceil() as i64;
    let (c, r) = (here as i64 % w, here as i64 / w);
    let mut best: Option<(i64, u32)> = None;
    for dr in -k..=k {
        for dc in -k..=k {
            let (cc, rr) = (c + dc, r + dr);
            if cc < 0 || rr < 0 || cc >= w || rr >= h {
                continue;
            }
            let id = obstacles.surface[(rr * w + cc) as usize];
            let d2 = dc * dc + dr * dr;
            if id != u32::MAX && best.is_none_or(|(b, _)| d2 < b) {
                best = Some((d2, id));
            }
        }
    }
    best.map(|(_, id)| id)
}

/// `pairs` start and goal pairs with the length of the optimal path between them on the
/// truth: both at least [`PAIR_CLEARANCE_M`] from any true obstacle and from the cells the
/// map (`seen`) never saw, in two different true rooms, the goal reachable in the truth.
fn draw_pairs(
    world: &WorldTruth,
    world_from_map: &Pose2,
    truth: &Traversable,
    seen: &Traversable,
    pairs: usize,
    seed: u64,
) -> Vec<(Point2, Point2, f64)> {
    // How far each cell is from the cells the map never saw.
    let known: Vec<bool> = seen.unknown.iter().map(|u| !u).collect();
    let unseen_m: Vec<f64> =
        hybridmap_geometry::squared_distance_transform(&known, seen.width, seen.height)
            .into_iter()
            .map(|d2| d2.sqrt() * seen.resolution_m)
            .collect();
    let seen_around = |i: usize| unseen_m.get(i).is_some_and(|&d| d >= PAIR_CLEARANCE_M);
    let n = truth.width * truth.height;
    let mut search = Search::new(n);
    let rooms: Vec<(u32, hybridmap_geometry::Polygon2)> = world
        .rooms
        .iter()
        .map(|r| {
            let poly = r.polygon.iter().map(|q| Point2::new(q[0], q[1])).collect();
            (r.id, hybridmap_geometry::Polygon2::new(poly))
        })
        .collect();
    let room_of = |p: Point2| {
        let w = world_from_map.transform_point(p);
        rooms
            .iter()
            .find(|(_, poly)| poly.contains(&w))
            .map(|(id, _)| *id)
    };
    let candidates: Vec<usize> = (0..n)
        .filter(|&i| {
            f64::from(truth.clearance_m[i]) >= PAIR_CLEARANCE_M + truth.resolution_m / 2.0
                && seen_around(i)
        })
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut drawn = Vec::new();
    let mut attempts = 0;
    while drawn.len() < pairs && attempts < 50 * pairs && !candidates.is_empty() {
        attempts += 1;
        let a = candidates[rng.random_range(0..candidates.len())];
        let b = candidates[rng.random_range(0..candidates.len())];
        let (pa, pb) = (truth.center(a), truth.center(b));
        let (ra, rb) = (room_of(pa), room_of(pb));
        if ra.is_none() || rb.is_none() || ra == rb {
            continue;
        }
        search.run(truth, &|_| true, a, Some(b), &[]);
        if !search.cost(b).is_finite() {
            continue;
        }
        let optimal = length_m(&smooth(truth, &search.path_to(b)));
        drawn.push((pa, pb, optimal));
    }
    drawn
}

/// Draws `pairs` start and goal pairs in the true free space (at least
/// [`PAIR_CLEARANCE_M`] from any true obstacle, in two different true rooms, the goal
/// reachable from the start in the truth), plans each on every grid of `grids`, and scores
/// the routes. `truth_obstacles` is [`true_obstacles`] on the grids' frame (for the pairs
/// and the optimal paths), `fine` on [`fine_frame`] of it (for the collisions).
#[allow(clippy::too_many_arguments)]
pub fn score_routes(
    world: &WorldTruth,
    world_from_map: &Pose2,
    truth_obstacles: &TrueObstacles,
    fine: &TrueObstacles,
    observed_points: &[usize],
    grids: &mut [(String, RouteMap)],
    pairs: usize,
    seed: u64,
) -> RouteScores {
    let radius_m = grids.first().map_or(0.3, |(_, g)| g.grid.radius_m);
    let truth = Traversable::of(&truth_obstacles.map, radius_m, 0.0);
    let fine_truth = Traversable::of(&fine.map, radius_m, 0.0);
    let drawn = match grids.first() {
        Some((_, g)) => draw_pairs(world, world_from_map, &truth, &g.grid, pairs, seed),
        None => Vec::new(),
    };
    let mut out = Vec::new();
    for (name, routes) in grids.iter_mut() {
        let (mut found, mut false_blocks, mut colliding, mut colliding_observed) = (0, 0, 0, 0);
        let mut collisions = Vec::new();
        let mut blocked_because = Vec::new();
        let mut depths = Vec::new();
        let mut detours: Vec<([f64; 4], f64)> = Vec::new();
        let (mut ratios, mut times, mut astar) = (Vec::new(), Vec::new(), Vec::new());
        let mut peer = Search::new(routes.grid.width * routes.grid.height);
        for &(a, b, optimal) in &drawn {
            let t = Instant::now();
            let result = routes.route(a, b);
            times.push(t.elapsed().as_secs_f64() * 1000.0);
            match result {
                Ok(route) => {
                    found += 1;
                    if let Some((p, depth)) = collision(&fine_truth, &route.path) {
                        colliding += 1;
                        depths.push(depth);
                        let observed = surface_near(&fine_truth, fine, p, radius_m)
                            .and_then(|id| observed_points.get(id as usize))
                            .is_some_and(|&n| n >= OBSERVED_MIN_POINTS);
                        colliding_observed += usize::from(observed);
                        let w = world_from_map.transform_point(p);
                        collisions.push([w.x, w.y]);
                    }
                    ratios.push(route.length_m / optimal.max(1e-6));
                    detours.push(([a.x, a.y, b.x, b.y], route.length_m / optimal.max(1e-6)));
                }
                Err(e) => {
                    false_blocks += 1;
                    blocked_because.push(e.to_string());
                }
            }
            // The peer: one A* over the whole grid, then the same shortening.
            if let (Some(sa), Some(sb)) = (routes.grid.cell_of(a), routes.grid.cell_of(b)) {
                let t = Instant::now();
                peer.run(&routes.grid, &|_| true, sa, Some(sb), &[]);
                let _ = smooth(&routes.grid, &peer.path_to(sb));
                astar.push(t.elapsed().as_secs_f64() * 1000.0);
            }
        }
        out.push((
            name.clone(),
            GridRouteScores {
                pairs: drawn.len(),
                found,
                false_blocks,
                colliding,
                colliding_observed,
                collisions,
                collision_depths_m: depths,
                blocked_because,
                length_ratio_median: quantile(&mut ratios, 0.5),
                length_ratio_p95: quantile(&mut ratios, 0.95),
                longest_detours: {
                    detours.sort_by(|x, y| y.1.total_cmp(&x.1));
                    detours.truncate(5);
                    detours
                },
                time_ms_median: quantile(&mut times.clone(), 0.5),
                time_ms_max: quantile(&mut times, 1.0),
                astar_ms_median: quantile(&mut astar.clone(), 0.5),
                astar_ms_max: quantile(&mut astar, 1.0),
            },
        ));
    }
    RouteScores {
        radius_m,
        pairs: drawn.len(),
        grids: out,
    }
}

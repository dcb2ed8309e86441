//! The paper's room model: a rectangle where the room is rectangular, its outline polygon
//! otherwise.

use crate::free_space::FreeSpace;
use hybridmap_geometry::{Point2, Polygon2, Vector2, convex_hull, squared_distance_transform};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// An oriented rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoomRectangle {
    /// Center, metres.
    pub center: Point2,
    /// Direction of the `width` side, radians in `(-pi/2, pi/2]`.
    pub yaw: f64,
    /// Extent along `yaw`, metres.
    pub width: f64,
    /// Extent across `yaw`, metres.
    pub depth: f64,
}

impl RoomRectangle {
    /// The four corners, counter-clockwise.
    pub fn polygon(&self) -> Polygon2 {
        let u = Vector2::new(self.yaw.cos(), self.yaw.sin()) * (self.width / 2.0);
        let v = Vector2::new(-self.yaw.sin(), self.yaw.cos()) * (self.depth / 2.0);
        let c = self.center;
        Polygon2::new(vec![c - u - v, c + u - v, c + u + v, c - u + v])
    }

    /// Area, m².
    pub fn area(&self) -> f64 {
        self.width * self.depth
    }
}

/// The rectangle of least area enclosing `points` (rotating calipers on their convex hull);
/// `None` for fewer than three points not all on a line.
pub fn min_area_rectangle(points: &[Point2]) -> Option<RoomRectangle> {
    let hull = convex_hull(points);
    if hull.len() < 3 {
        return None;
    }
    let mut best: Option<(f64, RoomRectangle)> = None;
    for k in 0..hull.len() {
        let edge = hull[(k + 1) % hull.len()] - hull[k];
        if edge.norm() == 0.0 {
            continue;
        }
        let u = edge.normalize();
        let v = Vector2::new(-u.y, u.x);
        let (mut u0, mut u1, mut v0, mut v1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &hull {
            let (a, b) = (p.coords.dot(&u), p.coords.dot(&v));
            u0 = u0.min(a);
            u1 = u1.max(a);
            v0 = v0.min(b);
            v1 = v1.max(b);
        }
        let area = (u1 - u0) * (v1 - v0);
        if best.as_ref().is_none_or(|(a, _)| area < *a - 1e-12) {
            let center = Point2::from(u * ((u0 + u1) / 2.0) + v * ((v0 + v1) / 2.0));
            let mut yaw = u.y.atan2(u.x);
            if yaw <= -std::f64::consts::FRAC_PI_2 {
                yaw += std::f64::consts::PI;
            } else if yaw > std::f64::consts::FRAC_PI_2 {
                yaw -= std::f64::consts::PI;
            }
            let rect = RoomRectangle {
                center,
                yaw,
                width: u1 - u0,
                depth: v1 - v0,
            };
            best = Some((area, rect));
        }
    }
    best.map(|(_, r)| r)
}

/// Parameters of [`room_shapes`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShapeConfig {
    /// A room is rectangular when its outline covers at least this fraction of its
    /// rectangle.
    pub min_rectangularity: f64,
    /// A room whose outline covers less than `min_rectangularity` of its rectangle is still
    /// rectangular when no disc of this radius fits in the part of the rectangle outside
    /// its outline: that part is furniture along its walls, not a part of the building (the
    /// missing leg of an L), metres.
    pub min_notch_radius_m: f64,
    /// Douglas-Peucker tolerance of the outline polygon, in cells.
    pub outline_tolerance_cells: f64,
    /// A side of the rectangle lies at the outermost line of cells across it that holds
    /// at least this fraction of the fullest such line: doorway recesses and other notches
    /// narrower than that stay outside (0 keeps the least-area rectangle around all cells).
    pub min_side_fill: f64,
}

impl Default for ShapeConfig {
    fn default() -> Self {
        ShapeConfig {
            min_rectangularity: 0.85,
            min_notch_radius_m: 0.75,
            outline_tolerance_cells: 1.5,
            min_side_fill: 0.3,
        }
    }
}

/// The shape of one room.
#[derive(Debug, Clone, PartialEq)]
pub struct RoomShape {
    /// Room id (its label).
    pub id: u32,
    /// The outer outline of the room's cells (holes filled), simplified, counter-clockwise,
    /// world coordinates.
    pub outline: Polygon2,
    /// The least-area rectangle around the room's cells.
    pub rectangle: RoomRectangle,
    /// Outline area over rectangle area.
    pub rectangularity: f64,
    /// Whether the rectangle stands for the room (`rectangularity` high enough).
    pub is_rectangular: bool,
    /// Area of the room's cells, m².
    pub area_m2: f64,
    /// Centroid of the room's cells, world coordinates.
    pub centroid: Point2,
}

/// A row's maximal run of one room's cells: columns `c0..=c1` of row `row`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Run {
    row: u32,
    c0: u32,
    c1: u32,
}

impl Run {
    fn columns(&self) -> std::ops::RangeInclusive<usize> {
        self.c0 as usize..=self.c1 as usize
    }

    fn len(&self) -> usize {
        (self.c1 - self.c0 + 1) as usize
    }
}

/// The shape of every room of a label image (`labels`: a room id per cell of `space`, 0 =
/// none), by id.
pub fn room_shapes(space: &FreeSpace, labels: &[u32], config: &ShapeConfig) -> Vec<RoomShape> {
    let w = space.width.max(1);
    let max_id = labels.iter().copied().max().unwrap_or(0) as usize;
    // Each room's cells as runs along rows, in scan order: a run is much cheaper to gather
    // and to visit than its cells.
    let mut members: Vec<Vec<Run>> = vec![Vec::new(); max_id + 1];
    for (r, row) in labels.chunks(w).enumerate() {
        let mut c = 0;
        while c < row.len() {
            let l = row[c];
            let c0 = c;
            while c < row.len() && row[c] == l {
                c += 1;
            }
            if l != 0 {
                members[l as usize].push(Run {
                    row: r as u32,
                    c0: c0 as u32,
                    c1: (c - 1) as u32,
                });
            }
        }
    }
    // Rooms in parallel, in order of their ids.
    members
        .par_iter()
        .enumerate()
        .skip(1)
        .filter_map(|(id, runs)| room_shape(space, id as u32, runs, config))
        .collect()
}

/// The shape of the room `id` of the cells in `runs` (in scan order: rows ascending,
/// columns ascending within a row); `None` without cells.
fn room_shape(space: &FreeSpace, id: u32, runs: &[Run], config: &ShapeConfig) -> Option<RoomShape> {
    let res = space.resolution_m;
    let (first, last) = (runs.first()?, runs.last()?);
    let to_world = space.grid_to_world();
    let (mut sc, mut sr) = (0.0, 0.0);
    let mut cells = 0usize;
    let mut corners = Vec::new();
    let (mut c_lo, mut c_hi) = (usize::MAX, 0);
    let mut row_start = 0;
    for (k, run) in runs.iter().enumerate() {
        let r = run.row as usize;
        // Summed cell by cell, in scan order (the centroid does not depend on how the
        // cells were gathered).
        for c in run.columns() {
            sc += c as f64 + 0.5;
            sr += r as f64 + 0.5;
        }
        cells += run.len();
        c_lo = c_lo.min(run.c0 as usize);
        c_hi = c_hi.max(run.c1 as usize);
        let row_ends = runs.get(k + 1).is_none_or(|next| next.row != run.row);
        if row_ends {
            let (c0, c1) = (runs[row_start].c0 as usize, run.c1 as usize);
            for (x, dy) in [(c0, 0), (c0, 1), (c1 + 1, 0), (c1 + 1, 1)] {
                corners.push(to_world(x as f64, (r + dy) as f64));
            }
            row_start = k + 1;
        }
    }
    let k = cells as f64;
    let centroid = to_world(sc / k, sr / k);
    let (r_lo, r_hi) = (first.row as usize, last.row as usize);
    // The rectangle and the outline side by side: a hallway's take most of the time of all
    // rooms, and would otherwise hold one thread while the other ran out of rooms.
    let (rectangles, outline) = rayon::join(
        || {
            let least_area = min_area_rectangle(&corners)?;
            let tight = tightened(&least_area, space, runs, config.min_side_fill);
            Some((least_area, tight))
        },
        || {
            let outline_cells = outer_outline(runs, (c_lo, r_lo), (c_hi, r_hi));
            let simplified = simplify_closed(&outline_cells, config.outline_tolerance_cells);
            Polygon2::new(simplified.iter().map(|&(x, y)| to_world(x, y)).collect())
        },
    );
    let (least_area, rectangle) = rectangles?;
    let rectangularity = if least_area.area() > 0.0 {
        (outline.area() / least_area.area()).min(1.0)
    } else {
        0.0
    };
    // A room whose outline fills its rectangle poorly is still rectangular when what its
    // rectangle holds besides the room is narrow (furniture along its walls); an L, whose
    // rectangle holds a part of the building, is not.
    let is_rectangular = rectangularity >= config.min_rectangularity
        || widest_notch_m(&least_area.polygon(), &outline, res) < config.min_notch_radius_m;
    Some(RoomShape {
        id,
        outline,
        rectangle,
        rectangularity,
        is_rectangular,
        area_m2: k * res * res,
        centroid,
    })
}

/// The radius of the widest disc that fits in the part of `rectangle` outside `outline`,
/// metres, on cells of `cell_m`.
fn widest_notch_m(rectangle: &Polygon2, outline: &Polygon2, cell_m: f64) -> f64 {
    let Some((lo, hi)) = rectangle.bounds() else {
        return 0.0;
    };
    // One cell of margin, outside the rectangle: the notch's edge there is the rectangle's.
    let (w, h) = (
        ((hi.x - lo.x) / cell_m).ceil() as usize + 2,
        ((hi.y - lo.y) / cell_m).ceil() as usize + 2,
    );
    if w.saturating_mul(h) > 20_000_000 {
        return 0.0;
    }
    let notch: Vec<bool> = (0..w * h)
        .map(|i| {
            let p = Point2::new(
                lo.x + ((i % w) as f64 - 0.5) * cell_m,
                lo.y + ((i / w) as f64 - 0.5) * cell_m,
            );
            rectangle.contains(&p) && !outline.contains(&p)
        })
        .collect();
    squared_distance_transform(&notch, w, h)
        .into_iter()
        .zip(&notch)
        .filter(|(_, n)| **n)
        .map(|(d2, _)| d2.sqrt() * cell_m)
        .fold(0.0, f64::max)
}

/// `rectangle` (around the cells of `runs`) with each side moved in to the outermost line
/// of cells parallel to it that holds at least `min_fill` of the fullest line (see
/// [`ShapeConfig::min_side_fill`]).
fn tightened(
    rectangle: &RoomRectangle,
    space: &FreeSpace,
    runs: &[Run],
    min_fill: f64,
) -> RoomRectangle {
    if min_fill <= 0.0 || runs.is_empty() {
        return *rectangle;
    }
    let res = space.resolution_m;
    let u = Vector2::new(rectangle.yaw.cos(), rectangle.yaw.sin());
    let v = Vector2::new(-u.y, u.x);
    let (half_w, half_d) = (0.5 * rectangle.width, 0.5 * rectangle.depth);
    let (nu, nv) = (
        (rectangle.width / res).ceil() as usize + 1,
        (rectangle.depth / res).ceil() as usize + 1,
    );
    let mut along_u = vec![0usize; nu];
    let mut along_v = vec![0usize; nv];
    // A cell's bins, in bin units from the rectangle's low sides: linear along a run, so
    // stepped from the run's first cell.
    let to_world = space.grid_to_world();
    let step = to_world(1.0, 0.0) - to_world(0.0, 0.0);
    let (step_u, step_v) = (step.dot(&u) / res, step.dot(&v) / res);
    for run in runs {
        let d = to_world(f64::from(run.c0) + 0.5, f64::from(run.row) + 0.5) - rectangle.center;
        let (bin_u, bin_v) = ((d.dot(&u) + half_w) / res, (d.dot(&v) + half_d) / res);
        for k in 0..run.len() {
            let k = k as f64;
            let a = ((bin_u + k * step_u).floor().max(0.0) as usize).min(nu - 1);
            let b = ((bin_v + k * step_v).floor().max(0.0) as usize).min(nv - 1);
            along_u[a] += 1;
            along_v[b] += 1;
        }
    }
    // The first and last bins holding at least `min_fill` of the fullest, as offsets of
    // their outer edges from the rectangle's low side.
    let span = |bins: &[usize]| -> Option<(f64, f64)> {
        let full = *bins.iter().max()? as f64;
        let first = bins.iter().position(|&c| c as f64 >= min_fill * full)?;
        let last = bins.iter().rposition(|&c| c as f64 >= min_fill * full)?;
        Some((first as f64 * res, (last + 1) as f64 * res))
    };
    let (Some((u0, u1)), Some((v0, v1))) = (span(&along_u), span(&along_v)) else {
        return *rectangle;
    };
    let (u0, u1) = (u0.max(0.0), u1.min(rectangle.width));
    let (v0, v1) = (v0.max(0.0), v1.min(rectangle.depth));
    RoomRectangle {
        center: rectangle.center + u * (0.5 * (u0 + u1) - half_w) + v * (0.5 * (v0 + v1) - half_d),
        yaw: rectangle.yaw,
        width: u1 - u0,
        depth: v1 - v0,
    }
}

/// The outer boundary of a 4-connected set of cells (`runs`, in scan order, within the cell
/// bounds `lo..=hi`) as a closed, counter-clockwise loop of lattice corners `(col, row)`:
/// cell edges with the set on their left, chained from the bottom edge of the first cell,
/// which lies on the outer boundary.
fn outer_outline(runs: &[Run], lo: (usize, usize), hi: (usize, usize)) -> Vec<(f64, f64)> {
    // Local mask with a one-cell margin.
    let bw = hi.0 - lo.0 + 3;
    let bh = hi.1 - lo.1 + 3;
    let local = |run: &Run| {
        let r = run.row as usize - lo.1 + 1;
        let (c0, c1) = (run.c0 as usize - lo.0 + 1, run.c1 as usize - lo.0 + 1);
        (r, c0, c1)
    };
    let mut mask = vec![false; bw * bh];
    for run in runs {
        let (r, c0, c1) = local(run);
        mask[r * bw + c0..=r * bw + c1].fill(true);
    }
    let has = |c: usize, r: usize| mask[r * bw + c];
    // Corners form a (bw + 1) x (bh + 1) lattice; each has at most two outgoing edges.
    let cw = bw + 1;
    let mut next: Vec<[u32; 2]> = vec![[u32::MAX; 2]; cw * (bh + 1)];
    let mut add = |from: (usize, usize), to: (usize, usize)| {
        let slot = &mut next[from.1 * cw + from.0];
        let to = (to.1 * cw + to.0) as u32;
        if slot[0] == u32::MAX {
            slot[0] = to;
        } else {
            slot[1] = to;
        }
    };
    // The set's cells in scan order.
    for run in runs {
        let (r, c0, c1) = local(run);
        for c in c0..=c1 {
            if !has(c, r - 1) {
                add((c, r), (c + 1, r));
            }
            if !has(c + 1, r) {
                add((c + 1, r), (c + 1, r + 1));
            }
            if !has(c, r + 1) {
                add((c + 1, r + 1), (c, r + 1));
            }
            if !has(c - 1, r) {
                add((c, r + 1), (c, r));
            }
        }
    }
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    let (r, c0, _) = local(first);
    let start = (c0, r);
    let start_idx = start.1 * cw + start.0;
    let mut pts = Vec::new();
    let mut at = start_idx;
    let mut came = (1i64, 0i64);
    for _ in 0..next.len() {
        let outs = next[at];
        let pick = if outs[1] == u32::MAX {
            0
        } else {
            // Where the set touches itself at a corner, turn right (keep the loop simple).
            let turn = |to: u32| {
                let d = (
                    (to as usize % cw) as i64 - (at % cw) as i64,
                    (to as usize / cw) as i64 - (at / cw) as i64,
                );
                came.0 * d.1 - came.1 * d.0
            };
            if turn(outs[1]) < turn(outs[0]) { 1 } else { 0 }
        };
        let to = outs[pick];
        if to == u32::MAX {
            break;
        }
        // Use each edge once.
        next[at][pick] = next[at][1 - pick];
        next[at][1 - pick] = u32::MAX;
        pts.push(((at % cw) as f64, (at / cw) as f64));
        let to = to as usize;
        came = (
            (to % cw) as i64 - (at % cw) as i64,
            (to / cw) as i64 - (at / cw) as i64,
        );
        at = to;
        if at == start_idx {
            break;
        }
    }
    let (ox, oy) = (lo.0 as f64 - 1.0, lo.1 as f64 - 1.0);
    pts.into_iter().map(|(x, y)| (x + ox, y + oy)).collect()
}

/// Douglas-Peucker simplification of a closed loop, split at its two farthest-apart
/// vertices.
fn simplify_closed(pts: &[(f64, f64)], tolerance: f64) -> Vec<(f64, f64)> {
    if pts.len() <= 4 {
        return pts.to_vec();
    }
    let far = (1..pts.len())
        .max_by(|&a, &b| {
            let da = (pts[a].0 - pts[0].0).hypot(pts[a].1 - pts[0].1);
            let db = (pts[b].0 - pts[0].0).hypot(pts[b].1 - pts[0].1);
            da.total_cmp(&db)
        })
        .unwrap_or(1);
    let mut first: Vec<(f64, f64)> = pts[..=far].to_vec();
    let mut second: Vec<(f64, f64)> = pts[far..].to_vec();
    second.push(pts[0]);
    first = douglas_peucker(&first, tolerance);
    second = douglas_peucker(&second, tolerance);
    first.pop();
    second.pop();
    first.extend(second);
    first
}

fn douglas_peucker(pts: &[(f64, f64)], tolerance: f64) -> Vec<(f64, f64)> {
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0usize, pts.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (p, q) = (pts[a], pts[b]);
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        let len = dx.hypot(dy);
        let mut worst = (0.0, a);
        for (k, s) in pts.iter().enumerate().take(b).skip(a + 1) {
            let d = if len == 0.0 {
                (s.0 - p.0).hypot(s.1 - p.1)
            } else {
                ((s.0 - p.0) * dy - (s.1 - p.1) * dx).abs() / len
            };
            if d > worst.0 {
                worst = (d, k);
            }
        }
        if worst.0 > tolerance {
            keep[worst.1] = true;
            stack.push((a, worst.1));
            stack.push((worst.1, b));
        }
    }
    pts.iter()
        .zip(keep)
        .filter_map(|(&p, k)| k.then_some(p))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::Pose2;

    #[test]
    fn min_area_rectangle_of_a_rotated_rectangle_is_itself() {
        let truth = RoomRectangle {
            center: Point2::new(2.0, -1.0),
            yaw: 0.3,
            width: 4.0,
            depth: 2.5,
        };
        let mut pts = truth.polygon().vertices;
        pts.push(Point2::new(2.1, -0.9)); // an inner point changes nothing
        let r = min_area_rectangle(&pts).expect("a rectangle");
        assert!((r.center - truth.center).norm() < 1e-9);
        let (w, d, yaw) = if (r.width - 4.0).abs() < 1e-6 {
            (r.width, r.depth, r.yaw)
        } else {
            (r.depth, r.width, r.yaw - std::f64::consts::FRAC_PI_2)
        };
        assert!((w - 4.0).abs() < 1e-9 && (d - 2.5).abs() < 1e-9);
        // The yaw of a rectangle's side is defined modulo pi.
        assert!(
            hybridmap_geometry::angle_diff(2.0 * yaw, 0.6).abs() < 1e-9,
            "{yaw}"
        );
    }

    #[test]
    fn an_l_shaped_room_is_a_polygon_and_a_box_a_rectangle() {
        // 10 x 10 grid of 0.1 m cells: room 1 a 4 x 3 box, room 2 an L.
        let (w, h) = (10, 10);
        let mut labels = vec![0u32; w * h];
        for r in 0..3 {
            for c in 0..4 {
                labels[r * w + c] = 1;
            }
        }
        for r in 4..10 {
            for c in 0..10 {
                if r < 6 || c < 3 {
                    labels[r * w + c] = 2;
                }
            }
        }
        let space = FreeSpace {
            width: w,
            height: h,
            resolution_m: 0.1,
            origin: Pose2::IDENTITY,
            free: labels.iter().map(|&l| l != 0).collect(),
        };
        // At this scale (0.1 m cells) the L's missing corner is 0.7 x 0.4 m.
        let config = ShapeConfig {
            min_notch_radius_m: 0.15,
            ..ShapeConfig::default()
        };
        let shapes = room_shapes(&space, &labels, &config);
        assert_eq!(shapes.len(), 2);
        let (a, b) = (&shapes[0], &shapes[1]);
        assert!(a.is_rectangular && (a.rectangularity - 1.0).abs() < 1e-9);
        assert!((a.area_m2 - 0.12).abs() < 1e-9 && (a.outline.area() - 0.12).abs() < 1e-9);
        assert_eq!(a.outline.vertices.len(), 4);
        assert!((a.centroid - Point2::new(0.2, 0.15)).norm() < 1e-9);
        // The L: 20 + 12 = 32 cells in a 10 x 6 box.
        assert!(!b.is_rectangular);
        assert!((b.outline.area() - 0.32).abs() < 1e-9);
        assert_eq!(b.outline.vertices.len(), 6);
        assert!((b.rectangle.area() - 0.6).abs() < 1e-9);
    }

    #[test]
    fn a_room_with_furniture_along_its_walls_is_still_a_rectangle() {
        // A 6 x 4 m room of 0.05 m cells, a sideboard 0.45 m deep against the north wall
        // (1.6 m long) and a shelf 0.35 m deep against the west wall: notches in the outline.
        let res = 0.05;
        let (w, h) = (120, 80);
        let mut labels = vec![0u32; w * h];
        for r in 0..h {
            for c in 0..w {
                let (x, y) = ((c as f64 + 0.5) * res, (r as f64 + 0.5) * res);
                let sideboard = (1.0..2.6).contains(&x) && y > 4.0 - 0.45;
                let shelf = x < 0.35 && (1.0..3.0).contains(&y);
                if !sideboard && !shelf {
                    labels[r * w + c] = 1;
                }
            }
        }
        let space = FreeSpace {
            width: w,
            height: h,
            resolution_m: res,
            origin: Pose2::IDENTITY,
            free: labels.iter().map(|&l| l != 0).collect(),
        };
        let strict = ShapeConfig {
            min_rectangularity: 0.99,
            ..ShapeConfig::default()
        };
        let shapes = room_shapes(&space, &labels, &strict);
        assert!(shapes[0].rectangularity < 0.99 && shapes[0].is_rectangular);
    }

    #[test]
    fn a_room_with_two_runs_in_a_row_keeps_its_notch() {
        // A U of 0.1 m cells: a 10 x 3 base, two 3-cell-wide arms 4 cells high, and in the
        // arms' rows, another room between them.
        let (w, h) = (12, 8);
        let mut labels = vec![0u32; w * h];
        for r in 0..7 {
            for c in 1..11 {
                let arm = !(4..=7).contains(&c);
                labels[r * w + c] = if r < 3 || arm { 1 } else { 2 };
            }
        }
        let space = FreeSpace {
            width: w,
            height: h,
            resolution_m: 0.1,
            origin: Pose2::new(1.0, 2.0, 0.0),
            free: labels.iter().map(|&l| l != 0).collect(),
        };
        // At this scale (0.1 m cells) the notch is 0.4 x 0.4 m.
        let config = ShapeConfig {
            min_notch_radius_m: 0.15,
            ..ShapeConfig::default()
        };
        let shapes = room_shapes(&space, &labels, &config);
        assert_eq!(shapes.len(), 2);
        let u = &shapes[0];
        // 30 + 2 * 3 * 4 = 54 cells; the outline has the notch: 8 corners.
        assert!((u.area_m2 - 0.54).abs() < 1e-9);
        assert!(
            (u.outline.area() - 0.54).abs() < 1e-9,
            "{}",
            u.outline.area()
        );
        assert_eq!(u.outline.vertices.len(), 8, "{:?}", u.outline.vertices);
        assert!(!u.is_rectangular);
        // Symmetric about the middle line of the columns, x = 1.0 + 0.6.
        assert!((u.centroid.x - 1.6).abs() < 1e-9 && u.centroid.y > 2.0);
        // Its rectangle spans the 10 x 7 cells' box.
        let r = u.rectangle;
        let (long, short) = (r.width.max(r.depth), r.width.min(r.depth));
        assert!(
            (long - 1.0).abs() < 1e-9 && (short - 0.7).abs() < 1e-9,
            "{r:?}"
        );
        let inner = &shapes[1];
        assert!(inner.is_rectangular && (inner.area_m2 - 0.16).abs() < 1e-9);
    }
}

//! Semantic places: the table tops and shelves of the 3D planes, where the robot can put
//! or find things.
//!
//! A place is what a horizontal plane's own points cover, never a hull across open floor:
//! the points are rasterized, gaps narrower than twice [`PlaceConfig::closing_m`] (the
//! sampling gaps of a top seen from afar) are closed, holes wholly inside a top (the shadow
//! of a thing on it) filled, and each connected piece is a place of its own. Two tables of
//! nearly the same height, merged into one plane by the plane detection, stay two places
//! with the floor between them free. Every cell the closing adds lies within `closing_m` of
//! a cell the top's points fell in.

use hybridmap_geometry::{Point2, Polygon2, convex_hull, disc_closing};
use hybridmap_planes::{PlaneLabel, PlaneMap};
use hybridmap_topology::components::label_components;
use hybridmap_topology::free_space::for_each_neighbour4;
use serde::{Deserialize, Serialize};

/// What a place is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaceKind {
    /// A horizontal surface at table height.
    TableTop,
    /// Another horizontal surface between floor and ceiling.
    Shelf,
}

/// The area a place covers seen from above: cells of a raster in the map frame, axis
/// aligned, `cells[row * width + col]`, row 0 at `origin.y`.
#[derive(Debug, Clone, PartialEq)]
pub struct Footprint {
    /// Map-frame position of the lower-left corner of cell (0, 0).
    pub origin: Point2,
    /// Edge of a cell, metres.
    pub cell_m: f64,
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Whether the place covers each cell.
    pub cells: Vec<bool>,
}

impl Footprint {
    /// The lower-left corners (map frame) of the covered cells, each `cell_m` on a side.
    pub fn squares(&self) -> impl Iterator<Item = Point2> + '_ {
        self.cells
            .iter()
            .enumerate()
            .filter(|(_, c)| **c)
            .map(|(i, _)| {
                Point2::new(
                    self.origin.x + (i % self.width) as f64 * self.cell_m,
                    self.origin.y + (i / self.width) as f64 * self.cell_m,
                )
            })
    }

    /// Covered area, square metres.
    pub fn area_m2(&self) -> f64 {
        self.cells.iter().filter(|&&c| c).count() as f64 * self.cell_m * self.cell_m
    }
}

/// A place of interest.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Place {
    /// What it is.
    pub kind: PlaceKind,
    /// Height of the surface above the floor, metres.
    pub height_m: f64,
    /// Its outline seen from above (the convex hull of its points), map frame,
    /// counter-clockwise.
    pub outline: Polygon2,
    /// Area it covers, square metres.
    pub area_m2: f64,
    /// The center of its points, map frame.
    pub centroid: Point2,
    /// The plane it came from (an id of the planes it was taken from).
    pub plane: usize,
    /// The room it stands in, if known.
    pub room: Option<u32>,
    /// The cells it covers.
    #[serde(skip)]
    pub footprint: Footprint,
}

/// Settings of [`places`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlaceConfig {
    /// Gaps between a top's points narrower than twice this are closed (every closed cell
    /// lies within this of a point), wider ones part two places, metres.
    pub closing_m: f64,
    /// Edge of a footprint's cells, metres.
    pub cell_m: f64,
    /// Pieces with fewer points are left out (stray points on a plane).
    pub min_points: usize,
}

impl Default for PlaceConfig {
    fn default() -> Self {
        PlaceConfig {
            closing_m: 0.15,
            cell_m: 0.015,
            min_points: 20,
        }
    }
}

/// The table tops and shelves of `planes` (map frame, z up), whose points are `points`
/// (in `planes.point_planes` order), with their heights above `floor_z_m`; `room_of` tells
/// the room a point of the map lies in.
pub fn places(
    planes: &PlaneMap,
    points: &[[f32; 3]],
    floor_z_m: f64,
    config: &PlaceConfig,
    room_of: impl Fn(Point2) -> Option<u32>,
) -> Vec<Place> {
    let mut members: Vec<Vec<Point2>> = vec![Vec::new(); planes.planes.len()];
    for (p, &id) in points.iter().zip(&planes.point_planes) {
        let Some(m) = usize::try_from(id).ok().and_then(|id| members.get_mut(id)) else {
            continue;
        };
        let q = Point2::new(f64::from(p[0]), f64::from(p[1]));
        if q.x.is_finite() && q.y.is_finite() {
            m.push(q);
        }
    }
    let mut out = Vec::new();
    for (id, p) in planes.planes.iter().enumerate() {
        let kind = match p.label {
            PlaneLabel::Table => PlaceKind::TableTop,
            PlaneLabel::Shelf => PlaceKind::Shelf,
            _ => continue,
        };
        let height_m = p.centroid.coords.dot(&planes.up) - floor_z_m;
        for (footprint, piece) in pieces(&members[id], config) {
            let centroid = Point2::from(
                piece
                    .iter()
                    .map(|q| q.coords)
                    .sum::<hybridmap_geometry::Vector2>()
                    / piece.len() as f64,
            );
            out.push(Place {
                kind,
                height_m,
                outline: Polygon2::new(convex_hull(&piece)),
                area_m2: footprint.area_m2(),
                centroid,
                plane: id,
                room: room_of(centroid),
                footprint,
            });
        }
    }
    out
}

/// The connected pieces of the closed raster of `points`, each with its points.
fn pieces(points: &[Point2], config: &PlaceConfig) -> Vec<(Footprint, Vec<Point2>)> {
    if points.len() < config.min_points.max(1) {
        return Vec::new();
    }
    let cell = config.cell_m;
    let r = config.closing_m / cell;
    let margin = r.ceil() as usize + 2;
    let (lo, hi) = points.iter().fold(
        (
            Point2::new(f64::INFINITY, f64::INFINITY),
            Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        ),
        |(lo, hi), p| {
            (
                Point2::new(lo.x.min(p.x), lo.y.min(p.y)),
                Point2::new(hi.x.max(p.x), hi.y.max(p.y)),
            )
        },
    );
    let origin = Point2::new(lo.x - margin as f64 * cell, lo.y - margin as f64 * cell);
    let w = ((hi.x - lo.x) / cell) as usize + 2 * margin + 1;
    let h = ((hi.y - lo.y) / cell) as usize + 2 * margin + 1;
    // A plane spanning more than a building is no place.
    if w.saturating_mul(h) > 50_000_000 {
        return Vec::new();
    }
    let index = |p: &Point2| {
        let (c, r) = (
            ((p.x - origin.x) / cell) as usize,
            ((p.y - origin.y) / cell) as usize,
        );
        r * w + c
    };
    let mut hit = vec![false; w * h];
    for p in points {
        hit[index(p)] = true;
    }
    let closed = fill_holes(&disc_closing(&hit, w, h, r), w, h);
    // Pieces: 4-connected components of the closed raster.
    let (labels, count) = label_components(&closed, w, h, 1);
    let mut piece_points: Vec<Vec<Point2>> = vec![Vec::new(); count];
    for p in points {
        let l = labels[index(p)];
        if l > 0 {
            piece_points[l as usize - 1].push(*p);
        }
    }
    piece_points
        .into_iter()
        .enumerate()
        .filter(|(_, pts)| pts.len() >= config.min_points)
        .map(|(k, pts)| {
            let label = k as u32 + 1;
            let footprint = Footprint {
                origin,
                cell_m: cell,
                width: w,
                height: h,
                cells: labels.iter().map(|&l| l == label).collect(),
            };
            (footprint.cropped(), pts)
        })
        .collect()
}

impl Footprint {
    /// The same footprint on the smallest raster that holds its cells.
    fn cropped(self) -> Footprint {
        let (mut c0, mut c1, mut r0, mut r1) = (usize::MAX, 0, usize::MAX, 0);
        for (i, _) in self.cells.iter().enumerate().filter(|(_, c)| **c) {
            let (c, r) = (i % self.width, i / self.width);
            (c0, c1, r0, r1) = (c0.min(c), c1.max(c), r0.min(r), r1.max(r));
        }
        if c0 > c1 {
            return Footprint {
                width: 0,
                height: 0,
                cells: Vec::new(),
                ..self
            };
        }
        let (w, h) = (c1 - c0 + 1, r1 - r0 + 1);
        let mut cells = vec![false; w * h];
        for r in 0..h {
            for c in 0..w {
                cells[r * w + c] = self.cells[(r + r0) * self.width + c + c0];
            }
        }
        Footprint {
            origin: Point2::new(
                self.origin.x + c0 as f64 * self.cell_m,
                self.origin.y + r0 as f64 * self.cell_m,
            ),
            cell_m: self.cell_m,
            width: w,
            height: h,
            cells,
        }
    }
}

/// `set` with every hole it wholly encloses filled: cells outside it that no 4-connected
/// path of such cells joins to the raster's border.
fn fill_holes(set: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut outside = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w * h)
        .filter(|&i| {
            let (c, r) = (i % w, i / w);
            !set[i] && (c == 0 || r == 0 || c + 1 == w || r + 1 == h)
        })
        .collect();
    for &i in &stack {
        outside[i] = true;
    }
    while let Some(i) = stack.pop() {
        for_each_neighbour4(i % w, i / w, w, h, |j| {
            if !set[j] && !outside[j] {
                outside[j] = true;
                stack.push(j);
            }
        });
    }
    outside.iter().map(|&o| !o).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points every `step` m over the rectangle `[x0, x1] x [y0, y1]`.
    fn grid_points(x0: f64, x1: f64, y0: f64, y1: f64, step: f64) -> Vec<Point2> {
        let mut out = Vec::new();
        let mut y = y0;
        while y <= y1 + 1e-9 {
            let mut x = x0;
            while x <= x1 + 1e-9 {
                out.push(Point2::new(x, y));
                x += step;
            }
            y += step;
        }
        out
    }

    fn covers(f: &Footprint, p: Point2) -> bool {
        let (c, r) = (
            ((p.x - f.origin.x) / f.cell_m),
            ((p.y - f.origin.y) / f.cell_m),
        );
        c >= 0.0
            && r >= 0.0
            && (c as usize) < f.width
            && (r as usize) < f.height
            && f.cells[r as usize * f.width + c as usize]
    }

    #[test]
    fn two_tops_apart_are_two_places_and_the_floor_between_stays_free() {
        // Two tables 0.8 m apart, one plane (as a coplanar merge would make them).
        let mut points = grid_points(0.0, 1.6, 0.0, 0.8, 0.02);
        points.extend(grid_points(2.4, 4.0, 0.0, 0.8, 0.02));
        let pieces = pieces(&points, &PlaceConfig::default());
        assert_eq!(pieces.len(), 2);
        for (f, _) in &pieces {
            assert!(!covers(f, Point2::new(2.0, 0.4)), "the gap is free");
            assert!((f.area_m2() - 1.28).abs() < 0.08, "{}", f.area_m2());
        }
    }

    #[test]
    fn sampling_gaps_and_shadows_inside_a_top_are_closed() {
        // A top seen from afar: rows of points 0.25 m apart, and a 0.4 m shadow in it.
        let points: Vec<Point2> = grid_points(0.0, 1.6, 0.0, 1.0, 0.02)
            .into_iter()
            .filter(|p| (p.y / 0.25).fract() < 0.1 || (p.y / 0.25).fract() > 0.9)
            .filter(|p| !((0.5..0.9).contains(&p.x) && (0.3..0.7).contains(&p.y)))
            .collect();
        let pieces = pieces(&points, &PlaceConfig::default());
        assert_eq!(pieces.len(), 1);
        let f = &pieces[0].0;
        assert!(covers(f, Point2::new(1.2, 0.125)), "between rows");
        assert!(covers(f, Point2::new(0.7, 0.5)), "the shadow");
        assert!(!covers(f, Point2::new(1.9, 0.5)), "beyond the edge");
    }

    #[test]
    fn closed_cells_lie_near_the_points() {
        // An L of two boards: the closing never fills the L's inner corner beyond its radius.
        let mut points = grid_points(0.0, 2.0, 0.0, 0.5, 0.02);
        points.extend(grid_points(0.0, 0.5, 0.5, 2.0, 0.02));
        let config = PlaceConfig::default();
        let pieces = pieces(&points, &config);
        assert_eq!(pieces.len(), 1);
        let f = &pieces[0].0;
        assert!(!covers(f, Point2::new(1.0, 1.0)));
        for corner in f.squares() {
            let center = corner + hybridmap_geometry::Vector2::repeat(f.cell_m / 2.0);
            let near = points
                .iter()
                .any(|p| (p - center).norm() <= config.closing_m + f.cell_m);
            assert!(near, "{center:?}");
        }
    }

    #[test]
    fn few_points_make_no_place() {
        assert!(
            pieces(
                &grid_points(0.0, 0.04, 0.0, 0.04, 0.02),
                &PlaceConfig::default()
            )
            .is_empty()
        );
    }
}

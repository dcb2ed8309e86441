//! The outline of a plane's points: their convex hull in the plane's own 2D coordinates,
//! and its area.

use crate::assign::point;
use crate::chunked;
pub use hybridmap_geometry::convex_hull;
use hybridmap_geometry::{Plane, Point2, Point3, Polygon2, Vector3};

/// Two unit vectors spanning a plane, `u x v = normal`, chosen the same way for the same
/// normal: `u` is horizontal (perpendicular to z) unless the plane is nearly horizontal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneBasis {
    /// The plane.
    pub plane: Plane,
    /// First in-plane axis.
    pub u: Vector3,
    /// Second in-plane axis.
    pub v: Vector3,
}

impl PlaneBasis {
    /// The basis of a plane.
    pub fn new(plane: Plane) -> Self {
        let n = plane.normal;
        let helper = if n.z.abs() < 0.9 {
            Vector3::z()
        } else {
            Vector3::x()
        };
        let u = helper.cross(&n).normalize();
        let v = n.cross(&u);
        PlaneBasis { plane, u, v }
    }

    /// In-plane coordinates of a point (projected onto the plane).
    pub fn coords_of(&self, p: &Point3) -> Point2 {
        Point2::new(p.coords.dot(&self.u), p.coords.dot(&self.v))
    }

    /// The point of the plane at in-plane coordinates `q`.
    pub fn point_at(&self, q: &Point2) -> Point3 {
        Point3::from(self.plane.normal * self.plane.d + self.u * q.x + self.v * q.y)
    }
}

/// The convex hull of many points, computed from the extreme points of each row of height
/// `row_m` (in `y`): exact up to `row_m`, and linear in the number of points. Non-finite
/// points are left out.
pub fn convex_hull_of_rows(points: &[Point2], row_m: f64) -> Vec<Point2> {
    convex_hull_of_kept_rows(points, |_| true, row_m)
}

/// [`convex_hull_of_rows`] of the points whose index `keep` holds for; a large set's rows
/// are gone through in chunks in parallel (see [`crate::chunked`]).
fn convex_hull_of_kept_rows(
    points: &[Point2],
    keep: impl Fn(usize) -> bool + Sync + Send,
    row_m: f64,
) -> Vec<Point2> {
    let kept = |k: &usize| {
        let p = &points[*k];
        p.x.is_finite() && p.y.is_finite() && keep(*k)
    };
    let (lo, hi) = chunked::per_chunk(points.len(), |r| {
        r.filter(kept)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), k| {
                (a.min(points[k].y), b.max(points[k].y))
            })
    })
    .into_iter()
    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (l, h)| {
        (a.min(l), b.max(h))
    });
    let rows_needed = ((hi - lo) / row_m).ceil();
    let extremes: Vec<Point2> = if rows_needed.is_finite() && rows_needed < 2e5 {
        let row_count = rows_needed as usize + 1;
        // Each row's leftmost and rightmost point, the first of equals kept: per chunk,
        // then over the chunks in order, which picks what one pass over all would.
        let mut parts = chunked::per_chunk(points.len(), |r| {
            let mut rows: Vec<Option<(Point2, Point2)>> = vec![None; row_count];
            for k in r.filter(kept) {
                let p = points[k];
                widen(&mut rows[((p.y - lo) / row_m) as usize], (p, p));
            }
            rows
        })
        .into_iter();
        let mut rows = parts.next().unwrap_or_default();
        for part in parts {
            for (row, other) in rows.iter_mut().zip(part) {
                if let Some(other) = other {
                    widen(row, other);
                }
            }
        }
        rows.iter().flatten().flat_map(|(l, h)| [*l, *h]).collect()
    } else {
        (0..points.len()).filter(kept).map(|k| points[k]).collect()
    };
    convex_hull(&extremes)
}

/// Widens a row's leftmost and rightmost points by `(left, right)`; of equals, the one the
/// row holds stays.
fn widen(row: &mut Option<(Point2, Point2)>, (left, right): (Point2, Point2)) {
    match row {
        Some((l, h)) => {
            if left.x < l.x {
                *l = left;
            }
            if right.x > h.x {
                *h = right;
            }
        }
        None => *row = Some((left, right)),
    }
}

/// Height of the rows a plane's points are reduced by for their hull, metres.
pub const HULL_ROW_M: f64 = 0.01;

/// The outline of a plane's points.
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    /// Vertices in the plane's coordinates, counter-clockwise.
    pub vertices_2d: Vec<Point2>,
    /// The same vertices in 3D, on the plane.
    pub vertices: Vec<Point3>,
    /// The enclosed area, square metres.
    pub area_m2: f64,
}

/// Edge of the cells that decide which points are isolated, metres.
pub const ISOLATION_CELL_M: f64 = 0.1;

/// The convex hull of the points `members` of `points`, on a plane, leaving out isolated
/// points: those alone in their cell of [`ISOLATION_CELL_M`] with no point in the 8 cells
/// around, so that a few stray points do not stretch the outline.
pub fn robust_plane_hull(basis: &PlaneBasis, points: &[[f32; 3]], members: &[u32]) -> Hull {
    let projected: Vec<Point2> =
        chunked::map(members, |&i| basis.coords_of(&point(&points[i as usize])));
    let empty = (
        Point2::new(f64::INFINITY, f64::INFINITY),
        Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    let (lo, hi) = chunked::per_chunk(projected.len(), |r| {
        projected[r]
            .iter()
            .fold(empty, |(lo, hi), q| (lo.inf(q), hi.sup(q)))
    })
    .into_iter()
    .fold(empty, |(lo, hi), (l, h)| (lo.inf(&l), hi.sup(&h)));
    let (w, h) = (
        ((hi.x - lo.x) / ISOLATION_CELL_M).floor() + 1.0,
        ((hi.y - lo.y) / ISOLATION_CELL_M).floor() + 1.0,
    );
    if !(w.is_finite() && h.is_finite()) || w * h > 4e6 {
        // A sprawling cloud: no isolation test.
        return hull_of(basis, convex_hull_of_rows(&projected, HULL_ROW_M));
    }
    let (w, h) = (w as usize, h as usize);
    // Each point's cell, found once for the counts and the test.
    let cell_of: Vec<u32> = chunked::map(&projected, |q| {
        let x = ((q.x - lo.x) / ISOLATION_CELL_M) as usize;
        let y = ((q.y - lo.y) / ISOLATION_CELL_M) as usize;
        (y.min(h - 1) * w + x.min(w - 1)) as u32
    });
    let mut count = vec![0u32; w * h];
    for &c in &cell_of {
        count[c as usize] = count[c as usize].saturating_add(1);
    }
    let isolated = |c: u32| {
        let c = c as usize;
        if count[c] > 1 {
            return false;
        }
        let (x, y) = (c % w, c / w);
        let (x0, x1) = (x.saturating_sub(1), (x + 1).min(w - 1));
        let (y0, y1) = (y.saturating_sub(1), (y + 1).min(h - 1));
        (y0..=y1).all(|yy| (x0..=x1).all(|xx| (xx, yy) == (x, y) || count[yy * w + xx] == 0))
    };
    hull_of(
        basis,
        convex_hull_of_kept_rows(&projected, |k| !isolated(cell_of[k]), HULL_ROW_M),
    )
}

/// The hull with the counter-clockwise in-plane vertices `vertices_2d`.
pub fn hull_of(basis: &PlaneBasis, vertices_2d: Vec<Point2>) -> Hull {
    let area_m2 = Polygon2::new(vertices_2d.clone()).area();
    Hull {
        vertices: vertices_2d.iter().map(|q| basis.point_at(q)).collect(),
        vertices_2d,
        area_m2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_grid_is_its_square() {
        let mut pts = Vec::new();
        for i in 0..11 {
            for j in 0..11 {
                pts.push(Point2::new(i as f64 * 0.1, j as f64 * 0.1));
            }
        }
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        assert!((Polygon2::new(h).signed_area() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn hull_by_rows_matches_the_exact_hull() {
        let pts: Vec<Point2> = (0..500)
            .map(|i| {
                let a = i as f64 * 0.7;
                Point2::new(a.cos() * (1.0 + (i % 7) as f64 * 0.01), a.sin())
            })
            .collect();
        let exact = Polygon2::new(convex_hull(&pts)).area();
        let rows = Polygon2::new(convex_hull_of_rows(&pts, 0.01)).area();
        assert!((exact - rows).abs() < 0.02 * exact, "{exact} {rows}");
    }

    #[test]
    fn basis_round_trips_points_of_the_plane() {
        let plane =
            Plane::from_point_normal(&Point3::new(1.0, 2.0, 3.0), &Vector3::new(0.3, -0.4, 0.8))
                .expect("a normal");
        let b = PlaneBasis::new(plane);
        assert!(b.u.cross(&b.v).dot(&plane.normal) > 0.999);
        let q = Point2::new(0.7, -1.1);
        let p = b.point_at(&q);
        assert!(plane.signed_distance(&p).abs() < 1e-12);
        assert!((b.coords_of(&p) - q).norm() < 1e-12);
    }
}

//! Ear-clipping triangulation of simple polygons.

use hybridmap_geometry::Point2;

/// Triangulates a simple polygon (either orientation) by ear clipping.
/// Returns index triples into `vertices`, each counter-clockwise. Degenerate input gives
/// fewer triangles, never a panic.
pub fn triangulate(vertices: &[Point2]) -> Vec<[usize; 3]> {
    let n = vertices.len();
    if n < 3 {
        return Vec::new();
    }
    let ccw = hybridmap_geometry::Polygon2::new(vertices.to_vec()).signed_area() > 0.0;
    let mut remaining: Vec<usize> = if ccw {
        (0..n).collect()
    } else {
        (0..n).rev().collect()
    };
    let mut triangles = Vec::with_capacity(n - 2);
    let cross = |a: Point2, b: Point2, c: Point2| (b - a).perp(&(c - a));
    let mut guard = 0;
    while remaining.len() > 3 && guard < 10 * n * n {
        guard += 1;
        let m = remaining.len();
        let mut clipped = false;
        for i in 0..m {
            let (ia, ib, ic) = (
                remaining[(i + m - 1) % m],
                remaining[i],
                remaining[(i + 1) % m],
            );
            let (a, b, c) = (vertices[ia], vertices[ib], vertices[ic]);
            if cross(a, b, c) <= 1e-12 {
                continue; // reflex or flat corner: not an ear
            }
            let blocked = remaining.iter().any(|&j| {
                if j == ia || j == ib || j == ic {
                    return false;
                }
                let p = vertices[j];
                cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
            });
            if !blocked {
                triangles.push([ia, ib, ic]);
                remaining.remove(i);
                clipped = true;
                break;
            }
        }
        if !clipped {
            // Only collinear runs are left: drop a flat vertex and go on.
            let flat = (0..m).find(|&i| {
                let (a, b, c) = (
                    remaining[(i + m - 1) % m],
                    remaining[i],
                    remaining[(i + 1) % m],
                );
                cross(vertices[a], vertices[b], vertices[c]).abs() <= 1e-12
            });
            match flat {
                Some(i) => {
                    remaining.remove(i);
                }
                None => break,
            }
        }
    }
    if remaining.len() == 3 {
        let (a, b, c) = (remaining[0], remaining[1], remaining[2]);
        if cross(vertices[a], vertices[b], vertices[c]) > 1e-12 {
            triangles.push([a, b, c]);
        }
    }
    triangles
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(v: &[Point2], tris: &[[usize; 3]]) -> f64 {
        tris.iter()
            .map(|t| 0.5 * (v[t[1]] - v[t[0]]).perp(&(v[t[2]] - v[t[0]])))
            .sum()
    }

    #[test]
    fn l_shape_in_either_orientation_covers_its_area() {
        let mut l = vec![
            Point2::new(0.0, 0.0),
            Point2::new(4.0, 0.0),
            Point2::new(4.0, 1.0),
            Point2::new(1.0, 1.0),
            Point2::new(1.0, 3.0),
            Point2::new(0.0, 3.0),
        ];
        let t = triangulate(&l);
        assert_eq!(t.len(), 4);
        assert!((area(&l, &t) - 6.0).abs() < 1e-12);
        l.reverse();
        let t = triangulate(&l);
        assert!((area(&l, &t) - 6.0).abs() < 1e-12);
    }

    #[test]
    fn collinear_vertices_are_handled() {
        let v = vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 2.0),
            Point2::new(0.0, 2.0),
        ];
        let t = triangulate(&v);
        assert!((area(&v, &t) - 4.0).abs() < 1e-12);
        assert!(triangulate(&v[..2]).is_empty());
    }
}

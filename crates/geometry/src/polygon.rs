use crate::{Point2, Segment2};
use serde::{Deserialize, Serialize};

/// A simple polygon of the plane, vertices in order (either orientation), not closed
/// explicitly: the last vertex connects back to the first.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Polygon2 {
    /// The vertices in order.
    pub vertices: Vec<Point2>,
}

impl Polygon2 {
    /// A polygon from its vertices.
    pub fn new(vertices: Vec<Point2>) -> Self {
        Polygon2 { vertices }
    }

    /// The axis-aligned rectangle `[x0, x1] x [y0, y1]`, counter-clockwise.
    pub fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Polygon2::new(vec![
            Point2::new(x0, y0),
            Point2::new(x1, y0),
            Point2::new(x1, y1),
            Point2::new(x0, y1),
        ])
    }

    /// Signed area by the shoelace formula: positive for counter-clockwise vertices.
    pub fn signed_area(&self) -> f64 {
        let n = self.vertices.len();
        (0..n)
            .map(|i| {
                let (p, q) = (self.vertices[i], self.vertices[(i + 1) % n]);
                p.x * q.y - q.x * p.y
            })
            .sum::<f64>()
            * 0.5
    }

    /// Unsigned area, square metres.
    pub fn area(&self) -> f64 {
        self.signed_area().abs()
    }

    /// The area centroid (the vertex mean for a degenerate polygon).
    pub fn centroid(&self) -> Point2 {
        let n = self.vertices.len();
        let a = self.signed_area();
        if n == 0 {
            return Point2::origin();
        }
        if a.abs() < 1e-12 {
            let sum = self
                .vertices
                .iter()
                .fold(crate::Vector2::zeros(), |s, p| s + p.coords);
            return Point2::from(sum / n as f64);
        }
        let (mut cx, mut cy) = (0.0, 0.0);
        for i in 0..n {
            let (p, q) = (self.vertices[i], self.vertices[(i + 1) % n]);
            let cross = p.x * q.y - q.x * p.y;
            cx += (p.x + q.x) * cross;
            cy += (p.y + q.y) * cross;
        }
        Point2::new(cx / (6.0 * a), cy / (6.0 * a))
    }

    /// Whether `p` lies inside (even-odd rule; points on the boundary may go either way).
    pub fn contains(&self, p: &Point2) -> bool {
        let n = self.vertices.len();
        let mut inside = false;
        let mut j = n.wrapping_sub(1);
        for i in 0..n {
            let (vi, vj) = (self.vertices[i], self.vertices[j]);
            if (vi.y > p.y) != (vj.y > p.y) {
                let x_cross = vj.x + (p.y - vj.y) * (vi.x - vj.x) / (vi.y - vj.y);
                if p.x < x_cross {
                    inside = !inside;
                }
            }
            j = i;
        }
        inside
    }

    /// The boundary edges, in vertex order.
    pub fn edges(&self) -> impl Iterator<Item = Segment2> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |i| Segment2::new(self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// The distance from `p` to the boundary.
    pub fn boundary_distance(&self, p: &Point2) -> f64 {
        self.edges()
            .map(|e| e.distance_to_point(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// The part of this polygon inside the convex polygon `clip` (Sutherland–Hodgman). This
    /// polygon may be concave: the result then has the right area but may run along `clip`'s
    /// edges between its pieces. Empty when they do not overlap or `clip` is degenerate.
    pub fn clip_to_convex(&self, clip: &Polygon2) -> Polygon2 {
        let orientation = clip.signed_area().signum();
        if orientation == 0.0 || clip.vertices.len() < 3 {
            return Polygon2::default();
        }
        let mut output = self.vertices.clone();
        for edge in clip.edges() {
            if output.is_empty() {
                break;
            }
            let along = edge.b - edge.a;
            // Positive on the inner side of the edge, whichever way `clip` turns.
            let side = |p: &Point2| orientation * along.perp(&(p - edge.a));
            let input = std::mem::take(&mut output);
            for (i, current) in input.iter().enumerate() {
                let previous = input[(i + input.len() - 1) % input.len()];
                let (sc, sp) = (side(current), side(&previous));
                if sc >= 0.0 {
                    if sp < 0.0 {
                        output.push(previous + (current - previous) * (sp / (sp - sc)));
                    }
                    output.push(*current);
                } else if sp >= 0.0 {
                    output.push(previous + (current - previous) * (sp / (sp - sc)));
                }
            }
        }
        Polygon2::new(output)
    }

    /// Intersection over union of this polygon with the convex polygon `convex`; 0 when
    /// both are empty.
    pub fn iou_with_convex(&self, convex: &Polygon2) -> f64 {
        let inter = self.clip_to_convex(convex).area();
        let union = self.area() + convex.area() - inter;
        if union > 0.0 { inter / union } else { 0.0 }
    }

    /// Axis-aligned bounds `(min, max)`; `None` for an empty polygon.
    pub fn bounds(&self) -> Option<(Point2, Point2)> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), p| {
            (
                Point2::new(lo.x.min(p.x), lo.y.min(p.y)),
                Point2::new(hi.x.max(p.x), hi.y.max(p.y)),
            )
        }))
    }
}

/// The convex hull of 2D points, counter-clockwise, without collinear vertices
/// (Andrew's monotone chain). Fewer than three distinct points give them back.
pub fn convex_hull(points: &[Point2]) -> Vec<Point2> {
    let mut pts: Vec<Point2> = points.to_vec();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross =
        |o: &Point2, a: &Point2, b: &Point2| (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
    let mut hull: Vec<Point2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_to_a_convex_polygon() {
        let square = Polygon2::rectangle(0.0, 0.0, 2.0, 2.0);
        // Overlap of a quarter, whatever the clip polygon's orientation.
        let shifted = Polygon2::rectangle(1.0, 1.0, 3.0, 3.0);
        let mut clockwise = shifted.clone();
        clockwise.vertices.reverse();
        for clip in [&shifted, &clockwise] {
            assert!((square.clip_to_convex(clip).area() - 1.0).abs() < 1e-12);
        }
        assert!((square.iou_with_convex(&shifted) - 1.0 / 7.0).abs() < 1e-12);
        assert!((square.iou_with_convex(&square) - 1.0).abs() < 1e-12);
        let apart = Polygon2::rectangle(5.0, 5.0, 6.0, 6.0);
        assert_eq!(square.iou_with_convex(&apart), 0.0);
        // A concave L of area 3 clipped by a diamond around the notch: area by sampling.
        let l = Polygon2::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(1.0, 1.0),
            Point2::new(1.0, 2.0),
            Point2::new(0.0, 2.0),
        ]);
        let diamond = Polygon2::new(vec![
            Point2::new(1.0, -0.2),
            Point2::new(2.2, 1.0),
            Point2::new(1.0, 2.2),
            Point2::new(-0.2, 1.0),
        ]);
        let n = 400;
        let mut inside = 0;
        for i in 0..n {
            for j in 0..n {
                let p = Point2::new(
                    -0.5 + 3.0 * (i as f64 + 0.5) / n as f64,
                    -0.5 + 3.0 * (j as f64 + 0.5) / n as f64,
                );
                if l.contains(&p) && diamond.contains(&p) {
                    inside += 1;
                }
            }
        }
        let sampled = inside as f64 * 9.0 / (n * n) as f64;
        assert!((l.clip_to_convex(&diamond).area() - sampled).abs() < 0.02);
    }

    #[test]
    fn rectangle_area_centroid_containment() {
        let r = Polygon2::rectangle(1.0, 2.0, 4.0, 4.0);
        assert!((r.area() - 6.0).abs() < 1e-12);
        assert!((r.centroid() - Point2::new(2.5, 3.0)).norm() < 1e-12);
        assert!(r.contains(&Point2::new(2.0, 3.0)));
        assert!(!r.contains(&Point2::new(0.0, 3.0)));
        assert!((r.boundary_distance(&Point2::new(2.0, 3.0)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn l_shape_centroid_and_containment() {
        let l = Polygon2::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(1.0, 1.0),
            Point2::new(1.0, 2.0),
            Point2::new(0.0, 2.0),
        ]);
        assert!((l.area() - 3.0).abs() < 1e-12);
        assert!(!l.contains(&Point2::new(1.5, 1.5)));
        assert!(l.contains(&Point2::new(0.5, 1.5)));
        let c = l.centroid();
        assert!((c.x - 5.0 / 6.0).abs() < 1e-12 && (c.y - 5.0 / 6.0).abs() < 1e-12);
    }
}

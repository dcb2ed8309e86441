//! The points of no region, bucketed in space, so that the coplanar merge finds those near
//! a plane without looking at the others.

use crate::assign::point;
use hybridmap_geometry::{Plane, Point3};
use rayon::prelude::*;

/// Bucket edge, metres.
const BUCKET_M: f64 = 0.5;
/// Most buckets; beyond it they grow.
const MAX_BUCKETS: usize = 1 << 20;

/// Points bucketed in a 3D grid of cubes.
#[derive(Debug, Clone)]
pub struct LoosePoints {
    origin: Point3,
    bucket_m: f64,
    dims: [usize; 3],
    /// Point indices grouped by bucket (x fastest, then y, then z).
    order: Vec<u32>,
    /// Start of each bucket in `order`, one more entry than buckets.
    start: Vec<u32>,
}

impl LoosePoints {
    /// Buckets the points `indices` (finite ones) of `points`.
    pub fn new(points: &[[f32; 3]], indices: Vec<u32>) -> LoosePoints {
        let empty = || {
            (
                Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
                Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
            )
        };
        let (lo, hi) = indices
            .par_iter()
            .fold(empty, |(lo, hi), &i| {
                let p = point(&points[i as usize]);
                (lo.inf(&p), hi.sup(&p))
            })
            .reduce(empty, |(l0, h0), (l1, h1)| (l0.inf(&l1), h0.sup(&h1)));
        if !(lo.x.is_finite() && hi.x.is_finite()) {
            return LoosePoints {
                origin: Point3::origin(),
                bucket_m: BUCKET_M,
                dims: [0; 3],
                order: Vec::new(),
                start: vec![0],
            };
        }
        let mut bucket_m = BUCKET_M;
        let dims = loop {
            // A stray point far off makes the cast saturate; the buckets then grow.
            let d = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / bucket_m) as usize).saturating_add(1));
            if d[0].saturating_mul(d[1]).saturating_mul(d[2]) <= MAX_BUCKETS {
                break d;
            }
            bucket_m *= 2.0;
        };
        let bucket_of = |p: &Point3| {
            let k = [0, 1, 2].map(|a| (((p[a] - lo[a]) / bucket_m) as usize).min(dims[a] - 1));
            (k[2] * dims[1] + k[1]) * dims[0] + k[0]
        };
        let n = dims[0] * dims[1] * dims[2];
        let buckets: Vec<usize> = indices
            .par_iter()
            .map(|&i| bucket_of(&point(&points[i as usize])))
            .collect();
        let mut start = vec![0u32; n + 1];
        for &b in &buckets {
            start[b + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; indices.len()];
        for (&i, &b) in indices.iter().zip(&buckets) {
            order[fill[b] as usize] = i;
            fill[b] += 1;
        }
        LoosePoints {
            origin: lo,
            bucket_m,
            dims,
            order,
            start,
        }
    }

    /// Calls `f` with every point of a bucket that comes within `tolerance_m` of `plane`:
    /// a superset of the points that do.
    pub fn for_each_near(&self, plane: &Plane, tolerance_m: f64, mut f: impl FnMut(u32)) {
        let [nx, ny, nz] = self.dims;
        let n = plane.normal;
        // How far a bucket's points lie from its center along the normal, at most.
        let half = 0.5 * self.bucket_m * (n.x.abs() + n.y.abs() + n.z.abs());
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let c = self.origin
                        + nalgebra::Vector3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5)
                            * self.bucket_m;
                    if (n.dot(&c.coords) - plane.d).abs() > tolerance_m + half {
                        continue;
                    }
                    let b = (z * ny + y) * nx + x;
                    for &i in &self.order[self.start[b] as usize..self.start[b + 1] as usize] {
                        f(i);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::Vector3;

    #[test]
    fn finds_every_point_near_a_plane_and_skips_far_buckets() {
        let mut points = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                for k in 0..10 {
                    points.push([i as f32 * 0.1, j as f32 * 0.1, k as f32 * 0.3]);
                }
            }
        }
        let index = LoosePoints::new(&points, (0..points.len() as u32).collect());
        for normal in [
            Vector3::z(),
            Vector3::new(0.6, 0.0, 0.8),
            Vector3::new(-0.3, 0.9, 0.3),
        ] {
            let plane = Plane {
                normal: normal.normalize(),
                d: 1.2,
            };
            let mut seen = vec![false; points.len()];
            index.for_each_near(&plane, 0.03, |i| seen[i as usize] = true);
            for (k, p) in points.iter().enumerate() {
                let d = plane.normal.dot(&point(p).coords) - plane.d;
                if d.abs() <= 0.03 {
                    assert!(seen[k], "missed a point {d} m off the plane");
                }
            }
            assert!(seen.iter().filter(|s| **s).count() < points.len() / 2);
        }
    }

    #[test]
    fn a_stray_point_far_off_grows_the_buckets() {
        let points = vec![[0.0, 0.0, 0.0], [0.3, 0.2, 0.0], [3.0e38, 0.0, 0.0]];
        let index = LoosePoints::new(&points, vec![0, 1, 2]);
        let plane = Plane {
            normal: Vector3::z(),
            d: 0.0,
        };
        let mut seen = Vec::new();
        index.for_each_near(&plane, 0.03, |i| seen.push(i));
        seen.sort_unstable();
        assert_eq!(seen, vec![0, 1, 2]);
    }
}

//! First and second moments of a point set: the least-squares plane by principal component
//! analysis, accumulated incrementally so that cells and regions merge without revisiting
//! their points.

use hybridmap_geometry::{Plane, Point3, Vector3};
use nalgebra::{Matrix3, SymmetricEigen};

/// The count, sum and sum of outer products of a set of points, relative to a fixed
/// reference point (which keeps the sums small and the covariance exact in `f64`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// The reference all sums are taken from.
    reference: Vector3,
    /// Number of points.
    n: f64,
    /// Sum of `p - reference`.
    sum: Vector3,
    /// Sum of `(p - reference)(p - reference)^T`.
    outer: Matrix3<f64>,
}

/// A plane fitted by PCA with the spread of its points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    /// The plane through the centroid, normal along the smallest principal axis.
    pub plane: Plane,
    /// The centroid of the points.
    pub centroid: Point3,
    /// Standard deviations along the principal axes, smallest first (the first is the
    /// RMS distance of the points from the plane), metres.
    pub spread_m: [f64; 3],
}

impl Moments {
    /// No points yet; sums are taken relative to `reference`.
    pub fn new(reference: Point3) -> Self {
        Moments {
            reference: reference.coords,
            n: 0.0,
            sum: Vector3::zeros(),
            outer: Matrix3::zeros(),
        }
    }

    /// Adds a point.
    pub fn add(&mut self, p: &[f32; 3]) {
        let q = Vector3::new(
            f64::from(p[0]) - self.reference.x,
            f64::from(p[1]) - self.reference.y,
            f64::from(p[2]) - self.reference.z,
        );
        self.n += 1.0;
        self.sum += q;
        self.outer += q * q.transpose();
    }

    /// Adds all points of `other` (whatever its reference).
    pub fn merge(&mut self, other: &Moments) {
        if other.n == 0.0 {
            return;
        }
        // Shift other's sums to our reference: q' = q + delta.
        let delta = other.reference - self.reference;
        self.outer += other.outer
            + other.sum * delta.transpose()
            + delta * other.sum.transpose()
            + delta * delta.transpose() * other.n;
        self.sum += other.sum + delta * other.n;
        self.n += other.n;
    }

    /// Number of points.
    pub fn count(&self) -> usize {
        self.n as usize
    }

    /// The centroid (the reference while empty).
    pub fn centroid(&self) -> Point3 {
        if self.n == 0.0 {
            return Point3::from(self.reference);
        }
        Point3::from(self.reference + self.sum / self.n)
    }

    /// The least-squares plane; `None` with fewer than three points.
    pub fn fit(&self) -> Option<PlaneFit> {
        if self.n < 3.0 {
            return None;
        }
        let mean = self.sum / self.n;
        let cov = self.outer / self.n - mean * mean.transpose();
        let eig = SymmetricEigen::new(cov);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let normal: Vector3 = eig.eigenvectors.column(order[0]).into_owned();
        let centroid = self.centroid();
        let plane = Plane::from_point_normal(&centroid, &normal)?;
        let spread = |i: usize| eig.eigenvalues[order[i]].max(0.0).sqrt();
        Some(PlaneFit {
            plane,
            centroid,
            spread_m: [spread(0), spread(1), spread(2)],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn a_fitted_plane_recovers_a_planted_plane(
            nx in -1.0..1.0f64, ny in -1.0..1.0f64, nz in -1.0..1.0f64, d in -5.0..5.0f64,
        ) {
            let Some(n) = Vector3::new(nx, ny, nz).try_normalize(0.1) else { return Ok(()) };
            let a = if n.z.abs() < 0.9 { Vector3::z() } else { Vector3::x() };
            let u = n.cross(&a).normalize();
            let v = n.cross(&u);
            let mut m = Moments::new(Point3::new(1.0, 2.0, 3.0));
            for i in 0..20 {
                for j in 0..20 {
                    let p = n * d + u * (i as f64 * 0.05) + v * (j as f64 * 0.03);
                    m.add(&[p.x as f32, p.y as f32, p.z as f32]);
                }
            }
            let fit = m.fit().expect("400 points");
            prop_assert!(fit.plane.normal.dot(&n).abs() > 1.0 - 1e-6);
            prop_assert!((fit.plane.d * fit.plane.normal.dot(&n).signum() - d).abs() < 1e-4);
            prop_assert!(fit.spread_m[0] < 1e-4);
        }
    }

    #[test]
    fn merging_equals_adding() {
        let pts: Vec<[f32; 3]> = (0..50)
            .map(|i| [i as f32 * 0.1, (i * i % 7) as f32 * 0.2, (i % 3) as f32])
            .collect();
        let mut all = Moments::new(Point3::origin());
        pts.iter().for_each(|p| all.add(p));
        let mut a = Moments::new(Point3::new(5.0, 5.0, 5.0));
        let mut b = Moments::new(Point3::new(-1.0, 0.0, 2.0));
        pts[..20].iter().for_each(|p| a.add(p));
        pts[20..].iter().for_each(|p| b.add(p));
        a.merge(&b);
        assert_eq!(a.count(), 50);
        assert!((a.centroid() - all.centroid()).norm() < 1e-9);
        let (fa, fb) = (a.fit().expect("fit"), all.fit().expect("fit"));
        assert!(fa.plane.normal.dot(&fb.plane.normal).abs() > 1.0 - 1e-9);
        assert!((fa.spread_m[2] - fb.spread_m[2]).abs() < 1e-9);
    }
}

//! The up direction when no sensor pose gives it, estimated from the dominant planes:
//! indoors, large planes are either horizontal (floor, ceiling, tables) or vertical (walls,
//! cabinets), so up is the direction most of the plane area is parallel or perpendicular to.

use hybridmap_geometry::Vector3;
use nalgebra::{Matrix3, SymmetricEigen};

/// Planes counted as parallel or perpendicular to a candidate up within this angle.
const TOLERANCE_DEG: f64 = 5.0;
/// Directions explaining at least this share of the best one's plane area compete on
/// their nearness to the hint.
const NEAR_BEST: f64 = 0.8;
/// Largest planes whose normals (and their cross products) are tried as up.
const CANDIDATE_PLANES: usize = 10;

/// Estimates up from planes given as (unit normal, weight, e.g. area). `hint` breaks the
/// sign (up points to the side of `hint`) and, among directions that explain the planes
/// nearly equally well, the choice; `None` without planes.
pub fn estimate_up(planes: &[(Vector3, f64)], hint: &Vector3) -> Option<Vector3> {
    let mut order: Vec<usize> = (0..planes.len()).collect();
    order.sort_by(|&a, &b| planes[b].1.total_cmp(&planes[a].1).then(a.cmp(&b)));
    let top: Vec<Vector3> = order
        .iter()
        .take(CANDIDATE_PLANES)
        .map(|&i| planes[i].0)
        .collect();
    let mut candidates = top.clone();
    for i in 0..top.len() {
        for j in i + 1..top.len() {
            if let Some(c) = top[i].cross(&top[j]).try_normalize(0.2) {
                candidates.push(c);
            }
        }
    }
    let (cos_t, sin_t) = (
        TOLERANCE_DEG.to_radians().cos(),
        TOLERANCE_DEG.to_radians().sin(),
    );
    let score = |u: &Vector3| -> f64 {
        planes
            .iter()
            .filter(|(n, _)| {
                let c = n.dot(u).abs();
                c >= cos_t || c <= sin_t
            })
            .map(|(_, w)| w)
            .sum()
    };
    let scored: Vec<(f64, f64, Vector3)> = candidates
        .iter()
        .map(|u| (score(u), u.dot(hint).abs(), *u))
        .collect();
    let top = scored.iter().map(|s| s.0).fold(f64::NEG_INFINITY, f64::max);
    // In a box-shaped room every axis explains the planes about equally well: among the
    // directions that explain nearly as much as the best, the one nearest the hint.
    let best = scored
        .iter()
        .filter(|s| s.0 >= NEAR_BEST * top)
        .max_by(|a, b| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0)))?;
    let rough = best.2;

    // Least squares: perpendicular planes want n.u = 0, parallel ones |n.u| = 1.
    let mut m = Matrix3::zeros();
    for (n, w) in planes {
        let c = n.dot(&rough).abs();
        if c <= sin_t {
            m += n * n.transpose() * *w;
        } else if c >= cos_t {
            m -= n * n.transpose() * *w;
        }
    }
    let eig = SymmetricEigen::new(m);
    let k = (0..3)
        .min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]))
        .unwrap_or(0);
    let mut up: Vector3 = eig.eigenvectors.column(k).into_owned();
    if up.dot(&rough) < 0.0 {
        up = -up;
    }
    if up.dot(&rough) < cos_t {
        up = rough;
    }
    if up.dot(hint) < 0.0 {
        up = -up;
    }
    up.try_normalize(1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walls_alone_give_up_and_a_tilted_room_is_recovered() {
        let tilt = nalgebra::Rotation3::from_euler_angles(0.1, -0.05, 0.3);
        let up = tilt * Vector3::z();
        let planes: Vec<(Vector3, f64)> = vec![
            (tilt * Vector3::x(), 10.0),
            (tilt * Vector3::y(), 8.0),
            (tilt * -Vector3::x(), 9.0),
            (tilt * Vector3::new(1.0, 1.0, 0.5).normalize(), 1.0),
        ];
        let est = estimate_up(&planes, &Vector3::z()).expect("planes");
        assert!(est.dot(&up) > (0.2f64).to_radians().cos(), "{est:?}");
        let mut with_floor = planes.clone();
        with_floor.push((tilt * Vector3::z(), 20.0));
        let est = estimate_up(&with_floor, &-Vector3::z()).expect("planes");
        assert!(est.dot(&-up) > (0.2f64).to_radians().cos());
        assert!(estimate_up(&[], &Vector3::z()).is_none());
    }
}

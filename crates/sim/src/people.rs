//! People walking through the scene, as vertical cylinders: two legs, a torso, a head.

use hybridmap_geometry::{Point2, Point3, Vector2, Vector3};
use hybridmap_world::Person;

/// A vertical cylinder: center in plan, radius, bottom and top.
#[derive(Debug, Clone, Copy)]
struct Cylinder {
    center: Point2,
    radius_m: f64,
    z0: f64,
    z1: f64,
}

/// The cylinders of a person at time `t_s`, the legs side by side across the walking direction.
fn body(person: &Person, t_s: f64, floor_z_m: f64) -> [Cylinder; 4] {
    let p = person.position_at(t_s);
    let ahead = person.position_at(t_s + 0.2) - p;
    let heading = ahead.try_normalize(1e-9).unwrap_or_else(Vector2::x);
    let side = Vector2::new(-heading.y, heading.x) * 0.1;
    // The legs swing: alternately one is ahead of the other.
    let swing = heading * (0.15 * (t_s * person.speed_m_s * std::f64::consts::PI / 0.7).sin());
    let z = floor_z_m;
    [
        Cylinder {
            center: p + side + swing,
            radius_m: 0.07,
            z0: z,
            z1: z + 0.85,
        },
        Cylinder {
            center: p - side - swing,
            radius_m: 0.07,
            z0: z,
            z1: z + 0.85,
        },
        Cylinder {
            center: p,
            radius_m: 0.2,
            z0: z + 0.85,
            z1: z + 1.5,
        },
        Cylinder {
            center: p,
            radius_m: 0.11,
            z0: z + 1.5,
            z1: z + 1.75,
        },
    ]
}

/// Distance along the unit ray to the nearest person at time `t_s`, if closer than `max_m`.
pub fn cast(
    people: &[Person],
    t_s: f64,
    floor_z_m: f64,
    origin: &Point3,
    dir: &Vector3,
    max_m: f64,
) -> Option<f64> {
    let mut best: Option<f64> = None;
    for person in people {
        for c in body(person, t_s, floor_z_m) {
            let limit = best.unwrap_or(max_m);
            if let Some(t) = cast_cylinder(&c, origin, dir, limit) {
                best = Some(t);
            }
        }
    }
    best
}

/// The side wall of a vertical cylinder (caps are never seen from a scanner's height).
fn cast_cylinder(c: &Cylinder, o: &Point3, d: &Vector3, max_m: f64) -> Option<f64> {
    let (ox, oy) = (o.x - c.center.x, o.y - c.center.y);
    let a = d.x * d.x + d.y * d.y;
    if a < 1e-12 {
        return None;
    }
    let b = 2.0 * (ox * d.x + oy * d.y);
    let cc = ox * ox + oy * oy - c.radius_m * c.radius_m;
    let disc = b * b - 4.0 * a * cc;
    if disc < 0.0 || cc < 0.0 {
        return None; // missed, or the scanner is inside
    }
    let t = (-b - disc.sqrt()) / (2.0 * a);
    if t <= 0.0 || t >= max_m {
        return None;
    }
    let z = o.z + t * d.z;
    (c.z0..=c.z1).contains(&z).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scanner_sees_the_legs_low_and_the_torso_high() {
        let person = Person {
            path: vec![Point2::new(3.0, -1.0), Point2::new(3.0, 1.0)],
            speed_m_s: 1.0,
            phase_s: 1.0,
        };
        let low = cast(
            std::slice::from_ref(&person),
            0.0,
            0.0,
            &Point3::new(0.0, 0.0, 0.1),
            &Vector3::x(),
            30.0,
        );
        let high = cast(
            std::slice::from_ref(&person),
            0.0,
            0.0,
            &Point3::new(0.0, 0.0, 1.2),
            &Vector3::x(),
            30.0,
        );
        let over = cast(
            std::slice::from_ref(&person),
            0.0,
            0.0,
            &Point3::new(0.0, 0.0, 2.0),
            &Vector3::x(),
            30.0,
        );
        let t_high = high.expect("torso");
        assert!((t_high - 2.8).abs() < 0.05, "{t_high}");
        let t_low = low.expect("a leg");
        assert!(t_low > 2.7 && t_low < 3.2, "{t_low}");
        assert!(over.is_none());
    }
}

//! Scores against per-point truth: the plane detection metric of Hoover et al. (1996),
//! label accuracy, and the errors of the room rectangle.
//!
//! The truth planes are the world's surfaces, with the surfaces of one room that lie on one
//! plane and touch (three sideboards standing flush) taken as one, since no scan can tell
//! them apart. A found plane and a true plane are a correct detection when at least 80% of
//! each one's points belong to the other; only planes of at least `min_points` points count.

use hybridmap_geometry::{Point2, Polygon2, Segment2, Vector2};
pub use hybridmap_planes::normalize_yaw;
use hybridmap_planes::{PlaneBasis, PlaneLabel, RoomRectangle};
use hybridmap_world::{Surface, SurfaceLabel};
use serde::Serialize;
use std::collections::BTreeMap;

/// Surfaces that touch within this distance are one plane (when coplanar, in one room).
const TOUCH_M: f64 = 0.01;

/// The truth planes of a world.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthPlanes {
    /// For each surface id, its truth plane.
    pub of_surface: Vec<usize>,
    /// For each truth plane, its label.
    pub labels: Vec<SurfaceLabel>,
}

impl TruthPlanes {
    /// Groups the surfaces: coplanar ones of one room that touch become one plane.
    pub fn new(surfaces: &[Surface]) -> TruthPlanes {
        let n = surfaces.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for (i, a) in surfaces.iter().enumerate() {
            for (j, b) in surfaces.iter().enumerate().skip(i + 1) {
                if touching_coplanar(a, b) {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        let mut index = vec![usize::MAX; n];
        let mut labels = Vec::new();
        let mut of_surface = Vec::with_capacity(n);
        for i in 0..n {
            let r = root(&mut parent, i);
            if index[r] == usize::MAX {
                index[r] = labels.len();
                labels.push(surfaces[r].label);
            }
            of_surface.push(index[r]);
        }
        TruthPlanes { of_surface, labels }
    }

    /// The truth plane of each point, from its surface id (negative: none).
    pub fn of_points(&self, surface_ids: &[i32]) -> Vec<i32> {
        surface_ids
            .iter()
            .map(|&s| {
                usize::try_from(s)
                    .ok()
                    .and_then(|s| self.of_surface.get(s))
                    .map_or(-1, |&p| p as i32)
            })
            .collect()
    }
}

fn touching_coplanar(a: &Surface, b: &Surface) -> bool {
    if a.room != b.room || a.plane.normal.dot(&b.plane.normal) < 1.0 - 1e-6 {
        return false;
    }
    if (a.plane.d - b.plane.d).abs() > 1e-3 {
        return false;
    }
    let basis = PlaneBasis::new(a.plane);
    let poly = |s: &Surface| Polygon2::new(s.polygon.iter().map(|p| basis.coords_of(p)).collect());
    let (pa, pb) = (poly(a), poly(b));
    let near = |p: &Polygon2, q: &Polygon2| {
        p.vertices
            .iter()
            .any(|v| q.contains(v) || q.boundary_distance(v) <= TOUCH_M)
    };
    near(&pa, &pb) || near(&pb, &pa)
}

/// The plane detection scores.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Detection {
    /// Found planes of at least `min_points` points.
    pub found: usize,
    /// True planes of at least `min_points` points.
    pub truth: usize,
    /// Correct detections.
    pub correct: usize,
    /// `correct / found`.
    pub precision: f64,
    /// `correct / truth`.
    pub recall: f64,
}

/// The sizes of found and true planes and of their overlaps, from one label per point each
/// (negative: none).
struct Overlaps {
    found_size: BTreeMap<i32, usize>,
    truth_size: BTreeMap<i32, usize>,
    both: BTreeMap<(i32, i32), usize>,
}

impl Overlaps {
    fn of(found: &[i32], truth: &[i32]) -> Overlaps {
        let mut o = Overlaps {
            found_size: BTreeMap::new(),
            truth_size: BTreeMap::new(),
            both: BTreeMap::new(),
        };
        for (&f, &t) in found.iter().zip(truth) {
            if f >= 0 {
                *o.found_size.entry(f).or_default() += 1;
            }
            if t >= 0 {
                *o.truth_size.entry(t).or_default() += 1;
            }
            if f >= 0 && t >= 0 {
                *o.both.entry((f, t)).or_default() += 1;
            }
        }
        o
    }
}

/// Scores found planes against true planes, one label per point each (negative: none).
pub fn detection(found: &[i32], truth: &[i32], min_points: usize, overlap: f64) -> Detection {
    let Overlaps {
        found_size,
        truth_size,
        both,
    } = Overlaps::of(found, truth);
    let big = |m: &BTreeMap<i32, usize>, k: i32| m.get(&k).is_some_and(|&n| n >= min_points);
    let correct = both
        .iter()
        .filter(|&(&(f, t), &n)| {
            big(&found_size, f)
                && big(&truth_size, t)
                && n as f64 >= overlap * found_size[&f] as f64
                && n as f64 >= overlap * truth_size[&t] as f64
        })
        .count();
    let found_n = found_size.values().filter(|&&n| n >= min_points).count();
    let truth_n = truth_size.values().filter(|&&n| n >= min_points).count();
    let ratio = |a: usize, b: usize| if b == 0 { 1.0 } else { a as f64 / b as f64 };
    Detection {
        found: found_n,
        truth: truth_n,
        correct,
        precision: ratio(correct, found_n),
        recall: ratio(correct, truth_n),
    }
}

/// A counted plane that is not part of a correct detection, and the plane of the other set
/// it overlaps most.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mismatch {
    /// Its id (a found plane's id, or a truth plane's index).
    pub id: i32,
    /// Its points.
    pub points: usize,
    /// The plane of the other set sharing most of its points (-1: none).
    pub best: i32,
    /// The share of its points on `best`.
    pub share_of_self: f64,
    /// The share of `best`'s points on it.
    pub share_of_best: f64,
}

/// The counted truth planes missed and the counted found planes that match none, each with
/// its best partner: what keeps recall and precision below 1.
pub fn mismatches(
    found: &[i32],
    truth: &[i32],
    min_points: usize,
    overlap: f64,
) -> (Vec<Mismatch>, Vec<Mismatch>) {
    let Overlaps {
        found_size,
        truth_size,
        both,
    } = Overlaps::of(found, truth);
    let big = |sizes: &BTreeMap<i32, usize>, k: i32| sizes[&k] >= min_points;
    // Per plane of each side: whether it is part of a correct detection, and its best
    // partner (the first of those sharing the most points, in key order).
    let mut found_best: BTreeMap<i32, (bool, i32, usize)> = BTreeMap::new();
    let mut truth_best: BTreeMap<i32, (bool, i32, usize)> = BTreeMap::new();
    for (&(f, t), &n) in &both {
        let correct = big(&found_size, f)
            && big(&truth_size, t)
            && n as f64 >= overlap * found_size[&f] as f64
            && n as f64 >= overlap * truth_size[&t] as f64;
        for (best, me, other) in [(&mut found_best, f, t), (&mut truth_best, t, f)] {
            let e = best.entry(me).or_insert((false, -1, 0));
            e.0 |= correct;
            if n > e.2 {
                (e.1, e.2) = (other, n);
            }
        }
    }
    let side = |sizes: &BTreeMap<i32, usize>,
                others: &BTreeMap<i32, usize>,
                best: &BTreeMap<i32, (bool, i32, usize)>| {
        sizes
            .iter()
            .filter(|&(_, &n)| n >= min_points)
            .filter_map(|(&id, &n)| {
                let (correct, partner, shared) = best.get(&id).copied().unwrap_or((false, -1, 0));
                (!correct).then(|| Mismatch {
                    id,
                    points: n,
                    best: partner,
                    share_of_self: shared as f64 / n as f64,
                    share_of_best: others
                        .get(&partner)
                        .map_or(0.0, |&m| shared as f64 / m as f64),
                })
            })
            .collect::<Vec<_>>()
    };
    (
        side(&truth_size, &found_size, &truth_best),
        side(&found_size, &truth_size, &found_best),
    )
}

/// Points of one true class and how many carry the right label.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ClassScore {
    /// Points whose truth is this class.
    pub points: usize,
    /// Of them, those labelled right.
    pub right: usize,
}

/// Label accuracy on the points of floors, ceilings, walls and tables.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LabelAccuracy {
    /// Floor points.
    pub floor: ClassScore,
    /// Ceiling points.
    pub ceiling: ClassScore,
    /// Wall points: right when labelled wall or wall candidate.
    pub wall: ClassScore,
    /// Wall points labelled wall (not candidate).
    pub wall_strict: ClassScore,
    /// Table points.
    pub table: ClassScore,
}

impl LabelAccuracy {
    /// Scores per-point labels (`None`: on no plane) against per-point truth labels.
    pub fn new(found: &[Option<PlaneLabel>], truth: &[Option<SurfaceLabel>]) -> Self {
        let mut acc = LabelAccuracy::default();
        for (f, t) in found.iter().zip(truth) {
            let (score, right) = match t {
                Some(SurfaceLabel::Floor) => (&mut acc.floor, *f == Some(PlaneLabel::Floor)),
                Some(SurfaceLabel::Ceiling) => (&mut acc.ceiling, *f == Some(PlaneLabel::Ceiling)),
                Some(SurfaceLabel::Table) => (&mut acc.table, *f == Some(PlaneLabel::Table)),
                Some(SurfaceLabel::Wall) => {
                    acc.wall_strict.points += 1;
                    acc.wall_strict.right += usize::from(*f == Some(PlaneLabel::Wall));
                    let right = matches!(f, Some(PlaneLabel::Wall | PlaneLabel::WallCandidate));
                    (&mut acc.wall, right)
                }
                _ => continue,
            };
            score.points += 1;
            score.right += usize::from(right);
        }
        acc
    }

    /// The fraction of all floor, ceiling, wall and table points labelled right.
    pub fn overall(&self) -> f64 {
        let classes = [self.floor, self.ceiling, self.wall, self.table];
        let points: usize = classes.iter().map(|c| c.points).sum();
        let right: usize = classes.iter().map(|c| c.right).sum();
        if points == 0 {
            1.0
        } else {
            right as f64 / points as f64
        }
    }
}

/// The free rectangle of a rectangular room: between the faces of its walls. `walls` are
/// the wall surfaces facing the room; the orientation comes from the room's outline.
pub fn true_room_rectangle(outline: &Polygon2, walls: &[&Surface]) -> Option<RoomRectangle> {
    let n = outline.vertices.len();
    let longest = (0..n)
        .map(|i| Segment2::new(outline.vertices[i], outline.vertices[(i + 1) % n]))
        .max_by(|a, b| a.length().total_cmp(&b.length()))?;
    let yaw = normalize_yaw(longest.direction().y.atan2(longest.direction().x));
    let axis = [
        Vector2::new(yaw.cos(), yaw.sin()),
        Vector2::new(-yaw.sin(), yaw.cos()),
    ];
    let c = outline.centroid();
    // Per axis and side: area-weighted offset of the faces whose normal points inwards.
    let mut sums = [[(0.0f64, 0.0f64); 2]; 2];
    for w in walls {
        let n2 = Vector2::new(w.plane.normal.x, w.plane.normal.y);
        let Some(p) = w.polygon.first() else { continue };
        for (k, a) in axis.iter().enumerate() {
            let along = n2.dot(a);
            if along.abs() < 0.99 {
                continue;
            }
            // A face with its normal along -a bounds the room on the +a side.
            let side = usize::from(along < 0.0);
            let offset = (Point2::new(p.x, p.y) - c).dot(a);
            sums[k][side].0 += w.area_m2;
            sums[k][side].1 += w.area_m2 * offset;
        }
    }
    let mut bounds = [[0.0; 2]; 2];
    for k in 0..2 {
        for side in 0..2 {
            let (w, wo) = sums[k][side];
            if w <= 0.0 {
                return None;
            }
            bounds[k][side] = wo / w;
        }
    }
    let mid = c
        + axis[0] * ((bounds[0][0] + bounds[0][1]) / 2.0)
        + axis[1] * ((bounds[1][0] + bounds[1][1]) / 2.0);
    Some(RoomRectangle {
        center: [mid.x, mid.y],
        yaw,
        width: bounds[0][1] - bounds[0][0],
        depth: bounds[1][1] - bounds[1][0],
    })
}

/// How far a found rectangle is from the true one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RectangleErrors {
    /// Distance of the centers, metres.
    pub center_m: f64,
    /// Difference of the widths (the sides matched modulo 90 degrees), metres.
    pub width_m: f64,
    /// Difference of the depths, metres.
    pub depth_m: f64,
    /// Difference of the orientations modulo 90 degrees, degrees.
    pub yaw_deg: f64,
}

/// Compares two rectangles; the sides are matched by orientation.
pub fn rectangle_errors(found: &RoomRectangle, truth: &RoomRectangle) -> RectangleErrors {
    let raw = found.yaw - truth.yaw;
    let d = normalize_yaw(raw);
    let quarter_turns = ((raw - d) / std::f64::consts::FRAC_PI_2).round() as i64;
    let (w, dep) = if quarter_turns % 2 == 0 {
        (found.width, found.depth)
    } else {
        (found.depth, found.width)
    };
    RectangleErrors {
        center_m: ((found.center[0] - truth.center[0]).powi(2)
            + (found.center[1] - truth.center[1]).powi(2))
        .sqrt(),
        width_m: (w - truth.width).abs(),
        depth_m: (dep - truth.depth).abs(),
        yaw_deg: d.abs().to_degrees(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hoover_needs_80_percent_both_ways() {
        // Truth: planes 0 (500 points), 1 (500), 2 (100, too small to count).
        let truth: Vec<i32> = (0..1100)
            .map(|i| {
                if i < 500 {
                    0
                } else if i < 1000 {
                    1
                } else {
                    2
                }
            })
            .collect();
        // Found: 0 matches truth 0 with 450 of its points; found 1 swallows truth 1 and 2.
        let mut found: Vec<i32> = truth.iter().map(|&t| if t == 0 { 0 } else { 1 }).collect();
        for f in found.iter_mut().take(50) {
            *f = -1;
        }
        let d = detection(&found, &truth, 400, 0.8);
        assert_eq!((d.found, d.truth, d.correct), (2, 2, 2));
        // Found 1 taking 200 more points of truth 0: no longer 80% of itself is truth 1.
        for f in found.iter_mut().skip(50).take(400) {
            *f = 1;
        }
        let d = detection(&found, &truth, 400, 0.8);
        assert_eq!(d.correct, 0);
        assert!((d.recall - 0.0).abs() < 1e-12);
    }

    #[test]
    fn mismatches_name_the_best_partner() {
        // Truth 0 (500 points) found whole as 0; truth 1 (500) split 300 / 200 into found 1
        // and 2 (below the size that counts: 200 < 250).
        let truth: Vec<i32> = (0..1000).map(|i| if i < 500 { 0 } else { 1 }).collect();
        let found: Vec<i32> = (0..1000)
            .map(|i| match i {
                0..500 => 0,
                500..800 => 1,
                _ => 2,
            })
            .collect();
        let (missed, spurious) = mismatches(&found, &truth, 250, 0.8);
        assert_eq!(missed.len(), 1);
        let m = missed[0];
        assert_eq!((m.id, m.points, m.best), (1, 500, 1));
        assert!((m.share_of_self - 0.6).abs() < 1e-12 && (m.share_of_best - 1.0).abs() < 1e-12);
        assert_eq!(spurious.len(), 1);
        assert_eq!((spurious[0].id, spurious[0].best), (1, 1));
    }

    #[test]
    fn rectangles_compare_modulo_a_right_angle() {
        let a = RoomRectangle {
            center: [1.0, 2.0],
            yaw: 0.4,
            width: 5.0,
            depth: 3.0,
        };
        let b = RoomRectangle {
            center: [1.03, 2.04],
            yaw: 0.4 - std::f64::consts::FRAC_PI_2 + 0.01,
            width: 3.02,
            depth: 4.97,
        };
        let e = rectangle_errors(&b, &a);
        assert!((e.center_m - 0.05).abs() < 1e-9);
        assert!((e.width_m - 0.03).abs() < 1e-9 && (e.depth_m - 0.02).abs() < 1e-9);
        assert!((e.yaw_deg - 0.01f64.to_degrees()).abs() < 1e-9);
    }
}

//! Openings: door-wide gaps between collinear walls, and from a stub to the end of a wall
//! running across (a cubicle's front).

use hybridmap_geometry::{Point2, Segment2, Vector2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Settings of [`openings`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OpeningConfig {
    /// Narrowest gap reported as an opening, metres.
    pub min_width_m: f64,
    /// Widest gap reported as an opening, metres.
    pub max_width_m: f64,
    /// Most angle between the two walls of an opening, radians.
    pub max_angle_rad: f64,
    /// Most distance of the second wall's facing end from the first wall's line, metres.
    pub max_lateral_m: f64,
}

impl Default for OpeningConfig {
    fn default() -> Self {
        OpeningConfig {
            min_width_m: 0.7,
            max_width_m: 2.0,
            max_angle_rad: 5f64.to_radians(),
            max_lateral_m: 0.1,
        }
    }
}

/// An opening: a door-wide gap between two collinear walls.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    /// Across the gap, from the facing end of `walls[0]` to the facing end of `walls[1]`.
    pub segment: Segment2,
    /// Width of the gap (the length of `segment`), metres.
    pub width_m: f64,
    /// Indices of the two walls in the slice given to [`openings`], the smaller first.
    pub walls: [usize; 2],
}

/// Whether a wall other than `ends` (the two it joins) crosses the gap `segment`, shrunk a
/// little so that walls meeting its ends do not count.
fn crossed_by_another(segment: &Segment2, walls: &[Segment2], ends: [usize; 2]) -> bool {
    let margin = (0.05 * segment.length()).min(0.05);
    let u = segment.direction();
    let inner = Segment2::new(segment.a + u * margin, segment.b - u * margin);
    walls
        .iter()
        .enumerate()
        .any(|(k, w)| !ends.contains(&k) && segments_cross(&inner, w))
}

/// Whether the two segments cross at a point inside both.
fn segments_cross(p: &Segment2, q: &Segment2) -> bool {
    let side = |o: &Point2, a: &Point2, b: &Point2| (a - o).perp(&(b - o));
    side(&q.a, &q.b, &p.a) * side(&q.a, &q.b, &p.b) < 0.0
        && side(&p.a, &p.b, &q.a) * side(&p.a, &p.b, &q.b) < 0.0
}

/// Openings from a stub to the end of a wall running across: at each end of each wall no
/// longer than `max_stub_m`, the nearest end of a wall at least 45 degrees to it that lies
/// on its line beyond the end (within `max_lateral_m`), between `min_width_m` and
/// `max_width_m` away, with no wall crossing the gap. This is the front of a cubicle: the
/// stub beside its entrance and the end of the partition to the next one. A long wall's end
/// does not count: across a corridor, a partition's end often lines up with a door jamb.
pub fn corner_openings(
    walls: &[Segment2],
    max_stub_m: f64,
    config: &OpeningConfig,
) -> Vec<Opening> {
    let cos_across = 45f64.to_radians().cos();
    gaps_at_wall_ends(walls, |i, forward, measured| {
        let (wall, (length, d)) = (&walls[i], measured[i]);
        if length < 1e-9 || length > max_stub_m {
            return None;
        }
        let normal = Vector2::new(-d.y, d.x);
        let (end, out) = if forward { (wall.b, d) } else { (wall.a, -d) };
        let mut nearest: Option<(f64, usize, Point2)> = None;
        for (j, (other, &(other_length, other_d))) in walls.iter().zip(measured).enumerate() {
            if j == i || other_length < 1e-9 || d.dot(&other_d).abs() > cos_across {
                continue;
            }
            for p in [other.a, other.b] {
                let v = p - end;
                let along = v.dot(&out);
                if along < config.min_width_m
                    || along > config.max_width_m
                    || v.dot(&normal).abs() > config.max_lateral_m
                {
                    continue;
                }
                if nearest.is_none_or(|(u, _, _)| along < u) {
                    nearest = Some((along, j, p));
                }
            }
        }
        let (width, j, near) = nearest?;
        Some(gap_between(walls, i, j, Segment2::new(end, near), width))
    })
}

/// The gaps `gap` finds at each end of each wall (`i`, `forward` for its end `b`, with the
/// walls' lengths and unit directions), searched on their own in parallel, then taken in
/// the order of the ends: those no other wall crosses, the first of each pair of walls.
fn gaps_at_wall_ends(
    walls: &[Segment2],
    gap: impl Fn(usize, bool, &[(f64, Vector2)]) -> Option<(Opening, bool)> + Sync,
) -> Vec<Opening> {
    let measured: Vec<(f64, Vector2)> = walls.iter().map(|w| (w.length(), w.direction())).collect();
    let gaps: Vec<Option<(Opening, bool)>> = (0..2 * walls.len())
        .into_par_iter()
        .map(|end| gap(end / 2, end % 2 == 0, &measured))
        .collect();
    uncrossed_first_per_pair(gaps)
}

/// The gap `segment` (`width_m` wide) between walls `i` and `j` as an opening, and whether
/// another wall crosses it.
fn gap_between(
    walls: &[Segment2],
    i: usize,
    j: usize,
    segment: Segment2,
    width_m: f64,
) -> (Opening, bool) {
    let opening = Opening {
        segment,
        width_m,
        walls: [i.min(j), i.max(j)],
    };
    (opening, crossed_by_another(&segment, walls, [i, j]))
}

/// Of the gaps, in order, those no other wall crosses, the first of each pair of walls.
fn uncrossed_first_per_pair(gaps: Vec<Option<(Opening, bool)>>) -> Vec<Opening> {
    let mut found: Vec<Opening> = Vec::new();
    for (opening, crossed) in gaps.into_iter().flatten() {
        if crossed || found.iter().any(|o| o.walls == opening.walls) {
            continue;
        }
        found.push(opening);
    }
    found
}

/// Door-wide gaps between collinear walls (for example `walls(..)` mapped to their segments).
///
/// At each end of each wall, the nearest wall beyond it that runs within `max_angle_rad` of
/// it, with its facing end within `max_lateral_m` of its line, closes the gap; the gap is an
/// opening when it is between `min_width_m` and `max_width_m` wide, when no such wall
/// overlaps the end, and when no other wall crosses it. A gap found from both of its walls is
/// reported once, and of openings on top of each other (the two faces of a thick wall: parallel,
/// midpoints closer than half the narrower width) only the narrowest is kept. In a single scan
/// a gap may also be a wall's shadow behind an obstacle: this function cannot tell.
pub fn openings(walls: &[Segment2], config: &OpeningConfig) -> Vec<Opening> {
    let cos_max = config.max_angle_rad.cos();
    let candidates = gaps_at_wall_ends(walls, |i, forward, measured| {
        let (wall, (length, d)) = (&walls[i], measured[i]);
        if length < 1e-9 {
            return None;
        }
        let normal = Vector2::new(-d.y, d.x);
        let end = if forward { wall.b } else { wall.a };
        // Distance beyond this end along the wall's line.
        let beyond = |p: &Point2| {
            let s = (p - wall.a).dot(&d);
            if forward { s - length } else { -s }
        };
        let mut nearest: Option<(f64, usize, Point2)> = None;
        for (j, (other, &(other_length, other_d))) in walls.iter().zip(measured).enumerate() {
            if j == i || other_length < 1e-9 || d.dot(&other_d).abs() < cos_max {
                continue;
            }
            let (ua, ub) = (beyond(&other.a), beyond(&other.b));
            let (near, near_u, far_u) = if ua <= ub {
                (other.a, ua, ub)
            } else {
                (other.b, ub, ua)
            };
            if far_u <= 0.0 || (near - wall.a).dot(&normal).abs() > config.max_lateral_m {
                continue;
            }
            if near_u <= 0.0 {
                // Another wall overlaps this end.
                return None;
            }
            if nearest.is_none_or(|(u, _, _)| near_u < u) {
                nearest = Some((near_u, j, near));
            }
        }
        let (_, j, near) = nearest?;
        let width = (near - end).norm();
        if width < config.min_width_m || width > config.max_width_m {
            return None;
        }
        let segment = if i < j {
            Segment2::new(end, near)
        } else {
            Segment2::new(near, end)
        };
        Some(gap_between(walls, i, j, segment, width))
    });
    // Of openings on top of each other, keep the narrowest, in the order found.
    let mut by_width: Vec<usize> = (0..candidates.len()).collect();
    by_width.sort_by(|&a, &b| candidates[a].width_m.total_cmp(&candidates[b].width_m));
    let mut kept: Vec<usize> = Vec::new();
    for a in by_width {
        let o = &candidates[a];
        let duplicate = kept.iter().any(|&b| {
            let k = &candidates[b];
            o.segment.direction().dot(&k.segment.direction()).abs() >= cos_max
                && (o.segment.midpoint() - k.segment.midpoint()).norm()
                    < 0.5 * o.width_m.min(k.width_m)
        });
        if !duplicate {
            kept.push(a);
        }
    }
    kept.sort_unstable();
    kept.into_iter().map(|a| candidates[a]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lines::test_support::*;
    use crate::lines::{ScanLineConfig, split_and_merge, walls};

    #[test]
    fn door_in_a_scanned_wall_is_one_opening() {
        // The top wall has a 0.9 m door from x = 0.5 to 1.4; behind it, far away, another wall.
        let mut room = rectangle(-2.0, -1.5, 4.0, 2.5);
        room[2] = seg(4.0, 2.5, 1.4, 2.5);
        room.push(seg(0.5, 2.5, -2.0, 2.5));
        room.push(seg(-10.0, 6.0, 10.0, 6.0));
        let start = (-1.5f64).atan2(-2.0) + 1e-4;
        for seed in 0..5 {
            let points = scan(&room, 1440, start, 0.01, seed);
            let lines = split_and_merge(&points, &ScanLineConfig::default());
            let long = walls(&lines, 1.0);
            // Four walls (the top one in two pieces) and the far wall seen through the door.
            assert_eq!(long.len(), 6, "seed {seed}: {long:#?}");
            let segments: Vec<Segment2> = long.iter().map(|l| l.segment).collect();
            let found = openings(&segments, &OpeningConfig::default());
            assert_eq!(found.len(), 1, "seed {seed}: {found:#?}");
            let door = found[0];
            assert!((door.width_m - 0.9).abs() < 0.05, "width {}", door.width_m);
            assert!((door.segment.length() - door.width_m).abs() < 1e-12);
            assert!(
                (door.segment.midpoint() - p(0.95, 2.5)).norm() < 0.04,
                "{door:?}"
            );
        }
    }
    #[test]
    fn openings_take_the_nearest_collinear_wall_only() {
        let config = OpeningConfig::default();
        let a = seg(0.0, 0.0, 2.0, 0.0);
        let b = seg(2.9, 0.02, 4.0, 0.03); // 0.9 m gap from a
        let c = seg(7.0, 0.0, 5.2, 0.0); // 1.2 m gap from b, reversed
        let far = seg(9.5, 0.0, 12.0, 0.0); // 2.5 m gap from c: too wide
        let found = openings(&[a, b, c, far], &config);
        assert_eq!(found.len(), 2, "{found:#?}");
        assert_eq!(found[0].walls, [0, 1]);
        assert!((found[0].width_m - (0.9f64.powi(2) + 0.02f64.powi(2)).sqrt()).abs() < 1e-12);
        assert!(matches(&found[0].segment, &seg(2.0, 0.0, 2.9, 0.02), 1e-12));
        assert_eq!(found[1].walls, [1, 2]);
        assert!((found[1].width_m - 1.2).abs() < 0.01);
        // A wall overlapping an end closes it; a wall across the gap closes it.
        let over = seg(1.5, 0.05, 2.5, 0.05);
        assert!(
            openings(&[a, b, over], &config)
                .iter()
                .all(|o| o.walls != [0, 1])
        );
        let across = seg(2.4, -1.0, 2.45, 1.0);
        assert!(openings(&[a, b, across], &config).is_empty());
        // Not collinear: offset, or at an angle.
        assert!(openings(&[a, seg(2.9, 0.3, 4.0, 0.3)], &config).is_empty());
        assert!(openings(&[a, seg(2.9, 0.0, 4.0, 0.2)], &config).is_empty());
        // Two faces of a thick wall: one opening.
        let faces = [a, b, seg(0.0, 0.2, 2.0, 0.2), seg(2.9, 0.2, 4.0, 0.2)];
        assert_eq!(openings(&faces, &config).len(), 1);
    }

    #[test]
    fn a_cubicle_front_runs_from_its_stub_to_the_partition_end() {
        let config = OpeningConfig::default();
        // A stub 0.6 m long along y = 3, then a partition ending 1.5 m beyond it, running
        // from the front line back to y = 0.
        let stub = seg(0.0, 3.0, 0.6, 3.0);
        let partition = seg(2.1, 3.02, 2.1, 0.0);
        let found = corner_openings(&[stub, partition], 1.2, &config);
        assert_eq!(found.len(), 1, "{found:#?}");
        assert!((found[0].width_m - 1.5).abs() < 0.01);
        // A long wall's end does not count (a corridor wall's end across from a jamb).
        let long = seg(-3.0, 3.0, 0.6, 3.0);
        assert!(corner_openings(&[long, partition], 1.2, &config).is_empty());
        // Off the stub's line, too far, or closed by a wall across: none.
        assert!(corner_openings(&[stub, seg(2.1, 3.4, 2.1, 6.0)], 1.2, &config).is_empty());
        assert!(corner_openings(&[stub, seg(3.0, 3.0, 3.0, 0.0)], 1.2, &config).is_empty());
        let across = seg(1.3, 2.0, 1.3, 4.0);
        assert!(
            corner_openings(&[stub, partition, across], 1.2, &config)
                .iter()
                .all(|o| o.walls != [0, 1])
        );
    }
}

//! Doors (step 6 of the room segmentation): the saddles between two rooms, across to the
//! nearest blocked cells on both sides, one per passage; and the closed openings between two
//! rooms.

use super::closed_openings::{Barrier, WIDTH_SLACK_CELLS};
use super::merging::DisjointSets;
use super::watershed::Saddle;
use super::{DoorPassage, SegmentationConfig};
use crate::free_space::FreeSpace;
use hybridmap_geometry::{Point2, Segment2};

/// The doors at closed openings: each barrier with a different room on either side that
/// is not already a door between them.
pub(super) fn barrier_doors(
    space: &FreeSpace,
    barriers: &[Barrier],
    labels: &[u32],
    existing: &[DoorPassage],
    config: &SegmentationConfig,
) -> Vec<DoorPassage> {
    let res = space.resolution_m;
    let mut doors: Vec<DoorPassage> = Vec::new();
    for b in barriers {
        let mid = b.segment.midpoint();
        let along = b.segment.direction();
        let normal = hybridmap_geometry::Vector2::new(-along.y, along.x);
        let label_at = |p: Point2| space.world_to_cell(p).map_or(0, |i| labels[i]);
        let (la, lb) = (
            label_at(mid + normal * (2.0 * res)),
            label_at(mid - normal * (2.0 * res)),
        );
        if la == 0 || lb == 0 || la == lb {
            continue;
        }
        let rooms = [la.min(lb), la.max(lb)];
        let separate = config.door_max_width_m.max(b.width_m);
        let duplicate = existing
            .iter()
            .chain(doors.iter())
            .any(|d| d.rooms == rooms && (d.segment.midpoint() - mid).norm() < separate);
        let Some(cell) = space.world_to_cell(mid) else {
            continue;
        };
        if !duplicate {
            doors.push(DoorPassage {
                rooms,
                cell,
                segment: b.segment,
                width_m: b.width_m,
            });
        }
    }
    doors
}

/// The doors: saddles between two different rooms that are passable and narrow enough,
/// one per passage (saddles of one pair of rooms closer than a door width apart are one
/// passage; the widest stands for it).
pub(super) fn find_doors(
    space: &FreeSpace,
    level: &[u32],
    saddles: &[Saddle],
    sets: &mut DisjointSets,
    id_of_root: &[u32],
    config: &SegmentationConfig,
) -> Vec<DoorPassage> {
    let res = space.resolution_m;
    let mut doors: Vec<DoorPassage> = Vec::new();
    for s in saddles {
        let room = |sets: &mut DisjointSets, b: u32| {
            id_of_root
                .get(sets.find(b) as usize)
                .copied()
                .filter(|&id| id != 0)
        };
        let (Some(ia), Some(ib)) = (room(sets, s.a), room(sets, s.b)) else {
            continue;
        };
        if ia == ib {
            continue;
        }
        let Some((segment, width_m)) = passage_across(space, level, s.cell) else {
            continue;
        };
        if width_m < config.door_min_width_m
            || width_m > config.door_max_width_m + WIDTH_SLACK_CELLS * res
        {
            continue;
        }
        let rooms = [ia.min(ib), ia.max(ib)];
        let center = space.cell_center(s.cell);
        let separate = config.door_max_width_m.max(width_m);
        let duplicate = doors
            .iter()
            .any(|d| d.rooms == rooms && (space.cell_center(d.cell) - center).norm() < separate);
        if !duplicate {
            doors.push(DoorPassage {
                rooms,
                cell: s.cell,
                segment,
                width_m,
            });
        }
    }
    doors
}

/// The segment across the passage through free cell `cell`: from the nearest blocked cell
/// to the nearest blocked cell on the opposite side, with the passage's free width.
fn passage_across(space: &FreeSpace, level: &[u32], cell: usize) -> Option<(Segment2, f64)> {
    let (w, h) = (space.width as i64, space.height as i64);
    let (c, r) = ((cell % space.width) as i64, (cell / space.width) as i64);
    let radius = (f64::from(level[cell]).sqrt().ceil() as i64 + 2).min(w.max(h));
    let blocked_within = |reach: i64| {
        let mut found = Vec::new();
        for rr in (r - reach).max(0)..=(r + reach).min(h - 1) {
            for cc in (c - reach).max(0)..=(c + reach).min(w - 1) {
                if !space.free[(rr * w + cc) as usize] {
                    found.push((cc - c, rr - r));
                }
            }
        }
        found
    };
    let near = blocked_within(radius);
    let &(ax, ay) = near
        .iter()
        .min_by_key(|&&(dx, dy)| (dx * dx + dy * dy, dy, dx))?;
    let far = blocked_within(2 * radius + 1);
    let &(bx, by) = far
        .iter()
        .filter(|&&(dx, dy)| dx * ax + dy * ay < 0)
        .min_by_key(|&&(dx, dy)| (dx * dx + dy * dy, dy, dx))?;
    let to_world = |dx: i64, dy: i64| -> Point2 {
        space.grid_point_to_world((c + dx) as f64 + 0.5, (r + dy) as f64 + 0.5)
    };
    let segment = Segment2::new(to_world(ax, ay), to_world(bx, by));
    let width_m = (segment.length() - space.resolution_m).max(0.0);
    Some((segment, width_m))
}

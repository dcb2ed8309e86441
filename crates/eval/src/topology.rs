//! Topological maps against the truth: rooms matched one to one by the IoU of the found
//! room's rectangle (the paper's room model) with the true room's outline, and doors matched
//! by their centers between the matched rooms.

use hybridmap_geometry::{Point2, Polygon2};
use serde::Serialize;

/// A room of the truth.
#[derive(Debug, Clone)]
pub struct TrueRoom {
    /// Its id in the truth.
    pub id: u32,
    /// Its name, for reports.
    pub name: String,
    /// Its outline, map frame.
    pub polygon: Polygon2,
}

/// A door of the truth, between two true rooms.
#[derive(Debug, Clone)]
pub struct TrueDoor {
    /// Its id in the truth.
    pub id: u32,
    /// The middle of the doorway, map frame.
    pub center: Point2,
    /// The true rooms it joins.
    pub rooms: [u32; 2],
}

/// A room of the map under test.
#[derive(Debug, Clone)]
pub struct FoundRoom {
    /// Its id in the map.
    pub id: u32,
    /// Its model, map frame: the fitted rectangle, or the outline of a room that is not a
    /// rectangle (an L-shaped corridor).
    pub rectangle: Polygon2,
}

/// A door of the map under test.
#[derive(Debug, Clone)]
pub struct FoundDoor {
    /// The middle of the doorway, map frame.
    pub center: Point2,
    /// The found rooms it joins.
    pub rooms: [u32; 2],
}

/// How one true room was found.
#[derive(Debug, Clone, Serialize)]
pub struct RoomMatch {
    /// The true room's id.
    pub truth_id: u32,
    /// The true room's name.
    pub name: String,
    /// The found room matched to it, if any.
    pub found_id: Option<u32>,
    /// IoU of the matched room's rectangle with the true outline (0 when unmatched).
    pub iou: f64,
}

/// How one true door was found.
#[derive(Debug, Clone, Serialize)]
pub struct DoorMatch {
    /// The true door's id.
    pub truth_id: u32,
    /// Whether a found door joins the rooms matched to its two rooms near its center.
    pub found: bool,
    /// Distance from the true center to the matched door's, metres (`None` when not found).
    pub center_error_m: Option<f64>,
}

/// Scores of a topological map.
#[derive(Debug, Clone, Serialize)]
pub struct TopologyScores {
    /// Per true room.
    pub rooms: Vec<RoomMatch>,
    /// Per true door.
    pub doors: Vec<DoorMatch>,
    /// True rooms matched.
    pub rooms_found: usize,
    /// Found rooms matched to no true room.
    pub extra_rooms: usize,
    /// True doors found.
    pub doors_found: usize,
    /// Found doors matched to no true door.
    pub extra_doors: usize,
    /// F1 of the doors: the harmonic mean of the share of true doors found and the share
    /// of found doors that are true (1 when there are none of either).
    pub door_f1: f64,
    /// Mean rectangle IoU over the true rooms (unmatched ones count 0).
    pub mean_iou: f64,
    /// Smallest rectangle IoU over the true rooms.
    pub min_iou: f64,
}

/// Matches `found` rooms to `truth` rooms one to one, largest IoU first, pairs under
/// `min_iou` left apart; then each true door to a found door between the matched rooms
/// whose center lies within `door_tolerance_m` of the true one (nearest first).
pub fn score_topology(
    truth: &[TrueRoom],
    true_doors: &[TrueDoor],
    found: &[FoundRoom],
    found_doors: &[FoundDoor],
    min_iou: f64,
    door_tolerance_m: f64,
) -> TopologyScores {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (t, tr) in truth.iter().enumerate() {
        for (f, fr) in found.iter().enumerate() {
            let iou = polygon_iou(&tr.polygon, &fr.rectangle);
            if iou >= min_iou && iou > 0.0 {
                pairs.push((iou, t, f));
            }
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut match_of_truth: Vec<Option<(usize, f64)>> = vec![None; truth.len()];
    let mut found_used = vec![false; found.len()];
    for (iou, t, f) in pairs {
        if match_of_truth[t].is_none() && !found_used[f] {
            match_of_truth[t] = Some((f, iou));
            found_used[f] = true;
        }
    }
    let rooms: Vec<RoomMatch> = truth
        .iter()
        .zip(&match_of_truth)
        .map(|(t, m)| RoomMatch {
            truth_id: t.id,
            name: t.name.clone(),
            found_id: m.map(|(f, _)| found[f].id),
            iou: m.map_or(0.0, |(_, iou)| iou),
        })
        .collect();
    let found_id_of = |truth_id: u32| {
        rooms
            .iter()
            .find(|r| r.truth_id == truth_id)
            .and_then(|r| r.found_id)
    };

    let mut door_used = vec![false; found_doors.len()];
    let doors: Vec<DoorMatch> = true_doors
        .iter()
        .map(|d| {
            let wanted = match (found_id_of(d.rooms[0]), found_id_of(d.rooms[1])) {
                (Some(a), Some(b)) => Some([a.min(b), a.max(b)]),
                _ => None,
            };
            let best = wanted.and_then(|wanted| {
                found_doors
                    .iter()
                    .enumerate()
                    .filter(|(k, f)| {
                        !door_used[*k]
                            && [f.rooms[0].min(f.rooms[1]), f.rooms[0].max(f.rooms[1])] == wanted
                    })
                    .map(|(k, f)| (k, (f.center - d.center).norm()))
                    .filter(|&(_, dist)| dist <= door_tolerance_m)
                    .min_by(|a, b| a.1.total_cmp(&b.1))
            });
            if let Some((k, _)) = best {
                door_used[k] = true;
            }
            DoorMatch {
                truth_id: d.id,
                found: best.is_some(),
                center_error_m: best.map(|(_, dist)| dist),
            }
        })
        .collect();
    let n = truth.len().max(1) as f64;
    let doors_found = doors.iter().filter(|d| d.found).count();
    let extra_doors = door_used.iter().filter(|&&u| !u).count();
    // 2 tp / (2 tp + fp + fn).
    let wrong = extra_doors + (doors.len() - doors_found);
    TopologyScores {
        rooms_found: rooms.iter().filter(|r| r.found_id.is_some()).count(),
        extra_rooms: found_used.iter().filter(|&&u| !u).count(),
        doors_found,
        extra_doors,
        door_f1: if doors_found + wrong == 0 {
            1.0
        } else {
            2.0 * doors_found as f64 / (2 * doors_found + wrong) as f64
        },
        mean_iou: rooms.iter().map(|r| r.iou).sum::<f64>() / n,
        min_iou: rooms
            .iter()
            .map(|r| r.iou)
            .fold(f64::INFINITY, f64::min)
            .min(1.0),
        rooms,
        doors,
    }
}

/// The sampling step of [`polygon_iou`] between polygons that are not both convex, metres.
pub const IOU_STEP_M: f64 = 0.02;

/// Intersection over union of two simple polygons: exact when `b` is convex, else counted
/// on a grid of [`IOU_STEP_M`] over their bounds.
pub fn polygon_iou(a: &Polygon2, b: &Polygon2) -> f64 {
    if is_convex(b) {
        return a.iou_with_convex(b);
    }
    let (Some((lo_a, hi_a)), Some((lo_b, hi_b))) = (a.bounds(), b.bounds()) else {
        return 0.0;
    };
    let (lo, hi) = (lo_a.inf(&lo_b), hi_a.sup(&hi_b));
    let (nx, ny) = (
        ((hi.x - lo.x) / IOU_STEP_M).ceil() as usize,
        ((hi.y - lo.y) / IOU_STEP_M).ceil() as usize,
    );
    if nx.saturating_mul(ny) > 100_000_000 {
        return 0.0;
    }
    let (mut both, mut either) = (0usize, 0usize);
    for r in 0..ny {
        for c in 0..nx {
            let p = Point2::new(
                lo.x + (c as f64 + 0.5) * IOU_STEP_M,
                lo.y + (r as f64 + 0.5) * IOU_STEP_M,
            );
            let (in_a, in_b) = (a.contains(&p), b.contains(&p));
            both += usize::from(in_a && in_b);
            either += usize::from(in_a || in_b);
        }
    }
    if either == 0 {
        0.0
    } else {
        both as f64 / either as f64
    }
}

/// Whether a polygon's turns all go one way.
fn is_convex(polygon: &Polygon2) -> bool {
    let v = &polygon.vertices;
    let n = v.len();
    let (mut left, mut right) = (false, false);
    for i in 0..n {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        let cross = (b - a).perp(&(c - b));
        left |= cross > 1e-12;
        right |= cross < -1e-12;
    }
    !(left && right)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_rooms() -> (Vec<TrueRoom>, Vec<TrueDoor>) {
        (
            vec![
                TrueRoom {
                    id: 1,
                    name: "a".into(),
                    polygon: Polygon2::rectangle(0.0, 0.0, 5.0, 4.0),
                },
                TrueRoom {
                    id: 2,
                    name: "b".into(),
                    polygon: Polygon2::rectangle(5.0, 0.0, 10.0, 4.0),
                },
            ],
            vec![TrueDoor {
                id: 7,
                center: Point2::new(5.0, 2.0),
                rooms: [2, 1],
            }],
        )
    }

    #[test]
    fn iou_of_an_l_is_counted_and_of_a_convex_one_exact() {
        let l = Polygon2::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(4.0, 0.0),
            Point2::new(4.0, 4.0),
            Point2::new(2.0, 4.0),
            Point2::new(2.0, 2.0),
            Point2::new(0.0, 2.0),
        ]);
        assert!((polygon_iou(&l, &l) - 1.0).abs() < 1e-9);
        // The L against its bounding square: 12 / 16.
        let square = Polygon2::rectangle(0.0, 0.0, 4.0, 4.0);
        assert!((polygon_iou(&l, &square) - 0.75).abs() < 1e-6);
        assert!((polygon_iou(&square, &l) - 0.75).abs() < 0.01);
    }

    #[test]
    fn a_good_map_matches_rooms_and_doors() {
        let (truth, doors) = two_rooms();
        let found = vec![
            FoundRoom {
                id: 10,
                rectangle: Polygon2::rectangle(5.1, 0.1, 9.9, 3.9),
            },
            FoundRoom {
                id: 11,
                rectangle: Polygon2::rectangle(0.1, 0.1, 4.9, 3.9),
            },
        ];
        let found_doors = vec![FoundDoor {
            center: Point2::new(5.05, 2.2),
            rooms: [10, 11],
        }];
        let s = score_topology(&truth, &doors, &found, &found_doors, 0.5, 0.5);
        assert_eq!(s.rooms_found, 2);
        assert_eq!(s.rooms[0].found_id, Some(11));
        assert_eq!(s.rooms[1].found_id, Some(10));
        let iou = (4.8 * 3.8) / 20.0;
        assert!((s.rooms[0].iou - iou).abs() < 1e-9);
        assert!((s.min_iou - iou).abs() < 1e-9);
        assert_eq!((s.doors_found, s.extra_doors, s.extra_rooms), (1, 0, 0));
        let error = s.doors[0].center_error_m.expect("the door is found");
        assert!((error - 0.05f64.hypot(0.2)).abs() < 1e-9);
    }

    #[test]
    fn merged_rooms_lose_one_room_and_the_door() {
        let (truth, doors) = two_rooms();
        // One room over both: IoU 0.5 with each; only one can have it.
        let found = vec![FoundRoom {
            id: 3,
            rectangle: Polygon2::rectangle(0.0, 0.0, 10.0, 4.0),
        }];
        let s = score_topology(&truth, &doors, &found, &[], 0.5, 0.5);
        assert_eq!(s.rooms_found, 1);
        assert_eq!(s.rooms[0].found_id, Some(3));
        assert_eq!(s.rooms[1].found_id, None);
        assert_eq!(s.doors_found, 0);
        assert!((s.mean_iou - 0.25).abs() < 1e-9);
        assert_eq!(s.min_iou, 0.0);
    }

    #[test]
    fn a_door_between_the_wrong_rooms_or_too_far_is_not_found() {
        let (truth, doors) = two_rooms();
        let found = vec![
            FoundRoom {
                id: 1,
                rectangle: Polygon2::rectangle(0.0, 0.0, 5.0, 4.0),
            },
            FoundRoom {
                id: 2,
                rectangle: Polygon2::rectangle(5.0, 0.0, 10.0, 4.0),
            },
            FoundRoom {
                id: 3,
                rectangle: Polygon2::rectangle(20.0, 0.0, 25.0, 4.0),
            },
        ];
        let wrong = [FoundDoor {
            center: Point2::new(5.0, 2.0),
            rooms: [1, 3],
        }];
        let far = [FoundDoor {
            center: Point2::new(5.0, 3.0),
            rooms: [1, 2],
        }];
        let s = score_topology(&truth, &doors, &found, &wrong, 0.5, 0.5);
        assert_eq!((s.doors_found, s.extra_doors, s.extra_rooms), (0, 1, 1));
        let s = score_topology(&truth, &doors, &found, &far, 0.5, 0.5);
        assert_eq!(s.doors_found, 0);
        let s = score_topology(&truth, &doors, &found, &far, 0.5, 1.5);
        assert_eq!(s.doors_found, 1);
    }
}

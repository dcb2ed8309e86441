//! Furniture from a furnished floor plan: the pixels solid in the furnished image and free in
//! the plain one, made into pieces of furniture of plausible kinds and heights.
//!
//! Furnished plans draw furniture as a planar laser at leg height sees it: the legs of
//! tables and chairs as dots, cabinets, shelves and bins as solid shapes. So the pixels are
//! grouped (8-connected) into blobs, and:
//!
//! - a blob at most [`LEG_MAX_M`] across is a *leg*. Legs closer than [`CHAIR_GAP_M`] to
//!   each other, with no wall in the rectangle they span, form a group; a group of three to five legs within [`CHAIR_MAX_M`] is a
//!   **chair** (0.9 m, seat at 0.45 m). The other legs, grouped at [`TABLE_GAP_M`], are the
//!   legs of a **table** (0.74 m) whose top spans the group, where the group has at least
//!   three legs and its top would cover neither a wall nor a solid piece (it may reach over
//!   chairs); a leg left over is a post of table height;
//! - a solid blob that fills most of its bounding box ([`MIN_FILL`]) is a **shelf** (1.8 m)
//!   when it is long and at most 0.6 m deep, a **box** (0.6 m: bins, plants) when it is at
//!   most 0.7 m across, and a **sideboard** (0.75 m, with a top) otherwise;
//! - any other blob (an L-shaped desk, a drawn outline) is cut into the rectangles that
//!   cover it exactly, each a box of 0.75 m.
//!
//! Everything is axis-aligned with the image, as the plan is.

use crate::description::{FurnitureDescription, FurnitureKind};

/// Largest side of a leg's blob, metres.
pub const LEG_MAX_M: f64 = 0.2;
/// Largest gap between the legs of one chair, metres.
pub const CHAIR_GAP_M: f64 = 0.45;
/// Largest side of a chair, metres.
pub const CHAIR_MAX_M: f64 = 0.8;
/// Largest gap between neighbouring legs of one table, metres.
pub const TABLE_GAP_M: f64 = 2.0;
/// Largest side of a table, metres.
pub const TABLE_MAX_M: f64 = 6.0;
/// A solid blob is one piece when it fills at least this share of its bounding box (a disc
/// fills 0.79).
pub const MIN_FILL: f64 = 0.6;

/// Pixel bounds, half-open, rows counted from the bottom of the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bounds {
    c0: usize,
    r0: usize,
    c1: usize,
    r1: usize,
}

impl Bounds {
    fn union(self, o: Bounds) -> Bounds {
        Bounds {
            c0: self.c0.min(o.c0),
            r0: self.r0.min(o.r0),
            c1: self.c1.max(o.c1),
            r1: self.r1.max(o.r1),
        }
    }

    /// The gap between two bounds, pixels (0 where they touch or overlap).
    fn gap(self, o: Bounds) -> f64 {
        let dx =
            o.c0.saturating_sub(self.c1)
                .max(self.c0.saturating_sub(o.c1)) as f64;
        let dy =
            o.r0.saturating_sub(self.r1)
                .max(self.r0.saturating_sub(o.r1)) as f64;
        dx.hypot(dy)
    }

    fn overlaps(self, o: Bounds) -> bool {
        self.c0 < o.c1 && o.c0 < self.c1 && self.r0 < o.r1 && o.r0 < self.r1
    }

    fn cols(self) -> usize {
        self.c1 - self.c0
    }

    fn rows(self) -> usize {
        self.r1 - self.r0
    }
}

/// A blob of furniture pixels.
struct Blob {
    bounds: Bounds,
    /// Its pixels, `(col, row from bottom)`.
    pixels: Vec<(usize, usize)>,
}

/// The furniture of a plan: `plain` and `furnished` are `width x height` grey pixels, top row
/// first, solid below `free_threshold`; a pixel is `resolution_m` wide and the plan's
/// lower-left corner is the origin. See the module docs for the rules.
pub fn plan_furniture(
    width: usize,
    height: usize,
    plain: &[u8],
    furnished: &[u8],
    resolution_m: f64,
    free_threshold: u8,
) -> Vec<FurnitureDescription> {
    let res = resolution_m;
    let at = |c: usize, r: usize| (height - 1 - r) * width + c;
    let wall = |c: usize, r: usize| plain[at(c, r)] < free_threshold;
    let piece = |c: usize, r: usize| !wall(c, r) && furnished[at(c, r)] < free_threshold;
    let blobs = blobs(width, height, &piece);
    let m = |px: usize| px as f64 * res;
    let mut out = Vec::new();
    let mut legs = Vec::new();
    let mut solid_pieces = Vec::new();
    for blob in blobs {
        let b = blob.bounds;
        let (l, d) = (m(b.cols().max(b.rows())), m(b.cols().min(b.rows())));
        if l <= LEG_MAX_M + 1e-9 {
            legs.push(b);
            continue;
        }
        solid_pieces.push(b);
        let fill = blob.pixels.len() as f64 / (b.cols() * b.rows()) as f64;
        if fill >= MIN_FILL {
            let (kind, h) = if d <= 0.6 && l >= 2.0 * d {
                (FurnitureKind::Shelf, 1.8)
            } else if l <= 0.7 {
                (FurnitureKind::Box, 0.6)
            } else {
                (FurnitureKind::Sideboard, 0.75)
            };
            out.push(piece_over(b, kind, h, res));
        } else {
            for r in blob_rectangles(&blob) {
                out.push(piece_over(r, FurnitureKind::Box, 0.75, res));
            }
        }
    }
    // A table's top may reach over chairs (they stand under it), not over a wall or a solid
    // piece.
    let occupied = |b: Bounds| {
        (b.r0..b.r1).any(|r| (b.c0..b.c1).any(|c| wall(c, r)))
            || solid_pieces.iter().any(|s| s.overlaps(b))
    };
    let leg_px = (LEG_MAX_M / res).ceil() as usize + 1;
    // Two legs are of one piece only where no wall lies between them: the rectangle they
    // span, which a top over them would cover, holds no wall pixel.
    let in_sight = |a: Bounds, b: Bounds| {
        let u = a.union(b);
        !(u.r0..u.r1).any(|r| (u.c0..u.c1).any(|c| wall(c, r)))
    };
    let groups = single_linkage(&legs, CHAIR_GAP_M / res, leg_px, &in_sight);
    let mut table_legs = Vec::new();
    for group in groups {
        let b = span(&group);
        if (3..=5).contains(&group.len()) && m(b.cols().max(b.rows())) <= CHAIR_MAX_M {
            out.push(piece_over(b, FurnitureKind::Chair, 0.9, res));
        } else {
            table_legs.extend(group);
        }
    }
    for group in single_linkage(&table_legs, TABLE_GAP_M / res, leg_px, &in_sight) {
        let b = span(&group);
        let fits = m(b.cols().max(b.rows())) <= TABLE_MAX_M
            && m(b.cols().min(b.rows())) >= 0.4
            && !occupied(b);
        if group.len() >= 3 && fits {
            out.push(piece_over(b, FurnitureKind::Table, 0.74, res));
        } else {
            out.extend(
                group
                    .iter()
                    .map(|&g| piece_over(g, FurnitureKind::Box, 0.74, res)),
            );
        }
    }
    out
}

/// A piece of `kind`, `height_m` high, over the pixel bounds `b`.
fn piece_over(b: Bounds, kind: FurnitureKind, height_m: f64, res: f64) -> FurnitureDescription {
    let (x0, y0) = (b.c0 as f64 * res, b.r0 as f64 * res);
    let (x1, y1) = (b.c1 as f64 * res, b.r1 as f64 * res);
    // A furniture's length is along its x axis: turn it where the blob is taller than wide.
    let (along, across, yaw_deg) = if x1 - x0 >= y1 - y0 {
        (x1 - x0, y1 - y0, 0.0)
    } else {
        (y1 - y0, x1 - x0, 90.0)
    };
    FurnitureDescription {
        kind,
        at: [(x0 + x1) / 2.0, (y0 + y1) / 2.0],
        yaw_deg,
        size: Some([along, across, height_m]),
        clutter: None,
    }
}

/// The bounds around all of `group`.
fn span(group: &[Bounds]) -> Bounds {
    group[1..].iter().fold(group[0], |a, &b| a.union(b))
}

/// The 8-connected blobs of the pixels where `solid(col, row_from_bottom)`, in scan order.
fn blobs(width: usize, height: usize, solid: &dyn Fn(usize, usize) -> bool) -> Vec<Blob> {
    let mut seen = vec![false; width * height];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for r0 in 0..height {
        for c0 in 0..width {
            if seen[r0 * width + c0] || !solid(c0, r0) {
                continue;
            }
            seen[r0 * width + c0] = true;
            stack.push((c0, r0));
            let mut pixels = Vec::new();
            let mut bounds = Bounds {
                c0,
                r0,
                c1: c0 + 1,
                r1: r0 + 1,
            };
            while let Some((c, r)) = stack.pop() {
                pixels.push((c, r));
                bounds = bounds.union(Bounds {
                    c0: c,
                    r0: r,
                    c1: c + 1,
                    r1: r + 1,
                });
                for (dc, dr) in [
                    (-1, -1),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    let (nc, nr) = (c as i64 + dc, r as i64 + dr);
                    if nc < 0 || nr < 0 || nc >= width as i64 || nr >= height as i64 {
                        continue;
                    }
                    let (nc, nr) = (nc as usize, nr as usize);
                    if !seen[nr * width + nc] && solid(nc, nr) {
                        seen[nr * width + nc] = true;
                        stack.push((nc, nr));
                    }
                }
            }
            out.push(Blob { bounds, pixels });
        }
    }
    out
}

/// Groups of `items` (each at most `max_side` pixels across) whose gaps chain at most
/// `max_gap` pixels between pairs that are `linked`, each in the order of `items`, the groups in the order of their first
/// item. Items are bucketed on a grid of cells wider than a gap plus an item, so each looks
/// at its own and the eight neighbouring cells only.
fn single_linkage(
    items: &[Bounds],
    max_gap: f64,
    max_side: usize,
    linked: &dyn Fn(Bounds, Bounds) -> bool,
) -> Vec<Vec<Bounds>> {
    use std::collections::HashMap;
    let cell = max_gap.ceil() as usize + max_side + 1;
    let key = |b: &Bounds| (b.c0 / cell, b.r0 / cell);
    let mut buckets: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
    for (i, b) in items.iter().enumerate() {
        buckets.entry(key(b)).or_default().push(i);
    }
    let n = items.len();
    let mut group = vec![usize::MAX; n];
    let mut groups = Vec::new();
    for start in 0..n {
        if group[start] != usize::MAX {
            continue;
        }
        let id = groups.len();
        group[start] = id;
        let mut members = vec![start];
        let mut k = 0;
        while k < members.len() {
            let a = items[members[k]];
            let (kc, kr) = key(&a);
            for bc in kc.saturating_sub(1)..=kc + 1 {
                for br in kr.saturating_sub(1)..=kr + 1 {
                    for &j in buckets.get(&(bc, br)).map_or(&[][..], |v| &v[..]) {
                        if group[j] == usize::MAX
                            && a.gap(items[j]) <= max_gap
                            && linked(a, items[j])
                        {
                            group[j] = id;
                            members.push(j);
                        }
                    }
                }
            }
            k += 1;
        }
        members.sort_unstable();
        groups.push(members.into_iter().map(|i| items[i]).collect());
    }
    groups
}

/// Rectangles covering a blob's pixels exactly: runs along rows, extended up while the next
/// row has the same run.
fn blob_rectangles(blob: &Blob) -> Vec<Bounds> {
    let b = blob.bounds;
    let (w, h) = (b.cols(), b.rows());
    let mut mask = vec![false; w * h];
    for &(c, r) in &blob.pixels {
        mask[(r - b.r0) * w + (c - b.c0)] = true;
    }
    let mut out = Vec::new();
    let mut used = vec![false; w * h];
    for r in 0..h {
        let mut c = 0;
        while c < w {
            if !mask[r * w + c] || used[r * w + c] {
                c += 1;
                continue;
            }
            let start = c;
            while c < w && mask[r * w + c] && !used[r * w + c] {
                c += 1;
            }
            let mut top = r + 1;
            while top < h && (start..c).all(|k| mask[top * w + k] && !used[top * w + k]) {
                top += 1;
            }
            for rr in r..top {
                for k in start..c {
                    used[rr * w + k] = true;
                }
            }
            out.push(Bounds {
                c0: b.c0 + start,
                r0: b.r0 + r,
                c1: b.c0 + c,
                r1: b.r0 + top,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 100 x 100 plan of 5 cm pixels, all free, with the furnished pixels `solid` drawn.
    fn furnish(solid: &[(usize, usize, usize, usize)]) -> Vec<FurnitureDescription> {
        let (w, h) = (100, 100);
        let plain = vec![255u8; w * h];
        let mut furnished = plain.clone();
        for &(c0, r0, c1, r1) in solid {
            for r in r0..r1 {
                for c in c0..c1 {
                    furnished[(h - 1 - r) * w + c] = 0;
                }
            }
        }
        plan_furniture(w, h, &plain, &furnished, 0.05, 250)
    }

    #[test]
    fn four_close_dots_are_a_chair_and_four_far_dots_a_table() {
        // A chair: 2 x 2 pixel legs 0.4 m apart; a table: legs at the corners of 1.6 x 0.8 m.
        let chair = [
            (10, 10, 12, 12),
            (18, 10, 20, 12),
            (10, 18, 12, 20),
            (18, 18, 20, 20),
        ];
        let table = [
            (50, 50, 52, 52),
            (82, 50, 84, 52),
            (50, 66, 52, 68),
            (82, 66, 84, 68),
        ];
        let all: Vec<_> = chair.iter().chain(&table).copied().collect();
        let pieces = furnish(&all);
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert_eq!(pieces[0].kind, FurnitureKind::Chair);
        assert_eq!(pieces[1].kind, FurnitureKind::Table);
        let [l, d, h] = pieces[1].size.expect("a size");
        assert!((l - 1.7).abs() < 1e-9 && (d - 0.9).abs() < 1e-9 && h == 0.74);
        assert!((pieces[1].at[0] - 3.35).abs() < 1e-9 && (pieces[1].at[1] - 2.95).abs() < 1e-9);
    }

    #[test]
    fn solid_shapes_become_shelves_boxes_and_sideboards_by_their_size() {
        // A 2.5 x 0.4 m board standing along y, a 0.4 m square, a 1.2 x 1 m block and an L.
        let pieces = furnish(&[
            (5, 20, 13, 70),
            (40, 5, 48, 13),
            (60, 60, 84, 80),
            (30, 30, 50, 34),
            (30, 34, 34, 50),
        ]);
        let kinds: Vec<_> = pieces.iter().map(|p| (p.kind, p.yaw_deg)).collect();
        assert_eq!(
            kinds,
            vec![
                (FurnitureKind::Box, 0.0),
                (FurnitureKind::Shelf, 90.0),
                (FurnitureKind::Box, 0.0),
                (FurnitureKind::Box, 90.0),
                (FurnitureKind::Sideboard, 0.0),
            ]
        );
        assert_eq!(pieces[1].size, Some([2.5, 0.4, 1.8]));
    }

    #[test]
    fn legs_whose_top_would_cover_a_wall_stay_posts() {
        let (w, h) = (100, 100);
        let mut plain = vec![255u8; w * h];
        // A wall along row 60 from the bottom, between the legs.
        for c in 0..w {
            plain[(h - 1 - 60) * w + c] = 0;
        }
        let mut furnished = plain.clone();
        for (c0, r0) in [(50, 50), (70, 50), (50, 70), (70, 70)] {
            for r in r0..r0 + 2 {
                for c in c0..c0 + 2 {
                    furnished[(h - 1 - r) * w + c] = 0;
                }
            }
        }
        let pieces = plan_furniture(w, h, &plain, &furnished, 0.05, 250);
        assert_eq!(pieces.len(), 4);
        assert!(pieces.iter().all(|p| p.kind == FurnitureKind::Box));
    }
}

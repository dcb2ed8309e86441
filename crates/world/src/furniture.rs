//! Furniture kinds as compositions of boxes, in the furniture's own frame.
//!
//! The frame has its origin at the center of the footprint on the floor, x along the length,
//! y along the depth (the back at +y, the front at -y), z up.

use crate::description::{FurnitureDescription, FurnitureKind};
use crate::surface::SurfaceLabel;
use rand::{Rng, SeedableRng};

/// An axis-aligned box of the furniture frame, with the labels of its faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxPart {
    /// Lower corner `[x, y, z]`.
    pub min: [f64; 3],
    /// Upper corner `[x, y, z]`.
    pub max: [f64; 3],
    /// Label of the upward face.
    pub top: SurfaceLabel,
    /// Label of the four vertical faces and the downward face.
    pub sides: SurfaceLabel,
}

impl BoxPart {
    fn new(min: [f64; 3], max: [f64; 3], top: SurfaceLabel, sides: SurfaceLabel) -> Self {
        BoxPart {
            min,
            max,
            top,
            sides,
        }
    }
}

/// `[length, depth, height]` of a kind when the description gives none; `room_height_m`
/// is the clear height from floor to ceiling.
pub fn default_size(kind: FurnitureKind, room_height_m: f64) -> [f64; 3] {
    match kind {
        FurnitureKind::Table | FurnitureKind::Desk => [1.6, 0.8, 0.74],
        FurnitureKind::Chair => [0.46, 0.46, 0.9],
        FurnitureKind::Cabinet => [1.0, 0.45, room_height_m],
        FurnitureKind::Sideboard => [1.6, 0.45, 0.75],
        FurnitureKind::Shelf => [1.0, 0.35, 1.8],
        FurnitureKind::Workbench => [2.0, 0.8, 0.9],
        FurnitureKind::Kitchenette => [2.4, 0.6, 0.9],
        FurnitureKind::Fridge => [0.6, 0.65, 1.8],
        FurnitureKind::Box => [0.5, 0.4, 0.4],
    }
}

/// The boxes a piece of furniture is made of. `index` seeds the placement of clutter, so a
/// world file alone fixes the geometry.
pub fn parts(desc: &FurnitureDescription, index: usize, room_height_m: f64) -> Vec<BoxPart> {
    use SurfaceLabel::{Cabinet, Other, Table};
    let size = desc
        .size
        .unwrap_or_else(|| default_size(desc.kind, room_height_m));
    let [l, d, h] = size;
    let (hl, hd) = (l / 2.0, d / 2.0);
    let mut parts = Vec::new();
    match desc.kind {
        FurnitureKind::Table | FurnitureKind::Desk => {
            table(&mut parts, size, desc.kind == FurnitureKind::Desk);
        }
        FurnitureKind::Chair => chair(&mut parts, size),
        FurnitureKind::Cabinet | FurnitureKind::Fridge => {
            parts.push(BoxPart::new([-hl, -hd, 0.0], [hl, hd, h], Cabinet, Cabinet));
        }
        FurnitureKind::Sideboard => {
            parts.push(BoxPart::new([-hl, -hd, 0.0], [hl, hd, h], Table, Cabinet));
        }
        FurnitureKind::Shelf => shelf(&mut parts, size),
        FurnitureKind::Workbench => {
            workbench(&mut parts, size, index, desc.clutter.unwrap_or(6));
        }
        FurnitureKind::Kitchenette => kitchenette(&mut parts, size, room_height_m),
        FurnitureKind::Box => {
            parts.push(BoxPart::new([-hl, -hd, 0.0], [hl, hd, h], Other, Other));
        }
    }
    parts
}

/// Four square legs of side `leg`, `inset` in from the corners of a `[length, depth]`
/// footprint, from the floor up to `top_z`.
fn legs(parts: &mut Vec<BoxPart>, [l, d]: [f64; 2], top_z: f64, leg: f64, inset: f64) {
    let (hl, hd) = (l / 2.0, d / 2.0);
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let cx = sx * (hl - inset - leg / 2.0);
        let cy = sy * (hd - inset - leg / 2.0);
        parts.push(BoxPart::new(
            [cx - leg / 2.0, cy - leg / 2.0, 0.0],
            [cx + leg / 2.0, cy + leg / 2.0, top_z],
            SurfaceLabel::Other,
            SurfaceLabel::Other,
        ));
    }
}

/// A table top on four legs; a desk also has a screen on a stand near the back edge.
fn table(parts: &mut Vec<BoxPart>, [l, d, h]: [f64; 3], with_screen: bool) {
    use SurfaceLabel::{Other, Table};
    let (hl, hd) = (l / 2.0, d / 2.0);
    let board = 0.03;
    parts.push(BoxPart::new(
        [-hl, -hd, h - board],
        [hl, hd, h],
        Table,
        Other,
    ));
    legs(parts, [l, d], h - board, 0.05, 0.04);
    if with_screen {
        // A screen on a stand near the back edge.
        let y = hd - 0.2;
        parts.push(BoxPart::new(
            [-0.05, y - 0.05, h],
            [0.05, y + 0.05, h + 0.1],
            Other,
            Other,
        ));
        parts.push(BoxPart::new(
            [-0.3, y - 0.02, h + 0.1],
            [0.3, y + 0.02, h + 0.45],
            Other,
            Other,
        ));
    }
}

/// A seat on four legs with a backrest.
fn chair(parts: &mut Vec<BoxPart>, [l, d, h]: [f64; 3]) {
    use SurfaceLabel::Other;
    let (hl, hd) = (l / 2.0, d / 2.0);
    let seat_z = 0.46_f64.min(h * 0.55);
    parts.push(BoxPart::new(
        [-hl, -hd, seat_z - 0.04],
        [hl, hd, seat_z],
        Other,
        Other,
    ));
    legs(parts, [l, d], seat_z - 0.04, 0.03, 0.02);
    parts.push(BoxPart::new(
        [-hl, hd - 0.03, seat_z],
        [hl, hd, h],
        Other,
        Other,
    ));
}

/// Two side panels with boards between them, about 0.38 m apart.
fn shelf(parts: &mut Vec<BoxPart>, [l, d, h]: [f64; 3]) {
    use SurfaceLabel::{Other, Shelf};
    let (hl, hd) = (l / 2.0, d / 2.0);
    let side = 0.02;
    parts.push(BoxPart::new(
        [-hl, -hd, 0.0],
        [-hl + side, hd, h],
        Other,
        Other,
    ));
    parts.push(BoxPart::new(
        [hl - side, -hd, 0.0],
        [hl, hd, h],
        Other,
        Other,
    ));
    let boards = ((h - 0.1) / 0.38).floor().max(1.0) as usize;
    for i in 0..=boards {
        let z = (0.1 + i as f64 * (h - 0.1) / boards as f64).min(h);
        parts.push(BoxPart::new(
            [-hl + side, -hd, z - 0.02],
            [hl - side, hd, z],
            Shelf,
            Other,
        ));
    }
}

/// A top on a closed body, with `clutter` boxes on it placed by a generator seeded from
/// `index`.
fn workbench(parts: &mut Vec<BoxPart>, [l, d, h]: [f64; 3], index: usize, clutter: usize) {
    use SurfaceLabel::{Cabinet, Other, Table};
    let (hl, hd) = (l / 2.0, d / 2.0);
    let board = 0.05;
    parts.push(BoxPart::new(
        [-hl, -hd, h - board],
        [hl, hd, h],
        Table,
        Other,
    ));
    // Closed body: drawers and a front panel down to the floor.
    parts.push(BoxPart::new(
        [-hl + 0.02, -hd + 0.02, 0.0],
        [hl - 0.02, hd - 0.02, h - board],
        Other,
        Cabinet,
    ));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x5eed_0000 + index as u64);
    for _ in 0..clutter {
        let (sx, sy, sz) = (
            rng.random_range(0.08..0.35),
            rng.random_range(0.08..0.3),
            rng.random_range(0.04..0.3),
        );
        let cx = rng.random_range((-hl + sx / 2.0)..(hl - sx / 2.0).max(-hl + sx / 2.0 + 1e-6));
        let cy = rng.random_range((-hd + sy / 2.0)..(hd - sy / 2.0).max(-hd + sy / 2.0 + 1e-6));
        parts.push(BoxPart::new(
            [cx - sx / 2.0, cy - sy / 2.0, h],
            [cx + sx / 2.0, cy + sy / 2.0, h + sz],
            Other,
            Other,
        ));
    }
}

/// A counter on cabinets, with wall cabinets above it where the room is high enough.
fn kitchenette(parts: &mut Vec<BoxPart>, [l, d, h]: [f64; 3], room_height_m: f64) {
    use SurfaceLabel::{Cabinet, Other, Table};
    let (hl, hd) = (l / 2.0, d / 2.0);
    let counter = 0.04;
    parts.push(BoxPart::new(
        [-hl, -hd, h - counter],
        [hl, hd, h],
        Table,
        Other,
    ));
    parts.push(BoxPart::new(
        [-hl, -hd + 0.05, 0.0],
        [hl, hd, h - counter],
        Cabinet,
        Cabinet,
    ));
    // Wall cabinets above the counter, against the back.
    let (z0, z1) = (1.45, 2.15_f64.min(room_height_m - 0.05));
    if z1 > z0 {
        parts.push(BoxPart::new(
            [-hl, hd - 0.35, z0],
            [hl, hd, z1],
            Cabinet,
            Cabinet,
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn desc(kind: FurnitureKind) -> FurnitureDescription {
        FurnitureDescription {
            kind,
            at: [0.0, 0.0],
            yaw_deg: 0.0,
            size: None,
            clutter: None,
        }
    }

    #[test]
    fn tables_stand_on_four_legs_under_their_top() {
        let p = parts(&desc(FurnitureKind::Table), 0, 2.8);
        assert_eq!(p.len(), 5);
        assert_eq!(p[0].top, SurfaceLabel::Table);
        assert!((p[0].max[2] - 0.74).abs() < 1e-12);
        assert!(
            p[1..]
                .iter()
                .all(|leg| leg.min[2] == 0.0 && (leg.max[2] - 0.71).abs() < 1e-12)
        );
    }

    #[test]
    fn cabinets_reach_the_ceiling_and_clutter_is_deterministic() {
        let c = parts(&desc(FurnitureKind::Cabinet), 0, 2.6);
        assert!((c[0].max[2] - 2.6).abs() < 1e-12);
        let a = parts(&desc(FurnitureKind::Workbench), 3, 2.8);
        let b = parts(&desc(FurnitureKind::Workbench), 3, 2.8);
        assert_eq!(a, b);
        assert_eq!(a.len(), 2 + 6);
    }
}

//! The colours every picture shares: one per room, one per plane label.

use hybridmap_planes::PlaneLabel;

/// A colour for room `id`: hues spread by the golden angle.
pub fn room_colour(id: u32) -> (u8, u8, u8) {
    let hue = (f64::from(id) * 137.507_764) % 360.0;
    let (s, v) = (0.55, 0.92);
    let c = v * s;
    let x = c * (1.0 - ((hue / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (hue / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let to = |f: f64| ((f + m) * 255.0).round() as u8;
    (to(r), to(g), to(b))
}

/// The colour of a label in `planes.ply` and `outline.svg`.
pub fn label_colour(label: PlaneLabel) -> [u8; 3] {
    match label {
        PlaneLabel::Floor => [150, 150, 150],
        PlaneLabel::Ceiling => [90, 160, 230],
        PlaneLabel::Wall => [235, 200, 40],
        PlaneLabel::WallCandidate => [240, 130, 30],
        PlaneLabel::Table => [200, 40, 40],
        PlaneLabel::Shelf => [160, 60, 200],
        PlaneLabel::Other => [60, 170, 90],
    }
}

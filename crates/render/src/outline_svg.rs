//! The room outline of a plane map from above, as SVG.

use hybridmap_planes::{PlaneLabel, PlaneMap, ScanSet};

/// The top view: walls and wall candidates (yellow, orange), virtual segments closing the
/// gaps (blue), the room rectangle (red) and the scan positions (black circles).
pub fn outline_svg(set: &ScanSet, map: &PlaneMap) -> String {
    let level = &map.level_from_input;
    let sensors: Vec<[f64; 2]> = set
        .scans
        .iter()
        .map(|s| {
            let p = level * s.sensor_m;
            [p.x, p.y]
        })
        .collect();
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for s in &map.outline.segments {
        xs.extend([s.segment.a.x, s.segment.b.x]);
        ys.extend([s.segment.a.y, s.segment.b.y]);
    }
    for p in &sensors {
        xs.push(p[0]);
        ys.push(p[1]);
    }
    let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1, y0, y1) = if xs.is_empty() {
        (-1.0, 1.0, -1.0, 1.0)
    } else {
        (lo(&xs) - 0.5, hi(&xs) + 0.5, lo(&ys) - 0.5, hi(&ys) + 0.5)
    };
    let scale = 800.0 / (x1 - x0).max(y1 - y0).max(1e-3);
    // SVG's y grows downwards: flip so that +y (left) is up.
    let px = |x: f64, y: f64| ((x - x0) * scale, (y1 - y) * scale);
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0}\" height=\"{:.0}\" \
         viewBox=\"0 0 {:.1} {:.1}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
        (x1 - x0) * scale,
        (y1 - y0) * scale,
        (x1 - x0) * scale,
        (y1 - y0) * scale
    );
    for s in &map.outline.segments {
        let (ax, ay) = px(s.segment.a.x, s.segment.a.y);
        let (bx, by) = px(s.segment.b.x, s.segment.b.y);
        let (colour, dash) = match s.plane.map(|p| map.planes[p].label) {
            None => ("#1f5fd6", " stroke-dasharray=\"6 4\""),
            Some(PlaneLabel::Wall) => ("#e0b400", ""),
            Some(_) => ("#f08020", ""),
        };
        svg.push_str(&format!(
            "<line x1=\"{ax:.1}\" y1=\"{ay:.1}\" x2=\"{bx:.1}\" y2=\"{by:.1}\" stroke=\"{colour}\" \
             stroke-width=\"4\"{dash}/>\n"
        ));
    }
    if let Some(r) = map.outline.room {
        let (c, s) = (r.yaw.cos(), r.yaw.sin());
        let corners: Vec<String> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|(u, v)| {
                let (dx, dy) = (u * r.width / 2.0, v * r.depth / 2.0);
                let (x, y) = px(r.center[0] + c * dx - s * dy, r.center[1] + s * dx + c * dy);
                format!("{x:.1},{y:.1}")
            })
            .collect();
        svg.push_str(&format!(
            "<polygon points=\"{}\" fill=\"none\" stroke=\"#d02020\" stroke-width=\"2\"/>\n",
            corners.join(" ")
        ));
    }
    for p in &sensors {
        let (x, y) = px(p[0], p[1]);
        svg.push_str(&format!(
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"6\" fill=\"none\" stroke=\"black\" stroke-width=\"2\"/>\n"
        ));
    }
    svg.push_str("</svg>\n");
    svg
}

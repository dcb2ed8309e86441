//! One stop's evidence for the hybrid grid: per cell and height layer of the band, whether
//! the stop's points hit it or its rays saw through it.

use super::{GridFrame, HybridConfig, StopCloud};
use hybridmap_geometry::Point2;

/// One stop's evidence: per cell, a bit per layer.
pub(super) struct StopEvidence {
    /// Bit `l` set: the stop hit the cell's layer `l`.
    pub(super) hit: Vec<u32>,
    /// Bit `l` set: the stop saw through the cell's layer `l`.
    pub(super) through: Vec<u32>,
    /// Bit `l` set: a point or a traced ray of the stop reached the cell's layer `l`.
    pub(super) reached: Vec<u32>,
    /// The stop's wall points mark the cell.
    pub(super) wall: Vec<bool>,
}

/// What `stop` saw of each cell's `layers` layers of the band: hits (points there) and
/// see-throughs (rays across them), and its wall cells.
pub(super) fn stop_evidence(
    frame: &GridFrame,
    stop: &StopCloud,
    layers: usize,
    config: &HybridConfig,
) -> StopEvidence {
    let n = frame.width * frame.height;
    let (z_lo, z_hi) = (
        stop.floor_z_m + config.band_m[0],
        stop.floor_z_m + config.band_m[1],
    );
    let layer_of = |z: f64| -> Option<usize> {
        (z >= z_lo && z < z_hi).then(|| (((z - z_lo) / config.layer_m) as usize).min(layers - 1))
    };
    let mut hits = vec![0u16; n * layers];
    let mut wall_points = vec![0u16; n];
    let wall_top = stop.floor_z_m + config.wall_top_m;
    for (k, p) in stop.points.iter().enumerate() {
        let (x, y, z) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            continue;
        }
        let Some(i) = frame.index_of(Point2::new(x, y)) else {
            continue;
        };
        if let Some(l) = layer_of(z) {
            hits[i * layers + l] = hits[i * layers + l].saturating_add(1);
        }
        if stop.on_wall.get(k).copied().unwrap_or(false) && z >= z_lo && z < wall_top {
            wall_points[i] = wall_points[i].saturating_add(1);
        }
    }
    let mut passes = vec![0u16; n * layers];
    let step = 0.5;
    let s = stop.sensor;
    let (sc, sr) = frame.to_grid(Point2::new(s.x, s.y));
    for p in stop.points.iter().step_by(config.ray_stride.max(1)) {
        let (x, y, z) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            continue;
        }
        // The part of the ray inside the band, as parameters of sensor + t (point - sensor).
        let dz = z - s.z;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        if dz.abs() < 1e-9 {
            if layer_of(s.z).is_none() {
                continue;
            }
        } else {
            let (a, b) = ((z_lo - s.z) / dz, (z_hi - s.z) / dz);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        let (pc, pr) = frame.to_grid(Point2::new(x, y));
        // Only the part over the grid: a stray far point must not make a long walk.
        let Some((t0, t1)) = clip_to_box(
            (sc, sr),
            (pc - sc, pr - sr),
            (frame.width as f64, frame.height as f64),
            (t0, t1),
        ) else {
            continue;
        };
        let end = frame.index_of_grid(pc, pr);
        let cells_long = ((pc - sc).hypot(pr - sr) * (t1 - t0)).max(0.0);
        let samples = (cells_long / step).ceil() as usize;
        let mut last = usize::MAX;
        for k in 0..samples {
            let t = t0 + (t1 - t0) * ((k as f64 + 0.5) / samples as f64);
            let Some(i) = frame.index_of_grid(sc + t * (pc - sc), sr + t * (pr - sr)) else {
                continue;
            };
            if Some(i) == end {
                break;
            }
            let Some(l) = layer_of(s.z + t * dz) else {
                continue;
            };
            let slot = i * layers + l;
            if slot != last {
                passes[slot] = passes[slot].saturating_add(1);
                last = slot;
            }
        }
    }
    let mut hit = vec![0u32; n];
    let mut through = vec![0u32; n];
    let mut reached = vec![0u32; n];
    let (w, h_rows) = (frame.width, frame.height);
    for i in 0..n {
        for l in 0..layers {
            let (h, p) = (hits[i * layers + l], passes[i * layers + l]);
            if h > 0 || p > 0 {
                reached[i] |= 1 << l;
            }
            if h > 0 && neighbourhood_hits(&hits, i, l, layers, w, h_rows) >= config.min_hits {
                hit[i] |= 1 << l;
            } else if h == 0 && u32::from(p) >= config.min_passes {
                through[i] |= 1 << l;
            }
        }
    }
    StopEvidence {
        hit,
        through,
        reached,
        wall: wall_points
            .iter()
            .map(|&c| u32::from(c) >= config.min_hits)
            .collect(),
    }
}

/// The points of layer `l` in cell `i` and its eight neighbours: a surface sampled more
/// sparsely than one point per cell (a chair seat seen from afar) still hits its cells, a
/// lone stray point does not.
fn neighbourhood_hits(hits: &[u16], i: usize, l: usize, layers: usize, w: usize, h: usize) -> u32 {
    let (c, r) = (i % w, i / w);
    let mut sum = 0u32;
    for rr in r.saturating_sub(1)..=(r + 1).min(h - 1) {
        for cc in c.saturating_sub(1)..=(c + 1).min(w - 1) {
            sum += u32::from(hits[(rr * w + cc) * layers + l]);
        }
    }
    sum
}

/// The parameters `[t0, t1]` (within `range`) of `origin + t dir` inside the box
/// `[0, size.0] x [0, size.1]` (Liang–Barsky); `None` when it misses the box.
fn clip_to_box(
    origin: (f64, f64),
    dir: (f64, f64),
    size: (f64, f64),
    range: (f64, f64),
) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = range;
    for (o, d, hi) in [(origin.0, dir.0, size.0), (origin.1, dir.1, size.1)] {
        if d.abs() < 1e-12 {
            if !(o >= 0.0 && o <= hi) {
                return None;
            }
            continue;
        }
        let (a, b) = ((0.0 - o) / d, (hi - o) / d);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 < t1).then_some((t0, t1))
}

//! The beams of a scan sorted by direction, so that the beams towards a box are found
//! without looking at the others: bins of azimuth and elevation around the sensor.

use hybridmap_geometry::{Point3, Vector3};
use rayon::prelude::*;

/// Bin edge, radians (2 degrees).
const BIN_RAD: f64 = std::f64::consts::PI / 90.0;
const AZIMUTH_BINS: usize = 180;
const ELEVATION_BINS: usize = 90;
/// Points binned by one task.
const BIN_CHUNK: usize = 1 << 14;

/// One scan's points sorted into direction bins around its sensor.
#[derive(Debug, Clone)]
pub struct BeamIndex {
    /// Point indices grouped by bin (elevation major, then azimuth).
    order: Vec<u32>,
    /// The points in the same order: a query reads them in sequence.
    points: Vec<[f32; 3]>,
    /// Start of each bin in `order`, one more entry than bins.
    start: Vec<u32>,
}

/// The bin of direction `d` (elevation major), [`NO_BIN`] for a zero or NaN direction. In
/// single precision, with a polynomial arctangent: its error of 1e-5 rad is far inside the
/// bin of slack every query allows. Without branches, so that a loop over points runs in
/// vector registers.
fn bin_of(d: [f32; 3]) -> u32 {
    let horizontal = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let extent = horizontal + d[2].abs();
    let none = extent.is_nan() || extent <= 1e-9;
    let el = fast_atan2(d[2], horizontal) + std::f32::consts::FRAC_PI_2;
    let az = fast_atan2(d[1], d[0]) + std::f32::consts::PI;
    let bin = BIN_RAD as f32;
    let e = ((el / bin) as u32).min(ELEVATION_BINS as u32 - 1);
    let a = ((az / bin) as u32).min(AZIMUTH_BINS as u32 - 1);
    if none {
        NO_BIN
    } else {
        e * AZIMUTH_BINS as u32 + a
    }
}

/// No bin: a zero or NaN direction.
const NO_BIN: u32 = u32::MAX;

/// `y.atan2(x)` within 1e-5 rad: a minimax polynomial on [0, 1] folded to the octants, with
/// selects instead of branches.
fn fast_atan2(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    let (small, large) = (ax.min(ay), ax.max(ay));
    let a = if large == 0.0 { 0.0 } else { small / large };
    let s = a * a;
    let mut r = ((((-0.011_721_2 * s + 0.052_653_32) * s - 0.116_432_87) * s + 0.193_543_46) * s
        - 0.332_623_47)
        * s;
    r = (r + 0.999_977_26) * a;
    r = if ay > ax {
        std::f32::consts::FRAC_PI_2 - r
    } else {
        r
    };
    r = if x < 0.0 { std::f32::consts::PI - r } else { r };
    if y < 0.0 { -r } else { r }
}

impl BeamIndex {
    /// Sorts the points `range` of `points` (finite ones) by their direction from `sensor`.
    pub fn new(points: &[[f32; 3]], range: std::ops::Range<usize>, sensor: Point3) -> Self {
        let o = sensor.coords.map(|v| v as f32);
        let mut bins = vec![NO_BIN; range.len()];
        bins.par_chunks_mut(BIN_CHUNK)
            .zip(points[range.clone()].par_chunks(BIN_CHUNK))
            .for_each(|(bins, points)| {
                for (b, p) in bins.iter_mut().zip(points) {
                    *b = bin_of([p[0] - o.x, p[1] - o.y, p[2] - o.z]);
                }
            });
        let n = AZIMUTH_BINS * ELEVATION_BINS;
        let mut start = vec![0u32; n + 1];
        for &b in bins.iter().filter(|&&b| b != NO_BIN) {
            start[b as usize + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; start[n] as usize];
        for (k, &b) in bins.iter().enumerate() {
            if b != NO_BIN {
                let slot = &mut fill[b as usize];
                order[*slot as usize] = (range.start + k) as u32;
                *slot += 1;
            }
        }
        let points = order.iter().map(|&i| points[i as usize]).collect();
        BeamIndex {
            order,
            points,
            start,
        }
    }

    /// Calls `f` with the index and position of every point whose direction from `sensor`
    /// may meet the box `[lo, hi]` (and more; bin by bin), or returns `false` without a call
    /// when the sensor lies above or below the box, inside its footprint, where azimuth
    /// does not bound the box. The bins visited span the box's own range of azimuth and
    /// elevation, plus a bin: tighter than a cone around it for a long, flat box such as a
    /// wall.
    pub fn for_each_towards_box(
        &self,
        sensor: &Point3,
        lo: &Vector3,
        hi: &Vector3,
        mut f: impl FnMut(u32, &[f32; 3]),
    ) -> bool {
        let (ox, oy, oz) = (sensor.x, sensor.y, sensor.z);
        if ox >= lo.x && ox <= hi.x && oy >= lo.y && oy <= hi.y {
            return false;
        }
        // Horizontal distances from the sensor to the box's footprint, nearest and farthest.
        let dx_near = (lo.x - ox).max(ox - hi.x).max(0.0);
        let dy_near = (lo.y - oy).max(oy - hi.y).max(0.0);
        let near = dx_near.hypot(dy_near);
        let far = (lo.x - ox)
            .abs()
            .max((hi.x - ox).abs())
            .hypot((lo.y - oy).abs().max((hi.y - oy).abs()));
        // Elevation is highest at the top and the nearest horizontal distance when the top
        // is above the sensor (else at the farthest), lowest likewise at the bottom.
        let (dz_top, dz_bottom) = (hi.z - oz, lo.z - oz);
        let el_hi = dz_top.atan2(if dz_top > 0.0 { near } else { far });
        let el_lo = dz_bottom.atan2(if dz_bottom > 0.0 { far } else { near });
        // Azimuth: the footprint's corners bound it, the sensor being outside the footprint;
        // measured from the direction to its center, so no range wraps.
        let center = ((lo.y + hi.y) / 2.0 - oy).atan2((lo.x + hi.x) / 2.0 - ox);
        let (mut az_lo, mut az_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in [(lo.x, lo.y), (lo.x, hi.y), (hi.x, lo.y), (hi.x, hi.y)] {
            let a = (y - oy).atan2(x - ox);
            let rel = (a - center + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            az_lo = az_lo.min(rel);
            az_hi = az_hi.max(rel);
        }
        if !(el_lo.is_finite() && el_hi.is_finite() && az_lo.is_finite() && az_hi.is_finite()) {
            return false;
        }
        let (e_lo, e_hi) = (
            bin_index(
                el_lo - BIN_RAD + std::f64::consts::FRAC_PI_2,
                ELEVATION_BINS,
            ),
            bin_index(
                el_hi + BIN_RAD + std::f64::consts::FRAC_PI_2,
                ELEVATION_BINS,
            ),
        );
        let first = ((center + az_lo + std::f64::consts::PI) / BIN_RAD).floor() as i64 - 1;
        let last = ((center + az_hi + std::f64::consts::PI) / BIN_RAD).floor() as i64 + 1;
        let a_count = ((last - first + 1).max(1) as usize).min(AZIMUTH_BINS);
        let a_first = first.rem_euclid(AZIMUTH_BINS as i64) as usize;
        for e in e_lo..=e_hi {
            for k in 0..a_count {
                self.visit_bin(e * AZIMUTH_BINS + (a_first + k) % AZIMUTH_BINS, &mut f);
            }
        }
        true
    }

    /// Calls `f` with the index and position of every point whose direction may have a
    /// positive component along `towards` (a unit vector), bin by bin: the beams that head
    /// for a plane, when `towards` points from the sensor to it. Near the poles, where a bin
    /// spans more of a circle of azimuth, every bin is visited.
    pub fn for_each_heading(&self, towards: &Vector3, mut f: impl FnMut(u32, &[f32; 3])) {
        let slack = BIN_RADIUS_RAD.sin();
        // The bins' center directions, from one sine and cosine per row and per column.
        let azimuths: Vec<(f64, f64)> = (0..AZIMUTH_BINS)
            .map(|a| ((a as f64 + 0.5) * BIN_RAD - std::f64::consts::PI).sin_cos())
            .collect();
        for e in 0..ELEVATION_BINS {
            let el = (e as f64 + 0.5) * BIN_RAD - std::f64::consts::FRAC_PI_2;
            let (sin_el, cos_el) = el.sin_cos();
            let wide = cos_el < 0.1;
            for (a, &(sin_az, cos_az)) in azimuths.iter().enumerate() {
                let b = e * AZIMUTH_BINS + a;
                if self.start[b] == self.start[b + 1] {
                    continue;
                }
                let center = Vector3::new(cos_el * cos_az, cos_el * sin_az, sin_el);
                if wide || center.dot(towards) >= -slack {
                    self.visit_bin(b, &mut f);
                }
            }
        }
    }

    /// Calls `f` with the index and position of every point of bin `b`.
    fn visit_bin(&self, b: usize, f: &mut impl FnMut(u32, &[f32; 3])) {
        let (lo, hi) = (self.start[b] as usize, self.start[b + 1] as usize);
        for (i, p) in self.order[lo..hi].iter().zip(&self.points[lo..hi]) {
            f(*i, p);
        }
    }
}

/// No direction in a bin is farther from its center than this, radians (half the diagonal,
/// widened a little).
const BIN_RADIUS_RAD: f64 = 0.75 * BIN_RAD;

fn bin_index(angle: f64, bins: usize) -> usize {
    ((angle / BIN_RAD).floor().max(0.0) as usize).min(bins - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bin of a direction by the library's arctangent, in double precision.
    fn exact_bin(d: [f32; 3]) -> Option<u32> {
        let [x, y, z] = d.map(f64::from);
        let horizontal = x.hypot(y);
        let extent = horizontal + z.abs();
        if extent.is_nan() || extent <= 1e-9 {
            return None;
        }
        let el = z.atan2(horizontal) + std::f64::consts::FRAC_PI_2;
        let az = y.atan2(x) + std::f64::consts::PI;
        let e = ((el / BIN_RAD) as usize).min(ELEVATION_BINS - 1);
        let a = ((az / BIN_RAD) as usize).min(AZIMUTH_BINS - 1);
        Some((e * AZIMUTH_BINS + a) as u32)
    }

    /// [`fast_atan2`] with branches, as it was written first: the selects must not change a
    /// single result.
    fn branching_atan2(y: f32, x: f32) -> f32 {
        let (ax, ay) = (x.abs(), y.abs());
        let (small, large) = if ax < ay { (ax, ay) } else { (ay, ax) };
        if large == 0.0 {
            return 0.0;
        }
        let a = small / large;
        let s = a * a;
        let mut r = ((((-0.011_721_2 * s + 0.052_653_32) * s - 0.116_432_87) * s + 0.193_543_46)
            * s
            - 0.332_623_47)
            * s;
        r = (r + 0.999_977_26) * a;
        if ay > ax {
            r = std::f32::consts::FRAC_PI_2 - r;
        }
        if x < 0.0 {
            r = std::f32::consts::PI - r;
        }
        if y < 0.0 { -r } else { r }
    }

    #[test]
    fn directions_fall_in_their_bins() {
        // The selects give what the branches gave, signed zeros and axes included; zero and
        // NaN have no bin.
        let values = [-3.0f32, -1.0, -0.37, -0.0, 0.0, 1e-30, 0.37, 1.0, 3.0];
        for x in values {
            for y in values {
                assert_eq!(
                    fast_atan2(y, x).to_bits(),
                    branching_atan2(y, x).to_bits(),
                    "{y} {x}"
                );
            }
        }
        for d in [[f32::NAN, 1.0, 0.0], [1.0, 0.0, f32::NAN], [0.0, -0.0, 0.0]] {
            assert_eq!(bin_of(d), NO_BIN, "{d:?}");
        }
        // Away from bin edges (and from the seam at -pi, where a signed zero decides) the
        // fast bin is the exact one.
        let mut uniform = crate::test_rng::uniform(11);
        let mut next = || (uniform() * 20.0 - 10.0) as f32;
        let mut near_edge = 0;
        for _ in 0..100_000 {
            let d = [next(), next(), next()];
            assert_eq!(
                fast_atan2(d[1], d[0]).to_bits(),
                branching_atan2(d[1], d[0]).to_bits()
            );
            let exact = exact_bin(d).unwrap_or(NO_BIN);
            if bin_of(d) != exact {
                // Only within the arctangent's error of a bin edge.
                near_edge += 1;
            }
        }
        assert!(near_edge < 100, "{near_edge} of 100000 off their bin");
    }

    /// Points on a sphere of `radius` around `sensor`, every `step_deg` of elevation and
    /// azimuth.
    fn sphere(sensor: Point3, step_deg: usize, radius: f64) -> Vec<[f32; 3]> {
        let (rows, columns) = (180 / step_deg, 360 / step_deg);
        let step = (step_deg as f64).to_radians();
        let mut points = Vec::with_capacity(rows * columns);
        for i in 0..rows {
            for j in 0..columns {
                let (el, az) = (
                    (i as f64 - (rows as f64 - 1.0) / 2.0) * step,
                    j as f64 * step,
                );
                let d = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
                let p = sensor + d * radius;
                points.push([p.x as f32, p.y as f32, p.z as f32]);
            }
        }
        points
    }

    #[test]
    fn the_fast_arctangent_is_within_its_bound() {
        let mut worst = 0.0f64;
        for k in 0..20_000 {
            let a = k as f64 / 20_000.0 * std::f64::consts::TAU - std::f64::consts::PI;
            for r in [1e-3, 1.0, 70.0] {
                let (y, x) = ((a.sin() * r) as f32, (a.cos() * r) as f32);
                let exact = f64::from(y).atan2(f64::from(x));
                let mut e = (f64::from(fast_atan2(y, x)) - exact).abs();
                e = e.min(std::f64::consts::TAU - e);
                worst = worst.max(e);
            }
        }
        assert!(worst < 2e-5, "error {worst}");
        assert_eq!(fast_atan2(0.0, 0.0), 0.0);
    }

    #[test]
    fn the_box_query_finds_every_point_inside_the_box() {
        for sensor in [
            Point3::new(1.0, 2.0, 1.0),
            Point3::new(-3.0, 0.5, 2.5),
            Point3::new(0.2, -4.0, -1.0),
        ] {
            let points = sphere(sensor, 1, 4.0);
            let index = BeamIndex::new(&points, 0..points.len(), sensor);
            for (lo, hi) in [
                (Vector3::new(2.0, -1.0, 0.0), Vector3::new(3.0, 6.0, 2.5)),
                (Vector3::new(-2.0, 3.0, -1.0), Vector3::new(4.0, 3.2, 3.0)),
                (Vector3::new(-9.0, -9.0, 0.0), Vector3::new(-1.0, 9.0, 0.1)),
                (Vector3::new(0.9, 1.9, -5.0), Vector3::new(1.1, 2.1, -4.0)),
            ] {
                let mut seen = vec![false; points.len()];
                let visited =
                    index.for_each_towards_box(&sensor, &lo, &hi, |i, _| seen[i as usize] = true);
                let inside = |p: &[f32; 3]| {
                    (0..3).all(|k| f64::from(p[k]) >= lo[k] && f64::from(p[k]) <= hi[k])
                };
                let over =
                    sensor.x >= lo.x && sensor.x <= hi.x && sensor.y >= lo.y && sensor.y <= hi.y;
                assert_eq!(visited, !over);
                if !visited {
                    continue;
                }
                // Points on the sphere inside the box: their directions are the box's.
                let mut any = 0;
                for (k, p) in points.iter().enumerate() {
                    if inside(p) {
                        any += 1;
                        assert!(seen[k], "missed {p:?} in {lo:?} {hi:?} from {sensor:?}");
                    }
                }
                assert!(any > 0 || seen.iter().filter(|s| **s).count() < points.len() / 2);
                assert!(seen.iter().filter(|s| **s).count() < points.len());
            }
        }
    }

    #[test]
    fn heading_finds_every_point_towards_a_side() {
        let sensor = Point3::new(0.5, -1.0, 1.0);
        let points = sphere(sensor, 3, 2.0);
        let index = BeamIndex::new(&points, 0..points.len(), sensor);
        for towards in [-Vector3::z(), Vector3::new(0.6, -0.8, 0.0)] {
            let mut seen = vec![false; points.len()];
            index.for_each_heading(&towards, |i, _| seen[i as usize] = true);
            for (k, p) in points.iter().enumerate() {
                let d = Vector3::new(p[0].into(), p[1].into(), p[2].into()) - sensor.coords;
                if d.dot(&towards) > 0.0 {
                    assert!(seen[k], "missed a point heading along {towards:?}");
                }
            }
            assert!(seen.iter().filter(|s| **s).count() < points.len() * 6 / 10);
        }
    }
}

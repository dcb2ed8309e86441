//! What the pipeline takes: the points of one or several scans in one frame, and where each
//! scan was taken from.

use hybridmap_geometry::{Point3, Vector3};

/// One scan of a [`ScanSet`]: where the sensor stood and which points it measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanInfo {
    /// The sensor's position (the beams' origin) in the common frame, metres.
    pub sensor_m: Point3,
    /// End (exclusive) of the scan's points in [`ScanSet::points`]; the scan starts where
    /// the previous one ends.
    pub points_end: usize,
}

/// Points of one or several scans brought into one frame and merged.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ScanSet {
    /// All points, scan after scan, metres. Non-finite points are kept (they get no plane).
    pub points: Vec<[f32; 3]>,
    /// The scans in order.
    pub scans: Vec<ScanInfo>,
    /// The up direction (against gravity) in the common frame when the sensor pose gives
    /// it; `None` estimates it from the dominant planes.
    pub up: Option<Vector3>,
}

impl ScanSet {
    /// A single scan taken from `sensor_m`.
    pub fn single(points: Vec<[f32; 3]>, sensor_m: Point3, up: Option<Vector3>) -> Self {
        let points_end = points.len();
        ScanSet {
            points,
            scans: vec![ScanInfo {
                sensor_m,
                points_end,
            }],
            up,
        }
    }

    /// Appends a scan.
    pub fn push(&mut self, points: &[[f32; 3]], sensor_m: Point3) {
        self.points.extend_from_slice(points);
        self.scans.push(ScanInfo {
            sensor_m,
            points_end: self.points.len(),
        });
    }

    /// Appends a scan, taking its points: the first scan's are moved in, not copied.
    pub fn push_owned(&mut self, points: Vec<[f32; 3]>, sensor_m: Point3) {
        if self.points.is_empty() {
            self.points = points;
            self.push(&[], sensor_m);
        } else {
            self.push(&points, sensor_m);
        }
    }

    /// Each scan with the range of its points.
    pub fn ranges(&self) -> impl Iterator<Item = (&ScanInfo, std::ops::Range<usize>)> + '_ {
        let mut start = 0;
        self.scans.iter().map(move |s| {
            let range = start..s.points_end.max(start);
            start = range.end;
            (s, range)
        })
    }
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Point3,
    /// Upper corner.
    pub max: Point3,
}

impl Aabb {
    /// The empty box.
    pub fn empty() -> Self {
        Aabb {
            min: Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY),
            max: Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
        }
    }

    /// Grows the box to hold `p`.
    pub fn add(&mut self, p: &Point3) {
        self.min = self.min.inf(p);
        self.max = self.max.sup(p);
    }

    /// Whether two boxes overlap, with `margin` added around this one.
    pub fn overlaps(&self, other: &Aabb, margin: f64) -> bool {
        (0..3).all(|i| self.min[i] - margin <= other.max[i] && other.min[i] <= self.max[i] + margin)
    }
}

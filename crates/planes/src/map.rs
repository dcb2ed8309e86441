//! What the pipeline returns: the planes with their labels and outlines, every point's
//! plane, the up direction and the room outline.

use crate::assign::moments_of;
use crate::chunked;
use crate::classify::{PlaneFacts, PlaneLabel};
use crate::hull::{PlaneBasis, robust_plane_hull};
use crate::input::ScanSet;
use crate::outline::Outline;
use hybridmap_geometry::{Plane, Point3, Vector3};
use nalgebra::Rotation3;
use rayon::prelude::*;

/// A plane found in the scans.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectedPlane {
    /// What it is.
    pub label: PlaneLabel,
    /// The least-squares plane of its points, the normal towards the sensor (into the free
    /// space the surface faces).
    pub plane: Plane,
    /// The centroid of its points.
    pub centroid: Point3,
    /// Area of its hull, square metres.
    pub area_m2: f64,
    /// Number of points assigned to it.
    pub points: usize,
    /// Its outline: the convex hull of its points, a polygon on the plane.
    pub hull: Vec<Point3>,
    /// Whether it reaches the floor (vertical planes).
    pub touches_floor: bool,
    /// Whether it reaches the ceiling (vertical planes).
    pub touches_ceiling: bool,
}

/// Counts of the pipeline's steps, for reports.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stats {
    /// Occupied cells of the coarse and the fine pass.
    pub cells: [usize; 2],
    /// Cells with a plane, per pass.
    pub cell_planes: [usize; 2],
    /// Regions kept after growing, per pass.
    pub regions: [usize; 2],
    /// Surfaces after the coplanar merge (before dropping small ones).
    pub surfaces: usize,
    /// Wall time of each step, seconds, in order.
    pub step_s: Vec<(&'static str, f64)>,
}

/// Times the steps of the pipeline into [`Stats::step_s`].
pub struct Watch(std::time::Instant);

impl Watch {
    /// Starts the clock.
    pub fn start() -> Self {
        Watch(std::time::Instant::now())
    }

    /// Records the time since the last lap as step `name`.
    pub fn lap(&mut self, stats: &mut Stats, name: &'static str) {
        let now = std::time::Instant::now();
        stats.step_s.push((name, (now - self.0).as_secs_f64()));
        self.0 = now;
    }
}

/// The planes of a scan set and what they tell about the room.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneMap {
    /// The planes, largest (by points) first; a plane's id is its index.
    pub planes: Vec<DetectedPlane>,
    /// For every input point, in input order, the id of its plane; -1 for none.
    pub point_planes: Vec<i32>,
    /// The up direction used (unit), in the input frame.
    pub up: Vector3,
    /// Whether `up` was given by the sensor pose (else estimated from the planes).
    pub up_given: bool,
    /// The rotation from the input frame to the level frame (z along `up`), in which the
    /// outline is given. The identity when up is +z.
    pub level_from_input: Rotation3<f64>,
    /// Floor height along `up`, metres (from the floor plane, else the lowest wall).
    pub floor_height_m: Option<f64>,
    /// Ceiling height along `up`, metres.
    pub ceiling_height_m: Option<f64>,
    /// The room outline and rectangle in the level frame's x-y plane.
    pub outline: Outline,
    /// Step counts.
    pub stats: Stats,
}

/// A plane's geometry before classification.
#[derive(Debug, Clone)]
pub struct PlaneGeometry {
    /// The oriented plane.
    pub plane: Plane,
    /// Centroid.
    pub centroid: Point3,
    /// Hull on the plane.
    pub hull: Vec<Point3>,
    /// Hull area.
    pub area_m2: f64,
    /// Point count.
    pub points: usize,
}

impl PlaneGeometry {
    /// What the classifier sees of the plane, `up` being the unit up direction.
    pub fn facts(&self, up: &Vector3) -> PlaneFacts {
        let (lo, hi) = self
            .hull
            .iter()
            .map(|v| v.coords.dot(up))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), h| {
                (a.min(h), b.max(h))
            });
        let height_m = self.centroid.coords.dot(up);
        PlaneFacts {
            normal: self.plane.normal,
            area_m2: self.area_m2,
            height_m,
            span_m: if lo.is_finite() {
                [lo, hi]
            } else {
                [height_m, height_m]
            },
        }
    }
}

/// The geometry of each surface: least-squares plane (normal turned towards the sensors
/// that saw it), centroid, hull and area. `None` for fewer than three points.
pub fn describe(set: &ScanSet, surfaces: &[Vec<u32>]) -> Vec<Option<PlaneGeometry>> {
    let ends: Vec<usize> = set.scans.iter().map(|s| s.points_end).collect();
    surfaces
        .par_iter()
        .with_max_len(1)
        .map(|members| {
            let fit = moments_of(&set.points, members).fit()?;
            let mut plane = fit.plane;
            // Which side the sensors were on, counted over the points (a count: the same
            // in any order).
            let side: f64 = chunked::per_chunk(members.len(), |r| {
                let mut side = 0.0;
                for &i in &members[r] {
                    let scan = ends.partition_point(|&e| e <= i as usize);
                    if let Some(s) = set.scans.get(scan) {
                        side += plane.signed_distance(&s.sensor_m).signum();
                    }
                }
                side
            })
            .into_iter()
            .sum();
            if side < 0.0 {
                plane = Plane {
                    normal: -plane.normal,
                    d: -plane.d,
                };
            }
            let hull = robust_plane_hull(&PlaneBasis::new(plane), &set.points, members);
            Some(PlaneGeometry {
                plane,
                centroid: fit.centroid,
                hull: hull.vertices,
                area_m2: hull.area_m2,
                points: members.len(),
            })
        })
        .collect()
}

/// The rotation that turns `up` into +z (the identity for +z).
pub fn level_from(up: &Vector3) -> Rotation3<f64> {
    Rotation3::rotation_between(up, &Vector3::z())
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

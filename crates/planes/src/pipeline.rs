//! The plane pipeline, step by step as in the paper's section 4 (plus a second, finer pass
//! for small planes and a merge of coplanar regions).

use crate::assign::{NO_PLANE, OwnedCells, assign_points, members, reassign_to_nearer};
use crate::beam_index::BeamIndex;
use crate::cell_fit::fit_cells;
use crate::cells::CellGrid;
use crate::classify::{PlaneLabel, classify};
use crate::config::PlanesConfig;
use crate::gravity::estimate_up;
use crate::input::{Aabb, ScanSet};
use crate::map::{DetectedPlane, PlaneGeometry, PlaneMap, Stats, Watch, describe, level_from};
use crate::merge::{beam_indices, merge_coplanar};
use crate::outline::{WallLine, outline};
use crate::refine::refine_surfaces;
use crate::region::RegionInfo;
use crate::region_growing::grow_regions;
use hybridmap_geometry::{Plane, Point2, Segment2, Vector2, Vector3};
use rayon::prelude::*;

/// Why planes could not be extracted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanesError {
    /// A setting is out of range.
    #[error("invalid plane settings: {0}")]
    Config(String),
    /// The scans' point ranges do not match the points.
    #[error("the scans claim {claimed} points, but {actual} are given")]
    ScanRanges {
        /// Points the last scan ends at.
        claimed: usize,
        /// Points given.
        actual: usize,
    },
    /// Not a single finite point.
    #[error("the input has no finite points")]
    NoPoints,
}

/// Extracts, classifies and outlines the planes of `set`.
pub fn pipeline(set: &ScanSet, cfg: &PlanesConfig) -> Result<PlaneMap, PlanesError> {
    check(set, cfg)?;
    let mut stats = Stats::default();
    let mut watch = Watch::start();

    // 1-3. Points into a 3D grid of cells; the best plane of each cell with enough points by
    // RANSAC, refined by PCA; region growing over neighbouring cells, regions of few cells
    // dropped; points assigned. Then once more with finer cells on the points left over.
    // The beams sorted by direction, for step 4, beside the sequential parts of these.
    let (labels, beams) = rayon::join(
        || regions_in_cells(set, cfg, &mut stats),
        || beam_indices(set),
    );
    let labels = labels?;
    watch.lap(
        &mut stats,
        "cells, RANSAC + PCA, region growing, assignment",
    );

    // 4. Coplanar regions merged into one surface unless the scan proves them apart; points
    // too far off their surface for their beam's noise leave it.
    let surfaces = surfaces(set, &labels, &beams, cfg, &mut stats, &mut watch);

    // 5. Every point to its plane, or to none; planes largest first.
    let (geometry, point_planes) = planes_of(set, &surfaces);
    watch.lap(&mut stats, "plane fits and hulls");

    // 6. Gravity from the sensor pose, or estimated from the dominant planes.
    let up_given = set.up.and_then(|u| u.try_normalize(1e-9));
    let up = up_given
        .or_else(|| {
            let weighted: Vec<(Vector3, f64)> = geometry
                .iter()
                .map(|g| (g.plane.normal, g.area_m2))
                .collect();
            estimate_up(&weighted, &Vector3::z())
        })
        .unwrap_or_else(Vector3::z);

    // 7. Classification: horizontal or vertical; floor and ceiling; walls; table tops.
    let facts: Vec<_> = geometry.iter().map(|g| g.facts(&up)).collect();
    let classes = classify(&facts, &up, cfg);
    let planes: Vec<DetectedPlane> = geometry
        .into_iter()
        .zip(&classes.classes)
        .map(|(g, c)| DetectedPlane {
            label: c.label,
            plane: g.plane,
            centroid: g.centroid,
            area_m2: g.area_m2,
            points: g.points,
            hull: g.hull,
            touches_floor: c.touches_floor,
            touches_ceiling: c.touches_ceiling,
        })
        .collect();

    // 8. The room outline: walls in 2D, gaps closed by virtual segments, the rectangle.
    let level = level_from(&up);
    let outline = room_outline(set, &planes, &level, cfg);
    watch.lap(&mut stats, "gravity, classification, outline");

    Ok(PlaneMap {
        planes,
        point_planes,
        up,
        up_given: up_given.is_some(),
        level_from_input: level,
        floor_height_m: classes.floor_height_m,
        ceiling_height_m: classes.ceiling_height_m,
        outline,
        stats,
    })
}

/// Steps 1-3, both passes: every point's region (or [`NO_PLANE`]), regions numbered from 0.
fn regions_in_cells(
    set: &ScanSet,
    cfg: &PlanesConfig,
    stats: &mut Stats,
) -> Result<(Vec<i32>, usize), PlanesError> {
    let finite: Vec<u32> = (0..set.points.len() as u32)
        .filter(|&i| set.points[i as usize].iter().all(|v| v.is_finite()))
        .collect();
    if finite.is_empty() {
        return Err(PlanesError::NoPoints);
    }
    let mut labels = vec![NO_PLANE; set.points.len()];
    let mut planes = Vec::new();
    extract(
        set,
        &finite,
        Pass::Coarse,
        cfg,
        &mut planes,
        &mut labels,
        stats,
    );
    if cfg.fine_cell_m > 0.0 {
        // Small planes from the points left over, which then take back their points from
        // the large planes crossing them (a table top cuts a chair's back).
        let rest: Vec<u32> = finite
            .iter()
            .copied()
            .filter(|&i| labels[i as usize] == NO_PLANE)
            .collect();
        let owned = extract(set, &rest, Pass::Fine, cfg, &mut planes, &mut labels, stats);
        reassign_to_nearer(
            &set.points,
            cfg.fine_cell_m,
            &owned,
            &planes,
            cfg.inlier_m,
            &mut labels,
        );
    }
    Ok((labels, planes.len()))
}

/// Step 4: the regions merged and split into surfaces, refined, small ones dropped.
fn surfaces(
    set: &ScanSet,
    (labels, count): &(Vec<i32>, usize),
    beams: &[BeamIndex],
    cfg: &PlanesConfig,
    stats: &mut Stats,
    watch: &mut Watch,
) -> Vec<Vec<u32>> {
    // One task per region: the floor's holds a third of the points, most hold a few hundred.
    let regions: Vec<RegionInfo> = members(labels, *count)
        .into_par_iter()
        .with_max_len(1)
        .filter_map(|m| RegionInfo::new(&set.points, m))
        .collect();
    watch.lap(stats, "regions' fits and hulls");
    let mut surfaces = merge_coplanar(set, &scan_boxes(set), beams, &regions, cfg);
    stats.surfaces = surfaces.len();
    watch.lap(stats, "coplanar merge");
    refine_surfaces(set, &mut surfaces);
    surfaces.retain(|s| s.len() >= cfg.min_plane_points);
    watch.lap(stats, "refinement");
    surfaces
}

/// Step 5: the planes' geometry, largest first, and each point's plane.
fn planes_of(set: &ScanSet, surfaces: &[Vec<u32>]) -> (Vec<PlaneGeometry>, Vec<i32>) {
    let mut geometry: Vec<(&Vec<u32>, PlaneGeometry)> = surfaces
        .iter()
        .zip(describe(set, surfaces))
        .filter_map(|(m, g)| Some((m, g?)))
        .collect();
    geometry.sort_by(|(_, a), (_, b)| {
        b.points
            .cmp(&a.points)
            .then(a.centroid.x.total_cmp(&b.centroid.x))
            .then(a.centroid.y.total_cmp(&b.centroid.y))
            .then(a.centroid.z.total_cmp(&b.centroid.z))
    });
    let mut point_planes = vec![NO_PLANE; set.points.len()];
    for (id, (m, _)) in geometry.iter().enumerate() {
        for &i in m.iter() {
            point_planes[i as usize] = id as i32;
        }
    }
    (geometry.into_iter().map(|(_, g)| g).collect(), point_planes)
}

/// Step 8: walls and wall candidates as 2D segments in the level frame, traced around the
/// first scan's position.
fn room_outline(
    set: &ScanSet,
    planes: &[DetectedPlane],
    level: &nalgebra::Rotation3<f64>,
    cfg: &PlanesConfig,
) -> crate::outline::Outline {
    let lines: Vec<WallLine> = planes
        .iter()
        .enumerate()
        .filter(|(_, p)| matches!(p.label, PlaneLabel::Wall | PlaneLabel::WallCandidate))
        .filter_map(|(id, p)| wall_line(id, p, level))
        .collect();
    let center = set.scans.first().map_or(Point2::origin(), |s| {
        let c = level * s.sensor_m;
        Point2::new(c.x, c.y)
    });
    outline(&lines, &center, cfg)
}

fn check(set: &ScanSet, cfg: &PlanesConfig) -> Result<(), PlanesError> {
    if let Some(problem) = cfg.problem() {
        return Err(PlanesError::Config(problem));
    }
    let claimed = set.scans.last().map_or(0, |s| s.points_end);
    let ordered = set
        .scans
        .windows(2)
        .all(|w| w[0].points_end <= w[1].points_end);
    if claimed != set.points.len() || !ordered {
        return Err(PlanesError::ScanRanges {
            claimed,
            actual: set.points.len(),
        });
    }
    Ok(())
}

/// The two passes of steps 1-3.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// Cells of [`PlanesConfig::cell_m`] over all finite points.
    Coarse,
    /// Cells of [`PlanesConfig::fine_cell_m`] over the points the coarse pass left over;
    /// its cells are kept for the points to go to the nearer plane afterwards.
    Fine,
}

impl Pass {
    /// The pass's place in the [`Stats`] figures, and its RANSAC seed.
    fn index(self) -> usize {
        match self {
            Pass::Coarse => 0,
            Pass::Fine => 1,
        }
    }

    /// The cell edge of the pass, metres.
    fn cell_m(self, cfg: &PlanesConfig) -> f64 {
        match self {
            Pass::Coarse => cfg.cell_m,
            Pass::Fine => cfg.fine_cell_m,
        }
    }

    /// Whether the pass returns the cells around its regions (see [`OwnedCells`]).
    fn keeps_owned_cells(self) -> bool {
        self == Pass::Fine
    }
}

/// One pass of cells, RANSAC + PCA, region growing and assignment over the points
/// `indices`; appends the regions' planes to `planes` and labels the points with their
/// index there; returns, for [`Pass::Fine`], the cells around the regions (see
/// [`OwnedCells`]; else none).
fn extract(
    set: &ScanSet,
    indices: &[u32],
    pass: Pass,
    cfg: &PlanesConfig,
    planes: &mut Vec<Plane>,
    labels: &mut [i32],
    stats: &mut Stats,
) -> OwnedCells {
    let first = planes.len();
    let k = pass.index();
    let grid = CellGrid::build(&set.points, indices, pass.cell_m(cfg));
    let cell_planes = fit_cells(&set.points, &grid, cfg, k as u64);
    let (regions, cell_region) = grow_regions(&grid, &cell_planes, cfg);
    let pass_planes: Vec<Plane> = regions.iter().map(|r| r.fit.plane).collect();
    let owners: Vec<Vec<u32>> = cell_region
        .iter()
        .map(|r| r.map(|r| vec![r]).unwrap_or_default())
        .collect();
    assign_points(
        &set.points,
        &grid,
        &pass_planes,
        &owners,
        cfg.inlier_m,
        first as i32,
        labels,
    );
    stats.cells[k] = grid.cells.len();
    stats.cell_planes[k] = cell_planes.iter().filter(|p| p.is_some()).count();
    stats.regions[k] = regions.len();
    let owned = if pass.keeps_owned_cells() {
        OwnedCells::new(&grid, &owners, first as u32)
    } else {
        OwnedCells::default()
    };
    planes.extend(pass_planes);
    owned
}

/// The box around each scan's sensor and points: no beam of the scan leaves it.
fn scan_boxes(set: &ScanSet) -> Vec<Aabb> {
    let ranges: Vec<_> = set.ranges().map(|(s, r)| (s.sensor_m, r)).collect();
    ranges
        .into_par_iter()
        .with_max_len(1)
        .map(|(sensor, range)| {
            let mut b = Aabb::empty();
            b.add(&sensor);
            for p in &set.points[range] {
                if p.iter().all(|v| v.is_finite()) {
                    b.add(&crate::assign::point(p));
                }
            }
            b
        })
        .collect()
}

/// A vertical plane as a segment in the level frame.
fn wall_line(id: usize, p: &DetectedPlane, level: &nalgebra::Rotation3<f64>) -> Option<WallLine> {
    let n = level * p.plane.normal;
    let n2 = Vector2::new(n.x, n.y).try_normalize(1e-6)?;
    let dir = Vector2::new(-n2.y, n2.x);
    let c = level * p.centroid;
    let c2 = Point2::new(c.x, c.y);
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in &p.hull {
        let q = level * v;
        let t = (Point2::new(q.x, q.y) - c2).dot(&dir);
        t0 = t0.min(t);
        t1 = t1.max(t);
    }
    if t0.is_nan() || t1.is_nan() || t1 <= t0 {
        return None;
    }
    Some(WallLine {
        segment: Segment2::new(c2 + dir * t0, c2 + dir * t1),
        plane: id,
        reaches_ceiling: p.touches_ceiling,
        reaches_floor: p.touches_floor,
    })
}

//! Coplanar merge: regions that lie on one plane are one surface unless the scan proves
//! them apart. A floor cut into pieces by the furniture standing on it is one floor again;
//! two table tops at the same height, the ceilings of two rooms, or a wall on both sides of
//! a full-height opening stay apart, and so does the floor of the next room seen through a
//! door.
//!
//! For each group of coplanar regions a raster is laid on their common plane
//! ([`PlaneGrid`]): the regions' points occupy it, every beam that crossed the plane to a
//! point beyond marks it seen through, and every large surface crossing it (a wall on a
//! floor, a partition against a wall) draws a barrier along the line where it meets the
//! plane. The connected sets of the raster are the surfaces.

use crate::assign::{distance, point};
use crate::barriers::{crosses, mark_barriers};
use crate::beam_index::BeamIndex;
use crate::chunked;
use crate::config::PlanesConfig;
use crate::hull::PlaneBasis;
use crate::input::{Aabb, ScanSet};
use crate::loose_points::LoosePoints;
use crate::plane_grid::PlaneGrid;
use crate::region::RegionInfo;
use hybridmap_geometry::{Plane, Point2};
use rayon::prelude::*;

/// The beams of every scan of `set` sorted by direction (for [`merge_coplanar`]).
pub fn beam_indices(set: &ScanSet) -> Vec<BeamIndex> {
    set.ranges()
        .map(|(scan, range)| (scan.sensor_m, range))
        .collect::<Vec<_>>()
        .into_par_iter()
        .with_max_len(1)
        .map(|(sensor, range)| BeamIndex::new(&set.points, range, sensor))
        .collect()
}

/// Merges and splits `regions` into surfaces; returns each surface's points. `beams` are
/// [`beam_indices`] of `set`.
pub fn merge_coplanar(
    set: &ScanSet,
    scan_boxes: &[Aabb],
    beams: &[BeamIndex],
    regions: &[RegionInfo],
    cfg: &PlanesConfig,
) -> Vec<Vec<u32>> {
    let groups = coplanar_groups(regions, cfg);
    let mut region_of = vec![u32::MAX; set.points.len()];
    for (r, region) in regions.iter().enumerate() {
        for &i in &region.members {
            region_of[i as usize] = r as u32;
        }
    }
    // Bucketed only when they may be adopted.
    let loose_indices = if cfg.adopt_loose_points {
        (0..set.points.len() as u32)
            .into_par_iter()
            .filter(|&i| {
                region_of[i as usize] == u32::MAX
                    && set.points[i as usize].iter().all(|v| v.is_finite())
            })
            .collect()
    } else {
        Vec::new()
    };
    let loose = LoosePoints::new(&set.points, loose_indices);
    let context = Context {
        loose: &loose,
        set,
        scan_boxes,
        beams,
        regions,
        groups: &groups,
        region_of: &region_of,
        cfg,
    };
    // One task per group: their sizes differ by orders of magnitude.
    let split: Vec<Vec<Surface>> = (0..groups.len())
        .into_par_iter()
        .with_max_len(1)
        .map(|g| context.surfaces_of_group(g))
        .collect();
    let mut surfaces: Vec<Surface> = split.into_iter().flatten().collect();
    // A point near two planes (where a floor meets a wall) goes to the nearer one.
    let mut claim: Vec<(f32, u32)> = vec![(f32::INFINITY, u32::MAX); set.points.len()];
    for (k, s) in surfaces.iter().enumerate() {
        for &(i, d) in &s.adopted {
            let c = &mut claim[i as usize];
            if d < c.0 {
                *c = (d, k as u32);
            }
        }
    }
    surfaces
        .par_iter_mut()
        .with_max_len(1)
        .enumerate()
        .for_each(|(k, s)| {
            let adopted = std::mem::take(&mut s.adopted);
            s.members.extend(
                adopted
                    .into_iter()
                    .filter(|&(i, _)| claim[i as usize].1 == k as u32)
                    .map(|(i, _)| i),
            );
            if chunked::is_large(s.members.len()) {
                s.members.par_sort_unstable();
            } else {
                s.members.sort_unstable();
            }
        });
    surfaces.into_iter().map(|s| s.members).collect()
}

/// A surface of one coplanar group: the points of its regions, and the points of no region
/// it adopted with their distance from its plane.
struct Surface {
    members: Vec<u32>,
    adopted: Vec<(u32, f32)>,
}

/// Where a group's points fell on its raster.
struct Occupancy {
    /// `(point, cell)` of each of the group's regions' points on the raster.
    cells: Vec<(u32, u32)>,
    /// Whether a cell holds points of the group's regions.
    region_occupied: Vec<bool>,
    /// `(point, distance from the plane, cell)` of each loose point on the raster.
    loose_cells: Vec<(u32, f32, u32)>,
}

impl Occupancy {
    /// The surfaces of the raster's connected sets `labels`, with their points; surfaces of
    /// at least half of `large_cells` region cells adopt the loose points in them.
    fn surfaces(self, labels: &[i32], large_cells: usize) -> Vec<Surface> {
        let count = labels
            .iter()
            .copied()
            .max()
            .map_or(0, |m| (m + 1).max(0) as usize);
        let mut surfaces: Vec<Surface> = (0..count)
            .map(|_| Surface {
                members: Vec::new(),
                adopted: Vec::new(),
            })
            .collect();
        for (i, c) in self.cells {
            let l = labels[c as usize];
            if l >= 0 {
                surfaces[l as usize].members.push(i);
            }
        }
        // Surfaces of half a large plane or more adopt.
        let mut region_cells = vec![0usize; count];
        for c in 0..self.region_occupied.len() {
            if self.region_occupied[c] && labels[c] >= 0 {
                region_cells[labels[c] as usize] += 1;
            }
        }
        for (i, d, c) in self.loose_cells {
            let l = labels[c as usize];
            if l >= 0 && region_cells[l as usize] >= large_cells / 2 {
                surfaces[l as usize].adopted.push((i, d));
            }
        }
        surfaces.retain(|s| !s.members.is_empty());
        surfaces
    }
}

/// What every group's split needs.
struct Context<'a> {
    set: &'a ScanSet,
    scan_boxes: &'a [Aabb],
    /// Each scan's points sorted by direction.
    beams: &'a [BeamIndex],
    regions: &'a [RegionInfo],
    groups: &'a [Vec<usize>],
    /// The region of each point (`u32::MAX`: none).
    region_of: &'a [u32],
    /// The finite points of no region.
    loose: &'a LoosePoints,
    cfg: &'a PlanesConfig,
}

/// Groups of regions whose planes agree in angle and offset (union-find over pairs);
/// each group sorted, groups in the order of their first region.
pub fn coplanar_groups(regions: &[RegionInfo], cfg: &PlanesConfig) -> Vec<Vec<usize>> {
    let n = regions.len();
    let cos = cfg.merge_angle_deg.to_radians().cos();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for (i, ri) in regions.iter().enumerate() {
        let (pi, ci) = (&ri.fit.plane, &ri.fit.centroid);
        for (j, rj) in regions.iter().enumerate().skip(i + 1) {
            let (pj, cj) = (&rj.fit.plane, &rj.fit.centroid);
            let coplanar = pi.normal.dot(&pj.normal).abs() >= cos
                && distance(pi, cj).abs() <= cfg.merge_offset_m
                && distance(pj, ci).abs() <= cfg.merge_offset_m;
            if coplanar {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of = vec![usize::MAX; n];
    for i in 0..n {
        let r = root(&mut parent, i);
        if group_of[r] == usize::MAX {
            group_of[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[group_of[r]].push(i);
    }
    groups
}

impl Context<'_> {
    /// The surfaces of coplanar group `g`.
    fn surfaces_of_group(&self, g: usize) -> Vec<Surface> {
        let (regions, cfg) = (self.regions, self.cfg);
        let group = &self.groups[g];
        let Some(plane) = self.common_plane(group) else {
            return Vec::new();
        };
        let basis = PlaneBasis::new(plane);
        let (mut lo, mut hi, extent) = self.hull_bounds(group, &basis);
        if !(lo.x.is_finite() && hi.x.is_finite()) {
            return Vec::new();
        }
        let loose = self.loose_near(group, &plane, &basis, (lo, hi));
        for (_, _, q) in &loose {
            lo = lo.inf(q);
            hi = hi.sup(q);
        }
        // The raster covers them, the beams are followed only towards the regions: beyond,
        // the loose points join across what was not observed, within the bridge.
        let mut grid = PlaneGrid::new(basis, lo, hi, cfg.surface_grid_m);
        let occupancy = self.occupy(group, loose, &mut grid);
        // The large surfaces crossing the plane; what they hide is not in shadow.
        let crossing = self.crossing(g, &plane);
        let mut hides = vec![true; regions.len()];
        for &r in crossing.iter().flatten() {
            hides[r] = false;
        }
        self.mark_beams(&extent, &plane, &hides, &mut grid);

        for large in &crossing {
            mark_barriers(&plane, regions, large, &mut grid, cfg);
        }

        let bridge_cells = (cfg.bridge_m / (2.0 * grid.cell_m)).round() as usize;
        let large_cells = (cfg.large_plane_m2 / (grid.cell_m * grid.cell_m)).ceil() as usize;
        let labels = grid.components(cfg.see_through_beams, bridge_cells, large_cells);
        occupancy.surfaces(&labels, large_cells)
    }

    /// The common plane of a group, from all its regions' points.
    fn common_plane(&self, group: &[usize]) -> Option<Plane> {
        let regions = self.regions;
        let mut moments = regions[group[0]].moments;
        for &r in &group[1..] {
            moments.merge(&regions[r].moments);
        }
        moments.fit().map(|fit| fit.plane)
    }

    /// The in-plane box `(lo, hi)` of the hulls of a group's regions, and their box in
    /// space.
    fn hull_bounds(&self, group: &[usize], basis: &PlaneBasis) -> (Point2, Point2, Aabb) {
        let mut lo = Point2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut extent = Aabb::empty();
        for &r in group {
            for v in &self.regions[r].hull.vertices {
                let q = basis.coords_of(v);
                lo = lo.inf(&q);
                hi = hi.sup(&q);
                extent.add(v);
            }
        }
        (lo, hi, extent)
    }

    /// Points of no region on the plane, `(index, distance from the plane, in-plane
    /// coordinates)`, within reach of the in-plane box `(lo, hi)` of the group's regions:
    /// the sparse far parts of a surface, seen at ranges where no cell held enough of them
    /// for a plane of its own. They join the surface they connect to; alone they make none.
    fn loose_near(
        &self,
        group: &[usize],
        plane: &Plane,
        basis: &PlaneBasis,
        (lo, hi): (Point2, Point2),
    ) -> Vec<(u32, f32, Point2)> {
        let (set, regions, cfg) = (self.set, self.regions, self.cfg);
        // Only surfaces of half a large plane or more adopt (below): the legs of a chair lie
        // within the band of its back.
        let hull_area: f64 = group.iter().map(|&r| regions[r].hull.area_m2).sum();
        let mut loose: Vec<(u32, f32, Point2)> = Vec::new();
        if cfg.adopt_loose_points && hull_area >= 0.5 * cfg.large_plane_m2 {
            self.loose.for_each_near(plane, cfg.inlier_m, |i| {
                let p = point(&set.points[i as usize]);
                let d = distance(plane, &p).abs();
                if d <= cfg.inlier_m {
                    loose.push((i, d as f32, basis.coords_of(&p)));
                }
            });
        }
        // Within reach of the box of the regions only.
        let reach = nalgebra::Vector2::repeat(cfg.loose_reach_m);
        let (near_lo, near_hi) = (lo - reach, hi + reach);
        loose.retain(|(_, _, q)| {
            q.x >= near_lo.x && q.y >= near_lo.y && q.x <= near_hi.x && q.y <= near_hi.y
        });
        loose
    }

    /// Counts the group's points and the loose points into the raster's occupied cells.
    fn occupy(
        &self,
        group: &[usize],
        loose: Vec<(u32, f32, Point2)>,
        grid: &mut PlaneGrid,
    ) -> Occupancy {
        let set = self.set;
        let basis = grid.basis;
        // Occupied: the group's points.
        let mut cells: Vec<(u32, u32)> = Vec::new();
        for &r in group {
            for &i in &self.regions[r].members {
                if let Some(c) = grid.cell(&basis.coords_of(&point(&set.points[i as usize]))) {
                    grid.occupied[c] += 1;
                    cells.push((i, c as u32));
                }
            }
        }
        let mut region_occupied = vec![false; grid.occupied.len()];
        for &(_, c) in &cells {
            region_occupied[c as usize] = true;
        }
        let mut loose_cells: Vec<(u32, f32, u32)> = Vec::with_capacity(loose.len());
        for (i, d, q) in loose {
            if let Some(c) = grid.cell(&q) {
                grid.occupied[c] += 1;
                loose_cells.push((i, d, c as u32));
            }
        }
        Occupancy {
            cells,
            region_occupied,
            loose_cells,
        }
    }

    /// For every group but `g`, its regions that are large surfaces crossing `plane`.
    fn crossing(&self, g: usize, plane: &Plane) -> Vec<Vec<usize>> {
        let (set, regions, cfg) = (self.set, self.regions, self.cfg);
        self.groups
            .iter()
            .enumerate()
            .filter(|&(o, _)| o != g)
            .map(|(_, other)| {
                other
                    .iter()
                    .copied()
                    .filter(|&r| crosses(plane, &regions[r], &set.points, cfg))
                    .collect()
            })
            .collect()
    }

    /// Follows every beam of the scans towards the plane's extent: one ending beyond the
    /// plane marks where it passed through it, one ending in front of it (on a region that
    /// `hides`: not a stray point, not a wall crossing the plane) marks where it would have
    /// met it.
    fn mark_beams(&self, extent: &Aabb, plane: &Plane, hides: &[bool], grid: &mut PlaneGrid) {
        let margin = self.cfg.see_through_margin_m;
        let n = plane.normal;
        for (((scan, _), bounds), beams) in self.set.ranges().zip(self.scan_boxes).zip(self.beams) {
            if !bounds.overlaps(extent, grid.cell_m) {
                continue;
            }
            let o = scan.sensor_m;
            let s_o = distance(plane, &o);
            if s_o.abs() <= margin {
                continue;
            }
            let sign = s_o.signum();
            let reach = s_o.abs() - margin;
            // In single precision, relative to the sensor: 5 cm cells need no more.
            let (nf, df) = (n.map(|v| (v * sign) as f32), (plane.d * sign) as f32);
            let (mf, rf) = (margin as f32, reach as f32);
            let s_of = s_o.abs() as f32;
            let of = o.coords.map(|v| v as f32);
            let (uf, vf) = (
                grid.basis.u.map(|v| v as f32),
                grid.basis.v.map(|v| v as f32),
            );
            let (ou, ov) = (
                (o.coords.dot(&grid.basis.u) - grid.min.x) as f32,
                (o.coords.dot(&grid.basis.v) - grid.min.y) as f32,
            );
            let inv_cell = (1.0 / grid.cell_m) as f32;
            let (gw, gh) = (grid.width, grid.height);
            let (through, shadow) = (&mut grid.through, &mut grid.shadow);
            let mut visit = |i: u32, p: &[f32; 3]| {
                let sf = nf.x * p[0] + nf.y * p[1] + nf.z * p[2] - df;
                let beyond = sf < -mf;
                if !(beyond || (sf > mf && sf < rf)) {
                    return;
                }
                if !beyond {
                    let r = self.region_of[i as usize];
                    if r == u32::MAX || !hides[r as usize] {
                        return;
                    }
                }
                // Where the beam meets the plane, in the raster's cells.
                let t = s_of / (s_of - sf);
                let d = nalgebra::Vector3::new(p[0] - of.x, p[1] - of.y, p[2] - of.z) * t;
                let (x, y) = ((ou + d.dot(&uf)) * inv_cell, (ov + d.dot(&vf)) * inv_cell);
                if !(x >= 0.0 && y >= 0.0 && x < gw as f32 && y < gh as f32) {
                    return;
                }
                let c = y as usize * gw + x as usize;
                let count = if beyond {
                    &mut through[c]
                } else {
                    &mut shadow[c]
                };
                *count = count.saturating_add(1);
            };
            // Only beams towards the plane's extent can mark it: those within its range of
            // azimuth and elevation, or where azimuth does not bound it (the sensor above a
            // floor), those heading for the plane.
            let (lo, hi) = (
                extent.min.coords.add_scalar(-grid.cell_m),
                extent.max.coords.add_scalar(grid.cell_m),
            );
            if !beams.for_each_towards_box(&o, &lo, &hi, &mut visit) {
                beams.for_each_heading(&(-n * sign), &mut visit);
            }
        }
    }
}

//! The tour's planning grid: the clearance to the nearest obstacle in every cell of the
//! world's plan, and which cells the robot can reach from which.

use super::TourError;
use crate::config::MotionConfig;
use hybridmap_geometry::{Point2, squared_distance_transform};
use hybridmap_world::World;

/// A grid over the world's plan: clearance to the nearest obstacle in every cell.
pub(super) struct Grid {
    pub(super) x0: f64,
    pub(super) y0: f64,
    pub(super) res: f64,
    pub(super) w: usize,
    pub(super) h: usize,
    pub(super) clearance_m: Vec<f64>,
}

impl Grid {
    pub(super) fn build(world: &World, cfg: &MotionConfig) -> Result<Grid, TourError> {
        let res = cfg.planning_resolution_m.max(0.01);
        let (mut lo, mut hi) = (
            Point2::new(f64::INFINITY, f64::INFINITY),
            Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for r in &world.rooms {
            if let Some((a, b)) = r.polygon.bounds() {
                lo = Point2::new(lo.x.min(a.x), lo.y.min(a.y));
                hi = Point2::new(hi.x.max(b.x), hi.y.max(b.y));
            }
        }
        let (x0, y0) = (lo.x - 0.5, lo.y - 0.5);
        let (w_cells, h_cells) = (
            (((hi.x - lo.x) + 1.0) / res).ceil(),
            (((hi.y - lo.y) + 1.0) / res).ceil(),
        );
        // Checked before anything is sized by it (a world of no rooms has an empty grid).
        let cells = w_cells * h_cells;
        if lo.x <= hi.x && cells > cfg.max_planning_cells as f64 {
            return Err(TourError::TooLarge {
                width_m: hi.x - lo.x,
                height_m: hi.y - lo.y,
                resolution_m: res,
                cells,
                limit: cfg.max_planning_cells,
            });
        }
        let (w, h) = (w_cells as usize, h_cells as usize);
        let mut free = vec![false; w * h];
        for (i, f) in free.iter_mut().enumerate() {
            let p = Point2::new(
                x0 + (i % w) as f64 * res + res / 2.0,
                y0 + (i / w) as f64 * res + res / 2.0,
            );
            *f = world.from_floor_plan || world.rooms.iter().any(|r| r.polygon.contains(&p));
        }
        for o in &world.obstacles {
            if o.z_min_m >= world.floor_z_m + cfg.robot_height_m {
                continue;
            }
            let Some((a, b)) = o.footprint.bounds() else {
                continue;
            };
            let c0 = (((a.x - x0) / res).floor().max(0.0) as usize).min(w);
            let c1 = (((b.x - x0) / res).ceil().max(0.0) as usize).min(w);
            let r0 = (((a.y - y0) / res).floor().max(0.0) as usize).min(h);
            let r1 = (((b.y - y0) / res).ceil().max(0.0) as usize).min(h);
            for r in r0..r1 {
                for c in c0..c1 {
                    let p = Point2::new(
                        x0 + c as f64 * res + res / 2.0,
                        y0 + r as f64 * res + res / 2.0,
                    );
                    if o.footprint.contains(&p) {
                        free[r * w + c] = false;
                    }
                }
            }
        }
        let clearance_m = squared_distance_transform(&free, w, h)
            .into_iter()
            .map(|d2| d2.sqrt() * res)
            .collect();
        Ok(Grid {
            x0,
            y0,
            res,
            w,
            h,
            clearance_m,
        })
    }

    pub(super) fn cell(&self, p: &Point2) -> Option<usize> {
        let c = ((p.x - self.x0) / self.res).floor();
        let r = ((p.y - self.y0) / self.res).floor();
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.w && (r as usize) < self.h)
            .then(|| r as usize * self.w + c as usize)
    }

    pub(super) fn center(&self, i: usize) -> Point2 {
        Point2::new(
            self.x0 + (i % self.w) as f64 * self.res + self.res / 2.0,
            self.y0 + (i / self.w) as f64 * self.res + self.res / 2.0,
        )
    }

    /// The traversable cell nearest to `p` within `radius_m`.
    pub(super) fn nearest_traversable(
        &self,
        p: &Point2,
        min_clearance: f64,
        search_m: f64,
    ) -> Option<usize> {
        let k = (search_m / self.res).ceil() as i64;
        let here = self.cell(p)?;
        let (hc, hr) = ((here % self.w) as i64, (here / self.w) as i64);
        let mut best: Option<(f64, usize)> = None;
        for dr in -k..=k {
            for dc in -k..=k {
                let (c, r) = (hc + dc, hr + dr);
                if c < 0 || r < 0 || c as usize >= self.w || r as usize >= self.h {
                    continue;
                }
                let i = r as usize * self.w + c as usize;
                let d = (self.center(i) - p).norm();
                if self.clearance_m[i] >= min_clearance
                    && d <= search_m
                    && best.is_none_or(|(bd, _)| d < bd)
                {
                    best = Some((d, i));
                }
            }
        }
        best.map(|(_, i)| i)
    }
}

/// A label per cell: the 8-connected component of the cells with at least `radius_m` of
/// clearance it belongs to (the moves of the tour's search), `u32::MAX` for the others.
pub(super) fn traversable_components(grid: &Grid, radius_m: f64) -> Vec<u32> {
    let n = grid.w * grid.h;
    let mut label = vec![u32::MAX; n];
    let mut next = 0;
    let mut stack = Vec::new();
    for seed in 0..n {
        if label[seed] != u32::MAX || grid.clearance_m[seed] < radius_m {
            continue;
        }
        label[seed] = next;
        stack.push(seed);
        while let Some(i) = stack.pop() {
            let (c, r) = ((i % grid.w) as i64, (i / grid.w) as i64);
            for dr in -1..=1 {
                for dc in -1..=1 {
                    let (c2, r2) = (c + dc, r + dr);
                    if c2 < 0 || r2 < 0 || c2 as usize >= grid.w || r2 as usize >= grid.h {
                        continue;
                    }
                    let j = r2 as usize * grid.w + c2 as usize;
                    if label[j] == u32::MAX && grid.clearance_m[j] >= radius_m {
                        label[j] = next;
                        stack.push(j);
                    }
                }
            }
        }
        next += 1;
    }
    label
}

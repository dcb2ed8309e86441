//! The particle filter: motion, scan-matched proposal, weighting, resampling, map updates.

use crate::config::SlamConfig;
use crate::grid::Grid;
use crate::motion_model;
use crate::observation::{Observation, ScanPoints};
use crate::path::{self, PathNode};
use crate::scan_matcher;
use crate::wall_correction::{WallMap, apply, scan_segments};
use hybridmap_geometry::Pose2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::Arc;

/// One hypothesis: a pose, a weight, a map and the path that led there.
#[derive(Clone)]
pub struct Particle {
    /// Current pose in the map frame.
    pub pose: Pose2,
    /// Log of the weight accumulated since the last resampling.
    pub log_weight: f64,
    /// The particle's own map.
    pub map: Grid,
    /// Poses at every update so far.
    pub path: Option<Arc<PathNode>>,
}

/// The set of particles and its bookkeeping.
pub struct ParticleFilter {
    cfg: SlamConfig,
    /// The particles.
    pub particles: Vec<Particle>,
    /// Updates done.
    pub updates: usize,
    /// Resamplings done.
    pub resamples: usize,
    /// The walls mapped for the wall correction (empty when it is off).
    pub walls: WallMap,
    /// Updates whose pose the walls corrected.
    pub wall_corrections: usize,
}

fn stream(seed: u64, update: usize, particle: usize) -> ChaCha8Rng {
    let mut z = seed ^ 0x51a7_0000_0000_0000 ^ ((update as u64) << 20) ^ particle as u64;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ChaCha8Rng::seed_from_u64(z ^ (z >> 31))
}

/// Records the beams in a map, seen from `pose`.
pub(crate) fn integrate(map: &mut Grid, pose: &Pose2, beams: &ScanPoints) {
    if beams.is_empty() {
        return;
    }
    let world: Vec<((f64, f64), (f64, f64))> = beams
        .origins
        .iter()
        .zip(&beams.ends)
        .map(|(o, e)| {
            let (a, b) = (pose.transform_point(*o), pose.transform_point(*e));
            ((a.x, a.y), (b.x, b.y))
        })
        .collect();
    map.reserve_covering(std::iter::once((pose.x, pose.y)).chain(world.iter().map(|w| w.1)));
    for (a, b) in world {
        map.integrate_beam(a, b, true);
    }
}

impl ParticleFilter {
    /// All particles at `start` with empty maps.
    pub fn new(cfg: &SlamConfig, start: Pose2) -> Self {
        let p = Particle {
            pose: start,
            log_weight: 0.0,
            map: Grid::new(cfg.resolution_m, cfg.max_extent_m),
            path: None,
        };
        ParticleFilter {
            cfg: cfg.clone(),
            particles: vec![p; cfg.particles.max(1)],
            updates: 0,
            resamples: 0,
            walls: WallMap::default(),
            wall_corrections: 0,
        }
    }

    /// One update with the odometry moving from `odom_from` to `odom_to` and what was seen
    /// there: motion, scan-matched proposal and weight per particle, resampling, the wall
    /// correction (when on), then the scan into every particle's path and map.
    pub fn update(&mut self, odom_from: &Pose2, odom_to: &Pose2, obs: &Observation) {
        let update = self.updates;
        let first = update == 0;
        if !first {
            let cfg = &self.cfg;
            self.particles
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, p)| {
                    let mut rng = stream(cfg.seed, update, i);
                    let guess = motion_model::sample(&p.pose, odom_from, odom_to, cfg, &mut rng);
                    let (pose, fit) = scan_matcher::optimize(&p.map, &guess, &obs.matched, cfg);
                    // Without enough structure to match, trust the motion model.
                    if fit.matched * 5 >= obs.matched.len() {
                        p.pose = pose;
                        p.log_weight += fit.log_likelihood;
                    } else {
                        p.pose = guess;
                        p.log_weight +=
                            scan_matcher::fit(&p.map, &guess, &obs.matched, cfg).log_likelihood;
                    }
                });
            self.resample_if_needed(update);
        }
        if self.cfg.walls.enabled {
            self.correct_by_walls(obs);
        }
        self.particles.par_iter_mut().for_each(|p| {
            p.path = path::push(&p.path, p.pose, update);
            integrate(&mut p.map, &p.pose, &obs.beams);
        });
        self.updates += 1;
    }

    /// Corrects every particle by the walls the best one's scan matches, then maps the
    /// scan's walls from the corrected best pose.
    fn correct_by_walls(&mut self, obs: &Observation) {
        let cfg = &self.cfg.walls;
        let segments = scan_segments(&obs.beams.ends, cfg);
        let best = self.best_index();
        let about = self.particles[best].pose;
        if let Some(c) = self.walls.correction(&segments, &about, cfg) {
            for p in &mut self.particles {
                p.pose = apply(&c, &about, &p.pose);
            }
            self.wall_corrections += 1;
        }
        let corrected = self.particles[best].pose;
        self.walls.add(&segments, &corrected, cfg);
    }

    /// Normalized weights, smoothed: `exp((l - l_max) / gain)`.
    pub fn weights(&self) -> Vec<f64> {
        let lmax = self
            .particles
            .iter()
            .map(|p| p.log_weight)
            .fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = self
            .particles
            .iter()
            .map(|p| ((p.log_weight - lmax) / self.cfg.weight_gain).exp())
            .collect();
        let sum: f64 = w.iter().sum();
        w.into_iter().map(|x| x / sum).collect()
    }

    fn resample_if_needed(&mut self, update: usize) {
        let w = self.weights();
        let neff = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
        if neff >= self.cfg.resample_threshold * self.particles.len() as f64 {
            return;
        }
        // Systematic resampling: one random offset, evenly spaced pointers.
        let n = self.particles.len();
        let mut rng = stream(self.cfg.seed, update, usize::MAX >> 1);
        let start: f64 = rng.random::<f64>() / n as f64;
        let mut chosen = Vec::with_capacity(n);
        let (mut cumulative, mut j) = (w[0], 0);
        for k in 0..n {
            let u = start + k as f64 / n as f64;
            while u > cumulative && j + 1 < n {
                j += 1;
                cumulative += w[j];
            }
            chosen.push(j);
        }
        self.particles = chosen
            .into_iter()
            .map(|j| Particle {
                log_weight: 0.0,
                ..self.particles[j].clone()
            })
            .collect();
        self.resamples += 1;
    }

    /// The particle of highest weight (the first of them on ties).
    pub fn best(&self) -> &Particle {
        &self.particles[self.best_index()]
    }

    fn best_index(&self) -> usize {
        let w = self.weights();
        let mut best = 0;
        for (i, x) in w.iter().enumerate() {
            if *x > w[best] {
                best = i;
            }
        }
        best
    }

    /// Distinct tiles over all particles' maps, and the bytes they take.
    pub fn map_memory_bytes(&self) -> usize {
        let mut ids: Vec<usize> = self
            .particles
            .iter()
            .flat_map(|p| p.map.tile_ids())
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids.len() * Grid::TILE_BYTES
    }
}

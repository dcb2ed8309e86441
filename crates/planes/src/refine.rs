//! Points off a plane by more than their beam's noise leave it: the edge of a table's
//! board, 3 cm below its top, lies within the inlier distance of the top, but a beam's range
//! noise moves a point of the top only by `sigma * |cos(incidence)|` along the normal. A
//! point farther off the plane than three times that (at least 5 mm) is on something else:
//! the board's edge, the wall behind a sideboard, what stands on a table. Each surface is
//! refitted to the points within that band first.
//!
//! The noise is estimated from the points in front of the large planes, which only noise
//! puts there; where the sensor positions do not explain it (a registered cloud without
//! its viewpoints) a plain distance noise is used instead.

use crate::assign::{distance, moments_of, point};
use crate::chunked;
use crate::input::ScanSet;
use hybridmap_geometry::{Plane, Point3};
use rayon::prelude::*;

/// Points behind a plane by less than this always stay, metres (the plane's own flatness).
const MIN_DEPTH_M: f64 = 0.005;
/// Beams this oblique or more are left out of the noise estimate.
const MIN_COSINE: f64 = 0.3;
/// Planes with at least this many points inform the noise estimate.
const MIN_ESTIMATE_POINTS: usize = 1000;

/// For each point of `members`: its signed distance from `plane` (positive towards its
/// sensor) and the cosine of its beam's incidence.
fn residuals(set: &ScanSet, members: &[u32], plane: &Plane) -> Vec<(f64, f64)> {
    // Members are in point order: the scan (end, sensor, side) changes only forwards.
    let mut current: Option<(usize, Point3, f64)> = None;
    let mut out = Vec::with_capacity(members.len());
    for &i in members {
        let i = i as usize;
        if current.is_none_or(|(end, _, _)| i >= end) {
            let scan = set.scans.partition_point(|s| s.points_end <= i);
            let (end, sensor) = set
                .scans
                .get(scan)
                .map_or((usize::MAX, Point3::origin()), |s| {
                    (s.points_end, s.sensor_m)
                });
            current = Some((end, sensor, distance(plane, &sensor).signum()));
        }
        let (_, sensor, side) = current.unwrap_or((0, Point3::origin(), 1.0));
        let p = point(&set.points[i]);
        let u = p - sensor;
        let len = u.norm();
        let cos = if len > 1e-9 {
            u.dot(&plane.normal).abs() / len
        } else {
            1.0
        };
        out.push((distance(plane, &p) * side, cos));
    }
    out
}

/// The noise of the points about their planes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Noise {
    /// Standard deviation, metres: of the range when `along_beams`, else of the distance.
    sigma: f64,
    /// Whether the noise runs along the beams (the sensor positions explain it).
    along_beams: bool,
}

/// How far a point may lie from the plane given its beam: three times the noise along the
/// normal, at least [`MIN_DEPTH_M`].
fn tolerance(noise: Noise, cos: f64) -> f64 {
    let along_normal = if noise.along_beams {
        noise.sigma * cos
    } else {
        noise.sigma
    };
    (3.0 * along_normal).max(MIN_DEPTH_M)
}

/// Refits each surface to its points within the noise of the plane, then removes the
/// points lying farther off it than their beams' noise.
pub fn refine_surfaces(set: &ScanSet, surfaces: &mut [Vec<u32>]) {
    // One task per surface, so that the small ones go to whichever thread is free.
    let fits: Vec<Option<Plane>> = surfaces
        .par_iter()
        .with_max_len(1)
        .map(|m| moments_of(&set.points, m).fit().map(|f| f.plane))
        .collect();
    let first: Vec<Option<Vec<(f64, f64)>>> = surfaces
        .par_iter()
        .with_max_len(1)
        .zip(&fits)
        .map(|(m, f)| f.as_ref().map(|f| residuals(set, m, f)))
        .collect();
    let Some(sigma) = noise(&first, surfaces) else {
        return;
    };
    surfaces
        .par_iter_mut()
        .with_max_len(1)
        .zip(first)
        .for_each(|(members, r)| {
            let Some(r) = r else { return };
            // Refit to the points within the noise, then keep those within it of the new plane.
            let core: Vec<u32> = members
                .iter()
                .zip(&r)
                .filter(|(_, (d, c))| d.abs() <= tolerance(sigma, *c))
                .map(|(&i, _)| i)
                .collect();
            let Some(fit) = moments_of(&set.points, &core).fit() else {
                return;
            };
            let r = residuals(set, members, &fit.plane);
            *members = members
                .iter()
                .zip(&r)
                .filter(|(_, (d, c))| d.abs() <= tolerance(sigma, *c))
                .map(|(&i, _)| i)
                .collect();
        });
}

/// The noise from the points in front of large planes, which only noise puts there. If
/// glancing beams scatter their points much less about the plane than frontal ones, the
/// noise runs along the beams and `sigma` is the range noise, `median(d / cos)`; otherwise
/// (the sensor positions are not known) it is the plain `median(d)`.
fn noise(all: &[Option<Vec<(f64, f64)>>], members: &[Vec<u32>]) -> Option<Noise> {
    // The residuals of the large planes in chunks, gone through in parallel.
    let chunks: Vec<&[(f64, f64)]> = all
        .iter()
        .zip(members)
        .filter(|(_, m)| m.len() >= MIN_ESTIMATE_POINTS)
        .filter_map(|(r, _)| r.as_deref())
        .flat_map(|r| r.chunks(chunked::CHUNK))
        .collect();
    // Of the points in front (d > 0): d of glancing beams, d of frontal ones, the range
    // noise d / cos of the beams not too oblique, and d of all.
    let [glancing, frontal, along, plain] = medians(&chunks, |d, c| {
        [
            (c < 0.4).then_some(d),
            (c > 0.7).then_some(d),
            (c >= MIN_COSINE).then(|| d / c),
            Some(d),
        ]
    });
    let along_beams = matches!((glancing, frontal), (Some(g), Some(f)) if g < 0.8 * f);
    let sigma = if along_beams { along? } else { plain? };
    Some(Noise {
        sigma: 1.4826 * sigma,
        along_beams,
    })
}

/// Mantissa bits kept in the buckets of [`medians`].
const BUCKET_MANTISSA_BITS: u32 = 6;
/// The bucket of the smallest value [`medians`] tells apart (smaller ones share it).
const BUCKET_LOW: f64 = 1e-9;
/// The bucket of the largest value told apart (larger ones share it).
const BUCKET_HIGH: f64 = 1e3;

/// The bucket of a positive value: its leading bits (exponent, then mantissa), which order
/// positive floats as their values, counted from [`BUCKET_LOW`]'s and clamped to the range.
fn bucket(v: f64) -> usize {
    let key = |v: f64| (v.to_bits() >> (52 - BUCKET_MANTISSA_BITS)) as i64;
    (key(v).clamp(key(BUCKET_LOW), key(BUCKET_HIGH)) - key(BUCKET_LOW)) as usize
}

/// For each of `K` sets of positive values, its median (the element of rank `n / 2`);
/// `None` for a set of fewer than 50. Point `(d, cos)` of `chunks` (those with `d > 0`)
/// puts `values(d, cos)[k]` into set `k`, where there is one. Exact, in two parallel
/// passes and without gathering the sets: the values are counted by [`bucket`], then
/// those of the bucket holding the median are gathered and the median found among them.
fn medians<const K: usize>(
    chunks: &[&[(f64, f64)]],
    values: impl Fn(f64, f64) -> [Option<f64>; K] + Sync,
) -> [Option<f64>; K] {
    let buckets = bucket(BUCKET_HIGH) + 1;
    let for_each_value = |r: &[(f64, f64)], f: &mut dyn FnMut(usize, f64)| {
        for &(d, c) in r {
            if d > 0.0 {
                for (k, v) in values(d, c).into_iter().enumerate() {
                    if let Some(v) = v {
                        f(k, v);
                    }
                }
            }
        }
    };
    let counts = chunks
        .par_iter()
        .fold(
            || vec![0u32; K * buckets],
            |mut counts, r| {
                for_each_value(r, &mut |k, v| counts[k * buckets + bucket(v)] += 1);
                counts
            },
        )
        .reduce_with(|mut a, b| {
            a.iter_mut().zip(&b).for_each(|(a, b)| *a += b);
            a
        })
        .unwrap_or_default();
    // Each set's bucket of its median, and the median's rank within it.
    let mut wanted: [Option<(usize, usize)>; K] = [None; K];
    for (k, w) in wanted.iter_mut().enumerate() {
        let counts =
            &counts[(k * buckets).min(counts.len())..((k + 1) * buckets).min(counts.len())];
        let n: usize = counts.iter().map(|&c| c as usize).sum();
        if n < 50 {
            continue;
        }
        let mut rank = n / 2;
        for (b, &c) in counts.iter().enumerate() {
            if rank < c as usize {
                *w = Some((b, rank));
                break;
            }
            rank -= c as usize;
        }
    }
    let gathered = chunks
        .par_iter()
        .fold(
            || vec![Vec::new(); K],
            |mut sets: Vec<Vec<f64>>, r| {
                for_each_value(r, &mut |k, v| {
                    if wanted[k].is_some_and(|(b, _)| b == bucket(v)) {
                        sets[k].push(v);
                    }
                });
                sets
            },
        )
        .reduce_with(|mut a, b| {
            a.iter_mut().zip(b).for_each(|(a, b)| a.extend(b));
            a
        })
        .unwrap_or_default();
    let mut out = [None; K];
    for (k, (w, mut set)) in wanted.iter().zip(gathered).enumerate() {
        if let Some((_, rank)) = *w {
            let (_, m, _) = set.select_nth_unstable_by(rank, f64::total_cmp);
            out[k] = Some(*m);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted_median(mut v: Vec<f64>) -> Option<f64> {
        if v.len() < 50 {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(v[v.len() / 2])
    }

    #[test]
    fn medians_by_buckets_are_the_exact_medians() {
        // Values over many octaves, some beyond the buckets' range, many repeated.
        let mut next = crate::test_rng::uniform(7);
        for n in [0, 49, 60, 1000, 3 * chunked::CHUNK + 5] {
            let residuals: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let d = match i % 5 {
                        0 => 1e-12 * next(),
                        1 => 1e4 * (1.0 + next()),
                        2 => 0.003,
                        _ => 0.02 * (next() - 0.3),
                    };
                    (d, next())
                })
                .collect();
            let chunks: Vec<&[(f64, f64)]> = residuals.chunks(chunked::CHUNK).collect();
            let values = |d: f64, c: f64| [(c < 0.5).then_some(d), Some(d / (c + 0.1))];
            let got = medians(&chunks, values);
            for (k, got) in got.iter().enumerate() {
                let set: Vec<f64> = residuals
                    .iter()
                    .filter(|(d, _)| *d > 0.0)
                    .filter_map(|&(d, c)| values(d, c)[k])
                    .collect();
                assert_eq!(*got, sorted_median(set), "n {n}, set {k}");
            }
        }
    }
}

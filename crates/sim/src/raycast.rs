//! Ray casting against a triangle soup through a bounding volume hierarchy.
//!
//! The hierarchy is built top-down with the surface area heuristic over binned centroids,
//! stored flat (children of a node side by side), and traversed near child first. Geometry
//! is held in `f32`: at indoor ranges that is micrometre precision, far below sensor noise.

// Loops over the three axes index several arrays at once; indices read clearer than zips.
#![allow(clippy::needless_range_loop)]

use hybridmap_geometry::{Point3, Vector3};
use hybridmap_world::Triangle;

/// Where a ray first meets the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (unit) ray direction, metres.
    pub range_m: f64,
    /// Id of the surface hit.
    pub surface: u32,
    /// Unit normal of the triangle hit (either side).
    pub normal: Vector3,
}

#[derive(Clone, Copy)]
struct Aabb {
    min: [f32; 3],
    max: [f32; 3],
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: [f32::INFINITY; 3],
        max: [f32::NEG_INFINITY; 3],
    };

    fn grow(&mut self, p: &[f32; 3]) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    fn merge(&mut self, o: &Aabb) {
        self.grow(&o.min);
        self.grow(&o.max);
    }

    fn half_area(&self) -> f32 {
        let d = [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ];
        if d[0] < 0.0 {
            return 0.0;
        }
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }

    /// Entry distance of the ray into the box, if it enters before `t_max`.
    #[inline]
    fn entry(&self, origin: &[f32; 3], inv_dir: &[f32; 3], t_max: f32) -> Option<f32> {
        let mut t0 = 0.0f32;
        let mut t1 = t_max;
        for k in 0..3 {
            let a = (self.min[k] - origin[k]) * inv_dir[k];
            let b = (self.max[k] - origin[k]) * inv_dir[k];
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            // NaN (0 * inf on a slab face) compares false and leaves the interval as is.
            if lo > t0 {
                t0 = lo;
            }
            if hi < t1 {
                t1 = hi;
            }
        }
        (t0 <= t1).then_some(t0)
    }
}

#[derive(Clone, Copy)]
struct Node {
    bounds: Aabb,
    /// First triangle (leaf) or left child (interior; the right child follows it).
    first: u32,
    /// Triangles in a leaf; 0 for an interior node.
    count: u32,
}

#[derive(Clone, Copy)]
struct PreparedTriangle {
    v0: [f32; 3],
    e1: [f32; 3],
    e2: [f32; 3],
}

/// A ray caster over a fixed set of triangles.
pub struct RayCaster {
    nodes: Vec<Node>,
    triangles: Vec<PreparedTriangle>,
    surfaces: Vec<u32>,
    normals: Vec<[f32; 3]>,
}

const LEAF_SIZE: usize = 4;
const BINS: usize = 16;

fn f32x3(p: &Point3) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

fn sub(a: &[f32; 3], b: &[f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: &[f32; 3], b: &[f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl RayCaster {
    /// Builds the hierarchy over the given triangles.
    pub fn new(input: &[Triangle]) -> RayCaster {
        let verts: Vec<[[f32; 3]; 3]> = input
            .iter()
            .map(|t| t.vertices.map(|v| f32x3(&v)))
            .collect();
        let centroids: Vec<[f32; 3]> = verts
            .iter()
            .map(|v| [0, 1, 2].map(|k| (v[0][k] + v[1][k] + v[2][k]) / 3.0))
            .collect();
        let bounds: Vec<Aabb> = verts
            .iter()
            .map(|v| {
                let mut b = Aabb::EMPTY;
                v.iter().for_each(|p| b.grow(p));
                b
            })
            .collect();
        let mut order: Vec<u32> = (0..input.len() as u32).collect();
        let mut nodes = vec![Node {
            bounds: Aabb::EMPTY,
            first: 0,
            count: input.len() as u32,
        }];
        let mut stack = vec![0usize];
        while let Some(ni) = stack.pop() {
            let (first, count) = (nodes[ni].first as usize, nodes[ni].count as usize);
            let items = &mut order[first..first + count];
            let mut nb = Aabb::EMPTY;
            let mut cb = Aabb::EMPTY;
            for &i in items.iter() {
                nb.merge(&bounds[i as usize]);
                cb.grow(&centroids[i as usize]);
            }
            nodes[ni].bounds = nb;
            if count <= LEAF_SIZE {
                continue;
            }
            let Some((axis, split)) = best_split(items, &centroids, &bounds, &cb) else {
                continue;
            };
            let mid = partition(items, |&i| centroids[i as usize][axis] < split);
            let mid = if mid == 0 || mid == count {
                count / 2
            } else {
                mid
            };
            let left = nodes.len() as u32;
            nodes.push(Node {
                bounds: Aabb::EMPTY,
                first: first as u32,
                count: mid as u32,
            });
            nodes.push(Node {
                bounds: Aabb::EMPTY,
                first: (first + mid) as u32,
                count: (count - mid) as u32,
            });
            nodes[ni].first = left;
            nodes[ni].count = 0;
            stack.push(left as usize);
            stack.push(left as usize + 1);
        }
        let mut triangles = Vec::with_capacity(order.len());
        let mut surfaces = Vec::with_capacity(order.len());
        let mut normals = Vec::with_capacity(order.len());
        for &i in &order {
            let v = verts[i as usize];
            let (e1, e2) = (sub(&v[1], &v[0]), sub(&v[2], &v[0]));
            let n = cross(&e1, &e2);
            let len = dot(&n, &n).sqrt().max(f32::MIN_POSITIVE);
            triangles.push(PreparedTriangle { v0: v[0], e1, e2 });
            surfaces.push(input[i as usize].surface);
            normals.push([n[0] / len, n[1] / len, n[2] / len]);
        }
        RayCaster {
            nodes,
            triangles,
            surfaces,
            normals,
        }
    }

    /// The first hit of the ray `origin + t * direction`, `0 < t <= max_range_m`.
    /// `direction` must have unit length for `range_m` to be in metres.
    pub fn cast(&self, origin: &Point3, direction: &Vector3, max_range_m: f64) -> Option<Hit> {
        let o = f32x3(origin);
        let d = [direction.x as f32, direction.y as f32, direction.z as f32];
        let inv = d.map(|v| 1.0 / v);
        let mut best_t = max_range_m as f32;
        let mut best: Option<usize> = None;
        let mut stack = [0u32; 64];
        let mut top = 0usize;
        if self.nodes.is_empty() || self.nodes[0].bounds.entry(&o, &inv, best_t).is_none() {
            return None;
        }
        stack[top] = 0;
        top += 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if node.bounds.entry(&o, &inv, best_t).is_none() {
                continue;
            }
            if node.count > 0 {
                for ti in node.first as usize..(node.first + node.count) as usize {
                    if let Some(t) = intersect(&self.triangles[ti], &o, &d, best_t) {
                        best_t = t;
                        best = Some(ti);
                    }
                }
                continue;
            }
            let (l, r) = (node.first as usize, node.first as usize + 1);
            let tl = self.nodes[l].bounds.entry(&o, &inv, best_t);
            let tr = self.nodes[r].bounds.entry(&o, &inv, best_t);
            // Push the far child first so that the near one is visited next.
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    let (near, far) = if a <= b { (l, r) } else { (r, l) };
                    if top + 2 <= stack.len() {
                        stack[top] = far as u32;
                        stack[top + 1] = near as u32;
                        top += 2;
                    }
                }
                (Some(_), None) => {
                    stack[top] = l as u32;
                    top += 1;
                }
                (None, Some(_)) => {
                    stack[top] = r as u32;
                    top += 1;
                }
                (None, None) => {}
            }
        }
        best.map(|ti| {
            let n = self.normals[ti];
            Hit {
                range_m: best_t as f64,
                surface: self.surfaces[ti],
                normal: Vector3::new(n[0] as f64, n[1] as f64, n[2] as f64),
            }
        })
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
}

/// Möller-Trumbore ray-triangle intersection, both sides, `1e-5 < t < t_max`.
#[inline]
fn intersect(tri: &PreparedTriangle, o: &[f32; 3], d: &[f32; 3], t_max: f32) -> Option<f32> {
    let p = cross(d, &tri.e2);
    let det = dot(&tri.e1, &p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = sub(o, &tri.v0);
    let u = dot(&s, &p) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(&s, &tri.e1);
    let v = dot(d, &q) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(&tri.e2, &q) * inv_det;
    (t > 1e-5 && t < t_max).then_some(t)
}

/// Chooses a split axis and position by the surface area heuristic over binned centroids.
fn best_split(
    items: &[u32],
    centroids: &[[f32; 3]],
    bounds: &[Aabb],
    cb: &Aabb,
) -> Option<(usize, f32)> {
    let mut best: Option<(f32, usize, f32)> = None;
    for axis in 0..3 {
        let (lo, hi) = (cb.min[axis], cb.max[axis]);
        if hi - lo < 1e-6 {
            continue;
        }
        let scale = BINS as f32 / (hi - lo);
        let mut bins = [(Aabb::EMPTY, 0usize); BINS];
        for &i in items {
            let b = (((centroids[i as usize][axis] - lo) * scale) as usize).min(BINS - 1);
            bins[b].0.merge(&bounds[i as usize]);
            bins[b].1 += 1;
        }
        // Sweep from the right to get suffix costs, then from the left.
        let mut right_cost = [0.0f32; BINS];
        let (mut acc, mut n) = (Aabb::EMPTY, 0usize);
        for b in (1..BINS).rev() {
            acc.merge(&bins[b].0);
            n += bins[b].1;
            right_cost[b] = acc.half_area() * n as f32;
        }
        let (mut acc, mut n) = (Aabb::EMPTY, 0usize);
        for b in 0..BINS - 1 {
            acc.merge(&bins[b].0);
            n += bins[b].1;
            let cost = acc.half_area() * n as f32 + right_cost[b + 1];
            if n > 0 && n < items.len() && best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, lo + (b + 1) as f32 / scale));
            }
        }
    }
    best.map(|(_, axis, split)| (axis, split))
}

/// Moves the items for which `pred` holds to the front; returns how many there are.
fn partition(items: &mut [u32], pred: impl Fn(&u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..items.len() {
        if pred(&items[j]) {
            items.swap(i, j);
            i += 1;
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_soup(n: usize, seed: u64) -> Vec<Triangle> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|i| {
                let c = Point3::new(
                    rng.random_range(-5.0..5.0),
                    rng.random_range(-5.0..5.0),
                    rng.random_range(-5.0..5.0),
                );
                let mut v = || {
                    c + Vector3::new(
                        rng.random_range(-0.5..0.5),
                        rng.random_range(-0.5..0.5),
                        rng.random_range(-0.5..0.5),
                    )
                };
                Triangle {
                    vertices: [v(), v(), v()],
                    surface: i as u32,
                }
            })
            .collect()
    }

    #[test]
    fn hierarchy_agrees_with_brute_force() {
        let soup = random_soup(500, 1);
        let caster = RayCaster::new(&soup);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let mut hits = 0;
        for _ in 0..2000 {
            let o = Point3::new(
                rng.random_range(-6.0..6.0),
                rng.random_range(-6.0..6.0),
                rng.random_range(-6.0..6.0),
            );
            let d = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            let fast = caster.cast(&o, &d, 100.0);
            let mut slow: Option<(f32, u32)> = None;
            for t in &soup {
                let v = t.vertices.map(|p| f32x3(&p));
                let pt = PreparedTriangle {
                    v0: v[0],
                    e1: sub(&v[1], &v[0]),
                    e2: sub(&v[2], &v[0]),
                };
                let dd = [d.x as f32, d.y as f32, d.z as f32];
                if let Some(h) = intersect(&pt, &f32x3(&o), &dd, slow.map_or(100.0, |s| s.0)) {
                    slow = Some((h, t.surface));
                }
            }
            match (fast, slow) {
                (Some(f), Some(s)) => {
                    hits += 1;
                    assert!((f.range_m - s.0 as f64).abs() < 1e-4);
                }
                (None, None) => {}
                other => panic!("disagree: {other:?}"),
            }
        }
        assert!(hits > 200);
    }

    #[test]
    fn axis_aligned_rays_hit_an_axis_aligned_quad() {
        let quad = [
            Triangle {
                vertices: [
                    Point3::new(2.0, -1.0, -1.0),
                    Point3::new(2.0, 1.0, -1.0),
                    Point3::new(2.0, 1.0, 1.0),
                ],
                surface: 7,
            },
            Triangle {
                vertices: [
                    Point3::new(2.0, -1.0, -1.0),
                    Point3::new(2.0, 1.0, 1.0),
                    Point3::new(2.0, -1.0, 1.0),
                ],
                surface: 7,
            },
        ];
        let caster = RayCaster::new(&quad);
        let hit = caster
            .cast(&Point3::origin(), &Vector3::x(), 10.0)
            .expect("hit");
        assert!((hit.range_m - 2.0).abs() < 1e-6);
        assert_eq!(hit.surface, 7);
        assert!((hit.normal.x.abs() - 1.0).abs() < 1e-6);
        assert!(caster.cast(&Point3::origin(), &Vector3::x(), 1.5).is_none());
        assert!(
            caster
                .cast(&Point3::origin(), &-Vector3::x(), 10.0)
                .is_none()
        );
    }
}

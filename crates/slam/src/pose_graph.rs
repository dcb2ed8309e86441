//! A pose graph over the filter's updates and its least-squares optimization.
//!
//! Nodes are robot poses; a constraint says where node `to` lies in the frame of node
//! `from`, with an information matrix. Gauss-Newton with Levenberg damping minimizes the
//! sum of squared, robustly weighted errors. The normal equations are solved by eliminating
//! one node at a time in a greedy minimum-degree order, on 3 x 3 blocks: a pose graph is
//! sparse (a chain plus a few loop closures), so the fill stays small and a building-sized
//! graph of thousands of nodes solves in milliseconds. The first node is held fixed.

use hybridmap_geometry::{Pose2, normalize_angle};
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

/// One relative measurement between two nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constraint {
    /// The node whose frame the measurement is in.
    pub from: usize,
    /// The node measured.
    pub to: usize,
    /// `from_from_to`: where `to` lies seen from `from`.
    pub relative: Pose2,
    /// Inverse covariance of the measurement, over (x, y, theta).
    pub information: Matrix3<f64>,
    /// Whether the error is weighted robustly (Huber); loop closures are, because a wrong
    /// match must not bend the whole graph.
    pub robust: bool,
}

/// Poses and the constraints between them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseGraph {
    /// Node poses, `map_from_robot`.
    pub poses: Vec<Pose2>,
    /// Constraints.
    pub constraints: Vec<Constraint>,
}

/// Figures of an optimization.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OptimizeStats {
    /// Gauss-Newton iterations run.
    pub iterations: usize,
    /// Weighted squared error before.
    pub initial_error: f64,
    /// Weighted squared error after.
    pub final_error: f64,
}

/// Huber threshold on the Mahalanobis length of a robust constraint's error.
const HUBER_K: f64 = 3.0;

/// The error of a constraint at the given poses, and its Jacobians with respect to the two
/// poses (x, y, theta each).
fn error_and_jacobians(
    c: &Constraint,
    pi: &Pose2,
    pj: &Pose2,
) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let (si, ci) = pi.theta.sin_cos();
    let (sz, cz) = c.relative.theta.sin_cos();
    let (dx, dy) = (pj.x - pi.x, pj.y - pi.y);
    // Ri^T (tj - ti), and its derivative with respect to theta_i.
    let (lx, ly) = (ci * dx + si * dy, -si * dx + ci * dy);
    let (dlx, dly) = (-si * dx + ci * dy, -ci * dx - si * dy);
    let (ex, ey) = (lx - c.relative.x, ly - c.relative.y);
    let e = Vector3::new(
        cz * ex + sz * ey,
        -sz * ex + cz * ey,
        normalize_angle(pj.theta - pi.theta - c.relative.theta),
    );
    // Rz^T Ri^T as a 2 x 2 block.
    let (r00, r01) = (cz * ci - sz * si, cz * si + sz * ci);
    let (r10, r11) = (-sz * ci - cz * si, -sz * si + cz * ci);
    let a = Matrix3::new(
        -r00,
        -r01,
        cz * dlx + sz * dly,
        -r10,
        -r11,
        -sz * dlx + cz * dly,
        0.0,
        0.0,
        -1.0,
    );
    let b = Matrix3::new(r00, r01, 0.0, r10, r11, 0.0, 0.0, 0.0, 1.0);
    (e, a, b)
}

/// The weight of a constraint's error: 1, or Huber's for a robust one.
fn robust_weight(c: &Constraint, e: &Vector3<f64>) -> f64 {
    let chi2 = (e.transpose() * c.information * e)[0];
    if c.robust && chi2 > HUBER_K * HUBER_K {
        HUBER_K / chi2.sqrt()
    } else {
        1.0
    }
}

impl PoseGraph {
    /// The squared Mahalanobis length of a constraint's error at the current poses.
    pub fn chi2(&self, c: &Constraint) -> f64 {
        let (e, _, _) = error_and_jacobians(c, &self.poses[c.from], &self.poses[c.to]);
        (e.transpose() * c.information * e)[0]
    }

    /// The total weighted squared error (Huber's cost on robust constraints).
    pub fn error(&self) -> f64 {
        self.constraints
            .iter()
            .map(|c| {
                let chi2 = self.chi2(c);
                if c.robust && chi2 > HUBER_K * HUBER_K {
                    2.0 * HUBER_K * chi2.sqrt() - HUBER_K * HUBER_K
                } else {
                    chi2
                }
            })
            .sum()
    }

    /// Minimizes the error, at most `max_iterations` Gauss-Newton steps; stops when a step
    /// improves the error by less than a millionth. Constraints naming a node out of range
    /// are ignored.
    pub fn optimize(&mut self, max_iterations: usize) -> OptimizeStats {
        let n = self.poses.len();
        self.constraints
            .retain(|c| c.from < n && c.to < n && c.from != c.to);
        let initial = self.error();
        let mut stats = OptimizeStats {
            iterations: 0,
            initial_error: initial,
            final_error: initial,
        };
        if n < 2 || self.constraints.is_empty() {
            return stats;
        }
        let mut lambda = 1e-6;
        let mut current = initial;
        for _ in 0..max_iterations {
            stats.iterations += 1;
            let Some(step) = self.solve_step(lambda) else {
                break;
            };
            let before = self.poses.clone();
            for (p, d) in self.poses.iter_mut().zip(&step) {
                *p = Pose2::new(p.x + d[0], p.y + d[1], p.theta + d[2]);
            }
            let after = self.error();
            if after <= current {
                let gain = current - after;
                current = after;
                lambda = (lambda * 0.1).max(1e-9);
                if gain <= 1e-6 * current.max(1e-12) {
                    break;
                }
            } else {
                self.poses = before;
                lambda *= 10.0;
                if lambda > 1e6 {
                    break;
                }
            }
        }
        stats.final_error = current;
        stats
    }

    /// One damped Gauss-Newton step: solves `(H + lambda diag(H)) dx = -g`.
    fn solve_step(&self, lambda: f64) -> Option<Vec<Vector3<f64>>> {
        let n = self.poses.len();
        let mut diagonal = vec![Matrix3::zeros(); n];
        let mut gradient = vec![Vector3::zeros(); n];
        // Off-diagonal blocks H[i][j] for i != j, both orders stored.
        let mut off: Vec<BTreeMap<usize, Matrix3<f64>>> = vec![BTreeMap::new(); n];
        for c in &self.constraints {
            let (i, j) = (c.from, c.to);
            let (e, a, b) = error_and_jacobians(c, &self.poses[i], &self.poses[j]);
            let omega = c.information * robust_weight(c, &e);
            let (at_o, bt_o) = (a.transpose() * omega, b.transpose() * omega);
            diagonal[i] += at_o * a;
            diagonal[j] += bt_o * b;
            gradient[i] += at_o * e;
            gradient[j] += bt_o * e;
            let hij = at_o * b;
            *off[i].entry(j).or_insert_with(Matrix3::zeros) += hij;
            *off[j].entry(i).or_insert_with(Matrix3::zeros) += hij.transpose();
        }
        for d in diagonal.iter_mut() {
            for k in 0..3 {
                d[(k, k)] += lambda * d[(k, k)].max(1e-9) + 1e-12;
            }
        }
        // Hold the first node: a strong prior at its current value.
        for k in 0..3 {
            diagonal[0][(k, k)] += 1e12;
        }
        let mut rhs: Vec<Vector3<f64>> = gradient.iter().map(|g| -g).collect();
        eliminate_and_solve(diagonal, off, &mut rhs)?;
        Some(rhs)
    }
}

/// An eliminated node: its index, the inverse of its pivot block, and its blocks to the
/// nodes still present when it was eliminated.
type Elimination = (usize, Matrix3<f64>, Vec<(usize, Matrix3<f64>)>);

/// Solves the symmetric positive definite block system in place of `rhs`, eliminating one
/// node at a time, always one of least remaining degree (lowest index on ties).
fn eliminate_and_solve(
    mut diagonal: Vec<Matrix3<f64>>,
    mut off: Vec<BTreeMap<usize, Matrix3<f64>>>,
    rhs: &mut [Vector3<f64>],
) -> Option<()> {
    let n = diagonal.len();
    let mut eliminated = vec![false; n];
    // Nodes by degree, for the minimum-degree choice.
    let mut by_degree: std::collections::BTreeSet<(usize, usize)> =
        (0..n).map(|k| (off[k].len(), k)).collect();
    // For back substitution: (node, inverse of its pivot, its remaining neighbours' blocks).
    let mut eliminations: Vec<Elimination> = Vec::with_capacity(n);
    while let Some((_, k)) = by_degree.pop_first() {
        eliminated[k] = true;
        let pivot_inverse = diagonal[k].try_inverse()?;
        let neighbours: Vec<(usize, Matrix3<f64>)> = std::mem::take(&mut off[k])
            .into_iter()
            .filter(|(j, _)| !eliminated[*j])
            .collect();
        let rk = rhs[k];
        // Schur complement onto the neighbours: H_ab -= H_ak H_kk^-1 H_kb.
        let scaled: Vec<Matrix3<f64>> = neighbours
            .iter()
            .map(|(_, h_jk_t)| h_jk_t.transpose() * pivot_inverse)
            .collect();
        for (a, _) in &neighbours {
            by_degree.remove(&(off[*a].len(), *a));
            off[*a].remove(&k);
        }
        for (x, (a, _)) in neighbours.iter().enumerate() {
            let h_ak_inv = scaled[x];
            rhs[*a] -= h_ak_inv * rk;
            for (b, h_kb) in &neighbours {
                let update = h_ak_inv * h_kb;
                if a == b {
                    diagonal[*a] -= update;
                } else {
                    *off[*a].entry(*b).or_insert_with(Matrix3::zeros) -= update;
                }
            }
        }
        for (a, _) in &neighbours {
            by_degree.insert((off[*a].len(), *a));
        }
        eliminations.push((k, pivot_inverse, neighbours));
    }
    // Back substitution, last eliminated first: x_k = H_kk^-1 (r_k - sum_j H_kj x_j).
    for (k, pivot_inverse, neighbours) in eliminations.iter().rev() {
        let mut r = rhs[*k];
        for (j, h_kj) in neighbours {
            r -= h_kj * rhs[*j];
        }
        rhs[*k] = pivot_inverse * r;
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn constraint(from: usize, to: usize, relative: Pose2, robust: bool) -> Constraint {
        Constraint {
            from,
            to,
            relative,
            information: Matrix3::from_diagonal(&Vector3::new(400.0, 400.0, 4000.0)),
            robust,
        }
    }

    /// A square loop driven with a heading bias: the loop closure pulls the end back to the
    /// start and the error is spread over the loop.
    #[test]
    fn a_drifted_loop_closes() {
        let truth: Vec<Pose2> = (0..40)
            .map(|k| {
                let side = k / 10;
                let t = (k % 10) as f64;
                let (x, y, th) = match side {
                    0 => (t, 0.0, 0.0),
                    1 => (10.0, t, std::f64::consts::FRAC_PI_2),
                    2 => (10.0 - t, 10.0, std::f64::consts::PI),
                    _ => (0.0, 10.0 - t, -std::f64::consts::FRAC_PI_2),
                };
                Pose2::new(x, y, th)
            })
            .collect();
        let mut graph = PoseGraph::default();
        let mut drifted = truth[0];
        graph.poses.push(drifted);
        for k in 1..truth.len() {
            let step = truth[k - 1].delta_to(&truth[k]);
            graph.constraints.push(constraint(k - 1, k, step, false));
            // Odometry-like initial guess with a heading bias.
            let biased = Pose2::new(step.x * 1.02, step.y, step.theta + 0.01);
            drifted = drifted * biased;
            graph.poses.push(drifted);
        }
        let last = truth.len() - 1;
        graph
            .constraints
            .push(constraint(last, 0, truth[last].delta_to(&truth[0]), true));
        let before = (graph.poses[last].translation() - truth[last].translation()).norm();
        let stats = graph.optimize(20);
        assert!(
            stats.final_error < 1e-6 * stats.initial_error.max(1.0),
            "{stats:?}"
        );
        for (p, t) in graph.poses.iter().zip(&truth) {
            assert!(
                (p.translation() - t.translation()).norm() < 1e-3,
                "{p:?} {t:?}"
            );
        }
        assert!(before > 0.5, "the test needs drift: {before}");
    }

    /// A wrong loop closure among good ones is outweighed by the robust kernel.
    #[test]
    fn a_false_loop_closure_barely_bends_the_graph() {
        let mut graph = PoseGraph::default();
        for k in 0..30 {
            graph.poses.push(Pose2::new(k as f64 * 0.5, 0.0, 0.0));
            if k > 0 {
                graph
                    .constraints
                    .push(constraint(k - 1, k, Pose2::new(0.5, 0.0, 0.0), false));
            }
        }
        for k in 0..10 {
            graph
                .constraints
                .push(constraint(k, k + 20, Pose2::new(10.0, 0.0, 0.0), true));
        }
        graph
            .constraints
            .push(constraint(5, 25, Pose2::new(7.0, 2.0, 0.5), true));
        graph.optimize(30);
        for (k, p) in graph.poses.iter().enumerate() {
            assert!(
                (p.x - k as f64 * 0.5).abs() < 0.05 && p.y.abs() < 0.05,
                "{k}: {p:?}"
            );
        }
    }

    #[test]
    fn elimination_solves_a_dense_system() {
        // Three nodes all connected: the result must equal a dense solve.
        let m = |s: f64| Matrix3::new(4.0 + s, 1.0, 0.5, 1.0, 3.0 + s, 0.2, 0.5, 0.2, 2.0 + s);
        let h01 = Matrix3::new(-1.0, 0.2, 0.0, 0.1, -0.5, 0.0, 0.0, 0.3, -0.4);
        let h02 = Matrix3::new(-0.3, 0.0, 0.1, 0.0, -0.2, 0.0, 0.1, 0.0, -0.6);
        let h12 = Matrix3::new(-0.5, 0.1, 0.0, 0.0, -0.7, 0.2, 0.0, 0.0, -0.3);
        let diagonal = vec![m(0.0), m(1.0), m(2.0)];
        let mut off = vec![BTreeMap::new(); 3];
        for (i, j, h) in [(0, 1, h01), (0, 2, h02), (1, 2, h12)] {
            off[i].insert(j, h);
            off[j].insert(i, h.transpose());
        }
        let mut dense = nalgebra::DMatrix::<f64>::zeros(9, 9);
        for i in 0..3 {
            dense
                .view_mut((3 * i, 3 * i), (3, 3))
                .copy_from(&diagonal[i]);
            for (j, h) in &off[i] {
                dense.view_mut((3 * i, 3 * j), (3, 3)).copy_from(h);
            }
        }
        let b = nalgebra::DVector::from_fn(9, |k, _| (k as f64 * 0.7).sin());
        let expected = dense.lu().solve(&b).expect("invertible");
        let mut rhs: Vec<Vector3<f64>> = (0..3)
            .map(|i| Vector3::new(b[3 * i], b[3 * i + 1], b[3 * i + 2]))
            .collect();
        eliminate_and_solve(diagonal, off, &mut rhs).expect("solvable");
        for i in 0..3 {
            for k in 0..3 {
                assert!((rhs[i][k] - expected[3 * i + k]).abs() < 1e-9);
            }
        }
    }
}

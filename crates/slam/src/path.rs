//! The particles' paths as a shared ancestry tree: a child's path is its parent's plus one pose.

use hybridmap_geometry::Pose2;
use std::sync::Arc;

/// One pose of a path, linked to the poses before it.
#[derive(Debug)]
pub struct PathNode {
    /// Pose at the update.
    pub pose: Pose2,
    /// Index of the update.
    pub update: usize,
    /// The path before.
    pub parent: Option<Arc<PathNode>>,
}

/// Extends a path by one pose.
pub fn push(path: &Option<Arc<PathNode>>, pose: Pose2, update: usize) -> Option<Arc<PathNode>> {
    Some(Arc::new(PathNode {
        pose,
        update,
        parent: path.clone(),
    }))
}

/// The poses of a path, first to last, with their update indices.
pub fn collect(path: &Option<Arc<PathNode>>) -> Vec<(usize, Pose2)> {
    let mut out = Vec::new();
    let mut node = path.as_deref();
    while let Some(n) = node {
        out.push((n.update, n.pose));
        node = n.parent.as_deref();
    }
    out.reverse();
    out
}

impl Drop for PathNode {
    // Unlink iteratively: a long path dropped recursively would overflow the stack.
    fn drop(&mut self) {
        let mut next = self.parent.take();
        while let Some(node) = next {
            match Arc::try_unwrap(node) {
                Ok(mut n) => next = n.parent.take(),
                Err(_) => break,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_prefixes_and_long_paths() {
        let mut a = None;
        for i in 0..200_000 {
            a = push(&a, Pose2::new(i as f64, 0.0, 0.0), i);
        }
        let b = push(&a, Pose2::new(-1.0, 0.0, 0.0), 200_000);
        let poses = collect(&b);
        assert_eq!(poses.len(), 200_001);
        assert_eq!(poses[0].0, 0);
        drop(a);
        drop(b);
    }
}

//! The example route `map` plans on both grids for the report: from the first scan stop to
//! the stop farthest from it, checked against the truth where the run has one.

use hybridmap_eval::route::collides_with_truth;
use hybridmap_eval::{MapEvaluation, RunTruth};
use hybridmap_formats::map_server::OccupancyMap;
use hybridmap_geometry::Point2;
use hybridmap_nav::{RouteMap, Traversable};
use hybridmap_pipeline::HybridRun;
use hybridmap_render::{ExampleLeg, ExampleRoute};
use hybridmap_topology::graph::TopologicalMap;
use std::time::Instant;

/// The robot radius of the example route, metres (`route`'s default).
pub const EXAMPLE_RADIUS_M: f64 = 0.3;

/// The example route of a run, `None` with fewer than two stops.
pub fn example_route(
    run: &HybridRun,
    truth: Option<(&RunTruth, &MapEvaluation)>,
) -> Option<ExampleRoute> {
    let first = run.stops.first()?;
    let from = first.pose.translation();
    let far = run.stops.iter().skip(1).max_by(|a, b| {
        (a.pose.translation() - from)
            .norm()
            .total_cmp(&(b.pose.translation() - from).norm())
    })?;
    let to = far.pose.translation();
    let leg = |map: &OccupancyMap, labels: &[u32], topology: &TopologicalMap| {
        let grid = Traversable::of(map, EXAMPLE_RADIUS_M, hybridmap_nav::DEFAULT_MARGIN_M);
        // A stop is where the robot stood; the planner keeps a cell more than the radius.
        let snap = |p: Point2| grid.nearest_ok(p, 0.5).map_or(p, |i| grid.center(i));
        let (a, b) = (snap(from), snap(to));
        let mut routes = RouteMap::new(grid, labels.to_vec(), topology.clone());
        let started = Instant::now();
        match routes.route(a, b) {
            Ok(route) => {
                let time_ms = started.elapsed().as_secs_f64() * 1000.0;
                let collides = truth.map(|(t, e)| {
                    collides_with_truth(
                        &t.stops.world,
                        &e.pose.alignment,
                        map,
                        &route.path,
                        EXAMPLE_RADIUS_M,
                    )
                });
                ExampleLeg::Found {
                    path: route.path,
                    length_m: route.length_m,
                    time_ms,
                    collides,
                }
            }
            Err(e) => ExampleLeg::None(e.to_string()),
        }
    };
    Some(ExampleRoute {
        from,
        to,
        between: format!("from stop {} to stop {}", first.index, far.index),
        planar: leg(&run.map_2d, &run.segmentation_2d.labels, &run.topology_2d),
        hybrid: leg(&run.map_hybrid, &run.segmentation.labels, &run.topology),
    })
}

//! The routes `map` plans on the map it made, for a robot of the default size: the example
//! route of the report on both grids (from the first scan stop to the stop farthest from
//! it, checked against the truth where the run has one), and the hybrid grid's routes the
//! nav2 route graph is computed with.

use hybridmap_eval::route::TruthCheck;
use hybridmap_eval::{MapEvaluation, RunTruth};
use hybridmap_geometry::Point2;
use hybridmap_nav::{DEFAULT_MARGIN_M, DEFAULT_RADIUS_M, RouteMap, Traversable};
use hybridmap_pipeline::HybridRun;
use hybridmap_render::{ExampleLeg, ExampleRoute};
use std::time::Instant;

/// Routes on a run's hybrid grid for a robot of the default radius and margin.
pub fn hybrid_routes(run: &HybridRun) -> RouteMap {
    let grid = Traversable::of(&run.map_hybrid, DEFAULT_RADIUS_M, DEFAULT_MARGIN_M);
    RouteMap::new(grid, run.segmentation.labels.clone(), run.topology.clone())
}

/// Routes on a run's planar grid alone, as [`hybrid_routes`].
fn planar_routes(run: &HybridRun) -> RouteMap {
    let grid = Traversable::of(&run.map_2d, DEFAULT_RADIUS_M, DEFAULT_MARGIN_M);
    RouteMap::new(
        grid,
        run.segmentation_2d.labels.clone(),
        run.topology_2d.clone(),
    )
}

/// The example route of a run on its planar grid and on `hybrid` (its [`hybrid_routes`]),
/// `None` with fewer than two stops.
pub fn example_route(
    run: &HybridRun,
    hybrid: &mut RouteMap,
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
    // Both grids share the map's frame: one check of the truth serves both.
    let check = truth.map(|(t, e)| {
        TruthCheck::new(
            &t.stops.world,
            &e.pose.alignment,
            &run.map_hybrid,
            DEFAULT_RADIUS_M,
        )
    });
    let leg = |routes: &mut RouteMap| {
        // A stop is where the robot stood; the planner keeps more than the radius.
        let snap = |p: Point2| {
            routes
                .grid
                .nearest_ok(p, 0.5)
                .map_or(p, |i| routes.grid.center(i))
        };
        let (a, b) = (snap(from), snap(to));
        let started = Instant::now();
        match routes.route(a, b) {
            Ok(route) => ExampleLeg::Found {
                time_ms: started.elapsed().as_secs_f64() * 1000.0,
                collides: check.as_ref().map(|c| c.collides(&route.path)),
                path: route.path,
                length_m: route.length_m,
            },
            Err(e) => ExampleLeg::None(e.to_string()),
        }
    };
    Some(ExampleRoute {
        between: format!("from stop {} to stop {}", first.index, far.index),
        planar: leg(&mut planar_routes(run)),
        hybrid: leg(hybrid),
    })
}

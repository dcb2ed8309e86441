//! A world larger than the tour's planning grid may be is an error before the grid is made.

use hybridmap_sim::{NoProgress, SimConfig, SimError, TourError, simulate};
use hybridmap_world::{FloorPlan, world_from_floor_plan};

/// Found by `bench/fuzz.sh` (a floor plan's resolution of 4.035 m for 0.035): a world of
/// 920 x 452 m made the planning grid of 5 cm cells take 4.7 GB and the tour run for
/// minutes. Now an error naming the grid's size, at once.
#[test]
fn a_world_too_large_for_the_planning_grid_is_an_error() {
    let pixels = vec![255u8; 200 * 100];
    let plan = FloorPlan {
        width: 200,
        height: 100,
        pixels: &pixels,
        resolution_m: 2.0,
        free_threshold: 250,
        furnished: None,
    };
    let world = world_from_floor_plan("town", &plan, None, 2.5).expect("a world of 400 x 200 m");
    let started = std::time::Instant::now();
    let e = simulate(&world, &SimConfig::default(), &NoProgress).expect_err("too large");
    assert!(started.elapsed().as_secs_f64() < 5.0);
    match e {
        SimError::Tour {
            source: TourError::TooLarge { cells, limit, .. },
            ..
        } => assert!(cells > limit as f64, "{cells} cells, limit {limit}"),
        other => panic!("not TooLarge: {other}"),
    }
}

//! The world of a floor plan as a user expects it: the plan segmented into rooms and doors
//! by the topology stage (as `hybridmap rooms` does), then extruded into walls, furnished
//! and given a scan stop per room by `hybridmap-world`.

use hybridmap_geometry::Pose2;
use hybridmap_topology::free_space::FreeSpace;
use hybridmap_topology::graph::{TopologyConfig, graph_of};
use hybridmap_topology::room_segmentation::segment_rooms;
use hybridmap_world::{FloorPlan, PlanDoor, PlanLayout, PlanRoom, World, WorldError};
use hybridmap_world::{check_floor_plan, world_from_floor_plan};

/// The rooms and doors of a plan's free pixels, segmented with `config` (the plan's lower-left
/// corner is the origin, as in [`world_from_floor_plan`]). Room ids are 1.. in the order of
/// the segmentation, named `room_<id>`.
pub fn plan_layout(plan: &FloorPlan, config: &TopologyConfig) -> PlanLayout {
    let (w, h) = (plan.width, plan.height);
    let free = (0..w * h)
        .map(|i| {
            let (r, c) = (i / w, i % w);
            plan.pixels
                .get((h - 1 - r) * w + c)
                .is_some_and(|&v| v >= plan.free_threshold)
        })
        .collect();
    let space = FreeSpace {
        width: w,
        height: h,
        resolution_m: plan.resolution_m,
        origin: Pose2::IDENTITY,
        free,
    };
    let segmentation = segment_rooms(&space, &config.segmentation);
    let topology = graph_of(&space, &segmentation, &config.shape);
    let index_of = |id: u32| topology.rooms.iter().position(|r| r.id == id);
    let rooms = topology
        .rooms
        .iter()
        .enumerate()
        .map(|(k, r)| PlanRoom {
            name: format!("room_{}", k + 1),
            outline: r.polygon.clone(),
        })
        .collect();
    let doors = topology
        .doors
        .iter()
        .filter_map(|d| {
            let (a, b) = (index_of(d.rooms[0])?, index_of(d.rooms[1])?);
            Some(PlanDoor {
                segment: d.segment,
                width_m: d.width_m,
                rooms: [a.min(b) as u32 + 1, a.max(b) as u32 + 1],
            })
        })
        .collect();
    PlanLayout { rooms, doors }
}

/// The world of a floor plan with its rooms segmented (see [`plan_layout`]) and a scan stop
/// in each, `ceiling_z_m` high.
pub fn segmented_plan_world(
    name: &str,
    plan: &FloorPlan,
    ceiling_z_m: f64,
) -> Result<World, WorldError> {
    // The plan's checks (size, pixel count) come first: segmenting a plan that fails them
    // would be wasted, or worse.
    check_floor_plan(name, plan, ceiling_z_m)?;
    let layout = plan_layout(plan, &TopologyConfig::default());
    world_from_floor_plan(name, plan, Some(&layout), ceiling_z_m)
}

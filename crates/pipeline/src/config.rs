//! The settings of every stage of the hybrid pipeline, as one TOML/JSON document.

use hybridmap_fusion::walls::WallConfig;
use hybridmap_fusion::{HybridConfig, PlaceConfig, RefineConfig};
use hybridmap_planes::PlanesConfig;
use hybridmap_slam::SlamConfig;
use hybridmap_topology::graph::TopologyConfig;
use serde::{Deserialize, Serialize};

/// Every setting of the pipeline, by stage.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapConfig {
    /// Grid SLAM. Its wall correction (`[slam.walls] enabled`) stays off as in `slam`: it
    /// brings the simulated office from 1.3 to 1.0 cm, but with people walking past the walls
    /// it thins the mapped walls until doors no longer separate rooms.
    pub slam: SlamConfig,
    /// Planes of the 3D scans.
    pub planes: PlanesConfig,
    /// Wall traces and their fusion.
    pub walls: WallConfig,
    /// The hybrid grid.
    pub hybrid: HybridConfig,
    /// Table tops and shelves.
    pub places: PlaceConfig,
    /// Rooms and doors.
    pub topology: TopologyConfig,
    /// Rectangles refined by the 3D walls.
    pub refine: RefineConfig,
}

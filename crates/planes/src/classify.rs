//! Classification by orientation and position (the paper's section 4, steps 1-3, and the
//! table tops it names as future work):
//!
//! 1. by the normal: horizontal, vertical or other;
//! 2. floor = the lowest large horizontal plane, ceiling = the highest (the biggest where
//!    several lie at a similar height); a candidate with large vertical planes reaching far
//!    below (above) it is no floor (ceiling): the scan simply missed the floor;
//! 3. vertical planes touching floor and ceiling are walls, touching one of them wall
//!    candidates, touching neither other (chairs, screens);
//! 4. horizontal planes in between are table tops 0.6-1.1 m above the floor, else shelves.

use crate::config::PlanesConfig;
use hybridmap_geometry::Vector3;
use serde::{Deserialize, Serialize};

/// What a plane is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaneLabel {
    /// The floor.
    Floor,
    /// The ceiling.
    Ceiling,
    /// A vertical plane from floor to ceiling.
    Wall,
    /// A vertical plane touching the floor or the ceiling.
    WallCandidate,
    /// A horizontal plane 0.6-1.1 m above the floor.
    Table,
    /// Another horizontal plane between floor and ceiling.
    Shelf,
    /// Anything else.
    Other,
}

impl PlaneLabel {
    /// Every label, in the order reports list them.
    pub const ALL: [PlaneLabel; 7] = [
        PlaneLabel::Floor,
        PlaneLabel::Ceiling,
        PlaneLabel::Wall,
        PlaneLabel::WallCandidate,
        PlaneLabel::Table,
        PlaneLabel::Shelf,
        PlaneLabel::Other,
    ];

    /// The label as written in files.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlaneLabel::Floor => "floor",
            PlaneLabel::Ceiling => "ceiling",
            PlaneLabel::Wall => "wall",
            PlaneLabel::WallCandidate => "wall_candidate",
            PlaneLabel::Table => "table",
            PlaneLabel::Shelf => "shelf",
            PlaneLabel::Other => "other",
        }
    }
}

/// What the classifier needs to know of a plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFacts {
    /// Unit normal.
    pub normal: Vector3,
    /// Area, square metres.
    pub area_m2: f64,
    /// Height (along up) of its centroid, metres.
    pub height_m: f64,
    /// Lowest and highest height of its outline.
    pub span_m: [f64; 2],
}

/// A plane's class and its contact with floor and ceiling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneClass {
    /// The label.
    pub label: PlaneLabel,
    /// Whether it reaches the floor.
    pub touches_floor: bool,
    /// Whether it reaches the ceiling.
    pub touches_ceiling: bool,
}

/// The classes of all planes, with the floor and ceiling heights found (or, without a floor
/// or ceiling plane, taken from the lowest and highest large vertical plane).
#[derive(Debug, Clone, PartialEq)]
pub struct Classification {
    /// One class per plane.
    pub classes: Vec<PlaneClass>,
    /// Floor height along up, metres.
    pub floor_height_m: Option<f64>,
    /// Ceiling height along up, metres.
    pub ceiling_height_m: Option<f64>,
}

/// Which end of the heights a reference plane (floor or ceiling) is taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Extreme {
    /// The lowest: the floor.
    Lowest,
    /// The highest: the ceiling.
    Highest,
}

/// Classifies planes, `up` being the unit up direction.
pub fn classify(facts: &[PlaneFacts], up: &Vector3, cfg: &PlanesConfig) -> Classification {
    let cos_h = cfg.horizontal_tolerance_deg.to_radians().cos();
    let sin_v = cfg.vertical_tolerance_deg.to_radians().sin();
    let horizontal = |f: &PlaneFacts| f.normal.dot(up).abs() >= cos_h;
    let vertical = |f: &PlaneFacts| f.normal.dot(up).abs() <= sin_v;
    // Large vertical planes bound where floor and ceiling can be.
    let walls: Vec<&PlaneFacts> = facts
        .iter()
        .filter(|f| vertical(f) && f.area_m2 >= cfg.large_plane_m2)
        .collect();
    let lowest_wall = walls
        .iter()
        .map(|f| f.span_m[0])
        .fold(f64::INFINITY, f64::min);
    let highest_wall = walls
        .iter()
        .map(|f| f.span_m[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let slack = 2.0 * cfg.touch_m;
    let large: Vec<&PlaneFacts> = facts
        .iter()
        .filter(|f| horizontal(f) && f.area_m2 >= cfg.large_plane_m2)
        .collect();
    let reference = |candidates: Vec<&&PlaneFacts>, end: Extreme| -> Option<f64> {
        let lowest = end == Extreme::Lowest;
        let extreme = candidates.iter().map(|f| f.height_m).fold(
            if lowest {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            },
            |a, h| {
                if lowest { a.min(h) } else { a.max(h) }
            },
        );
        candidates
            .iter()
            .filter(|f| (f.height_m - extreme).abs() <= cfg.same_height_m)
            .max_by(|a, b| a.area_m2.total_cmp(&b.area_m2))
            .map(|f| f.height_m)
    };
    let floor_plane = reference(
        large
            .iter()
            .filter(|f| lowest_wall >= f.height_m - slack)
            .collect(),
        Extreme::Lowest,
    );
    let ceiling_plane = reference(
        large
            .iter()
            .filter(|f| highest_wall <= f.height_m + slack)
            .filter(|f| floor_plane.is_none_or(|h| f.height_m > h + 1.0))
            .collect(),
        Extreme::Highest,
    );
    let floor = floor_plane.or(lowest_wall.is_finite().then_some(lowest_wall));
    let ceiling = ceiling_plane.or(highest_wall.is_finite().then_some(highest_wall));

    let classes = facts
        .iter()
        .map(|f| {
            let touches_floor = floor.is_some_and(|h| f.span_m[0] <= h + cfg.touch_m);
            let touches_ceiling = ceiling.is_some_and(|h| f.span_m[1] >= h - cfg.touch_m);
            let near =
                |h: Option<f64>| h.is_some_and(|h| (f.height_m - h).abs() <= cfg.same_height_m);
            let label = if horizontal(f) {
                if floor_plane.is_some() && near(floor) {
                    PlaneLabel::Floor
                } else if ceiling_plane.is_some() && near(ceiling) {
                    PlaneLabel::Ceiling
                } else {
                    let above = floor.map(|h| f.height_m - h);
                    let below_ceiling = ceiling.is_none_or(|h| f.height_m < h);
                    match above {
                        Some(a)
                            if (cfg.table_min_height_m..=cfg.table_max_height_m).contains(&a) =>
                        {
                            PlaneLabel::Table
                        }
                        Some(a) if a > 0.0 && below_ceiling => PlaneLabel::Shelf,
                        None => PlaneLabel::Shelf,
                        _ => PlaneLabel::Other,
                    }
                }
            } else if vertical(f) {
                match (touches_floor, touches_ceiling) {
                    (true, true) => PlaneLabel::Wall,
                    (true, false) | (false, true) => PlaneLabel::WallCandidate,
                    (false, false) => PlaneLabel::Other,
                }
            } else {
                PlaneLabel::Other
            };
            PlaneClass {
                label,
                touches_floor,
                touches_ceiling,
            }
        })
        .collect();
    Classification {
        classes,
        floor_height_m: floor,
        ceiling_height_m: ceiling,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn facts(normal: Vector3, area_m2: f64, span_m: [f64; 2]) -> PlaneFacts {
        PlaneFacts {
            normal,
            area_m2,
            height_m: (span_m[0] + span_m[1]) / 2.0,
            span_m,
        }
    }

    #[test]
    fn a_room_with_a_table_a_sideboard_and_a_chair() {
        let z = Vector3::z();
        let planes = [
            facts(z, 12.0, [0.0, 0.0]),            // floor
            facts(-z, 20.0, [2.6, 2.6]),           // ceiling
            facts(z, 0.3, [0.01, 0.01]),           // a floor patch seen through a door
            facts(Vector3::x(), 9.0, [0.0, 2.6]),  // wall
            facts(Vector3::y(), 6.0, [0.8, 2.6]),  // wall above furniture
            facts(Vector3::y(), 1.2, [0.0, 0.75]), // sideboard front
            facts(Vector3::x(), 0.2, [0.46, 0.9]), // chair back
            facts(z, 1.3, [0.74, 0.74]),           // table
            facts(z, 0.4, [1.6, 1.6]),             // shelf
            facts(Vector3::new(1.0, 0.0, 1.0).normalize(), 1.0, [0.5, 1.0]),
        ];
        let c = classify(&planes, &z, &PlanesConfig::default());
        let labels: Vec<PlaneLabel> = c.classes.iter().map(|c| c.label).collect();
        use PlaneLabel::*;
        assert_eq!(
            labels,
            [
                Floor,
                Ceiling,
                Floor,
                Wall,
                WallCandidate,
                WallCandidate,
                Other,
                Table,
                Shelf,
                Other
            ]
        );
        assert_eq!(c.floor_height_m, Some(0.0));
        assert_eq!(c.ceiling_height_m, Some(2.6));
    }

    #[test]
    fn without_a_floor_the_desk_is_no_floor() {
        let z = Vector3::z();
        let planes = [
            facts(Vector3::x(), 9.0, [0.07, 2.2]),
            facts(Vector3::y(), 9.0, [0.07, 2.2]),
            facts(z, 2.0, [0.73, 0.73]),
        ];
        let c = classify(&planes, &z, &PlanesConfig::default());
        assert_eq!(c.classes[2].label, PlaneLabel::Table);
        assert_eq!(c.classes[0].label, PlaneLabel::Wall);
        assert_eq!(c.floor_height_m, Some(0.07));
    }
}

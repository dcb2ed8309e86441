//! Every number of a world description within physical bounds, checked before anything is
//! built from it: a coordinate of `1e300` or a shelf `1e9` m high would otherwise size
//! loops and buffers (boards, clutter, the simulator's planning grid) by a corrupt number.

use crate::description::{WorldDescription, WorldError};

/// The farthest any point of a world may lie from its origin, metres: a building within
/// a kilometre (SLAM maps up to 2 km on a side).
pub const MAX_COORDINATE_M: f64 = 1000.0;
/// The largest size of anything (a wall's thickness, a door, a piece of furniture), metres.
pub const MAX_SIZE_M: f64 = 100.0;
/// The fastest a person may walk, metres per second.
pub const MAX_WALKING_SPEED_M_S: f64 = 10.0;
/// The most clutter items on one workbench.
pub const MAX_CLUTTER: usize = 1000;

/// An error naming the first number of `desc` out of bounds: coordinates and heights
/// finite within [`MAX_COORDINATE_M`], sizes positive up to [`MAX_SIZE_M`], angles and
/// times finite, speeds within [`MAX_WALKING_SPEED_M_S`], clutter up to [`MAX_CLUTTER`].
pub fn check_bounds(desc: &WorldDescription, source_name: &str) -> Result<(), WorldError> {
    let mut c = Checker {
        source_name,
        first: None,
    };
    c.length("wall_thickness_m", desc.wall_thickness_m);
    c.coordinate("floor_z_m", desc.floor_z_m);
    c.coordinate("ceiling_z_m", desc.ceiling_z_m);
    if let Some([x, y, yaw]) = desc.start {
        c.point("start", [x, y]);
        c.finite("start yaw", yaw);
    }
    for (i, r) in desc.rooms.iter().enumerate() {
        let at = |what: &str| format!("rooms[{i}] ({}) {what}", r.name);
        r.polygon.iter().for_each(|p| c.point(&at("polygon"), *p));
        r.scan_stops
            .iter()
            .for_each(|p| c.point(&at("scan_stops"), *p));
        r.floor_z_m
            .iter()
            .for_each(|z| c.coordinate(&at("floor_z_m"), *z));
        r.ceiling_z_m
            .iter()
            .for_each(|z| c.coordinate(&at("ceiling_z_m"), *z));
    }
    for (i, w) in desc.walls.iter().enumerate() {
        c.point(&format!("walls[{i}] from"), w.from);
        c.point(&format!("walls[{i}] to"), w.to);
        w.thickness_m
            .iter()
            .for_each(|t| c.length(&format!("walls[{i}] thickness_m"), *t));
    }
    for (i, d) in desc.doors.iter().enumerate() {
        c.point(&format!("doors[{i}] center"), d.center);
        c.length(&format!("doors[{i}] width_m"), d.width_m);
        c.length(&format!("doors[{i}] height_m"), d.height_m);
    }
    for (i, f) in desc.furniture.iter().enumerate() {
        c.point(&format!("furniture[{i}] at"), f.at);
        c.finite(&format!("furniture[{i}] yaw_deg"), f.yaw_deg);
        for v in f.size.iter().flatten() {
            c.length(&format!("furniture[{i}] size"), *v);
        }
        if f.clutter.is_some_and(|n| n > MAX_CLUTTER) {
            c.fail(
                format!("furniture[{i}] clutter"),
                format!("at most {MAX_CLUTTER} items, not {:?}", f.clutter),
            );
        }
    }
    for (i, p) in desc.people.iter().enumerate() {
        p.path
            .iter()
            .for_each(|q| c.point(&format!("people[{i}] path"), *q));
        c.finite(&format!("people[{i}] phase_s"), p.phase_s);
        if !(0.0..=MAX_WALKING_SPEED_M_S).contains(&p.speed_m_s) {
            c.fail(
                format!("people[{i}] speed_m_s"),
                format!(
                    "{} m/s is not a walking speed (0 to {MAX_WALKING_SPEED_M_S})",
                    p.speed_m_s
                ),
            );
        }
    }
    for (i, w) in desc.tour.iter().enumerate() {
        c.point(&format!("tour[{i}] at"), w.at);
    }
    c.first.map_or(Ok(()), Err)
}

/// Keeps the first failure.
struct Checker<'a> {
    source_name: &'a str,
    first: Option<WorldError>,
}

impl Checker<'_> {
    fn fail(&mut self, what: String, message: String) {
        if self.first.is_none() {
            self.first = Some(WorldError::Invalid {
                source_name: self.source_name.to_string(),
                what,
                message,
            });
        }
    }

    fn finite(&mut self, what: &str, v: f64) {
        if !v.is_finite() {
            self.fail(what.to_string(), format!("{v} is not a finite number"));
        }
    }

    fn coordinate(&mut self, what: &str, v: f64) {
        if v.is_nan() || v.abs() > MAX_COORDINATE_M {
            self.fail(
                what.to_string(),
                format!("{v} m is not within {MAX_COORDINATE_M} m of the origin"),
            );
        }
    }

    fn point(&mut self, what: &str, [x, y]: [f64; 2]) {
        if !(x.abs() <= MAX_COORDINATE_M && y.abs() <= MAX_COORDINATE_M) {
            self.fail(
                what.to_string(),
                format!("[{x}, {y}] is not within {MAX_COORDINATE_M} m of the origin"),
            );
        }
    }

    fn length(&mut self, what: &str, v: f64) {
        if !(v > 0.0 && v <= MAX_SIZE_M) {
            self.fail(
                what.to_string(),
                format!("{v} m is not a size (more than 0, at most {MAX_SIZE_M} m)"),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::check_bounds;
    use crate::description::WorldDescription;

    fn room(extra: &str) -> String {
        format!(
            "name = \"w\"\n{extra}\n[[rooms]]\nname = \"a\"\npolygon = [[0, 0], [4, 0], [4, 3], [0, 3]]\n\
             [[walls]]\nfrom = [0, 0]\nto = [4, 0]\n"
        )
    }

    fn check(text: &str) -> Result<(), String> {
        let desc = WorldDescription::from_toml(text, "w.toml").map_err(|e| e.to_string())?;
        check_bounds(&desc, "w.toml").map_err(|e| e.to_string())
    }

    #[test]
    fn a_plain_room_is_within_bounds() {
        assert_eq!(check(&room("")), Ok(()));
    }

    #[test]
    fn corrupt_numbers_are_errors_naming_the_field() {
        for (extra, field) in [
            ("ceiling_z_m = 1e300", "ceiling_z_m"),
            ("wall_thickness_m = -0.1", "wall_thickness_m"),
            ("wall_thickness_m = nan", "wall_thickness_m"),
            ("start = [5000, 0, 0]", "start"),
            ("start = [1, 1, inf]", "start yaw"),
        ] {
            let e = check(&room(extra)).expect_err(extra);
            assert!(
                e.starts_with("w.toml: ") && e.contains(field),
                "{extra}: {e}"
            );
        }
        let shelf = format!(
            "{}[[furniture]]\nkind = \"shelf\"\nat = [1, 1]\nsize = [1, 0.4, 1e9]\n",
            room("")
        );
        let e = check(&shelf).expect_err("a shelf 1e9 m high");
        assert!(e.contains("furniture[0] size"), "{e}");
        let bench = format!(
            "{}[[furniture]]\nkind = \"workbench\"\nat = [1, 1]\nclutter = 99999999999\n",
            room("")
        );
        assert!(
            check(&bench)
                .expect_err("clutter")
                .contains("furniture[0] clutter")
        );
    }
}

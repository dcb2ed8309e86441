//! The in-memory point cloud shared by the PCD, PLY and XYZ readers and writers.

use hybridmap_geometry::{Isometry3, Point3};

/// The storage type of a per-point channel in a file (PCD `TYPE`/`SIZE`, PLY property type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScalarKind {
    /// signed 8-bit integer
    I8,
    /// unsigned 8-bit integer
    U8,
    /// signed 16-bit integer
    I16,
    /// unsigned 16-bit integer
    U16,
    /// signed 32-bit integer
    I32,
    /// unsigned 32-bit integer
    U32,
    /// 32-bit float
    F32,
    /// 64-bit float
    F64,
}

/// One per-point field besides x, y, z (e.g. `label`, `intensity`, `rgb`, `normal_x`).
///
/// Values are held as `f64`, which represents every listed integer type exactly; `kind`
/// remembers the file's type so that a writer reproduces it.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Field name as in the file.
    pub name: String,
    /// Storage type in the file.
    pub kind: ScalarKind,
    /// One value per point, in point order.
    pub values: Vec<f64>,
}

/// A point cloud: positions, extra channels, organization and the sensor viewpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    /// Point positions in the cloud's frame, metres. Organized clouds may hold NaN points.
    pub points: Vec<[f32; 3]>,
    /// Other per-point fields, in file order, each with `points.len()` values.
    pub channels: Vec<Channel>,
    /// Organization: columns (`points.len()` for an unorganized cloud).
    pub width: usize,
    /// Organization: rows (1 for an unorganized cloud).
    pub height: usize,
    /// `parent_from_cloud`: the pose of the frame the points are given in (the sensor's or
    /// the robot's) in a parent frame, as PCD's `VIEWPOINT` (translation, then quaternion
    /// w x y z). `viewpoint * p` brings a stored point `p` into the parent frame.
    pub viewpoint: Isometry3,
}

impl PointCloud {
    /// An unorganized cloud of the given points, with no channels and an identity viewpoint.
    pub fn from_points(points: Vec<[f32; 3]>) -> Self {
        let width = points.len();
        PointCloud {
            points,
            channels: Vec::new(),
            width,
            height: 1,
            viewpoint: Isometry3::identity(),
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The channel of this name, if any.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// Adds (or replaces) a channel. Panics in debug builds if the length does not match.
    pub fn set_channel(&mut self, name: &str, kind: ScalarKind, values: Vec<f64>) {
        debug_assert_eq!(values.len(), self.points.len());
        let channel = Channel {
            name: name.to_string(),
            kind,
            values,
        };
        match self.channels.iter_mut().find(|c| c.name == name) {
            Some(c) => *c = channel,
            None => self.channels.push(channel),
        }
    }

    /// The points with the viewpoint applied, i.e. in the parent frame. NaN points stay NaN.
    pub fn points_in_parent(&self) -> Vec<[f32; 3]> {
        let v = &self.viewpoint;
        if *v == Isometry3::identity() {
            return self.points.clone();
        }
        self.points
            .iter()
            .map(|p| {
                let q = v * Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
                [q.x as f32, q.y as f32, q.z as f32]
            })
            .collect()
    }
}

/// The values of a channel to write, borrowed in the type they are kept in (see
/// [`CloudView`]); every variant converts to `f64` exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChannelValues<'a> {
    /// As a [`Channel`] holds them.
    F64(&'a [f64]),
    /// Signed 32-bit integers (plane ids, labels).
    I32(&'a [i32]),
    /// Bytes (colour components).
    U8(&'a [u8]),
}

impl<'a> ChannelValues<'a> {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            ChannelValues::F64(v) => v.len(),
            ChannelValues::I32(v) => v.len(),
            ChannelValues::U8(v) => v.len(),
        }
    }

    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i`, if there is one.
    pub fn get(&self, i: usize) -> Option<f64> {
        match self {
            ChannelValues::F64(v) => v.get(i).copied(),
            ChannelValues::I32(v) => v.get(i).map(|&x| f64::from(x)),
            ChannelValues::U8(v) => v.get(i).map(|&x| f64::from(x)),
        }
    }

    /// The values `range` (empty past the end).
    pub fn slice(&self, range: std::ops::Range<usize>) -> ChannelValues<'a> {
        match self {
            ChannelValues::F64(v) => ChannelValues::F64(v.get(range).unwrap_or(&[])),
            ChannelValues::I32(v) => ChannelValues::I32(v.get(range).unwrap_or(&[])),
            ChannelValues::U8(v) => ChannelValues::U8(v.get(range).unwrap_or(&[])),
        }
    }
}

/// A channel of a [`CloudView`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelView<'a> {
    /// Field name in the file.
    pub name: &'a str,
    /// Storage type in the file.
    pub kind: ScalarKind,
    /// One value per point, in point order.
    pub values: ChannelValues<'a>,
}

/// A cloud to write, borrowed from wherever its values already are: the PCD and PLY writers
/// take one, so that a large cloud is not first copied into a [`PointCloud`] and its `f64`
/// channels. The fields mean what [`PointCloud`]'s do.
#[derive(Debug, Clone, PartialEq)]
pub struct CloudView<'a> {
    /// Point positions, metres.
    pub points: &'a [[f32; 3]],
    /// Other per-point fields, in file order.
    pub channels: Vec<ChannelView<'a>>,
    /// Organization: columns.
    pub width: usize,
    /// Organization: rows.
    pub height: usize,
    /// `parent_from_cloud`, as PCD's `VIEWPOINT`.
    pub viewpoint: Isometry3,
}

impl<'a> CloudView<'a> {
    /// An unorganized cloud of `points`, with no channels and an identity viewpoint.
    pub fn unorganized(points: &'a [[f32; 3]]) -> Self {
        CloudView {
            points,
            channels: Vec::new(),
            width: points.len(),
            height: 1,
            viewpoint: Isometry3::identity(),
        }
    }

    /// The view with one more channel.
    pub fn with_channel(
        mut self,
        name: &'a str,
        kind: ScalarKind,
        values: ChannelValues<'a>,
    ) -> Self {
        self.channels.push(ChannelView { name, kind, values });
        self
    }
}

impl PointCloud {
    /// The cloud as a [`CloudView`].
    pub fn view(&self) -> CloudView<'_> {
        CloudView {
            points: &self.points,
            channels: self
                .channels
                .iter()
                .map(|c| ChannelView {
                    name: &c.name,
                    kind: c.kind,
                    values: ChannelValues::F64(&c.values),
                })
                .collect(),
            width: self.width,
            height: self.height,
            viewpoint: self.viewpoint,
        }
    }
}

/// Reads a cloud by the file's extension: `.pcd`, `.ply`, `.xyz` (also `.txt`/`.pts` as XYZ).
///
/// The extension is compared case-insensitively; any other extension (or none) is an error
/// naming the file and the extension.
pub fn read_cloud(path: &std::path::Path) -> Result<PointCloud, crate::FormatError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("pcd") => crate::pcd::read_pcd(path),
        Some("ply") => crate::ply::read_ply(path),
        Some("xyz" | "txt" | "pts") => crate::xyz::read_xyz(path),
        Some(other) => Err(crate::FormatError::invalid(
            path,
            crate::Location::None,
            format!(
                "unknown point cloud extension `.{other}` (expected .pcd, .ply, .xyz, .txt or .pts)"
            ),
        )),
        None => Err(crate::FormatError::invalid(
            path,
            crate::Location::None,
            "no file extension: cannot tell the point cloud format (expected .pcd, .ply, .xyz, .txt or .pts)",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybridmap_geometry::nalgebra::{Translation3, UnitQuaternion, Vector3};

    #[test]
    fn points_in_parent_applies_viewpoint() {
        let mut c = PointCloud::from_points(vec![[1.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0]]);
        assert_eq!(c.points_in_parent()[0], [1.0, 0.0, 0.0]);
        c.viewpoint = Isometry3::from_parts(
            Translation3::new(1.0, 2.0, 3.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let p = c.points_in_parent();
        assert!(
            (p[0][0] - 1.0).abs() < 1e-6
                && (p[0][1] - 3.0).abs() < 1e-6
                && (p[0][2] - 3.0).abs() < 1e-6
        );
        assert!(p[1][0].is_nan());
    }

    #[test]
    fn channels() {
        let mut c = PointCloud::from_points(vec![[0.0; 3]; 2]);
        assert_eq!(c.len(), 2);
        assert!(!c.is_empty());
        c.set_channel("label", ScalarKind::U8, vec![1.0, 2.0]);
        c.set_channel("label", ScalarKind::U16, vec![3.0, 4.0]);
        assert_eq!(c.channels.len(), 1);
        assert_eq!(c.channel("label").map(|ch| ch.kind), Some(ScalarKind::U16));
        assert!(c.channel("nope").is_none());
    }

    #[test]
    fn read_cloud_dispatches_and_rejects_unknown() {
        let e = read_cloud(std::path::Path::new("scan.las"))
            .err()
            .map(|e| e.to_string());
        let e = e.unwrap_or_default();
        assert!(e.contains("scan.las") && e.contains(".las"), "{e}");
        let e = read_cloud(std::path::Path::new("noext"))
            .err()
            .map(|e| e.to_string());
        assert!(e.unwrap_or_default().contains("noext"));
        // Dispatch: a missing file of each kind reports an I/O error naming the file.
        for name in ["a.PCD", "b.Ply", "c.xyz", "d.TXT", "e.pts"] {
            let e = read_cloud(std::path::Path::new(name))
                .err()
                .map(|e| e.to_string());
            assert!(e.unwrap_or_default().starts_with(name));
        }
    }
}

//! Readers and writers of the formats robotics people record in and exchange.
//!
//! Every reader returns a [`FormatError`] that names the file and the line or byte offset
//! where the input went wrong; none of them panics on bad input. Every writer writes to a
//! temporary file beside the target and renames it into place, so no half-written file is
//! ever left behind.

mod atomic;
pub mod carmen;
mod cloud;
mod error;
pub mod label_image;
pub mod lzf;
pub mod map_server;
pub mod motion_limits;
pub mod out_dir;
pub mod pcd;
pub mod ply;
mod scalar;
#[cfg(test)]
mod test_strategies;
pub mod tum;
mod whole_file;
pub mod xyz;

pub use atomic::{write_atomically, write_bytes_atomically};
pub use cloud::{
    Channel, ChannelValues, ChannelView, CloudView, PointCloud, ScalarKind, read_cloud,
};
pub use error::{FormatError, Location};

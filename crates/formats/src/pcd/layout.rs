//! Where each value stored in a PCD point goes: a coordinate, a channel, or nowhere.

use super::header::Header;
use crate::scalar::Scalar;
use crate::{FormatError, ScalarKind};
use std::path::Path;

#[derive(Debug, Clone, Copy)]
pub(super) enum Target {
    Coord(usize),
    Channel(usize),
    Skip,
}

#[derive(Debug)]
pub(super) struct Slot {
    pub(super) target: Target,
    pub(super) scalar: Scalar,
    /// Byte offset of the value inside a point (binary).
    pub(super) point_offset: usize,
    /// Byte offset of the field's block per point (binary_compressed: block at n * this).
    pub(super) field_offset: usize,
    /// Index of the value inside its field.
    pub(super) element: usize,
    /// Bytes per point of the field.
    pub(super) field_size: usize,
}

#[derive(Debug)]
pub(super) struct Layout {
    pub(super) slots: Vec<Slot>,
    pub(super) point_size: usize,
    pub(super) channel_names: Vec<String>,
    pub(super) channel_kinds: Vec<ScalarKind>,
}

impl Layout {
    pub(super) fn new(header: &Header, name: &Path) -> Result<Layout, FormatError> {
        let mut slots = Vec::new();
        let mut channel_names = Vec::new();
        let mut channel_kinds = Vec::new();
        let mut offset = 0usize;
        let mut coords = [false; 3];
        for f in &header.fields {
            let field_size =
                f.scalar.size().checked_mul(f.count).ok_or_else(|| {
                    FormatError::at_line(name, header.fields_line, "field too large")
                })?;
            let coord = ["x", "y", "z"].iter().position(|c| *c == f.name);
            if let Some(c) = coord {
                if coords[c] {
                    return Err(FormatError::at_line(
                        name,
                        header.fields_line,
                        format!("field `{}` appears twice", f.name),
                    ));
                }
                if f.count != 1 {
                    return Err(FormatError::at_line(
                        name,
                        header.fields_line,
                        format!("field `{}` has COUNT {}; expected 1", f.name, f.count),
                    ));
                }
                coords[c] = true;
            }
            for element in 0..f.count {
                let target = if let Some(c) = coord {
                    Target::Coord(c)
                } else if f.name == "_" {
                    Target::Skip
                } else {
                    channel_names.push(if f.count > 1 {
                        format!("{}_{element}", f.name)
                    } else {
                        f.name.clone()
                    });
                    channel_kinds.push(f.scalar.kind());
                    Target::Channel(channel_names.len() - 1)
                };
                slots.push(Slot {
                    target,
                    scalar: f.scalar,
                    point_offset: offset + element * f.scalar.size(),
                    field_offset: offset,
                    element,
                    field_size,
                });
            }
            offset = offset
                .checked_add(field_size)
                .ok_or_else(|| FormatError::at_line(name, header.fields_line, "point too large"))?;
        }
        if let Some(missing) = coords.iter().position(|c| !c) {
            return Err(FormatError::at_line(
                name,
                header.fields_line,
                format!("FIELDS has no `{}` field", ["x", "y", "z"][missing]),
            ));
        }
        Ok(Layout {
            slots,
            point_size: offset,
            channel_names,
            channel_kinds,
        })
    }
}

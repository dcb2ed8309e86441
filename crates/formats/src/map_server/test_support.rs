//! Helpers of the map tests: a temporary folder and files written into it.

use crate::FormatError;
use std::path::Path;

pub(super) fn tmp() -> Result<tempfile::TempDir, FormatError> {
    tempfile::tempdir().map_err(|e| FormatError::io(Path::new("tmp"), e))
}

pub(super) fn write(path: &Path, bytes: &[u8]) -> Result<(), FormatError> {
    std::fs::write(path, bytes).map_err(|e| FormatError::io(path, e))
}

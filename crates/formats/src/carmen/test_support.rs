//! Helpers of the CARMEN tests: parsing a text and sample lines.

use super::{CarmenLog, parse_log};
use crate::FormatError;
use std::path::Path;

pub(super) fn parse(
    text: &str,
    options: impl Into<super::ReadOptions>,
) -> Result<CarmenLog, FormatError> {
    parse_log(text.as_bytes(), Path::new("log.clf"), options)
}

pub(super) fn flaser(n: usize) -> String {
    let ranges: Vec<String> = (0..n)
        .map(|i| format!("{}", 1.0 + i as f64 * 0.01))
        .collect();
    format!(
        "FLASER {n} {} 1.5 2.5 0.1 1.0 2.0 0.2 12.345678 myhost 12.400000",
        ranges.join(" ")
    )
}

pub(super) const ODOM: &str =
    "ODOM 0.097185 -0.033908 -0.572863 0.1 0.2 0.3 1000.500000 radish 1000.600000";

//! Scalar storage types of binary and text point formats, and fast column codecs.

use crate::{ChannelValues, ScalarKind};
use std::io::{self, Write};

/// A file's storage type of one value: [`ScalarKind`] plus the 64-bit integers of PCD.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    /// Bytes per value.
    pub(crate) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    /// The channel kind values of this type are kept as (64-bit integers become `F64`).
    pub(crate) fn kind(self) -> ScalarKind {
        match self {
            Scalar::I8 => ScalarKind::I8,
            Scalar::U8 => ScalarKind::U8,
            Scalar::I16 => ScalarKind::I16,
            Scalar::U16 => ScalarKind::U16,
            Scalar::I32 => ScalarKind::I32,
            Scalar::U32 => ScalarKind::U32,
            Scalar::F32 => ScalarKind::F32,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => ScalarKind::F64,
        }
    }

    /// The storage type of a channel kind.
    pub(crate) fn of_kind(kind: ScalarKind) -> Scalar {
        match kind {
            ScalarKind::I8 => Scalar::I8,
            ScalarKind::U8 => Scalar::U8,
            ScalarKind::I16 => Scalar::I16,
            ScalarKind::U16 => Scalar::U16,
            ScalarKind::I32 => Scalar::I32,
            ScalarKind::U32 => Scalar::U32,
            ScalarKind::F32 => Scalar::F32,
            ScalarKind::F64 => Scalar::F64,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    fn range(self) -> (f64, f64) {
        match self {
            Scalar::I8 => (i8::MIN as f64, i8::MAX as f64),
            Scalar::U8 => (0.0, u8::MAX as f64),
            Scalar::I16 => (i16::MIN as f64, i16::MAX as f64),
            Scalar::U16 => (0.0, u16::MAX as f64),
            Scalar::I32 => (i32::MIN as f64, i32::MAX as f64),
            Scalar::U32 => (0.0, u32::MAX as f64),
            Scalar::I64 => (i64::MIN as f64, i64::MAX as f64),
            Scalar::U64 => (0.0, u64::MAX as f64),
            Scalar::F32 | Scalar::F64 => (f64::NEG_INFINITY, f64::INFINITY),
        }
    }

    /// Parses a text token as a value of this type. Floats accept `nan`/`inf`; integer
    /// types accept integral numbers within range (also written as `3.0` or `1e3`).
    pub(crate) fn parse(self, token: &str) -> Result<f64, String> {
        match self {
            Scalar::F32 => token
                .parse::<f32>()
                .map(f64::from)
                .map_err(|_| format!("`{token}` is not a number")),
            Scalar::F64 => token
                .parse::<f64>()
                .map_err(|_| format!("`{token}` is not a number")),
            _ => {
                let v = if let Ok(i) = token.parse::<i64>() {
                    i as f64
                } else if let Ok(u) = token.parse::<u64>() {
                    u as f64
                } else {
                    let f = token
                        .parse::<f64>()
                        .map_err(|_| format!("`{token}` is not a number"))?;
                    if !f.is_finite() || f.fract() != 0.0 {
                        return Err(format!("`{token}` is not an integer"));
                    }
                    f
                };
                let (lo, hi) = self.range();
                if v < lo || v > hi {
                    return Err(format!("`{token}` is out of range for {}", self.name()));
                }
                Ok(v)
            }
        }
    }

    /// A human name for messages.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "int8",
            Scalar::U8 => "uint8",
            Scalar::I16 => "int16",
            Scalar::U16 => "uint16",
            Scalar::I32 => "int32",
            Scalar::U32 => "uint32",
            Scalar::I64 => "int64",
            Scalar::U64 => "uint64",
            Scalar::F32 => "float32",
            Scalar::F64 => "float64",
        }
    }

    /// Writes a value as a text token (`nan`, `inf`, `-inf` for non-finite floats; floats
    /// in their shortest exact form; integers without a fraction).
    pub(crate) fn write_text(self, w: &mut dyn Write, v: f64) -> io::Result<()> {
        if self.is_float() {
            if v.is_nan() {
                return w.write_all(b"nan");
            }
            if self == Scalar::F32 {
                write!(w, "{}", v as f32)
            } else {
                write!(w, "{v}")
            }
        } else if self == Scalar::U64 {
            write!(w, "{}", v as u64)
        } else {
            write!(w, "{}", self.saturate(v) as i64)
        }
    }

    /// Clamps a value into this type's range (NaN becomes 0 for integer types).
    fn saturate(self, v: f64) -> f64 {
        if self.is_float() {
            return v;
        }
        let (lo, hi) = self.range();
        if v.is_nan() {
            0.0
        } else {
            v.round().clamp(lo, hi)
        }
    }
}

#[inline(always)]
fn each<const N: usize>(
    data: &[u8],
    stride: usize,
    count: usize,
    conv: impl Fn([u8; N]) -> f64,
    mut sink: impl FnMut(usize, f64),
) {
    for (i, c) in data.chunks(stride.max(1)).take(count).enumerate() {
        if let Some(b) = c.first_chunk::<N>() {
            sink(i, conv(*b));
        }
    }
}

/// Calls `sink(i, value)` for `count` values of type `scalar` found at `data[i * stride..]`.
/// The caller checks that the data is long enough; values that do not fit are skipped.
pub(crate) fn decode_column(
    data: &[u8],
    stride: usize,
    count: usize,
    scalar: Scalar,
    big_endian: bool,
    sink: impl FnMut(usize, f64),
) {
    macro_rules! go {
        ($t:ty, $n:literal) => {
            if big_endian {
                each::<$n>(data, stride, count, |b| <$t>::from_be_bytes(b) as f64, sink)
            } else {
                each::<$n>(data, stride, count, |b| <$t>::from_le_bytes(b) as f64, sink)
            }
        };
    }
    match scalar {
        Scalar::I8 => go!(i8, 1),
        Scalar::U8 => go!(u8, 1),
        Scalar::I16 => go!(i16, 2),
        Scalar::U16 => go!(u16, 2),
        Scalar::I32 => go!(i32, 4),
        Scalar::U32 => go!(u32, 4),
        Scalar::I64 => go!(i64, 8),
        Scalar::U64 => go!(u64, 8),
        Scalar::F32 => go!(f32, 4),
        Scalar::F64 => go!(f64, 8),
    }
}

/// Encodes `values` into `out` at `out[i * stride..]` for each index `i` (integer types
/// saturate). The type and byte
/// order are matched once, not per value: a cloud of millions of values is written in a
/// tight loop.
pub(crate) fn encode_column(
    out: &mut [u8],
    stride: usize,
    values: impl Iterator<Item = f64>,
    scalar: Scalar,
    big_endian: bool,
) {
    fn put<const N: usize>(
        out: &mut [u8],
        stride: usize,
        values: impl Iterator<Item = f64>,
        bytes: impl Fn(f64) -> [u8; N],
    ) {
        for (chunk, v) in out.chunks_mut(stride.max(1)).zip(values) {
            if let Some(dst) = chunk.first_chunk_mut::<N>() {
                *dst = bytes(v);
            }
        }
    }
    macro_rules! column {
        ($t:ty) => {
            if big_endian {
                put(out, stride, values, |v| (v as $t).to_be_bytes())
            } else {
                put(out, stride, values, |v| (v as $t).to_le_bytes())
            }
        };
    }
    match scalar {
        Scalar::I8 => column!(i8),
        Scalar::U8 => column!(u8),
        Scalar::I16 => column!(i16),
        Scalar::U16 => column!(u16),
        Scalar::I32 => column!(i32),
        Scalar::U32 => column!(u32),
        Scalar::I64 => column!(i64),
        Scalar::U64 => column!(u64),
        Scalar::F32 => column!(f32),
        Scalar::F64 => column!(f64),
    }
}

/// [`encode_column`] of a channel's values, in the type they are kept in.
pub(crate) fn encode_values(
    out: &mut [u8],
    stride: usize,
    values: ChannelValues<'_>,
    scalar: Scalar,
    big_endian: bool,
) {
    fn wide<T: Copy + Into<f64>>(v: &[T]) -> impl Iterator<Item = f64> + '_ {
        v.iter().map(|&x| x.into())
    }
    match values {
        ChannelValues::F64(v) => encode_column(out, stride, wide(v), scalar, big_endian),
        ChannelValues::I32(v) => encode_column(out, stride, wide(v), scalar, big_endian),
        ChannelValues::U8(v) => encode_column(out, stride, wide(v), scalar, big_endian),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_tokens() {
        assert_eq!(Scalar::F32.parse("1.5"), Ok(1.5));
        assert!(Scalar::F32.parse("nan").is_ok_and(f64::is_nan));
        assert!(Scalar::F64.parse("abc").is_err());
        assert_eq!(Scalar::U8.parse("255"), Ok(255.0));
        assert!(Scalar::U8.parse("256").is_err());
        assert!(Scalar::U8.parse("-1").is_err());
        assert_eq!(Scalar::I16.parse("-3.0"), Ok(-3.0));
        assert!(Scalar::I16.parse("2.5").is_err());
        assert!(Scalar::I32.parse("nan").is_err());
        assert_eq!(
            Scalar::U64.parse("18446744073709551615"),
            Ok(u64::MAX as f64)
        );
    }

    #[test]
    fn column_codec_round_trip() {
        for scalar in [
            Scalar::I8,
            Scalar::U8,
            Scalar::I16,
            Scalar::U16,
            Scalar::I32,
            Scalar::U32,
            Scalar::I64,
            Scalar::U64,
            Scalar::F32,
            Scalar::F64,
        ] {
            for big in [false, true] {
                let values = [0.0, 1.0, 100.0, 7.0];
                let stride = scalar.size() + 3;
                let mut buf = vec![0u8; stride * values.len()];
                encode_column(&mut buf, stride, values.iter().copied(), scalar, big);
                let mut back = vec![f64::NAN; values.len()];
                decode_column(&buf, stride, values.len(), scalar, big, |i, v| back[i] = v);
                assert_eq!(back, values, "{scalar:?} big={big}");
            }
        }
    }

    #[test]
    fn text_output() {
        let mut out = Vec::new();
        Scalar::F32.write_text(&mut out, f64::NAN).ok();
        out.push(b' ');
        Scalar::F32.write_text(&mut out, f64::from(0.1f32)).ok();
        out.push(b' ');
        Scalar::I8.write_text(&mut out, -5.0).ok();
        out.push(b' ');
        Scalar::U8.write_text(&mut out, 300.0).ok();
        assert_eq!(String::from_utf8_lossy(&out), "nan 0.1 -5 255");
    }
}

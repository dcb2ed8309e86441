//! LZF compression as used by PCD's `binary_compressed` data (liblzf's format).
//!
//! The compressed stream is a sequence of chunks, each starting with a control byte:
//!
//! * `000LLLLL`: a literal run of `L + 1` bytes (1..=32) that follow the control byte;
//! * `LLLooooo oooooooo`: a back reference of length `L + 2` (3..=8, `L` = 1..=6) to the
//!   output `o + 1` bytes before the current end (`o` is 13 bits, so up to 8192 back);
//! * `111ooooo LLLLLLLL oooooooo`: a long back reference of length `L + 9` (9..=264).
//!
//! A back reference may overlap the bytes it produces (run-length encoding).

use std::fmt;

/// Why an LZF stream could not be decompressed. Offsets are into the compressed input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LzfError {
    /// The stream ends in the middle of a chunk.
    Truncated {
        /// Offset of the chunk's control byte.
        offset: usize,
    },
    /// A back reference points before the start of the output.
    BadBackReference {
        /// Offset of the chunk's control byte.
        offset: usize,
        /// How far back the reference points.
        distance: usize,
        /// How many bytes had been produced.
        produced: usize,
    },
    /// The output would exceed the expected length.
    OutputOverflow {
        /// Offset of the chunk's control byte.
        offset: usize,
        /// The expected output length.
        expected: usize,
    },
    /// The stream ended before the expected length was produced.
    ShortOutput {
        /// Bytes produced.
        produced: usize,
        /// The expected output length.
        expected: usize,
    },
}

impl LzfError {
    /// The offset into the compressed input where the problem is.
    pub fn offset(&self, input_len: usize) -> usize {
        match self {
            LzfError::Truncated { offset }
            | LzfError::BadBackReference { offset, .. }
            | LzfError::OutputOverflow { offset, .. } => *offset,
            LzfError::ShortOutput { .. } => input_len,
        }
    }
}

impl fmt::Display for LzfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LzfError::Truncated { offset } => {
                write!(
                    f,
                    "corrupt LZF data: stream ends inside the chunk at offset {offset}"
                )
            }
            LzfError::BadBackReference {
                offset,
                distance,
                produced,
            } => write!(
                f,
                "corrupt LZF data: back reference at offset {offset} points {distance} bytes \
                 back but only {produced} bytes were produced"
            ),
            LzfError::OutputOverflow { offset, expected } => write!(
                f,
                "corrupt LZF data: chunk at offset {offset} would exceed the expected \
                 {expected} bytes"
            ),
            LzfError::ShortOutput { produced, expected } => write!(
                f,
                "corrupt LZF data: stream produces {produced} bytes, expected {expected}"
            ),
        }
    }
}

impl std::error::Error for LzfError {}

/// Decompresses an LZF stream that must produce exactly `expected_len` bytes.
///
/// Never panics: corrupt or truncated input gives an [`LzfError`].
pub fn decompress(input: &[u8], expected_len: usize) -> Result<Vec<u8>, LzfError> {
    // A chunk of at most 3 input bytes produces at most 264 output bytes: never reserve
    // more than the input can produce, whatever length the caller was told to expect.
    let mut out: Vec<u8> =
        Vec::with_capacity(expected_len.min(input.len().saturating_mul(88) + 32));
    let mut ip = 0usize;
    while ip < input.len() {
        let start = ip;
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let len = ctrl + 1;
            let lit = input
                .get(ip..ip + len)
                .ok_or(LzfError::Truncated { offset: start })?;
            if out.len() + len > expected_len {
                return Err(LzfError::OutputOverflow {
                    offset: start,
                    expected: expected_len,
                });
            }
            out.extend_from_slice(lit);
            ip += len;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input.get(ip).ok_or(LzfError::Truncated { offset: start })? as usize;
                ip += 1;
            }
            len += 2;
            let low = *input.get(ip).ok_or(LzfError::Truncated { offset: start })? as usize;
            ip += 1;
            let distance = (((ctrl & 0x1f) << 8) | low) + 1;
            let produced = out.len();
            if distance > produced {
                return Err(LzfError::BadBackReference {
                    offset: start,
                    distance,
                    produced,
                });
            }
            if produced + len > expected_len {
                return Err(LzfError::OutputOverflow {
                    offset: start,
                    expected: expected_len,
                });
            }
            let from = produced - distance;
            if distance >= len {
                out.extend_from_within(from..from + len);
            } else {
                for k in 0..len {
                    let b = out[from + k];
                    out.push(b);
                }
            }
        }
    }
    if out.len() != expected_len {
        return Err(LzfError::ShortOutput {
            produced: out.len(),
            expected: expected_len,
        });
    }
    Ok(out)
}

const HASH_LOG: u32 = 14;
const MAX_DISTANCE: usize = 8192;
const MAX_MATCH: usize = 264;
const MAX_LITERAL: usize = 32;

#[inline]
fn hash3(a: u8, b: u8, c: u8) -> usize {
    let v = (u32::from(a) << 16) | (u32::from(b) << 8) | u32::from(c);
    (v.wrapping_mul(2_654_435_761) >> (32 - HASH_LOG)) as usize
}

fn flush_literals(out: &mut Vec<u8>, mut literal: &[u8]) {
    while !literal.is_empty() {
        let n = literal.len().min(MAX_LITERAL);
        out.push((n - 1) as u8);
        out.extend_from_slice(&literal[..n]);
        literal = &literal[n..];
    }
}

/// Compresses `input` into an LZF stream that [`decompress`] (and liblzf's `lzf_decompress`)
/// reads back. Matches are found with a hash table of 3-byte sequences.
pub fn compress(input: &[u8]) -> Vec<u8> {
    let n = input.len();
    let mut out = Vec::with_capacity(n + n / MAX_LITERAL + 16);
    // Position + 1 of the latest occurrence of each hashed 3-byte sequence (0 = none).
    let mut table = vec![0usize; 1 << HASH_LOG];
    let mut literal_start = 0usize;
    let mut ip = 0usize;
    while ip + 2 < n {
        let h = hash3(input[ip], input[ip + 1], input[ip + 2]);
        let candidate = table[h];
        table[h] = ip + 1;
        if candidate > 0 {
            let cand = candidate - 1;
            let distance = ip - cand;
            if distance <= MAX_DISTANCE && input[cand..cand + 3] == input[ip..ip + 3] {
                let max_len = MAX_MATCH.min(n - ip);
                let mut len = 3;
                while len < max_len && input[cand + len] == input[ip + len] {
                    len += 1;
                }
                flush_literals(&mut out, &input[literal_start..ip]);
                let off = distance - 1;
                let l = len - 2;
                if l < 7 {
                    out.push(((l << 5) | (off >> 8)) as u8);
                } else {
                    out.push(((7 << 5) | (off >> 8)) as u8);
                    out.push((l - 7) as u8);
                }
                out.push((off & 0xff) as u8);
                // Index the positions inside the match so later data can refer to them.
                let end = ip + len;
                let mut p = ip + 1;
                while p < end && p + 2 < n {
                    table[hash3(input[p], input[p + 1], input[p + 2])] = p + 1;
                    p += 1;
                }
                ip = end;
                literal_start = ip;
                continue;
            }
        }
        ip += 1;
    }
    flush_literals(&mut out, &input[literal_start..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn empty_round_trip() {
        assert!(compress(&[]).is_empty());
        assert_eq!(decompress(&[], 0), Ok(Vec::new()));
        assert!(decompress(&[], 3).is_err());
    }

    #[test]
    fn repetitive_data_compresses() {
        let data: Vec<u8> = (0..100_000u32).map(|i| (i % 7) as u8).collect();
        let c = compress(&data);
        assert!(c.len() < data.len() / 20, "{} bytes", c.len());
        assert_eq!(decompress(&c, data.len()).ok(), Some(data));
        let zeros = vec![0u8; 70_000];
        let c = compress(&zeros);
        assert!(c.len() < 1000);
        assert_eq!(decompress(&c, zeros.len()).ok(), Some(zeros));
    }

    #[test]
    fn hand_made_stream() {
        // literal "abc", then back reference distance 3 length 6 (overlapping): "abcabcabc"
        let stream = [2, b'a', b'b', b'c', (4 << 5), 2];
        assert_eq!(decompress(&stream, 9).ok(), Some(b"abcabcabc".to_vec()));
        // long back reference: 'x' then 20 more 'x'
        let stream = [0, b'x', (7 << 5), 20 - 9, 0];
        assert_eq!(decompress(&stream, 21).ok(), Some(vec![b'x'; 21]));
    }

    #[test]
    fn corrupt_streams_are_rejected() {
        assert!(matches!(
            decompress(&[5, 1, 2], 6),
            Err(LzfError::Truncated { offset: 0 })
        ));
        assert!(matches!(
            decompress(&[0x20, 0], 3),
            Err(LzfError::BadBackReference { .. })
        ));
        assert!(matches!(
            decompress(&[0, 1, 0xe0], 30),
            Err(LzfError::Truncated { offset: 2 })
        ));
        assert!(matches!(
            decompress(&[0, 1, 0x20], 30),
            Err(LzfError::Truncated { offset: 2 })
        ));
        assert!(matches!(
            decompress(&[1, 1, 2], 1),
            Err(LzfError::OutputOverflow { .. })
        ));
        assert_eq!(decompress(&[0, 1, 0x20, 0], 4), Ok(vec![1; 4]));
        assert!(matches!(
            decompress(&[0, 1, 0x20, 0], 5),
            Err(LzfError::ShortOutput { .. })
        ));
        assert!(matches!(
            decompress(&[0, 1, 0x20, 0], 3),
            Err(LzfError::OutputOverflow { .. })
        ));
    }

    proptest! {
        #[test]
        fn random_round_trip(data in proptest::collection::vec(any::<u8>(), 0..5000)) {
            let c = compress(&data);
            prop_assert_eq!(decompress(&c, data.len()), Ok(data));
        }

        #[test]
        fn low_entropy_round_trip(
            data in proptest::collection::vec(0u8..3, 0..20000),
            period in 1usize..300,
        ) {
            let data: Vec<u8> = data.iter().enumerate()
                .map(|(i, &b)| if i % period == 0 { b } else { (i % period) as u8 })
                .collect();
            let c = compress(&data);
            prop_assert_eq!(decompress(&c, data.len()), Ok(data));
        }

        #[test]
        fn random_bytes_never_panic(data in proptest::collection::vec(any::<u8>(), 0..2000), len in 0usize..10000) {
            let _ = decompress(&data, len);
        }
    }
}

//! Mutation operators for fuzz-style property tests: a valid input built by the test (the
//! *seed*) is changed by a few operations, so that the reader under test gets past its
//! first checks and fails (or not) deep inside, where arbitrary bytes seldom reach.
//!
//! The operations are those that break real files: byte flips, deletions, truncation,
//! insertions, a digit turned into `.` or a `.` into a digit, and a number token replaced
//! by one of [`SPECIAL_NUMBERS`] (`nan`, `inf`, `-0`, `1e308`, `99999999999999999999`, `-1`,
//! `4294967296`...). Positions are [`Index`]es, taken modulo the length at the time the
//! operation is applied, so every list of operations applies to every seed and shrinks
//! towards the start of the input and fewer, smaller changes.
//!
//! This file depends on `proptest` and `std` only: another crate's tests may include it
//! with `#[path = "../../formats/tests/common/mutate.rs"] mod mutate;`.

#![allow(dead_code)]

use proptest::prelude::*;
use proptest::sample::{Index, select};
use std::fmt;

/// What a number token may be replaced by: the values readers most often get wrong.
pub const SPECIAL_NUMBERS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-0",
    "0",
    "1e308",
    "99999999999999999999",
    "-1",
    "4294967296",
    "2147483648",
    "18446744073709551615",
    "65536",
];

/// Short byte strings worth inserting into text formats.
const DICTIONARY: &[&[u8]] = &[
    b"\n", b"\r\n", b" ", b"\t", b"#", b"-", b".", b"e", b"0", b"9", b",", b"nan", b"\0", b"\xff",
    b"\xc3", b"[", b"]", b"{", b":", b"\"",
];

/// One change to an input.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// XOR the byte at `at` with `mask` (never 0).
    Flip {
        /// Where.
        at: Index,
        /// The bits flipped.
        mask: u8,
    },
    /// Delete `len` bytes from `at` (fewer at the end).
    Delete {
        /// Where.
        at: Index,
        /// How many bytes.
        len: usize,
    },
    /// Cut the input at `at`.
    Truncate {
        /// Where.
        at: Index,
    },
    /// Insert `bytes` before `at` (or at the end).
    Insert {
        /// Where.
        at: Index,
        /// What.
        bytes: Vec<u8>,
    },
    /// Turn the `nth` ASCII digit into `.`.
    DigitToDot {
        /// Which digit.
        nth: Index,
    },
    /// Turn the `nth` `.` into `digit`.
    DotToDigit {
        /// Which dot.
        nth: Index,
        /// The digit, `b'0'..=b'9'`.
        digit: u8,
    },
    /// Replace the `nth` number token (see [`number_tokens`]) by `with`.
    ReplaceNumber {
        /// Which number.
        nth: Index,
        /// The replacement, one of [`SPECIAL_NUMBERS`].
        with: &'static str,
    },
}

/// One mutation, number-level ones weighted up (most formats here are text).
pub fn mutation() -> impl Strategy<Value = Mutation> {
    let insert_bytes = prop_oneof![
        proptest::collection::vec(any::<u8>(), 1..8),
        select(DICTIONARY).prop_map(<[u8]>::to_vec),
    ];
    prop_oneof![
        3 => (any::<Index>(), 1u8..=255).prop_map(|(at, mask)| Mutation::Flip { at, mask }),
        2 => (any::<Index>(), 1usize..16).prop_map(|(at, len)| Mutation::Delete { at, len }),
        1 => any::<Index>().prop_map(|at| Mutation::Truncate { at }),
        2 => (any::<Index>(), insert_bytes).prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        2 => any::<Index>().prop_map(|nth| Mutation::DigitToDot { nth }),
        2 => (any::<Index>(), b'0'..=b'9').prop_map(|(nth, digit)| Mutation::DotToDigit { nth, digit }),
        4 => (any::<Index>(), select(SPECIAL_NUMBERS))
            .prop_map(|(nth, with)| Mutation::ReplaceNumber { nth, with }),
    ]
}

/// One to four mutations.
pub fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    proptest::collection::vec(mutation(), 1..=4)
}

/// The spans `start..end` of the number tokens of `bytes`: an optional sign, digits with at
/// most one `.`, an optional exponent; not preceded by a letter, digit or `_` (so the `1` of
/// `ROBOTLASER1` or `normal_1` is not a number).
pub fn number_tokens(bytes: &[u8]) -> Vec<(usize, usize)> {
    let word = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let boundary = i == 0 || !word(bytes[i - 1]);
        let mut j = i;
        if boundary && matches!(bytes[j], b'-' | b'+') {
            j += 1;
        }
        let digits_start = j;
        let mut seen_dot = false;
        let mut seen_digit = false;
        while j < bytes.len() {
            match bytes[j] {
                b'0'..=b'9' => seen_digit = true,
                b'.' if !seen_dot => seen_dot = true,
                _ => break,
            }
            j += 1;
        }
        if !boundary || !seen_digit || j == digits_start {
            i += 1;
            continue;
        }
        // An exponent, only if digits follow it.
        if j < bytes.len() && matches!(bytes[j], b'e' | b'E') {
            let mut k = j + 1;
            if k < bytes.len() && matches!(bytes[k], b'-' | b'+') {
                k += 1;
            }
            let exp_start = k;
            while k < bytes.len() && bytes[k].is_ascii_digit() {
                k += 1;
            }
            if k > exp_start {
                j = k;
            }
        }
        spans.push((i, j));
        i = j.max(i + 1);
    }
    spans
}

/// The position of the `nth` byte (modulo their count) for which `pred` holds.
fn nth_position(bytes: &[u8], nth: &Index, pred: impl Fn(u8) -> bool) -> Option<usize> {
    let count = bytes.iter().filter(|&&b| pred(b)).count();
    if count == 0 {
        return None;
    }
    let k = nth.index(count);
    bytes
        .iter()
        .enumerate()
        .filter(|&(_, &b)| pred(b))
        .nth(k)
        .map(|(i, _)| i)
}

/// Applies one mutation in place.
pub fn apply_one(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len();
    match m {
        Mutation::Flip { at, mask } => {
            if len > 0 {
                bytes[at.index(len)] ^= mask;
            }
        }
        Mutation::Delete { at, len: n } => {
            if len > 0 {
                let start = at.index(len);
                let end = (start + n).min(len);
                bytes.drain(start..end);
            }
        }
        Mutation::Truncate { at } => {
            if len > 0 {
                bytes.truncate(at.index(len));
            }
        }
        Mutation::Insert { at, bytes: new } => {
            let pos = at.index(len + 1);
            bytes.splice(pos..pos, new.iter().copied());
        }
        Mutation::DigitToDot { nth } => {
            if let Some(i) = nth_position(bytes, nth, |b| b.is_ascii_digit()) {
                bytes[i] = b'.';
            }
        }
        Mutation::DotToDigit { nth, digit } => {
            if let Some(i) = nth_position(bytes, nth, |b| b == b'.') {
                bytes[i] = *digit;
            }
        }
        Mutation::ReplaceNumber { nth, with } => {
            let spans = number_tokens(bytes);
            if !spans.is_empty() {
                let (start, end) = spans[nth.index(spans.len())];
                bytes.splice(start..end, with.bytes());
            }
        }
    }
}

/// `seed` with `mutations` applied in order.
pub fn apply(seed: &[u8], mutations: &[Mutation]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for m in mutations {
        apply_one(&mut bytes, m);
    }
    bytes
}

/// Bytes that print as a Rust byte-string literal, so that a failing case proptest reports
/// can be pasted into a regression test as it is.
#[derive(Clone, PartialEq, Eq)]
pub struct Bytes(pub Vec<u8>);

impl fmt::Debug for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "b\"")?;
        for &b in &self.0 {
            match b {
                b'\n' => write!(f, "\\n")?,
                b'\r' => write!(f, "\\r")?,
                b'\t' => write!(f, "\\t")?,
                b'\\' => write!(f, "\\\\")?,
                b'"' => write!(f, "\\\"")?,
                0x20..=0x7e => write!(f, "{}", b as char)?,
                _ => write!(f, "\\x{b:02x}")?,
            }
        }
        write!(f, "\"")
    }
}

/// Arbitrary bytes, `0..max_len` of them.
pub fn arbitrary_bytes(max_len: usize) -> impl Strategy<Value = Bytes> {
    proptest::collection::vec(any::<u8>(), 0..max_len).prop_map(Bytes)
}

/// One of `seeds`, mutated by one to four operations. Proptest shows (and shrinks) the
/// mutated bytes; the index of the seed is kept with them for the report.
pub fn mutated(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = (usize, Bytes)> {
    let n = seeds.len();
    (0..n, mutations()).prop_map(move |(k, m)| (k, Bytes(apply(&seeds[k], &m))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_tokens_skip_words() {
        let text = b"ROBOTLASER1 -1.5 2e-3 x_1 .5 7. nan 10";
        let spans: Vec<&[u8]> = number_tokens(text)
            .iter()
            .map(|&(a, b)| &text[a..b])
            .collect();
        assert_eq!(spans, [&b"-1.5"[..], b"2e-3", b".5", b"7.", b"10"]);
    }
}

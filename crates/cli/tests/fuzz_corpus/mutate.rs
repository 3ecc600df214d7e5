//! Mutations of valid inputs for the fuzz tests (shared by the CLI's process-level harness and the
//! in-process tests of core, study and inverse through `#[path]`; no dependencies).
//!
//! A mutation is a list of [`Op`]s applied in order to a valid seed input. Each op is built from
//! three numbers (`Op::from_parts`), so that proptest can generate and shrink them and a plain
//! seeded generator ([`Rng`]) can draw them in the process-level harness.

#![allow(dead_code)]

/// Numbers at and beyond the edges of f64, u64 and i64, a few spellings TOML, JSON and Rust's
/// parsers treat differently, and ordinary values (so that many mutated inputs stay valid and reach
/// the work behind the parser).
pub const EXTREMES: &[&str] = &[
    "1",
    "2",
    "3",
    "8",
    "0.5",
    "0.1",
    "20",
    "100",
    "2.5",
    "1000",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e309",
    "-0",
    "-0.0",
    "0",
    "0.0",
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "1e-320",
    "5e-324",
    "2.2250738585072014e-308",
    "1e-300",
    "1e300",
    "1e200",
    "1e-12",
    "1e-9",
    "1e9",
    "1e6",
    "18446744073709551616",
    "18446744073709551615",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775809",
    "4294967296",
    "1000000000",
    "340282366920938463463374607431768211456",
    "99999999999999999999999999999999999999999999999999999999999",
    "-1",
    "-1e-9",
    "1_000",
    "0x10",
    "1e",
    ".",
    "1.",
    ".5",
    "+",
    "--1",
    "\"1.0\"",
    "true",
    "[]",
    "{}",
    "",
];

/// Text spliced in by [`Op::Token`]: structure of TOML, JSON, CSV and the trajectory grammar.
pub const TOKENS: &[&str] = &[
    "\u{feff}",
    "\r\n",
    "\n",
    "\"",
    "'",
    "\\",
    ",",
    ",,",
    "=",
    "[",
    "]",
    "{",
    "}",
    "[[",
    "]]",
    "#",
    ":",
    "*",
    "+",
    "-",
    "(",
    ")",
    "sin(",
    "cos(",
    "*t",
    "t",
    "\0",
    "\t",
    " ",
    "é",
    "\u{202e}",
    "\u{fffd}",
    "/",
    "../",
    "..",
    "\"\"\"",
    "[systems.x]",
    "[[trajectories]]",
    "__metadata__",
];

/// One edit of the input's bytes. Positions are taken modulo the input's length (+1 for inserts).
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    /// Flip one bit.
    FlipBit { at: usize, bit: u8 },
    /// Overwrite one byte.
    SetByte { at: usize, byte: u8 },
    /// Insert one byte.
    InsertByte { at: usize, byte: u8 },
    /// Delete up to `len` bytes.
    Delete { at: usize, len: usize },
    /// Duplicate up to `len` bytes in place.
    Duplicate { at: usize, len: usize },
    /// Replace the `which`-th number of the input with [`EXTREMES`]`[extreme]`.
    Number { which: usize, extreme: usize },
    /// Insert [`EXTREMES`]`[extreme]` anywhere.
    InsertNumber { at: usize, extreme: usize },
    /// Insert [`TOKENS`]`[token]`.
    Token { at: usize, token: usize },
    /// Insert a very long token: `len` copies of one character (a digit, a letter, a quote, …).
    Long { at: usize, len: usize, kind: u8 },
    /// Cut the input at `at`.
    Truncate { at: usize },
    /// A UTF-8 byte-order mark in front.
    Bom,
    /// Every `\n` becomes `\r\n`.
    Crlf,
    /// Swap two lines.
    SwapLines { a: usize, b: usize },
    /// Repeat one line up to `times` times.
    RepeatLine { which: usize, times: usize },
}

/// Ways to build an [`Op`]: the first argument of [`Op::from_parts`] is taken modulo this.
pub const OP_KINDS: u64 = 14;
/// The longest token [`Op::Long`] inserts, bytes: long enough to show up in messages, small
/// enough to keep every case cheap.
pub const MAX_LONG: usize = 20_000;

impl Op {
    /// The op of kind `kind % OP_KINDS` with parameters from `a` and `b`.
    pub fn from_parts(kind: u64, a: u64, b: u64) -> Self {
        let at = a as usize;
        match kind % OP_KINDS {
            0 => Op::FlipBit {
                at,
                bit: (b % 8) as u8,
            },
            1 => Op::SetByte { at, byte: b as u8 },
            2 => Op::InsertByte { at, byte: b as u8 },
            3 => Op::Delete {
                at,
                len: 1 + (b % 16) as usize,
            },
            4 => Op::Duplicate {
                at,
                len: 1 + (b % 64) as usize,
            },
            5 | 6 => Op::Number {
                which: at,
                extreme: b as usize,
            },
            7 => Op::InsertNumber {
                at,
                extreme: b as usize,
            },
            8 => Op::Token {
                at,
                token: b as usize,
            },
            9 => Op::Long {
                at,
                len: 1 + (b >> 8) as usize % MAX_LONG,
                kind: b as u8,
            },
            10 => Op::Truncate { at },
            11 => {
                if b % 2 == 0 {
                    Op::Bom
                } else {
                    Op::Crlf
                }
            }
            12 => Op::SwapLines {
                a: at,
                b: b as usize,
            },
            _ => Op::RepeatLine {
                which: at,
                times: 1 + (b % 8) as usize,
            },
        }
    }

    /// Applies the op to `bytes`.
    pub fn apply(&self, bytes: &mut Vec<u8>) {
        let n = bytes.len();
        let pos = |at: usize| if n == 0 { 0 } else { at % n };
        let gap = |at: usize| at % (n + 1);
        match *self {
            Op::FlipBit { at, bit } if n > 0 => bytes[pos(at)] ^= 1 << bit,
            Op::SetByte { at, byte } if n > 0 => bytes[pos(at)] = byte,
            Op::InsertByte { at, byte } => bytes.insert(gap(at), byte),
            Op::Delete { at, len } if n > 0 => {
                let start = pos(at);
                bytes.drain(start..(start + len).min(n));
            }
            Op::Duplicate { at, len } if n > 0 => {
                let start = pos(at);
                let piece = bytes[start..(start + len).min(n)].to_vec();
                splice(bytes, start, &piece);
            }
            Op::Number { which, extreme } => {
                let numbers = number_spans(bytes);
                if numbers.is_empty() {
                    return;
                }
                let (start, end) = numbers[which % numbers.len()];
                let with = EXTREMES[extreme % EXTREMES.len()].as_bytes();
                bytes.splice(start..end, with.iter().copied());
            }
            Op::InsertNumber { at, extreme } => splice(
                bytes,
                gap(at),
                EXTREMES[extreme % EXTREMES.len()].as_bytes(),
            ),
            Op::Token { at, token } => {
                splice(bytes, gap(at), TOKENS[token % TOKENS.len()].as_bytes())
            }
            Op::Long { at, len, kind } => {
                let c = b"9a.\"-_ ,eZ"[kind as usize % 10];
                splice(bytes, gap(at), &vec![c; len.min(MAX_LONG)]);
            }
            Op::Truncate { at } => bytes.truncate(gap(at)),
            Op::Bom => splice(bytes, 0, "\u{feff}".as_bytes()),
            Op::Crlf => {
                let mut out = Vec::with_capacity(n + n / 8);
                for &b in bytes.iter() {
                    if b == b'\n' {
                        out.push(b'\r');
                    }
                    out.push(b);
                }
                *bytes = out;
            }
            Op::SwapLines { a, b } => {
                let mut lines: Vec<Vec<u8>> =
                    bytes.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
                let k = lines.len();
                lines.swap(a % k, b % k);
                *bytes = lines.join(&b'\n');
            }
            Op::RepeatLine { which, times } => {
                let mut lines: Vec<Vec<u8>> =
                    bytes.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
                let k = which % lines.len();
                let line = lines[k].clone();
                for _ in 0..times {
                    lines.insert(k, line.clone());
                }
                *bytes = lines.join(&b'\n');
            }
            _ => {}
        }
    }
}

fn splice(bytes: &mut Vec<u8>, at: usize, piece: &[u8]) {
    bytes.splice(at..at, piece.iter().copied());
}

/// Byte ranges of the numbers in `bytes`: maximal runs of digits, signs, `.`, `e`/`E` that hold a
/// digit and start at a token boundary (not inside a name such as `s1`).
pub fn number_spans(bytes: &[u8]) -> Vec<(usize, usize)> {
    let numeric = |c: u8| c.is_ascii_digit() || matches!(c, b'.' | b'e' | b'E' | b'-' | b'+');
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let boundary = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        if boundary && (bytes[i].is_ascii_digit() || matches!(bytes[i], b'-' | b'+' | b'.')) {
            let start = i;
            while i < bytes.len() && numeric(bytes[i]) {
                i += 1;
            }
            if bytes[start..i].iter().any(u8::is_ascii_digit)
                && !(i < bytes.len() && (bytes[i].is_ascii_alphabetic() || bytes[i] == b'_'))
            {
                spans.push((start, i));
            }
            if i == start {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    spans
}

/// `ops` applied in order to a copy of `seed`.
pub fn mutated(seed: &[u8], ops: &[Op]) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for op in ops {
        op.apply(&mut bytes);
    }
    bytes
}

/// SplitMix64: a tiny deterministic generator for the process-level harness.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }

    /// One to `max` ops. Number rewrites are drawn twice as often as any other kind: they are the
    /// mutations that keep an input well formed and reach the checks behind the parser.
    pub fn ops(&mut self, max: u64) -> Vec<Op> {
        let count = 1 + self.below(max);
        (0..count)
            .map(|_| {
                let kind = if self.below(3) == 0 { 5 } else { self.next() };
                let (a, b) = (self.next(), self.next());
                Op::from_parts(kind, a, b)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_found_at_token_boundaries_only() {
        let text = b"den = [0.5, 1.0]\nname = \"s1\"\nx = -2e-3*sin(4*t)";
        let spans: Vec<&str> = number_spans(text)
            .into_iter()
            .map(|(a, b)| std::str::from_utf8(&text[a..b]).unwrap())
            .collect();
        assert_eq!(spans, ["0.5", "1.0", "-2e-3", "4"]);
    }
}

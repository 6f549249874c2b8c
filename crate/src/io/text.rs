//! Shared helpers of the text readers and writers (OBJ, PLY ascii, STL ascii, OFF).
//!
//! The readers work on bytes rather than `str` so that a stray non-UTF-8 byte in a comment or a
//! name does not reject a file; only the tokens that must be numbers are decoded.

/// Lines of a text file as `(1-based line number, line without its `\n` or `\r\n`)`; a UTF-8
/// byte-order mark before the first line (as some Windows editors write) is not part of it.
pub(crate) fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .map(|(i, line)| (i + 1, line.strip_suffix(b"\r").unwrap_or(line)))
}

/// Whitespace-separated tokens of one line.
pub(crate) fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty())
}

/// Parses a decimal floating-point token (`inf`/`nan` included, as Rust spells them).
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// Parses a decimal integer token.
pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// A token shown in an error message: lossy, and cut short so a binary blob stays readable.
pub(crate) fn show(token: &[u8]) -> String {
    let cut = &token[..token.len().min(40)];
    let mut s = String::from_utf8_lossy(cut).into_owned();
    if token.len() > cut.len() {
        s.push('…');
    }
    s
}

/// Shortest decimal text that parses back to exactly `x`; integral values without `.0`.
pub(crate) fn fmt_f64(x: f64) -> String {
    if x.is_finite() && x == x.trunc() && x.abs() < 1e15 {
        format!("{x}")
    } else {
        // Debug switches to exponent notation for extreme magnitudes, Display never does.
        format!("{x:?}")
    }
}

/// A stream of whitespace-separated tokens with their line numbers, for formats whose records
/// may span or share lines (PLY ascii bodies, ascii STL).
#[derive(Clone)]
pub(crate) struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    comment: Option<u8>,
}

impl<'a> Tokens<'a> {
    /// Tokens of `bytes`, whose first byte is on line `first_line`; `comment` starts a comment
    /// running to the end of the line.
    pub(crate) fn new(bytes: &'a [u8], first_line: usize, comment: Option<u8>) -> Self {
        Self { bytes, pos: 0, line: first_line, comment }
    }

    /// The current line (of the last token returned, or where the stream ended).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// Bytes not yet consumed; bounds how many tokens can follow.
    pub(crate) fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    /// Skips what is left of the current line (the newline itself stays, to count the line).
    pub(crate) fn skip_line(&mut self) {
        while let Some(&c) = self.bytes.get(self.pos) {
            if c == b'\n' {
                break;
            }
            self.pos += 1;
        }
    }

    /// The next token and its line.
    pub(crate) fn next_token(&mut self) -> Option<(&'a [u8], usize)> {
        loop {
            let &b = self.bytes.get(self.pos)?;
            if b == b'\n' {
                self.line += 1;
                self.pos += 1;
            } else if b.is_ascii_whitespace() {
                self.pos += 1;
            } else if Some(b) == self.comment {
                while let Some(&c) = self.bytes.get(self.pos) {
                    if c == b'\n' {
                        break;
                    }
                    self.pos += 1;
                }
            } else {
                break;
            }
        }
        let start = self.pos;
        while let Some(&c) = self.bytes.get(self.pos) {
            if c.is_ascii_whitespace() || Some(c) == self.comment {
                break;
            }
            self.pos += 1;
        }
        Some((&self.bytes[start..self.pos], self.line))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_text_round_trips() {
        for x in [0.1, -0.0, 1.0, 1e-7, 1e300, -123.456, f64::MIN_POSITIVE, 3.0e15, 0.1f32 as f64] {
            let s = fmt_f64(x);
            let y: f64 = s.parse().unwrap();
            assert_eq!(x.to_bits(), y.to_bits(), "{x} -> {s}");
        }
        assert_eq!(fmt_f64(2.0), "2");
        assert!(parse_f64(fmt_f64(f64::NAN).as_bytes()).unwrap().is_nan());
        assert_eq!(parse_f64(fmt_f64(f64::NEG_INFINITY).as_bytes()), Some(f64::NEG_INFINITY));
    }

    #[test]
    fn tokens_track_lines_and_comments() {
        let mut t = Tokens::new(b"a b\r\n# c d\n\n e", 1, Some(b'#'));
        assert_eq!(t.next_token(), Some((&b"a"[..], 1)));
        assert_eq!(t.next_token(), Some((&b"b"[..], 1)));
        assert_eq!(t.next_token(), Some((&b"e"[..], 4)));
        assert_eq!(t.next_token(), None);
        let l: Vec<_> = lines(b"x\r\ny\n").collect();
        assert_eq!(l, vec![(1, &b"x"[..]), (2, &b"y"[..]), (3, &b""[..])]);
    }
}

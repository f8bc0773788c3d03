//! Line-oriented text input shared by every reader: a reused line buffer, line numbering,
//! skipping of blank and comment lines, and splitting a line into numeric columns.
//!
//! Nothing here allocates per line: [`Lines`] reads each line into one buffer that it keeps, and
//! [`parse_row`] parses the columns in place (allocation happens only to build an error).

use std::io::BufRead;

use super::error::{LineError, ReadError};

/// How the columns of a line are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Separator {
    /// One comma between columns (CSV); blanks around a column are ignored.
    Comma,
    /// Any run of ASCII whitespace (spaces, tabs) between columns; leading and trailing
    /// whitespace is ignored.
    Whitespace,
}

/// What a reader does with a column that parses to NaN or an infinity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NonFinitePolicy {
    /// Stop with [`LineError::NonFinite`] naming the line and the column.
    #[default]
    Error,
    /// Pass the value on, for a consumer that validates and counts bad samples itself (the
    /// replay hands IMU samples to [`crate::imu::IncrementBuilder`], which rejects and counts
    /// them).
    Pass,
}

/// Lines of a text file, read one at a time into a reused buffer.
///
/// A line is *content* unless it is blank (only whitespace) or a comment (its first non-blank
/// character is `#`); [`Lines::advance`] skips to the next content line. Line numbers count
/// every physical line, starting at 1.
#[derive(Debug)]
pub struct Lines<R> {
    reader: R,
    buf: Vec<u8>,
    line_no: u64,
    file: String,
    /// Bytes read so far: the offset just past the current line and its line end.
    offset: u64,
    /// Lines read so far that end in a bare `\n` (no `\r` before it).
    bare_lf: u64,
    /// The current line ends in `\n` (false only for a last line cut short).
    terminated: bool,
}

impl<R: BufRead> Lines<R> {
    /// Lines of `reader`; `file` names it in error messages.
    pub fn new(reader: R, file: impl Into<String>) -> Self {
        Self {
            reader,
            buf: Vec::with_capacity(256),
            line_no: 0,
            file: file.into(),
            offset: 0,
            bare_lf: 0,
            terminated: false,
        }
    }

    /// The file name given at construction.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// 1-based number of the current line (0 before the first).
    pub fn line_no(&self) -> u64 {
        self.line_no
    }

    /// The current line without its line ending (`\n` or `\r\n`).
    pub fn line(&self) -> &[u8] {
        &self.buf
    }

    /// Byte offset in the file just past the current line and its line ending (the number of
    /// bytes read so far, blank and comment lines included).
    pub fn end_offset(&self) -> u64 {
        self.offset
    }

    /// Number of lines read so far (through the current one, blank and comment lines included)
    /// that end in a bare `\n` rather than `\r\n`.
    pub fn bare_lf_count(&self) -> u64 {
        self.bare_lf
    }

    /// True when the current line ends in `\n`; false for a last line without a line ending
    /// (a record a logger cut short).
    pub fn terminated(&self) -> bool {
        self.terminated
    }

    /// Moves to the next content line; `Ok(false)` at the end of the file.
    pub fn advance(&mut self) -> Result<bool, ReadError> {
        loop {
            self.buf.clear();
            let n = self
                .reader
                .read_until(b'\n', &mut self.buf)
                .map_err(|source| ReadError::Io {
                    file: self.file.clone(),
                    source,
                })?;
            if n == 0 {
                return Ok(false);
            }
            self.line_no += 1;
            self.offset += n as u64;
            self.terminated = self.buf.last() == Some(&b'\n');
            if self.terminated {
                self.buf.pop();
                if self.buf.last() == Some(&b'\r') {
                    self.buf.pop();
                } else {
                    self.bare_lf += 1;
                }
            }
            match self.buf.iter().find(|b| !b.is_ascii_whitespace()) {
                None | Some(b'#') => continue,
                Some(_) => return Ok(true),
            }
        }
    }

    /// A [`ReadError::Line`] at the current line.
    pub fn error(&self, reason: LineError) -> ReadError {
        ReadError::Line {
            file: self.file.clone(),
            line: self.line_no,
            reason,
        }
    }
}

/// The columns of a line (see [`columns`]).
#[derive(Debug, Clone)]
pub struct Columns<'a> {
    rest: Option<&'a [u8]>,
    sep: Separator,
}

impl<'a> Iterator for Columns<'a> {
    type Item = &'a [u8];

    #[inline]
    fn next(&mut self) -> Option<&'a [u8]> {
        let rest = self.rest?;
        match self.sep {
            Separator::Comma => match rest.iter().position(|&b| b == b',') {
                Some(i) => {
                    self.rest = Some(&rest[i + 1..]);
                    Some(rest[..i].trim_ascii())
                }
                None => {
                    self.rest = None;
                    Some(rest.trim_ascii())
                }
            },
            Separator::Whitespace => {
                let start = rest.iter().position(|b| !b.is_ascii_whitespace());
                let Some(start) = start else {
                    self.rest = None;
                    return None;
                };
                let rest = &rest[start..];
                match rest.iter().position(u8::is_ascii_whitespace) {
                    Some(end) => {
                        self.rest = Some(&rest[end..]);
                        Some(&rest[..end])
                    }
                    None => {
                        self.rest = None;
                        Some(rest)
                    }
                }
            }
        }
    }
}

/// Splits `line` into its columns. With [`Separator::Comma`] each column is trimmed of
/// surrounding ASCII whitespace and an empty column counts; with [`Separator::Whitespace`]
/// columns are the non-blank runs.
#[inline]
pub fn columns(line: &[u8], sep: Separator) -> Columns<'_> {
    Columns {
        rest: Some(line),
        sep,
    }
}

/// Parses one column as an `f64`, correctly rounded (fast-float2: Eisel-Lemire on the bytes,
/// no UTF-8 validation; accepts what Rust's `f64::from_str` accepts, which the tests check).
#[inline]
pub fn parse_f64(text: &[u8]) -> Option<f64> {
    fast_float2::parse(text).ok()
}

/// [`parse_f64`] with Rust's standard parser (the reference the tests compare against).
pub fn parse_f64_std(text: &[u8]) -> Option<f64> {
    std::str::from_utf8(text).ok()?.parse().ok()
}

/// Parses the first `N` columns of `line` as numbers named `names`.
///
/// `expected` is the exact number of columns the line must have (`None`: any count of at least
/// `N`; the extra columns are not parsed). Returns the values and the column count.
pub fn parse_row<const N: usize>(
    line: &[u8],
    sep: Separator,
    names: &[&'static str; N],
    expected: Option<usize>,
    non_finite: NonFinitePolicy,
) -> Result<([f64; N], usize), LineError> {
    let mut out = [0.0; N];
    let mut cols = columns(line, sep);
    let mut found = 0;
    for (i, slot) in out.iter_mut().enumerate() {
        let Some(text) = cols.next() else {
            break;
        };
        found += 1;
        let Some(x) = parse_f64(text) else {
            return Err(LineError::BadNumber {
                column: i + 1,
                name: names[i],
                text: String::from_utf8_lossy(text).into_owned(),
            });
        };
        if !x.is_finite() && non_finite == NonFinitePolicy::Error {
            return Err(LineError::NonFinite {
                column: i + 1,
                name: names[i],
                text: String::from_utf8_lossy(text).into_owned(),
            });
        }
        *slot = x;
    }
    if found < N {
        return Err(LineError::ColumnCount {
            expected: expected.unwrap_or(N),
            found,
        });
    }
    let total = found + cols.count();
    match expected {
        Some(e) if e != total => Err(LineError::ColumnCount {
            expected: e,
            found: total,
        }),
        _ => Ok((out, total)),
    }
}

/// True when `line` is the CSV header made of `names` (columns compared after trimming).
pub fn is_header(line: &[u8], names: &[&str]) -> bool {
    let mut cols = columns(line, Separator::Comma);
    names.iter().all(|n| cols.next() == Some(n.as_bytes())) && cols.next().is_none()
}

/// Reads and checks the CSV header of `lines`: it must be the first content line and be one of
/// `headers`. Returns the index of the header that matched.
pub fn expect_header<R: BufRead>(
    lines: &mut Lines<R>,
    headers: &[&[&'static str]],
) -> Result<usize, ReadError> {
    if !lines.advance()? {
        return Err(ReadError::Empty {
            file: lines.file().to_owned(),
            what: "header",
        });
    }
    match headers.iter().position(|h| is_header(lines.line(), h)) {
        Some(i) => Ok(i),
        None => Err(lines.error(LineError::Header {
            expected: headers
                .iter()
                .map(|h| h.join(","))
                .collect::<Vec<_>>()
                .join(" or "),
            found: String::from_utf8_lossy(lines.line()).into_owned(),
        })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_split_and_trim() {
        let c: Vec<_> = columns(b" 1, 2 ,3", Separator::Comma).collect();
        assert_eq!(c, vec![&b"1"[..], b"2", b"3"]);
        let c: Vec<_> = columns(b"\t1   2\t 3  ", Separator::Whitespace).collect();
        assert_eq!(c, vec![&b"1"[..], b"2", b"3"]);
        // An empty CSV column is a column (and not a number).
        assert_eq!(columns(b"1,,3", Separator::Comma).count(), 3);
    }

    #[test]
    fn lines_skip_blank_and_comment_lines_and_count_all() {
        let text = b"# comment\n\n  \t\n1 2\r\n   # indented comment\n3 4";
        let mut l = Lines::new(&text[..], "x");
        assert!(l.advance().unwrap());
        assert_eq!((l.line(), l.line_no()), (&b"1 2"[..], 4));
        assert!(l.advance().unwrap());
        assert_eq!((l.line(), l.line_no()), (&b"3 4"[..], 6));
        assert!(!l.advance().unwrap());
    }

    #[test]
    fn lines_count_bytes_and_line_ends() {
        // Offsets count every byte, blank lines and `\r` included.
        let text = b"ab\r\n\ncd\nef";
        let mut l = Lines::new(&text[..], "x");
        assert!(l.advance().unwrap());
        assert_eq!(
            (l.end_offset(), l.bare_lf_count(), l.terminated()),
            (4, 0, true)
        );
        assert!(l.advance().unwrap());
        assert_eq!(l.line(), b"cd");
        assert_eq!(
            (l.end_offset(), l.bare_lf_count(), l.terminated()),
            (8, 2, true)
        );
        assert!(l.advance().unwrap());
        assert_eq!(l.line(), b"ef");
        assert_eq!(
            (l.end_offset(), l.bare_lf_count(), l.terminated()),
            (10, 2, false)
        );
        assert!(!l.advance().unwrap());
    }
}

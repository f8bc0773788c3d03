//! RTKLIB time-tag files (`<log>.tag`), written next to a log by RTKLIB's file streams with
//! the `::T` option.
//!
//! Layout (little-endian; checked against the walk's file with `xxd` and against RTKLIB's
//! `stream.c`, for facts only):
//!
//! | bytes | content |
//! | --- | --- |
//! | 0..60 | text header, `TIMETAG RTKLIB <version>`, NUL-padded |
//! | 60..64 | `uint32 tick_f`: the logging computer's millisecond tick when the log was opened |
//! | 64..68 | `uint32 time`: whole seconds of the GPST time of the opening, counted from 1970-01-01 like a Unix time (but in GPST: no leap seconds) |
//! | 68..76 | `float64 frac`: the fraction of that second |
//! | 76.. | 8-byte records `uint32 tick_ms, uint32 file_position` |
//!
//! A record is written after each write to the log: `tick_ms` is the computer's tick at that
//! write minus `tick_f` (milliseconds since the opening), `file_position` the size of the log
//! after it, so the bytes before `file_position` were all in the log `tick_ms` after the
//! opening. RTKLIB's `::P=8` option (8-byte positions, 12-byte records) is not supported: read
//! as 8-byte records, their ticks run back (the high word of a position reads as a tick of 0)
//! and the file is refused.

use super::RtklibImuError;

/// Length of the text part of the header (bytes).
pub const TEXT_HEADER_LEN: usize = 60;

/// Length of the whole header: text, `tick_f`, `time`, `frac` (bytes).
pub const HEADER_LEN: usize = TEXT_HEADER_LEN + 4 + 4 + 8;

/// Length of one record (bytes).
pub const RECORD_LEN: usize = 8;

/// What the text header starts with.
pub const MAGIC: &[u8] = b"TIMETAG RTKLIB";

/// One record: at `tick_ms` after the opening the log held `file_position` bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TagRecord {
    /// Milliseconds since the log was opened (the logging computer's tick).
    pub tick_ms: u32,
    /// Size of the log at that tick (bytes).
    pub file_position: u32,
}

/// A parsed time-tag file.
#[derive(Debug, Clone, PartialEq)]
pub struct TagFile {
    /// The text header without its NUL padding (`TIMETAG RTKLIB EX`).
    pub header: String,
    /// The computer's tick at the opening (ms; only a reference for other streams' tags).
    pub tick_f: u32,
    /// Whole seconds of the GPST opening time since 1970-01-01 (no leap seconds).
    pub start_unix_gpst_s: u32,
    /// Fraction of that second, in `[0, 1)`.
    pub start_frac_s: f64,
    /// The records, in file order (ticks and positions never decrease).
    pub records: Vec<TagRecord>,
}

impl TagFile {
    /// Reads and checks the tag file at `path`.
    pub fn read(path: &std::path::Path) -> Result<Self, RtklibImuError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| RtklibImuError::TagIo {
            file: file.clone(),
            source,
        })?;
        Self::parse(&bytes, &file)
    }

    /// Parses and checks the bytes of a tag file; `file` names it in errors.
    ///
    /// A trailing part of a record (a logger stopped between the two words of its last record)
    /// is dropped with a warning; ticks or positions that decrease are an error naming the
    /// record and its byte offset.
    pub fn parse(bytes: &[u8], file: &str) -> Result<Self, RtklibImuError> {
        if !bytes.starts_with(MAGIC) {
            // A file shorter than the magic cannot start with it either: say which it is.
            if bytes.len() < HEADER_LEN && MAGIC.starts_with(bytes) {
                return Err(RtklibImuError::TagTooShort {
                    file: file.to_owned(),
                    len: bytes.len(),
                });
            }
            return Err(RtklibImuError::TagMagic {
                file: file.to_owned(),
            });
        }
        if bytes.len() < HEADER_LEN {
            return Err(RtklibImuError::TagTooShort {
                file: file.to_owned(),
                len: bytes.len(),
            });
        }
        let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
        let text = &bytes[..TEXT_HEADER_LEN];
        let text_end = text.iter().position(|&b| b == 0).unwrap_or(TEXT_HEADER_LEN);
        let header = String::from_utf8_lossy(&text[..text_end]).into_owned();
        let tick_f = u32_at(TEXT_HEADER_LEN);
        let start_unix_gpst_s = u32_at(TEXT_HEADER_LEN + 4);
        let start_frac_s = f64::from_le_bytes(
            bytes[TEXT_HEADER_LEN + 8..HEADER_LEN]
                .try_into()
                .expect("8 bytes"),
        );
        if !(0.0..1.0).contains(&start_frac_s) {
            return Err(RtklibImuError::TagStart {
                file: file.to_owned(),
                reason: format!("fraction of the second {start_frac_s} is not in [0, 1)"),
            });
        }
        let body = &bytes[HEADER_LEN..];
        let whole = body.len() / RECORD_LEN;
        if body.len() % RECORD_LEN != 0 {
            tracing::warn!(
                file,
                bytes = body.len() % RECORD_LEN,
                "the tag file ends inside a record (logger stopped mid-record); the partial record is dropped"
            );
        }
        if whole == 0 {
            return Err(RtklibImuError::TagNoRecords {
                file: file.to_owned(),
            });
        }
        let mut records: Vec<TagRecord> = Vec::with_capacity(whole);
        for k in 0..whole {
            let o = HEADER_LEN + k * RECORD_LEN;
            let r = TagRecord {
                tick_ms: u32_at(o),
                file_position: u32_at(o + 4),
            };
            if let Some(p) = records.last() {
                let reason = if r.tick_ms < p.tick_ms {
                    Some(format!(
                        "tick {} ms runs back from {} ms",
                        r.tick_ms, p.tick_ms
                    ))
                } else if r.file_position < p.file_position {
                    Some(format!(
                        "file position {} runs back from {}",
                        r.file_position, p.file_position
                    ))
                } else {
                    None
                };
                if let Some(reason) = reason {
                    return Err(RtklibImuError::TagRecord {
                        file: file.to_owned(),
                        index: k + 1,
                        offset: o,
                        reason,
                    });
                }
            }
            records.push(r);
        }
        Ok(Self {
            header,
            tick_f,
            start_unix_gpst_s,
            start_frac_s,
            records,
        })
    }

    /// The bytes of this tag file (for tests and tools that craft one); `header` is written as
    /// the text header, cut to 60 bytes and NUL-padded.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = vec![0u8; TEXT_HEADER_LEN];
        let text = self.header.as_bytes();
        let n = text.len().min(TEXT_HEADER_LEN);
        b[..n].copy_from_slice(&text[..n]);
        b.extend_from_slice(&self.tick_f.to_le_bytes());
        b.extend_from_slice(&self.start_unix_gpst_s.to_le_bytes());
        b.extend_from_slice(&self.start_frac_s.to_le_bytes());
        for r in &self.records {
            b.extend_from_slice(&r.tick_ms.to_le_bytes());
            b.extend_from_slice(&r.file_position.to_le_bytes());
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> TagFile {
        TagFile {
            header: "TIMETAG RTKLIB test".into(),
            tick_f: 7,
            start_unix_gpst_s: 1_756_402_240,
            start_frac_s: 0.5,
            records: vec![
                TagRecord {
                    tick_ms: 10,
                    file_position: 100,
                },
                TagRecord {
                    tick_ms: 20,
                    file_position: 200,
                },
            ],
        }
    }

    #[test]
    fn round_trips_and_has_the_documented_layout() {
        let t = sample();
        let b = t.to_bytes();
        assert_eq!(b.len(), 76 + 2 * 8);
        assert_eq!(&b[60..64], &7u32.to_le_bytes());
        assert_eq!(&b[76..80], &10u32.to_le_bytes());
        assert_eq!(TagFile::parse(&b, "t.tag").unwrap(), t);
    }

    #[test]
    fn bad_files_name_the_file_and_the_reason() {
        let b = sample().to_bytes();
        let e = TagFile::parse(&b[..40], "t.tag").unwrap_err().to_string();
        assert!(e.contains("t.tag") && e.contains("shorter"), "{e}");
        let e = TagFile::parse(&b[..5], "t.tag").unwrap_err().to_string();
        assert!(e.contains("shorter"), "{e}");
        let e = TagFile::parse(b"0.1,0.2,0.3\n", "x.tag")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.tag") && e.contains("not an RTKLIB time-tag"),
            "{e}"
        );
        let e = TagFile::parse(&b[..HEADER_LEN], "t.tag")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no tick records"), "{e}");
        let mut back = sample();
        back.records[1].tick_ms = 5;
        let e = TagFile::parse(&back.to_bytes(), "t.tag")
            .unwrap_err()
            .to_string();
        assert!(e.contains("record 2") && e.contains("byte 84"), "{e}");
        // A partial last record is dropped.
        let mut cut = b.clone();
        cut.truncate(b.len() - 4);
        assert_eq!(TagFile::parse(&cut, "t.tag").unwrap().records.len(), 1);
    }
}

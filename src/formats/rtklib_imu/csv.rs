//! The IMU log as RTKLIB writes it: one sample a line, `acc_x, acc_y, acc_z` (g),
//! `gyro_x, gyro_y, gyro_z` (deg/s), `t_ms` (the IMU's millisecond counter), sensor axes, no
//! header.
//!
//! **Lines cut by the logger.** RTKLIB opens the log at whatever byte the stream is at and
//! closes it the same way, so the first line usually lacks its first fields and the last its
//! last ones. A first line with fewer than 7 columns, and a last line without a line end (the
//! logger writes the line end last, so without it any field, `t_ms` included, may be cut) are
//! dropped and counted: that is normal for this logger. A first line cut inside its first field
//! still has 7 columns and cannot be told from a whole one. Any other line with the wrong
//! column count, a field that is not a number or a `t_ms` that is not a whole number of
//! milliseconds is malformed: an error with the file, the line and the reason, or, in lenient
//! mode, skipped and counted.
//!
//! **Intervals** ([`check_intervals`]): each tick must exceed the previous sample's. A tick
//! that repeats or runs back is an error (lenient: the line is skipped). A step of more than
//! `jump_factor` times the median step is a jump: an error; in lenient mode a single line whose
//! tick jumps away while the next line continues from before it is skipped as garbled, while a
//! jump after which the ticks go on from the new value is a real gap in the data, kept (its
//! interval is the real one) and counted.

use std::io::BufRead;

use super::super::error::{LineError, ReadError};
use super::super::text::{Lines, NonFinitePolicy, Separator, columns, parse_row};

/// Column names of the log (used in messages).
pub const COLUMNS: [&str; 7] = [
    "acc_x_g",
    "acc_y_g",
    "acc_z_g",
    "gyro_x_dps",
    "gyro_y_dps",
    "gyro_z_dps",
    "t_ms",
];

/// One whole line of the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// 1-based line number.
    pub line: u64,
    /// Byte offset just past the line and its line end.
    pub end_offset: u64,
    /// Lines up to this one (included) that end in a bare `\n`.
    pub bare_lf: u64,
    /// The IMU's millisecond counter.
    pub t_ms: u32,
    /// Specific force, sensor axes (g).
    pub acc_g: [f64; 3],
    /// Angular rate, sensor axes (deg/s).
    pub gyro_dps: [f64; 3],
}

/// The lines of a log.
#[derive(Debug, Default)]
pub struct CsvRows {
    /// The whole lines, in file order.
    pub rows: Vec<Row>,
    /// Malformed lines, in file order (strict reading stops at the first).
    pub errors: Vec<ReadError>,
    /// The first line was cut short by the logger and dropped.
    pub truncated_first: bool,
    /// The last line has no line end and was dropped.
    pub truncated_last: bool,
    /// Size of the file (bytes), when it was read to the end.
    pub len: u64,
    /// Lines of the whole file that end in a bare `\n`.
    pub bare_lf: u64,
}

/// Reads the lines of a log; `file` names it in errors. Only an I/O error is returned as
/// `Err`: malformed lines are collected in [`CsvRows::errors`] (strict: reading stops there).
pub fn read_rows<R: BufRead>(reader: R, file: &str, lenient: bool) -> Result<CsvRows, ReadError> {
    let mut lines = Lines::new(reader, file);
    let mut out = CsvRows::default();
    let mut first = true;
    while lines.advance()? {
        let is_first = std::mem::take(&mut first);
        if !lines.terminated() {
            out.truncated_last = true;
            break;
        }
        match parse_line(lines.line()) {
            Ok((acc_g, gyro_dps, t_ms)) => out.rows.push(Row {
                line: lines.line_no(),
                end_offset: lines.end_offset(),
                bare_lf: lines.bare_lf_count(),
                t_ms,
                acc_g,
                gyro_dps,
            }),
            Err(LineError::ColumnCount { found, .. }) if is_first && found < COLUMNS.len() => {
                out.truncated_first = true;
            }
            Err(reason) => {
                out.errors.push(lines.error(reason));
                if !lenient {
                    return Ok(out);
                }
            }
        }
    }
    out.len = lines.end_offset();
    out.bare_lf = lines.bare_lf_count();
    Ok(out)
}

type Parsed = ([f64; 3], [f64; 3], u32);

fn parse_line(line: &[u8]) -> Result<Parsed, LineError> {
    let (v, _) = parse_row(
        line,
        Separator::Comma,
        &COLUMNS,
        Some(COLUMNS.len()),
        NonFinitePolicy::Error,
    )?;
    let t = v[6];
    if t.fract() != 0.0 || !(0.0..=f64::from(u32::MAX)).contains(&t) {
        let text = columns(line, Separator::Comma).nth(6).unwrap_or_default();
        return Err(LineError::BadField {
            column: 7,
            name: COLUMNS[6],
            text: String::from_utf8_lossy(text).into_owned(),
            reason: "is not a whole number of milliseconds in 0..=4294967295",
        });
    }
    Ok(([v[0], v[1], v[2]], [v[3], v[4], v[5]], t as u32))
}

/// What [`check_intervals`] found.
#[derive(Debug, Default)]
pub struct Intervals {
    /// Indices (into the rows) of the samples kept, in file order.
    pub kept: Vec<usize>,
    /// Lines refused, in file order (strict: only the first).
    pub errors: Vec<ReadError>,
    /// Lenient mode: gaps kept (line after the gap, its step in ms).
    pub gaps: Vec<(u64, u32)>,
    /// Median step between consecutive lines with increasing ticks (ms).
    pub median_ms: f64,
    /// Longest step accepted as an interval (ms).
    pub limit_ms: f64,
}

/// The median of the positive steps between consecutive rows (ms); `None` without any.
pub fn median_step_ms(rows: &[Row]) -> Option<f64> {
    let mut d: Vec<u32> = rows
        .windows(2)
        .filter(|w| w[1].t_ms > w[0].t_ms)
        .map(|w| w[1].t_ms - w[0].t_ms)
        .collect();
    if d.is_empty() {
        return None;
    }
    let n = d.len();
    let (_, hi, _) = d.select_nth_unstable(n / 2);
    let hi = f64::from(*hi);
    if n % 2 == 1 {
        return Some(hi);
    }
    let lo = d[..n / 2].iter().max().copied().map_or(hi, f64::from);
    Some(0.5 * (lo + hi))
}

/// Checks the ticks of `rows` (see the module documentation); `file` names the log.
pub fn check_intervals(rows: &[Row], file: &str, jump_factor: f64, lenient: bool) -> Intervals {
    let median_ms = median_step_ms(rows).unwrap_or(f64::NAN);
    let limit_ms = if median_ms.is_finite() {
        jump_factor * median_ms
    } else {
        f64::INFINITY
    };
    let mut out = Intervals {
        median_ms,
        limit_ms,
        ..Intervals::default()
    };
    let error = |row: &Row, msg: String| ReadError::Line {
        file: file.to_owned(),
        line: row.line,
        reason: LineError::Interval(msg),
    };
    for (i, row) in rows.iter().enumerate() {
        let Some(&p) = out.kept.last() else {
            out.kept.push(i);
            continue;
        };
        let prev = &rows[p];
        let step = i64::from(row.t_ms) - i64::from(prev.t_ms);
        let refused = if step == 0 {
            Some(format!(
                "tick {} ms repeats the tick of line {}",
                row.t_ms, prev.line
            ))
        } else if step < 0 {
            Some(format!(
                "tick {} ms runs back {} ms from {} ms at line {}",
                row.t_ms, -step, prev.t_ms, prev.line
            ))
        } else if step as f64 > limit_ms {
            let next_continues = rows.get(i + 1).is_some_and(|n| {
                let s = i64::from(n.t_ms) - i64::from(prev.t_ms);
                s > 0 && s as f64 <= limit_ms
            });
            if lenient && !next_continues {
                out.gaps.push((row.line, step as u32));
                tracing::warn!(
                    file,
                    line = row.line,
                    step_ms = step,
                    "gap in the IMU log: kept, its interval is the real one"
                );
                None
            } else {
                Some(format!(
                    "tick {} ms jumps {} ms after {} ms at line {}, more than {} ms ({} x the median step of {} ms)",
                    row.t_ms, step, prev.t_ms, prev.line, limit_ms, jump_factor, median_ms
                ))
            }
        } else {
            None
        };
        match refused {
            None => out.kept.push(i),
            Some(msg) => {
                out.errors.push(error(row, msg));
                if !lenient {
                    break;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str, lenient: bool) -> CsvRows {
        read_rows(text.as_bytes(), "imu.csv", lenient).unwrap()
    }

    #[test]
    fn cut_first_and_last_lines_are_dropped_not_errors() {
        let r = read(
            "1.0,0.1,0.2,0.3,100\n0,0,1,0,0,0,106\n0,0,1,0,0,0,112\n0,0,1,0,",
            false,
        );
        assert!(r.errors.is_empty(), "{:?}", r.errors);
        assert!(r.truncated_first && r.truncated_last);
        assert_eq!(
            r.rows.iter().map(|r| r.t_ms).collect::<Vec<_>>(),
            [106, 112]
        );
        assert_eq!(r.rows[0].line, 2);
        // A whole first line and a last line with its line end are kept.
        let r = read("0,0,1,0,0,0,100\n0,0,1,0,0,0,106\n", false);
        assert!(!r.truncated_first && !r.truncated_last && r.rows.len() == 2);
    }

    #[test]
    fn malformed_middle_lines_name_file_line_and_reason() {
        let cases = [
            (
                "0,0,1,0,0,0,100\n0,0,1,0,0,106\n0,0,1,0,0,0,112\n",
                "expected 7 columns, found 6",
            ),
            (
                "0,0,1,0,0,0,100\n0,0,1,x,0,0,106\n0,0,1,0,0,0,112\n",
                "gyro_x_dps",
            ),
            (
                "0,0,1,0,0,0,100\n0,0,1,0,0,0,106.5\n0,0,1,0,0,0,112\n",
                "whole number",
            ),
            (
                "0,0,1,0,0,0,100\n0,0,inf,0,0,0,106\n0,0,1,0,0,0,112\n",
                "non-finite",
            ),
        ];
        for (text, reason) in cases {
            let r = read(text, false);
            let e = r.errors[0].to_string();
            assert!(e.starts_with("imu.csv:2:") && e.contains(reason), "{e}");
            let r = read(text, true);
            assert_eq!((r.rows.len(), r.errors.len()), (2, 1));
        }
    }

    fn rows(ticks: &[u32]) -> Vec<Row> {
        ticks
            .iter()
            .enumerate()
            .map(|(i, &t)| Row {
                line: i as u64 + 1,
                end_offset: 0,
                bare_lf: 0,
                t_ms: t,
                acc_g: [0.0; 3],
                gyro_dps: [0.0; 3],
            })
            .collect()
    }

    #[test]
    fn median_of_steps() {
        assert_eq!(median_step_ms(&rows(&[0, 6, 12, 21])), Some(6.0));
        assert_eq!(median_step_ms(&rows(&[0, 6, 14])), Some(7.0));
        assert_eq!(median_step_ms(&rows(&[5])), None);
    }

    #[test]
    fn repeats_backward_steps_and_jumps() {
        let cases: [(&[u32], &str, u64); 3] = [
            (&[0, 6, 12, 12, 18], "repeats the tick of line 3", 4),
            (&[0, 6, 12, 9, 18], "runs back 3 ms", 4),
            (&[0, 6, 12, 500, 18], "jumps 488 ms", 4),
        ];
        for (ticks, reason, line) in cases {
            let c = check_intervals(&rows(ticks), "imu.csv", 10.0, false);
            let e = c.errors[0].to_string();
            assert!(
                e.starts_with(&format!("imu.csv:{line}:")) && e.contains(reason),
                "{e}"
            );
            // Lenient: the bad line goes, the others stay.
            let c = check_intervals(&rows(ticks), "imu.csv", 10.0, true);
            assert_eq!(c.kept, [0, 1, 2, 4], "{ticks:?}");
            assert!(c.gaps.is_empty());
        }
        // A real gap: refused when strict, kept and counted when lenient.
        let ticks = [0, 6, 12, 500, 506, 512];
        let c = check_intervals(&rows(&ticks), "imu.csv", 10.0, false);
        assert!(c.errors[0].to_string().contains("jumps 488 ms"));
        let c = check_intervals(&rows(&ticks), "imu.csv", 10.0, true);
        assert_eq!((c.kept.len(), c.gaps.as_slice()), (6, &[(4, 488)][..]));
    }
}

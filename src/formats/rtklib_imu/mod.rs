//! An IMU logged by RTKLIB (a CSV of the sensor's lines and its `.tag` time-tag file) in
//! navd's types: samples in GPS time, body axes, SI units. `navd-convert rtklib-imu` writes
//! them as `imu.csv`.
//!
//! - [`csv`]: the log's lines (`acc_x, acc_y, acc_z` in g, `gyro_x, gyro_y, gyro_z` in deg/s,
//!   `t_ms`), the lines the logger cuts short, malformed lines, ticks that repeat, run back or
//!   jump;
//! - [`tag`]: the time-tag file (the GPST of the opening, ticks and file positions);
//! - [`clock`]: the line fitted from the counter `t_ms` to the tag's clock;
//! - [`axes`]: the sensor-to-body rotation (roll/pitch/yaw or a matrix, also from a TOML file).
//!
//! **Time.** A sample's time is the tag's opening time plus the fitted line at its `t_ms`:
//! `GPST = time + frac + offset_s + seconds_per_tick (t_ms - t0_ms)`. Every interval is thus
//! the sample's own tick difference times the fitted length of a tick, never a nominal rate.
//! The samples are written, like every GPS-timed file navd reads (RTKLIB `.pos`, NMEA, see
//! [`crate::formats::gnss`]), as GPS seconds of week: `t = 604800 (week - gps_week) + sow`
//! with `gps_week` the week of the first sample, so that `navd-replay --imu imu.csv --gnss
//! solution.pos` finds both on one clock (its GNSS reader counts from the week of the first
//! fix, the same week unless the two logs straddle a Sunday 00:00 GPST).
//!
//! **Units and axes.** `f_b = c_s_b (STANDARD_GRAVITY a_g)` (m/s^2), `w_b = c_s_b (a_dps
//! pi/180)` (rad/s); `c_s_b` from [`axes::SensorAxes`].
//!
//! **Why rates.** The log holds point samples of rates, and the output keeps them so
//! ([`crate::formats::ImuFormat::CsvRates`]): each sample carries its own time, so its
//! interval is exactly the fitted one, and [`crate::imu::IncrementBuilder`] integrates it by
//! the trapezoidal rule over that interval. The counter's 1 ms quantisation makes a sample's
//! time wrong by up to 0.5 ms; in the trapezoidal sum an error `d_j` of time `t_j` lengthens
//! one interval and shortens the next, changing the integral by `(w_{j-1} - w_{j+1}) d_j / 2`:
//! the rate's change over one step times `d_j`, not `w d_j`, so it does not accumulate as
//! noise (only the first and last sample's errors count fully). Increments computed here would
//! need the same rule and lose the raw samples.

pub mod axes;
pub mod clock;
pub mod csv;
pub mod tag;

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use nalgebra::Vector3;
use thiserror::Error;

use super::error::ReadError;
use super::gnss::time::{GpsTime, SECONDS_PER_WEEK};
use super::skip::SkippedLines;
use crate::imu::{ImuSample, SampleKind};
use crate::units::{STANDARD_GRAVITY, deg_to_rad};

pub use axes::{AxesError, SensorAxes};
pub use clock::TickFit;
pub use tag::TagFile;

/// Seconds from 1970-01-01 to the GPS epoch 1980-01-06 (3657 days): the tag's Unix-like GPST
/// minus this is GPS seconds.
pub const GPS_EPOCH_UNIX_S: i64 = 315_964_800;

/// Default for [`RtklibImuOptions::jump_factor`].
pub const DEFAULT_JUMP_FACTOR: f64 = 10.0;

/// Largest accepted RMS residual of the tick fit (s): beyond it the tag does not date the log.
pub const MAX_FIT_RMS_S: f64 = 0.05;

/// Largest accepted rate error of the IMU's counter against the tag's clock (ppm): crystal
/// clocks are within 100 ppm; a counter not in milliseconds is far beyond.
pub const MAX_DRIFT_PPM: f64 = 1000.0;

/// How to convert.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RtklibImuOptions {
    /// Sensor-to-body rotation.
    pub axes: SensorAxes,
    /// Skip and count malformed lines and bad ticks instead of stopping at the first.
    pub lenient: bool,
    /// A step longer than this many median steps is a jump.
    pub jump_factor: f64,
}

impl RtklibImuOptions {
    /// Strict, with the default jump factor.
    pub fn new(axes: SensorAxes) -> Self {
        Self {
            axes,
            lenient: false,
            jump_factor: DEFAULT_JUMP_FACTOR,
        }
    }
}

/// Why a log cannot be converted.
#[derive(Debug, Error)]
pub enum RtklibImuError {
    /// The CSV cannot be read, or a line of it is malformed (file, line, reason).
    #[error(transparent)]
    Csv(#[from] ReadError),
    /// The tag file cannot be read.
    #[error("{file}: cannot read the time-tag file: {source}")]
    TagIo {
        /// Tag file name.
        file: String,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The tag file is shorter than its header.
    #[error("{file}: {len} bytes, shorter than the 76-byte header of an RTKLIB time-tag file")]
    TagTooShort {
        /// Tag file name.
        file: String,
        /// Its length (bytes).
        len: usize,
    },
    /// The tag file does not start with `TIMETAG RTKLIB`.
    #[error("{file}: not an RTKLIB time-tag file (it does not start with `TIMETAG RTKLIB`)")]
    TagMagic {
        /// Tag file name.
        file: String,
    },
    /// The tag file has a header but no records.
    #[error("{file}: no tick records after the header")]
    TagNoRecords {
        /// Tag file name.
        file: String,
    },
    /// The opening time in the header is unusable.
    #[error("{file}: start time: {reason}")]
    TagStart {
        /// Tag file name.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// A record of the tag file is inconsistent with the ones before.
    #[error("{file}: record {index} (byte {offset}): {reason}")]
    TagRecord {
        /// Tag file name.
        file: String,
        /// 1-based record number.
        index: usize,
        /// Byte offset of the record.
        offset: usize,
        /// What is wrong.
        reason: String,
    },
    /// The log has fewer than two usable samples.
    #[error("{file}: fewer than two usable samples")]
    TooFewSamples {
        /// CSV file name.
        file: String,
    },
    /// The tag does not date this log.
    #[error("{tag} does not date {csv}: {reason}")]
    Mismatch {
        /// CSV file name.
        csv: String,
        /// Tag file name.
        tag: String,
        /// What does not fit.
        reason: String,
    },
}

/// A converted log.
#[derive(Debug)]
pub struct RtklibImu {
    /// Rate samples, body axes, SI; `t` in GPS seconds of week [`RtklibImu::gps_week`].
    pub samples: Vec<ImuSample>,
    /// CSV line of each sample.
    pub lines: Vec<u64>,
    /// The GPS week the times count from (that of the first sample).
    pub gps_week: i64,
    /// The tag's opening time.
    pub start: GpsTime,
    /// The counter-to-tag line.
    pub fit: TickFit,
    /// Median step of the counter (ms).
    pub median_step_ms: f64,
    /// Lines cut by the logger and dropped (0, 1 or 2: the first and the last).
    pub truncated_lines: u32,
    /// Lenient mode: lines skipped (malformed, or with a bad tick).
    pub skipped: SkippedLines,
    /// Lenient mode: gaps kept (line after the gap, step in ms).
    pub gaps: Vec<(u64, u32)>,
    /// The tag counts two bytes per line end where the CSV has one (line ends converted from
    /// `\r\n` to `\n` after logging).
    pub crlf_restored: bool,
}

/// Converts the log at `csv` dated by the tag file at `tag`.
pub fn convert(
    csv: &Path,
    tag: &Path,
    opts: &RtklibImuOptions,
) -> Result<RtklibImu, RtklibImuError> {
    let tag_file = tag.display().to_string();
    let t = TagFile::read(tag)?;
    let csv_file = csv.display().to_string();
    let f = File::open(csv).map_err(|source| ReadError::Io {
        file: csv_file.clone(),
        source,
    })?;
    convert_from(BufReader::new(f), &csv_file, &t, &tag_file, opts)
}

/// [`convert`] from a reader of the log (named `csv` in errors) and a parsed tag (`tag_name`).
pub fn convert_from<R: BufRead>(
    reader: R,
    csv: &str,
    tag: &TagFile,
    tag_name: &str,
    opts: &RtklibImuOptions,
) -> Result<RtklibImu, RtklibImuError> {
    let read = csv::read_rows(reader, csv, opts.lenient)?;
    let checked = csv::check_intervals(&read.rows, csv, opts.jump_factor, opts.lenient);
    let mut errors: Vec<ReadError> = read.errors.into_iter().chain(checked.errors).collect();
    errors.sort_by_key(|e| match e {
        ReadError::Line { line, .. } => *line,
        _ => 0,
    });
    let mut skipped = SkippedLines::new();
    for e in errors {
        if !opts.lenient {
            return Err(e.into());
        }
        skipped.record(e);
    }
    let truncated_lines = u32::from(read.truncated_first) + u32::from(read.truncated_last);
    if truncated_lines > 0 {
        tracing::info!(
            file = csv,
            first = read.truncated_first,
            last = read.truncated_last,
            "dropped the lines the logger cut short"
        );
    }
    let rows: Vec<&csv::Row> = checked.kept.iter().map(|&i| &read.rows[i]).collect();
    if rows.len() < 2 {
        return Err(RtklibImuError::TooFewSamples {
            file: csv.to_owned(),
        });
    }

    let mismatch = |reason: String| RtklibImuError::Mismatch {
        csv: csv.to_owned(),
        tag: tag_name.to_owned(),
        reason,
    };
    // Which byte count the tag's positions use: this file's, or one with `\r\n` line ends.
    let last_pos = u64::from(tag.records.last().map_or(0, |r| r.file_position));
    let crlf_restored = if last_pos <= read.len {
        false
    } else if last_pos <= read.len + read.bare_lf {
        tracing::info!(
            file = csv,
            "the tag counts two bytes per line end: the log's `\\r\\n` were converted to `\\n`"
        );
        true
    } else {
        return Err(mismatch(format!(
            "its last file position {last_pos} is beyond the end of the log ({} bytes)",
            read.len
        )));
    };
    let pos = |r: &csv::Row| r.end_offset + if crlf_restored { r.bare_lf } else { 0 };

    // Points: each record's last whole line, earliest record per line.
    let mut points = Vec::new();
    let mut last_row = None;
    for rec in &tag.records {
        let k = rows.partition_point(|r| pos(r) <= u64::from(rec.file_position));
        if k == 0 || last_row == Some(k - 1) {
            continue;
        }
        last_row = Some(k - 1);
        points.push((rows[k - 1].t_ms, f64::from(rec.tick_ms) * 1e-3));
    }
    let fit = TickFit::fit(rows[0].t_ms, &points).ok_or_else(|| {
        mismatch(format!(
            "its records date {} distinct lines; the clock fit needs two",
            points.len()
        ))
    })?;
    if fit.rms_residual_s > MAX_FIT_RMS_S || fit.drift_ppm().abs() > MAX_DRIFT_PPM {
        return Err(mismatch(format!(
            "the counter fits the tag's clock with a rate error of {:.1} ppm and residuals of \
             {:.1} ms RMS (at most {MAX_DRIFT_PPM} ppm and {} ms expected)",
            fit.drift_ppm(),
            fit.rms_residual_s * 1e3,
            MAX_FIT_RMS_S * 1e3
        )));
    }
    tracing::info!(
        points = fit.points,
        drift_ppm = format_args!("{:.2}", fit.drift_ppm()),
        rms_residual_ms = format_args!("{:.2}", fit.rms_residual_s * 1e3),
        max_residual_ms = format_args!("{:.2}", fit.max_residual_s * 1e3),
        first_sample_after_start_s = format_args!("{:.4}", fit.offset_s),
        "IMU counter fitted to the tag's clock"
    );

    let start_gps = i64::from(tag.start_unix_gpst_s) - GPS_EPOCH_UNIX_S;
    if start_gps < 0 {
        return Err(RtklibImuError::TagStart {
            file: tag_name.to_owned(),
            reason: format!(
                "{} s since 1970 is before the GPS epoch",
                tag.start_unix_gpst_s
            ),
        });
    }
    let start = GpsTime::from_seconds(start_gps, tag.start_frac_s);
    // Seconds past `start_gps` of each sample; whole seconds stay integers until the week is
    // taken off, so the seconds of week keep their resolution.
    let since = |r: &csv::Row| tag.start_frac_s + fit.time_s(r.t_ms);
    let first = since(rows[0]);
    let gps_week = GpsTime::from_seconds(start_gps + first.floor() as i64, first.fract()).week;
    let base = (start_gps - gps_week * SECONDS_PER_WEEK) as f64;
    let c = &opts.axes;
    let samples = rows
        .iter()
        .map(|r| ImuSample {
            t: base + since(r),
            gyro: c.to_body(&Vector3::from(r.gyro_dps.map(deg_to_rad))),
            accel: c.to_body(&Vector3::from(r.acc_g.map(|a| a * STANDARD_GRAVITY))),
            kind: SampleKind::Rates,
        })
        .collect();
    if !skipped.is_empty() || !checked.gaps.is_empty() {
        tracing::warn!(
            file = csv,
            skipped_lines = skipped.count(),
            gaps = checked.gaps.len(),
            "lenient: lines skipped and gaps kept"
        );
    }
    Ok(RtklibImu {
        samples,
        lines: rows.iter().map(|r| r.line).collect(),
        gps_week,
        start,
        fit,
        median_step_ms: checked.median_ms,
        truncated_lines,
        skipped,
        gaps: checked.gaps,
        crlf_restored,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gps_epoch_in_unix_seconds() {
        let unix = chrono::NaiveDate::from_ymd_opt(1970, 1, 1).unwrap();
        let days = super::super::gnss::time::gps_epoch_date()
            .signed_duration_since(unix)
            .num_days();
        assert_eq!(days * 86_400, GPS_EPOCH_UNIX_S);
    }
}

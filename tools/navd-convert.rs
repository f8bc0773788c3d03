//! `navd-convert`: turns recordings of other datasets into navd's files.
//!
//! `navd-convert comma2k19 --dir DIR --out OUT [--uncalibrated-gyro]` reads a comma2k19 segment
//! (`imu.csv`, `ublox_fix.csv`, `truth_pose.csv`, see `navd::formats::comma2k19`) and writes
//! `OUT/imu.csv` (rates), `OUT/gnss.csv` and `OUT/truth.csv` (the reference pose of the camera).
//!
//! `navd-convert rtklib-imu --csv LOG [--tag LOG.tag] (--rpy-deg R,P,Y | --axes C11,..,C33 |
//! --config FILE) --out IMU_CSV [--lenient] [--jump-factor X]` reads an IMU logged by RTKLIB
//! and its time-tag file (see `navd::formats::rtklib_imu`) and writes `IMU_CSV` (rates, body
//! axes, GPS seconds of week).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use navd::formats::comma2k19::{CommaOptions, read};
use navd::formats::rtklib_imu::axes::{AxesMatrix, ConvertConfig, RpyDeg};
use navd::formats::rtklib_imu::{DEFAULT_JUMP_FACTOR, RtklibImuOptions, convert};
use navd::formats::{GnssWriteFormat, GnssWriter, ImuFormat, ImuWriter, NavFormat, NavWriter};

#[derive(Parser)]
#[command(version, about = "Convert other datasets to navd's file formats")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// A comma2k19 segment (phone IMU, u-blox fixes, reference pose).
    Comma2k19 {
        /// The segment directory.
        #[arg(long)]
        dir: PathBuf,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Use the raw gyro (`gyro_uncal_*`) instead of the phone's bias-corrected one.
        #[arg(long)]
        uncalibrated_gyro: bool,
    },
    /// An IMU logged by RTKLIB: CSV (g, deg/s, ms counter) and its `.tag` time-tag file.
    RtklibImu(Box<RtklibImuArgs>),
}

/// `navd-convert rtklib-imu` arguments.
#[derive(clap::Args)]
struct RtklibImuArgs {
    /// The IMU log (`acc_x,acc_y,acc_z` in g, `gyro_x,gyro_y,gyro_z` in deg/s, `t_ms`).
    #[arg(long)]
    csv: PathBuf,
    /// Its RTKLIB time-tag file (default: the log's path with `.tag` appended).
    #[arg(long)]
    tag: Option<PathBuf>,
    /// Sensor-to-body rotation as ZYX Euler angles in degrees: c_s_b = Rz(yaw) Ry(pitch)
    /// Rx(roll), the sensor's orientation in the body (forward-right-down) frame.
    #[arg(
        long,
        value_name = "ROLL,PITCH,YAW",
        allow_hyphen_values = true,
        conflicts_with_all = ["axes", "config"]
    )]
    rpy_deg: Option<RpyDeg>,
    /// Sensor-to-body rotation c_s_b, nine numbers row by row (v_b = c_s_b v_s); must be a
    /// rotation (orthonormal within 1e-6, determinant +1).
    #[arg(
        long,
        value_name = "C11,C12,...,C33",
        allow_hyphen_values = true,
        conflicts_with = "config"
    )]
    axes: Option<AxesMatrix>,
    /// TOML file with the rotation: `[axes]` with `rpy_deg = [r, p, y]` or `matrix`.
    #[arg(long)]
    config: Option<PathBuf>,
    /// The IMU file to write (navd's `imu.csv`: rates; parent directories are created).
    #[arg(long)]
    out: PathBuf,
    /// Skip and count malformed lines and bad ticks instead of stopping at the first.
    #[arg(long)]
    lenient: bool,
    /// A counter step longer than this many median steps is a jump (an error).
    #[arg(long, default_value_t = DEFAULT_JUMP_FACTOR)]
    jump_factor: f64,
}

fn main() -> Result<()> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_target(false)
        .init();
    match Cli::parse().cmd {
        Cmd::Comma2k19 {
            dir,
            out,
            uncalibrated_gyro,
        } => {
            let opts = CommaOptions {
                calibrated_gyro: !uncalibrated_gyro,
                ..CommaOptions::default()
            };
            let data = read(&dir, &opts)?;
            std::fs::create_dir_all(&out)?;
            let mut imu = ImuWriter::create(out.join("imu.csv"), ImuFormat::CsvRates)?;
            for s in &data.imu {
                imu.write(s)?;
            }
            imu.flush()?;
            let mut gnss = GnssWriter::create(out.join("gnss.csv"), GnssWriteFormat::Csv)?;
            for f in &data.gnss {
                gnss.write(f)?;
            }
            gnss.flush()?;
            let mut truth = NavWriter::create(out.join("truth.csv"), NavFormat::Csv)?;
            for s in &data.truth {
                truth.write_state(s)?;
            }
            truth.flush()?;
            tracing::info!(
                imu = data.imu.len(),
                gnss = data.gnss.len(),
                truth = data.truth.len(),
                out = %out.display(),
                "converted"
            );
        }
        Cmd::RtklibImu(args) => {
            let RtklibImuArgs {
                csv,
                tag,
                rpy_deg,
                axes,
                config,
                out,
                lenient,
                jump_factor,
            } = *args;
            let axes = match (rpy_deg, axes, config) {
                (Some(r), _, _) => r.0,
                (_, Some(m), _) => m.0,
                (_, _, Some(path)) => ConvertConfig::load_axes(&path)?,
                _ => bail!(
                    "give the sensor-to-body rotation: --rpy-deg, --axes or --config \
                     (--rpy-deg 0,0,0 when the sensor axes are the body axes)"
                ),
            };
            if !(jump_factor.is_finite() && jump_factor > 1.0) {
                bail!("--jump-factor {jump_factor}: must be a number above 1");
            }
            let tag = tag.unwrap_or_else(|| {
                let mut p = csv.clone().into_os_string();
                p.push(".tag");
                PathBuf::from(p)
            });
            let opts = RtklibImuOptions {
                axes,
                lenient,
                jump_factor,
            };
            let data = convert(&csv, &tag, &opts)?;
            if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("cannot create {}", dir.display()))?;
            }
            let mut imu = ImuWriter::create(&out, ImuFormat::CsvRates)?;
            for s in &data.samples {
                imu.write(s)?;
            }
            imu.flush()?;
            let (first, last) = (data.samples[0].t, data.samples[data.samples.len() - 1].t);
            tracing::info!(
                samples = data.samples.len(),
                gps_week = data.gps_week,
                first_sow_s = first,
                last_sow_s = last,
                truncated_lines = data.truncated_lines,
                skipped_lines = data.skipped.count(),
                gaps = data.gaps.len(),
                out = %out.display(),
                "converted"
            );
        }
    }
    Ok(())
}

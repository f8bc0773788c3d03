//! `navd-convert`: turns recordings of other datasets into navd's files.
//!
//! `navd-convert comma2k19 --dir DIR --out OUT [--uncalibrated-gyro]` reads a comma2k19 segment
//! (`imu.csv`, `ublox_fix.csv`, `truth_pose.csv`, see `navd::formats::comma2k19`) and writes
//! `OUT/imu.csv` (rates), `OUT/gnss.csv` and `OUT/truth.csv` (the reference pose of the camera).

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};
use navd::formats::comma2k19::{CommaOptions, read};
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
    }
    Ok(())
}

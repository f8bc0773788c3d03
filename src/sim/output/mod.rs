//! Writing a simulation to a directory, in the file formats shared by navd-sim, navd-replay and
//! navd-eval (see the project README for the column contract).
//!
//! | file | content |
//! |---|---|
//! | `truth.csv` | true state at every IMU epoch including `t0` |
//! | `imu.csv` | measured rates at every epoch including `t0` |
//! | `imu_increments.csv` | measured increments, one row per interval `(t_prev, t]` |
//! | `imu_increments.txt` | the same in the KF-GINS text format |
//! | `gnss.csv` | GNSS fixes of the antenna with sigmas |
//! | `gnss_kfgins.txt` | the same in the KF-GINS text format |
//! | `imu_errors.csv` | true total IMU bias at every epoch |
//! | `imu_errors.toml` | the realised IMU error constants (and any vibration, stamp jitter and equivalent noise) |
//! | `replay.toml` | a navd-replay configuration starting at the true state at `t0` |
//!
//! The writer sits on top of the [`Simulator`] generator and adds nothing to the physics.

pub mod num;
mod report;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use self::num::Row;
use super::imu_errors::RealisedTriad;
use super::scenario::Scenario;
use super::simulator::{SimEpoch, SimError, Simulator};
use crate::gnss::GnssFix;
use crate::imu::ImuErrorSpec;
use crate::units::rad_to_deg;

/// Header of `truth.csv` (and of navd-replay's CSV output).
pub const TRUTH_HEADER: &str =
    "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg";
/// Header of `imu.csv`.
pub const IMU_RATES_HEADER: &str =
    "t_s,gyro_x_rps,gyro_y_rps,gyro_z_rps,accel_x_mps2,accel_y_mps2,accel_z_mps2";
/// Header of `imu_increments.csv`.
pub const IMU_INCREMENTS_HEADER: &str =
    "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps";
/// Header of `gnss.csv`.
pub const GNSS_HEADER: &str = "t_s,t_arrival_s,lat_deg,lon_deg,h_m,sigma_n_m,sigma_e_m,sigma_d_m,\
vn_mps,ve_mps,vd_mps,sigma_vn_mps,sigma_ve_mps,sigma_vd_mps";
/// Header of `imu_errors.csv`.
pub const IMU_ERRORS_HEADER: &str = "t_s,gyro_bias_x_rps,gyro_bias_y_rps,gyro_bias_z_rps,\
accel_bias_x_mps2,accel_bias_y_mps2,accel_bias_z_mps2";

/// Decimals of latitude and longitude in degrees (1e-12 deg is 0.1 um).
const LATLON_DECIMALS: usize = 12;
/// Decimals of Euler angles in degrees.
const EULER_DECIMALS: usize = 9;

/// Why the output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file could not be created or written.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error (in the message, so not also reported as the source).
        error: std::io::Error,
    },
    /// The scenario cannot be simulated.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// What a run wrote.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunSummary {
    /// IMU epochs written (rows of `truth.csv`).
    pub epochs: u64,
    /// GNSS fixes written.
    pub fixes: u64,
    /// Simulated duration (s).
    pub duration_s: f64,
}

struct Out {
    path: PathBuf,
    w: BufWriter<File>,
}

impl Out {
    fn create(dir: &Path, name: &str, header: Option<&str>) -> Result<Self, OutputError> {
        let path = dir.join(name);
        let file = File::create(&path).map_err(|error| OutputError::Io {
            path: path.clone(),
            error,
        })?;
        let mut out = Self {
            path,
            w: BufWriter::with_capacity(1 << 16, file),
        };
        if let Some(h) = header {
            out.line(h.as_bytes())?;
        }
        Ok(out)
    }

    #[inline]
    fn line(&mut self, bytes: &[u8]) -> Result<(), OutputError> {
        self.w
            .write_all(bytes)
            .and_then(|_| self.w.write_all(b"\n"))
            .map_err(|error| OutputError::Io {
                path: self.path.clone(),
                error,
            })
    }

    fn finish(mut self) -> Result<(), OutputError> {
        self.w.flush().map_err(|error| OutputError::Io {
            path: self.path.clone(),
            error,
        })
    }
}

/// Writes every file of the module table for one simulation.
pub struct SimWriter {
    truth: Out,
    rates: Out,
    inc_csv: Out,
    inc_txt: Out,
    gnss_csv: Out,
    gnss_txt: Out,
    errors: Out,
    row: Row,
    summary: RunSummary,
    t0: Option<f64>,
}

fn io_err(path: PathBuf) -> impl FnOnce(std::io::Error) -> OutputError {
    move |error| OutputError::Io { path, error }
}

impl SimWriter {
    /// Creates the CSV and text files in `dir` (which must exist) and writes their headers.
    pub fn create(dir: &Path) -> Result<Self, OutputError> {
        Ok(Self {
            truth: Out::create(dir, "truth.csv", Some(TRUTH_HEADER))?,
            rates: Out::create(dir, "imu.csv", Some(IMU_RATES_HEADER))?,
            inc_csv: Out::create(dir, "imu_increments.csv", Some(IMU_INCREMENTS_HEADER))?,
            inc_txt: Out::create(dir, "imu_increments.txt", None)?,
            gnss_csv: Out::create(dir, "gnss.csv", Some(GNSS_HEADER))?,
            gnss_txt: Out::create(dir, "gnss_kfgins.txt", None)?,
            errors: Out::create(dir, "imu_errors.csv", Some(IMU_ERRORS_HEADER))?,
            row: Row::new(),
            summary: RunSummary::default(),
            t0: None,
        })
    }

    /// Writes the rows of one epoch (and its GNSS fix, if any).
    pub fn write_epoch(&mut self, e: &SimEpoch) -> Result<(), OutputError> {
        let t = e.truth.t;
        let t0 = *self.t0.get_or_insert(t);
        let r = &mut self.row;
        // truth.csv
        let eul = e.truth.euler_wrapped();
        r.clear();
        r.num(t);
        for x in [e.truth.pos.lat_deg(), e.truth.pos.lon_deg()] {
            r.sep(b',');
            r.fixed(x, LATLON_DECIMALS);
        }
        for x in [e.truth.pos.h, e.truth.v_n.x, e.truth.v_n.y, e.truth.v_n.z] {
            r.sep(b',');
            r.num(x);
        }
        for x in [eul.roll, eul.pitch, eul.yaw] {
            r.sep(b',');
            r.fixed(rad_to_deg(x), EULER_DECIMALS);
        }
        self.truth.line(r.as_bytes())?;
        // imu.csv (the reported stamp)
        write_vectors(r, e.rates.t, b',', &e.rates.gyro, &e.rates.accel);
        self.rates.line(r.as_bytes())?;
        // increments
        if let Some(inc) = &e.increment {
            write_vectors(r, inc.t, b',', &inc.gyro, &inc.accel);
            self.inc_csv.line(r.as_bytes())?;
            write_vectors(r, inc.t, b' ', &inc.gyro, &inc.accel);
            self.inc_txt.line(r.as_bytes())?;
        }
        // imu_errors.csv
        write_vectors(r, t, b',', &e.bias.gyro, &e.bias.accel);
        self.errors.line(r.as_bytes())?;
        if let Some(f) = &e.gnss {
            self.write_gnss(f)?;
        }
        self.summary.epochs += 1;
        self.summary.duration_s = t - t0;
        Ok(())
    }

    /// Writes one GNSS fix to `gnss.csv` and `gnss_kfgins.txt`. A fix without velocity gets
    /// `NaN` in the velocity columns.
    pub fn write_gnss(&mut self, f: &GnssFix) -> Result<(), OutputError> {
        use crate::formats::gnss::{GnssWriteFormat, push_gnss_row};
        for (format, out) in [
            (GnssWriteFormat::Csv, &mut self.gnss_csv),
            (GnssWriteFormat::KfGins, &mut self.gnss_txt),
        ] {
            let r = &mut self.row;
            r.clear();
            push_gnss_row(r.buf(), f, format);
            // `push_gnss_row` ends the row; `line` adds its own newline.
            r.buf().pop();
            out.line(r.as_bytes())?;
        }
        self.summary.fixes += 1;
        Ok(())
    }

    /// Flushes every file; returns what was written.
    pub fn finish(self) -> Result<RunSummary, OutputError> {
        for o in [
            self.truth,
            self.rates,
            self.inc_csv,
            self.inc_txt,
            self.gnss_csv,
            self.gnss_txt,
            self.errors,
        ] {
            o.finish()?;
        }
        Ok(self.summary)
    }
}

fn write_vectors(
    r: &mut Row,
    t: f64,
    sep: u8,
    a: &nalgebra::Vector3<f64>,
    b: &nalgebra::Vector3<f64>,
) {
    r.clear();
    r.num(t);
    for x in a.iter().chain(b.iter()) {
        r.sep(sep);
        r.num(*x);
    }
}

#[derive(Serialize)]
struct GyroConstants {
    scale_factor: [f64; 3],
    misalignment_rad: [[f64; 3]; 3],
    turn_on_bias_rps: [f64; 3],
}

#[derive(Serialize)]
struct AccelConstants {
    scale_factor: [f64; 3],
    misalignment_rad: [[f64; 3]; 3],
    turn_on_bias_mps2: [f64; 3],
}

#[derive(Serialize)]
struct ErrorsFile {
    scenario: String,
    errors_enabled: bool,
    seed: u64,
    gyro: GyroConstants,
    accel: AccelConstants,
    spec: ImuErrorSpec,
    #[serde(skip_serializing_if = "Option::is_none")]
    vibration: Option<report::VibrationTable>,
    #[serde(skip_serializing_if = "Option::is_none")]
    timestamps: Option<report::StampTable>,
    #[serde(skip_serializing_if = "Option::is_none")]
    equivalent_noise: Option<report::EquivalentTable>,
}

/// The rows of the misalignment matrix (`+ 0.0` writes a negative zero as a zero).
fn rows(t: &RealisedTriad) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| t.misalignment[(i, j)] + 0.0))
}

fn arr(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x + 0.0, v.y + 0.0, v.z + 0.0]
}

/// Writes `imu_errors.toml`: the realised error constants of the run.
pub fn write_errors_toml(
    dir: &Path,
    scenario: &Scenario,
    sim: &Simulator,
) -> Result<(), OutputError> {
    let r = sim.realised_errors();
    let file = ErrorsFile {
        scenario: scenario.name.clone(),
        errors_enabled: scenario.imu.errors_enabled,
        seed: scenario.imu.seed,
        gyro: GyroConstants {
            scale_factor: arr(&r.gyro.scale),
            misalignment_rad: rows(&r.gyro),
            turn_on_bias_rps: arr(&r.gyro.turn_on_bias),
        },
        accel: AccelConstants {
            scale_factor: arr(&r.accel.scale),
            misalignment_rad: rows(&r.accel),
            turn_on_bias_mps2: arr(&r.accel.turn_on_bias),
        },
        spec: scenario.imu.spec,
        vibration: sim
            .vibration()
            .map(|v| report::VibrationTable::new(v.config())),
        timestamps: scenario
            .imu
            .stamps
            .as_ref()
            .filter(|_| scenario.imu.errors_enabled)
            .map(|s| report::StampTable::new(s, scenario.imu.dt())),
        equivalent_noise: report::EquivalentTable::new(sim),
    };
    let extra = if file.vibration.is_some() || file.timestamps.is_some() {
        report::COMMENT
    } else {
        ""
    };
    let body = toml::to_string(&file).expect("plain numbers and strings serialise to TOML");
    let text = format!(
        "# IMU error constants realised by navd-sim, SI units, body axes forward-right-down.\n\
         # Model per triad: y = (I + S + M) x + b + w, S = diag(scale_factor),\n\
         # M = misalignment_rad (rows, zero diagonal), b = turn_on_bias + Gauss-Markov + random\n\
         # walk (the time series of b is imu_errors.csv). [spec] is the datasheet model used.\n\
         {extra}{body}"
    );
    let path = dir.join("imu_errors.toml");
    std::fs::write(&path, text).map_err(io_err(path))
}

/// Writes `replay.toml`: a navd-replay configuration whose `[init]` is the true state at `t0`.
pub fn write_replay_toml(
    dir: &Path,
    scenario: &Scenario,
    sim: &Simulator,
) -> Result<(), OutputError> {
    let truth = sim.initial_truth();
    let s = truth.nav_state();
    let e = truth.euler_wrapped();
    let mut r = Row::new();
    let mut num = |x: f64| {
        r.clear();
        r.num(x);
        String::from_utf8_lossy(r.as_bytes()).into_owned()
    };
    let text = format!(
        "# navd-replay configuration written by navd-sim for scenario \"{name}\".\n\
         # [init] is the true state at the first IMU epoch t0; imu_increments.txt starts at t0 + dt.\n\
         [init]\n\
         t_s = {t}\n\
         lat_deg = {lat}\n\
         lon_deg = {lon}\n\
         h_m = {h}\n\
         v_n_mps = [{vn}, {ve}, {vd}]\n\
         roll_deg = {roll}\n\
         pitch_deg = {pitch}\n\
         yaw_deg = {yaw}\n\
         \n\
         [mechanization]\n\
         frame = \"ned\"\n",
        name = scenario.name.replace('"', "'"),
        t = num(s.t),
        lat = num(s.pos.lat_deg()),
        lon = num(s.pos.lon_deg()),
        h = num(s.pos.h),
        vn = num(s.v_n.x),
        ve = num(s.v_n.y),
        vd = num(s.v_n.z),
        roll = num(rad_to_deg(e.roll)),
        pitch = num(rad_to_deg(e.pitch)),
        yaw = num(rad_to_deg(e.yaw)),
    );
    let path = dir.join("replay.toml");
    std::fs::write(&path, text).map_err(io_err(path))
}

/// Simulates `scenario` and writes every output file into `dir` (created if missing).
pub fn run_to_dir(scenario: &Scenario, dir: &Path) -> Result<RunSummary, OutputError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir.to_path_buf()))?;
    let mut sim = Simulator::new(scenario)?;
    write_replay_toml(dir, scenario, &sim)?;
    write_errors_toml(dir, scenario, &sim)?;
    let mut w = SimWriter::create(dir)?;
    while let Some(e) = sim.next_epoch() {
        w.write_epoch(&e)?;
    }
    // Fixes measured before the end but due after it: a file holds every measurement.
    for f in sim.drain_pending_gnss() {
        w.write_gnss(&f)?;
    }
    w.finish()
}

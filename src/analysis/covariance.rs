//! Covariance analysis: the "simulation analysis of the full linear model" (Farrell section
//! 11.4.4). The error covariance is propagated without measurements,
//! `P(k+1) = Phi P(k) Phi^T + Qd`, along a stationary trajectory or along a recorded one
//! (`truth.csv` and an IMU file, e.g. from `navd-sim`), and the one-sigma error of every state is
//! reported over time. It answers "how fast does this IMU drift unaided?" from the datasheet
//! alone.

use std::io::Write;
use std::path::{Path, PathBuf};

use nalgebra::{SMatrix, Vector3};
use serde::Deserialize;

use super::plot::{Panel, PlotError, Series, plot_panels};
use crate::attitude::Euler;
use crate::earth::Geodetic;
use crate::errstate::layout::{display_unit, state_name};
use crate::errstate::{ErrorModel, Linearization, discretize_van_loan};
use crate::imu::error_model::ErrorSpecError;
use crate::imu::{ImuErrorSpec, stationary::stationary_rates};
use crate::mech::NavState;
use crate::units::deg_to_rad;

/// A value given either once for all three axes or per axis.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Axis3 {
    /// The same value on every axis.
    Same(f64),
    /// One value per axis.
    PerAxis([f64; 3]),
}

impl Axis3 {
    /// The three values.
    pub fn to_vector(self) -> Vector3<f64> {
        match self {
            Axis3::Same(x) => Vector3::repeat(x),
            Axis3::PerAxis(v) => Vector3::from(v),
        }
    }
}

/// Where the error model is linearised: at rest at a position and attitude.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationarySpec {
    /// Latitude (deg).
    pub lat_deg: f64,
    /// Longitude (deg).
    #[serde(default)]
    pub lon_deg: f64,
    /// Ellipsoidal height (m).
    #[serde(default)]
    pub h_m: f64,
    /// Roll (deg).
    #[serde(default)]
    pub roll_deg: f64,
    /// Pitch (deg).
    #[serde(default)]
    pub pitch_deg: f64,
    /// Yaw (deg).
    #[serde(default)]
    pub yaw_deg: f64,
}

/// A recorded trajectory: the true states and the IMU output along them.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// Nav CSV of the true states (`truth.csv`), one row per IMU epoch; relative to the
    /// configuration file.
    pub truth: PathBuf,
    /// IMU file (rates or increments, any format `navd-replay` reads), relative to the
    /// configuration file.
    pub imu: PathBuf,
}

/// Initial one-sigma navigation errors (sensor errors start from the IMU datasheet).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSigma {
    /// Position, north-east-down (m).
    #[serde(default = "zero3")]
    pub position_m: Axis3,
    /// Velocity, NED (m/s).
    #[serde(default = "zero3")]
    pub velocity_mps: Axis3,
    /// Attitude error about north, east, down (deg).
    #[serde(default = "zero3")]
    pub attitude_deg: Axis3,
}

fn zero3() -> Axis3 {
    Axis3::Same(0.0)
}

fn default_states() -> usize {
    15
}

fn default_step() -> f64 {
    1.0
}

/// `navd-analyze covariance` configuration (TOML).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CovarianceConfig {
    /// Error-state size: 15 (biases) or 21 (biases and scale factors).
    #[serde(default = "default_states")]
    pub states: usize,
    /// Length of the analysis (s).
    pub duration_s: f64,
    /// Output and propagation step (s).
    #[serde(default = "default_step")]
    pub step_s: f64,
    /// Linearise at rest here (give this or `trajectory`).
    #[serde(default)]
    pub stationary: Option<StationarySpec>,
    /// Linearise along a recorded trajectory (give this or `stationary`).
    #[serde(default)]
    pub trajectory: Option<TrajectorySpec>,
    /// Directory the trajectory paths are relative to (the configuration file's).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Hold the vertical channel, as a perfect altimeter would: the height and vertical velocity
    /// errors stay zero. Unaided, the vertical channel diverges as `cosh(sqrt(2 g / R) t)` and
    /// its velocity error leaks into the horizontal through Coriolis, which hides the Schuler
    /// behaviour in runs longer than a few minutes.
    #[serde(default)]
    pub hold_vertical: bool,
    /// Initial navigation errors.
    pub initial_sigma: InitialSigma,
    /// The IMU datasheet.
    #[serde(default)]
    pub imu: ImuErrorSpec,
}

/// Why an analysis could not run.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The configuration file could not be read.
    #[error("reading {path}: {source}")]
    Read {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// The configuration is not valid TOML for this tool (toml names the line and key).
    #[error("{path}: {source}")]
    Parse {
        /// File.
        path: String,
        /// Cause, with line and column.
        source: Box<toml::de::Error>,
    },
    /// A configuration value is out of range.
    #[error("{path}: {key}: {reason}")]
    Invalid {
        /// File.
        path: String,
        /// Key.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The IMU datasheet values are invalid.
    #[error("{path}: imu.{source}")]
    Imu {
        /// File.
        path: String,
        /// Cause.
        source: ErrorSpecError,
    },
    /// A trajectory file could not be read (the message names file and line).
    #[error(transparent)]
    Trajectory(#[from] crate::formats::ReadError),
    /// The truth and IMU files do not describe the same epochs.
    #[error("{truth}: no true state at IMU time {t} s (the files must share their epochs)")]
    Mismatch {
        /// Truth file.
        truth: String,
        /// IMU epoch without a true state.
        t: f64,
    },
    /// Writing the CSV failed.
    #[error("writing {path}: {source}")]
    Write {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// Plotting failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// One-sigma errors over time, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct SigmaSeries {
    /// Number of error states.
    pub states: usize,
    /// Times (s from the start).
    pub t: Vec<f64>,
    /// `sigma[k][i]`: one-sigma error of state `i` at `t[k]` (SI).
    pub sigma: Vec<Vec<f64>>,
}

impl CovarianceConfig {
    /// Reads and checks a configuration file.
    pub fn from_file(path: &Path) -> Result<Self, AnalysisError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| AnalysisError::Read {
            path: p.clone(),
            source,
        })?;
        let mut cfg: Self = toml::from_str(&text).map_err(|e| AnalysisError::Parse {
            path: p.clone(),
            source: Box::new(e),
        })?;
        cfg.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        cfg.check(&p)?;
        Ok(cfg)
    }

    fn check(&self, path: &str) -> Result<(), AnalysisError> {
        let invalid = |key, reason: &str| AnalysisError::Invalid {
            path: path.to_string(),
            key,
            reason: reason.to_string(),
        };
        if self.states != 15 && self.states != 21 {
            return Err(invalid("states", "must be 15 or 21"));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(invalid(
                "duration_s",
                "must be a positive number of seconds",
            ));
        }
        if !(self.step_s.is_finite() && self.step_s > 0.0 && self.step_s <= self.duration_s) {
            return Err(invalid("step_s", "must be positive and at most duration_s"));
        }
        match (&self.stationary, &self.trajectory) {
            (Some(st), None) => {
                if !st.lat_deg.is_finite() || st.lat_deg.abs() >= 89.9 {
                    return Err(invalid("stationary.lat_deg", "must be within +-89.9 deg"));
                }
            }
            (None, Some(_)) => {}
            _ => {
                return Err(invalid(
                    "stationary",
                    "give exactly one of [stationary] and [trajectory]",
                ));
            }
        }
        let s = &self.initial_sigma;
        for (key, v) in [
            ("initial_sigma.position_m", s.position_m),
            ("initial_sigma.velocity_mps", s.velocity_mps),
            ("initial_sigma.attitude_deg", s.attitude_deg),
        ] {
            if v.to_vector().iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(invalid(key, "sigmas must be finite and not negative"));
            }
        }
        self.imu.to_si().map_err(|source| AnalysisError::Imu {
            path: path.to_string(),
            source,
        })?;
        Ok(())
    }

    /// Runs the analysis.
    pub fn run(&self) -> Result<SigmaSeries, AnalysisError> {
        let imu = self.imu.to_si().map_err(|source| AnalysisError::Imu {
            path: String::new(),
            source,
        })?;
        match (self.states, &self.trajectory) {
            (21, None) => Ok(propagate_stationary::<21>(self, ErrorModel::new(imu))),
            (_, None) => Ok(propagate_stationary::<15>(self, ErrorModel::new(imu))),
            (21, Some(tr)) => propagate_along::<21>(self, tr, ErrorModel::new(imu)),
            (_, Some(tr)) => propagate_along::<15>(self, tr, ErrorModel::new(imu)),
        }
    }
}

/// The initial covariance: the navigation sigmas of the configuration and the datasheet's
/// sensor states, with the vertical channel zeroed when held.
fn initial_p<const N: usize>(cfg: &CovarianceConfig, model: &ErrorModel<N>) -> SMatrix<f64, N, N> {
    let mut p: SMatrix<f64, N, N> = model.sensor_p0();
    let s0 = &cfg.initial_sigma;
    let att = s0.attitude_deg.to_vector().map(deg_to_rad);
    for (slot, v) in [
        (crate::errstate::POS, s0.position_m.to_vector()),
        (crate::errstate::VEL, s0.velocity_mps.to_vector()),
        (crate::errstate::ATT, att),
    ] {
        for i in 0..3 {
            p[(slot + i, slot + i)] = v[i] * v[i];
        }
    }
    if cfg.hold_vertical {
        for r in VERTICAL {
            p[(r, r)] = 0.0;
        }
    }
    p
}

/// The vertical position and velocity error states.
const VERTICAL: [usize; 2] = [crate::errstate::POS + 2, crate::errstate::VEL + 2];

/// `F` and `G Q G^T` at `lin`, with the vertical channel removed when held.
fn model_at<const N: usize>(
    cfg: &CovarianceConfig,
    model: &ErrorModel<N>,
    lin: &Linearization,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    let mut f = model.f(lin);
    let mut qc = model.qc(lin);
    if cfg.hold_vertical {
        for r in VERTICAL {
            for c in 0..N {
                f[(r, c)] = 0.0;
                qc[(r, c)] = 0.0;
                qc[(c, r)] = 0.0;
            }
        }
    }
    (f, qc)
}

fn sigmas<const N: usize>(p: &SMatrix<f64, N, N>) -> Vec<f64> {
    (0..N).map(|i| p[(i, i)].max(0.0).sqrt()).collect()
}

/// Along a recorded trajectory: `F` at every IMU epoch (true state, IMU output there), the
/// second-order series per epoch, one output row every `step_s`.
fn propagate_along<const N: usize>(
    cfg: &CovarianceConfig,
    tr: &TrajectorySpec,
    model: ErrorModel<N>,
) -> Result<SigmaSeries, AnalysisError> {
    use crate::formats::{ImuFormatChoice, ImuReader, NavReader, NonFinitePolicy};
    use crate::imu::{ImuLimits, IncrementBuilder};
    let truth_path = cfg.base_dir.join(&tr.truth);
    let imu_path = cfg.base_dir.join(&tr.imu);
    let truth_name = truth_path.display().to_string();
    let mut truth = NavReader::open(&truth_path, None)?.peekable();
    let imu = ImuReader::open(&imu_path, ImuFormatChoice::Auto, NonFinitePolicy::Error)?;
    let mut builder = IncrementBuilder::new(ImuLimits::default());
    let mut prop = crate::errstate::CovPropagator::<N>::for_model(&model);
    let mut p = initial_p(cfg, &model);
    let mut out = SigmaSeries {
        states: N,
        t: Vec::new(),
        sigma: Vec::new(),
    };
    let mut t0 = None;
    let mut next_out = cfg.step_s;
    out.t.push(0.0);
    out.sigma.push(sigmas(&p));
    for rec in imu {
        let s = rec?.sample;
        let t_start = *t0.get_or_insert(s.t);
        if s.t - t_start > cfg.duration_s + 1e-9 {
            break;
        }
        let Ok(Some(inc)) = builder.push(&s) else {
            continue;
        };
        // The true state at the start of the interval linearises it.
        let mut state = None;
        while let Some(Ok(r)) = truth.peek() {
            if r.row.t_s > inc.t - inc.dt + 1e-6 {
                break;
            }
            state = Some(r.row.to_state());
            truth.next();
        }
        if let Some(Err(_)) = truth.peek() {
            truth.next().transpose()?;
        }
        let Some(state) = state else {
            return Err(AnalysisError::Mismatch {
                truth: truth_name,
                t: inc.t - inc.dt,
            });
        };
        let lin = Linearization::new(&state, inc.f_b(), inc.w_ib_b());
        let (f, qc) = model_at(cfg, &model, &lin);
        prop.propagate(&mut p, &f, &qc, inc.dt);
        let t_rel = inc.t - t_start;
        if t_rel >= next_out - 1e-6 {
            out.t.push(t_rel);
            out.sigma.push(sigmas(&p));
            next_out += cfg.step_s;
        }
    }
    Ok(out)
}

fn propagate_stationary<const N: usize>(
    cfg: &CovarianceConfig,
    model: ErrorModel<N>,
) -> SigmaSeries {
    let st = cfg.stationary.unwrap_or(StationarySpec {
        lat_deg: 0.0,
        lon_deg: 0.0,
        h_m: 0.0,
        roll_deg: 0.0,
        pitch_deg: 0.0,
        yaw_deg: 0.0,
    });
    let state = NavState {
        t: 0.0,
        pos: Geodetic::from_degrees(st.lat_deg, st.lon_deg, st.h_m),
        v_n: Vector3::zeros(),
        q_b_n: Euler::from_degrees(st.roll_deg, st.pitch_deg, st.yaw_deg).to_quat(),
    };
    let (w_ib_b, f_b) = stationary_rates(&state.pos, &state.q_b_n);
    let lin = Linearization::new(&state, f_b, w_ib_b);
    let (f, qc) = model_at(cfg, &model, &lin);
    // At rest F is constant, so one Van Loan discretisation is exact for every step.
    let (phi, qd) = discretize_van_loan(&f, &qc, cfg.step_s);
    let mut p = initial_p(cfg, &model);
    let steps = (cfg.duration_s / cfg.step_s).round() as usize;
    let mut out = SigmaSeries {
        states: N,
        t: Vec::with_capacity(steps + 1),
        sigma: Vec::with_capacity(steps + 1),
    };
    let mut record = |t: f64, p: &SMatrix<f64, N, N>| {
        out.t.push(t);
        out.sigma
            .push((0..N).map(|i| p[(i, i)].max(0.0).sqrt()).collect());
    };
    record(0.0, &p);
    for k in 1..=steps {
        p = phi * p * phi.transpose() + qd;
        p = 0.5 * (p + p.transpose());
        record(k as f64 * cfg.step_s, &p);
    }
    out
}

impl SigmaSeries {
    /// CSV header: `t_s,sigma_pos_n_m,...` with the display unit of each state.
    pub fn header(&self) -> String {
        let mut h = String::from("t_s");
        for i in 0..self.states {
            h.push_str(&format!(",sigma_{}_{}", state_name(i), display_unit(i).0));
        }
        h
    }

    /// Writes the series as CSV in display units.
    pub fn write_csv(&self, path: &Path) -> Result<(), AnalysisError> {
        let werr = |source| AnalysisError::Write {
            path: path.display().to_string(),
            source,
        };
        let f = std::fs::File::create(path).map_err(werr)?;
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{}", self.header()).map_err(werr)?;
        for (t, s) in self.t.iter().zip(&self.sigma) {
            write!(w, "{t}").map_err(werr)?;
            for (i, v) in s.iter().enumerate() {
                write!(w, ",{:e}", v * display_unit(i).1).map_err(werr)?;
            }
            writeln!(w).map_err(werr)?;
        }
        w.flush().map_err(werr)
    }

    /// Plots position, velocity, attitude and bias sigmas (one panel per state slot).
    pub fn plot(&self, path: &Path, title: &str) -> Result<(), AnalysisError> {
        let titles = [
            "position",
            "velocity",
            "attitude",
            "accelerometer bias",
            "gyro bias",
            "accelerometer scale factor",
            "gyro scale factor",
        ];
        let panels: Vec<Panel> = (0..self.states / 3)
            .map(|slot| {
                let unit = display_unit(3 * slot);
                Panel {
                    title: format!("{} (1 sigma)", titles[slot]),
                    y_label: unit.0.replace("_per_", "/").replace("mps", "m/s"),
                    series: (0..3)
                        .map(|a| {
                            let i = 3 * slot + a;
                            Series {
                                label: state_name(i),
                                points: self
                                    .t
                                    .iter()
                                    .zip(&self.sigma)
                                    .map(|(t, s)| (*t, s[i] * unit.1))
                                    .collect(),
                                light: false,
                            }
                        })
                        .collect(),
                }
            })
            .collect();
        plot_panels(path, title, "time (s)", &panels)?;
        Ok(())
    }
}

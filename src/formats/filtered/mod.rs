//! The filtered navigation output of the aided `navd-replay`: one row per IMU epoch with the
//! filter's estimate, its uncertainty, the sensor-error estimates and the filter status.
//!
//! CSV with one header line ([`FILTERED_COLUMNS`], 84 columns). The first ten columns are exactly
//! the `truth.csv` columns (so a tool that reads truth by column name reads these too):
//!
//! | columns | content (units) | decimals |
//! | --- | --- | --- |
//! | `t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg` | the estimated state, as the nav CSV ([`super::nav`]) | 9, 12, 12, 6, 6, 6, 6, 9, 9, 9 |
//! | `sigma_pn_m,sigma_pe_m,sigma_pd_m` | one-sigma position error, north, east, down (m) | 9 |
//! | `sigma_vn_mps,sigma_ve_mps,sigma_vd_mps` | one-sigma velocity error, NED (m/s) | 9 |
//! | `sigma_att_n_deg,sigma_att_e_deg,sigma_att_d_deg` | one-sigma of the NED attitude error `phi_n` about north, east, down (deg) | 9 |
//! | `corr_pn_pe,corr_pn_pd,corr_pe_pd` | correlation coefficients of the position block | 12 |
//! | `corr_vn_ve,corr_vn_vd,corr_ve_vd` | the same for velocity | 12 |
//! | `corr_att_ne,corr_att_nd,corr_att_ed` | the same for `phi_n` | 12 |
//! | `bias_acc_{x,y,z}_mps2`, `bias_gyro_{x,y,z}_rps` | estimated accelerometer (m/s^2) and gyro (rad/s) biases, body axes | 9, 12 |
//! | `sigma_bias_acc_{x,y,z}_mps2`, `sigma_bias_gyro_{x,y,z}_rps` | their one-sigma | 9, 12 |
//! | `sf_acc_{x,y,z}`, `sf_gyro_{x,y,z}` | estimated scale-factor errors (dimensionless; 0 with 15 states) | 9 |
//! | `sigma_sf_acc_{x,y,z}`, `sigma_sf_gyro_{x,y,z}` | their one-sigma (0 with 15 states) | 9 |
//! | `obs_pos_{n,e,d}`, `obs_vel_*`, `obs_att_*`, `obs_bias_acc_*`, `obs_bias_gyro_*`, `obs_sf_acc_*`, `obs_sf_gyro_*` | degree of observability of each error state over the last window, 0..1 (`NaN` before the first window and for states not estimated) | 4 |
//! | `phase` | 0 levelling, 1 awaiting heading, 2 resetting, 3 running | integer |
//! | `aided` | 1 when a GNSS position was accepted within the last 2 s, else 0 | integer |
//! | `coasting_s` | time since the last accepted GNSS position (s; `inf` before the first) | 9 |
//! | `stationary` | 1 when the stationary detector reports rest, else 0 | integer |
//! | `noise_gyro,noise_accel,noise_gnss_pos,noise_gnss_vel` | the noise the filter uses, as one-sigma ratios to the configured (gyro and accelerometer white noise, GNSS position and velocity sigmas; 1: as configured, `NaN` unknown) | 6 |
//! | `align_waiting_for` | what the alignment waits for: [`crate::filter::status::align_wait`] bits (0 once aligned) | integer |
//! | `align_known` | which groups of the estimate are known: [`crate::filter::status::known`] bits | integer |
//! | `rejected` | total measurements rejected so far | integer |
//!
//! Version 2 inserted the noise and alignment columns before `rejected`; the reader still takes
//! version 1 files ([`FILTERED_COLUMNS_V1`], 78 columns): the noise is then `NaN`,
//! `align_waiting_for` 0 and `align_known` every group when running, none otherwise.
//!
//! The covariance of the position, velocity and attitude errors (`p_nav`, 9x9) is written as
//! three 3x3 blocks, each as three sigmas and three correlation coefficients
//! `rho_ij = P_ij / (sigma_i sigma_j)`; the cross-covariances between blocks are not written.
//! [`FilteredRow::block_covariance`] rebuilds a block, `P_ii = sigma_i^2`,
//! `P_ij = rho_ij sigma_i sigma_j`. A correlation whose sigmas are zero is written as 0 (the
//! covariance is zero too, so the rebuilt block is still right).
//!
//! Sigmas and correlations may be `NaN` (no covariance yet: before the filter runs, or while it
//! resets; a negative variance is also written as a `NaN` sigma, never hidden as zero). The
//! reader accepts `NaN` there and `inf` in `coasting_s`; everywhere else a non-finite value is
//! an error. It also rejects negative sigmas or noise ratios, correlations beyond +-1, a phase
//! other than 0..=3, flags other than 0 and 1, alignment bits outside their sets, and a
//! non-integer or negative `rejected`.
//!
//! Decimals are fixed, as in the nav CSV, and chosen to be lossless where it matters: sigmas to
//! 1 nm, 1 nm/s and 1e-9 deg (the resolution of the state columns), correlations to 1e-12 (a
//! rebuilt block keeps its definiteness unless it is within about 1e-12 of singular), biases to
//! 1e-9 m/s^2 (0.1 ng) and 1e-12 rad/s (2e-7 deg/h), scale factors to 1e-9 (0.001 ppm).

mod read;
mod write;

use nalgebra::{Matrix3, SMatrix};

use super::nav::{DECIMALS as NAV_DECIMALS, NavRow};
use crate::filter::aiding::{FilteredEpoch, PhaseKind, align_wait, known};
use crate::units::{deg_to_rad, rad_to_deg};

pub use read::{FilteredReader, FilteredRecord, is_filtered_header};
pub use write::FilteredWriter;

/// Number of columns of the filtered CSV.
pub const FILTERED_NCOLS: usize = 84;

/// Columns of the filtered CSV, in file order.
pub const FILTERED_COLUMNS: [&str; FILTERED_NCOLS] = [
    "t_s",
    "lat_deg",
    "lon_deg",
    "h_m",
    "vn_mps",
    "ve_mps",
    "vd_mps",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "sigma_pn_m",
    "sigma_pe_m",
    "sigma_pd_m",
    "sigma_vn_mps",
    "sigma_ve_mps",
    "sigma_vd_mps",
    "sigma_att_n_deg",
    "sigma_att_e_deg",
    "sigma_att_d_deg",
    "corr_pn_pe",
    "corr_pn_pd",
    "corr_pe_pd",
    "corr_vn_ve",
    "corr_vn_vd",
    "corr_ve_vd",
    "corr_att_ne",
    "corr_att_nd",
    "corr_att_ed",
    "bias_acc_x_mps2",
    "bias_acc_y_mps2",
    "bias_acc_z_mps2",
    "bias_gyro_x_rps",
    "bias_gyro_y_rps",
    "bias_gyro_z_rps",
    "sigma_bias_acc_x_mps2",
    "sigma_bias_acc_y_mps2",
    "sigma_bias_acc_z_mps2",
    "sigma_bias_gyro_x_rps",
    "sigma_bias_gyro_y_rps",
    "sigma_bias_gyro_z_rps",
    "sf_acc_x",
    "sf_acc_y",
    "sf_acc_z",
    "sf_gyro_x",
    "sf_gyro_y",
    "sf_gyro_z",
    "sigma_sf_acc_x",
    "sigma_sf_acc_y",
    "sigma_sf_acc_z",
    "sigma_sf_gyro_x",
    "sigma_sf_gyro_y",
    "sigma_sf_gyro_z",
    "obs_pos_n",
    "obs_pos_e",
    "obs_pos_d",
    "obs_vel_n",
    "obs_vel_e",
    "obs_vel_d",
    "obs_att_n",
    "obs_att_e",
    "obs_att_d",
    "obs_bias_acc_x",
    "obs_bias_acc_y",
    "obs_bias_acc_z",
    "obs_bias_gyro_x",
    "obs_bias_gyro_y",
    "obs_bias_gyro_z",
    "obs_sf_acc_x",
    "obs_sf_acc_y",
    "obs_sf_acc_z",
    "obs_sf_gyro_x",
    "obs_sf_gyro_y",
    "obs_sf_gyro_z",
    "phase",
    "aided",
    "coasting_s",
    "stationary",
    "noise_gyro",
    "noise_accel",
    "noise_gnss_pos",
    "noise_gnss_vel",
    "align_waiting_for",
    "align_known",
    "rejected",
];

/// Number of columns of version 1 of the filtered CSV (before the noise and alignment
/// columns).
pub const FILTERED_NCOLS_V1: usize = 78;

/// Columns of version 1 of the filtered CSV: the first 77 of [`FILTERED_COLUMNS`], then
/// `rejected`.
pub const FILTERED_COLUMNS_V1: [&str; FILTERED_NCOLS_V1] = columns_v1();

const fn columns_v1() -> [&'static str; FILTERED_NCOLS_V1] {
    let mut c = [""; FILTERED_NCOLS_V1];
    let mut i = 0;
    while i < col::NOISE {
        c[i] = FILTERED_COLUMNS[i];
        i += 1;
    }
    c[col::NOISE] = FILTERED_COLUMNS[col::REJECTED];
    c
}

/// First column of each group (indices into [`FILTERED_COLUMNS`]).
pub(crate) mod col {
    pub const SIGMA: usize = 10;
    pub const CORR: usize = 19;
    pub const BIAS: usize = 28;
    pub const SIGMA_BIAS: usize = 34;
    pub const SF: usize = 40;
    pub const SIGMA_SF: usize = 46;
    pub const OBS: usize = 52;
    pub const PHASE: usize = 73;
    pub const AIDED: usize = 74;
    pub const COASTING: usize = 75;
    pub const STATIONARY: usize = 76;
    pub const NOISE: usize = 77;
    pub const ALIGN_WAIT: usize = 81;
    pub const ALIGN_KNOWN: usize = 82;
    pub const REJECTED: usize = 83;
}

/// Decimals written for each column of [`FILTERED_COLUMNS`] (0 for the integer columns).
pub const DECIMALS: [usize; FILTERED_NCOLS] = decimals();

const fn decimals() -> [usize; FILTERED_NCOLS] {
    let mut d = [9; FILTERED_NCOLS];
    let mut i = 0;
    while i < 10 {
        d[i] = NAV_DECIMALS[i];
        i += 1;
    }
    let mut k = 0;
    while k < 9 {
        d[col::CORR + k] = 12;
        k += 1;
    }
    let mut k = 0;
    while k < 3 {
        d[col::BIAS + 3 + k] = 12;
        d[col::SIGMA_BIAS + 3 + k] = 12;
        k += 1;
    }
    let mut k = 0;
    while k < 21 {
        d[col::OBS + k] = 4;
        k += 1;
    }
    d[col::PHASE] = 0;
    d[col::AIDED] = 0;
    d[col::STATIONARY] = 0;
    let mut k = 0;
    while k < 4 {
        d[col::NOISE + k] = 6;
        k += 1;
    }
    d[col::ALIGN_WAIT] = 0;
    d[col::ALIGN_KNOWN] = 0;
    d[col::REJECTED] = 0;
    d
}

/// What a column may hold (the reader's checks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Check {
    /// A finite number.
    Finite,
    /// A standard deviation: `NaN` or a finite number >= 0.
    Sigma,
    /// A correlation coefficient: `NaN` or in [-1, 1].
    Corr,
    /// 0, 1, 2 or 3.
    Phase,
    /// 0 or 1.
    Flag,
    /// Any number but `NaN`, `inf` included (s).
    Coasting,
    /// A degree of observability: `NaN` or in [0, 1].
    Degree,
    /// A noise ratio: `NaN` or a finite number >= 0.
    Noise,
    /// A bit set: an integer in `0..=mask` (every bit within `mask`).
    Bits(u32),
}

impl Check {
    pub(crate) fn of(i: usize) -> Self {
        match i {
            0..col::SIGMA => Check::Finite,
            col::SIGMA..col::CORR => Check::Sigma,
            col::CORR..col::BIAS => Check::Corr,
            col::BIAS..col::SIGMA_BIAS => Check::Finite,
            col::SIGMA_BIAS..col::SF => Check::Sigma,
            col::SF..col::SIGMA_SF => Check::Finite,
            col::SIGMA_SF..col::OBS => Check::Sigma,
            col::OBS..col::PHASE => Check::Degree,
            col::PHASE => Check::Phase,
            col::AIDED | col::STATIONARY => Check::Flag,
            col::COASTING => Check::Coasting,
            col::NOISE..col::ALIGN_WAIT => Check::Noise,
            col::ALIGN_WAIT => Check::Bits(ALIGN_WAIT_MASK),
            // `align_known`; `rejected` is parsed as an integer and never checked here.
            _ => Check::Bits(known::ALL),
        }
    }

    /// `None` if `x` is allowed, else what the column must hold.
    fn violation(self, x: f64) -> Option<&'static str> {
        let ok = match self {
            Check::Finite => x.is_finite(),
            Check::Sigma => x.is_nan() || (x.is_finite() && x >= 0.0),
            Check::Corr => x.is_nan() || (-1.0..=1.0).contains(&x),
            Check::Phase => [0.0, 1.0, 2.0, 3.0].contains(&x),
            Check::Flag => x == 0.0 || x == 1.0,
            Check::Coasting => !x.is_nan(),
            Check::Degree => x.is_nan() || (0.0..=1.0).contains(&x),
            Check::Noise => x.is_nan() || (x.is_finite() && x >= 0.0),
            Check::Bits(mask) => {
                (0.0..=f64::from(mask)).contains(&x) && x.fract() == 0.0 && (x as u32) & !mask == 0
            }
        };
        if ok {
            return None;
        }
        Some(match self {
            Check::Finite => "a finite number",
            Check::Sigma => "a standard deviation (a number >= 0, or NaN)",
            Check::Corr => "a correlation coefficient (in [-1, 1], or NaN)",
            Check::Phase => "a phase (0 levelling, 1 awaiting heading, 2 resetting, 3 running)",
            Check::Flag => "a flag (0 or 1)",
            Check::Coasting => "a time (a number or inf, not NaN)",
            Check::Degree => "a degree of observability (in [0, 1], or NaN)",
            Check::Noise => "a noise ratio (a number >= 0, or NaN)",
            Check::Bits(_) => "a bit set (an integer of the documented bits)",
        })
    }
}

/// One of the three 3x3 blocks of the navigation-error covariance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavBlock {
    /// Position error, NED (m).
    Position,
    /// Velocity error, NED (m/s).
    Velocity,
    /// Attitude error `phi_n`, NED (rad).
    Attitude,
}

/// The integer code of a phase in the `phase` column.
pub fn phase_code(p: PhaseKind) -> u8 {
    match p {
        PhaseKind::Levelling => 0,
        PhaseKind::AwaitingHeading => 1,
        PhaseKind::Resetting => 2,
        PhaseKind::Running => 3,
    }
}

/// The phase of a `phase` code (`None` for a code other than 0..=3).
pub fn phase_from_code(code: u8) -> Option<PhaseKind> {
    Some(match code {
        0 => PhaseKind::Levelling,
        1 => PhaseKind::AwaitingHeading,
        2 => PhaseKind::Resetting,
        3 => PhaseKind::Running,
        _ => return None,
    })
}

/// One row of the filtered CSV in file units: every column as plain data.
///
/// Triples are in the order of the columns: north, east, down for the navigation blocks; x, y, z
/// (body axes) for the sensor errors; the correlation pairs are (n, e), (n, d), (e, d).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilteredRow {
    /// The estimated state (the ten `truth.csv` columns).
    pub nav: NavRow,
    /// One-sigma position error, north, east, down (m).
    pub sigma_pos_m: [f64; 3],
    /// One-sigma velocity error, NED (m/s).
    pub sigma_vel_mps: [f64; 3],
    /// One-sigma of the attitude error `phi_n` about north, east, down (deg).
    pub sigma_att_deg: [f64; 3],
    /// Correlation coefficients of the position block: (n, e), (n, d), (e, d).
    pub corr_pos: [f64; 3],
    /// Correlation coefficients of the velocity block.
    pub corr_vel: [f64; 3],
    /// Correlation coefficients of the attitude block.
    pub corr_att: [f64; 3],
    /// Estimated accelerometer bias (m/s^2).
    pub bias_acc_mps2: [f64; 3],
    /// Estimated gyro bias (rad/s).
    pub bias_gyro_rps: [f64; 3],
    /// One-sigma of the accelerometer bias (m/s^2).
    pub sigma_bias_acc_mps2: [f64; 3],
    /// One-sigma of the gyro bias (rad/s).
    pub sigma_bias_gyro_rps: [f64; 3],
    /// Estimated accelerometer scale-factor error (dimensionless).
    pub sf_acc: [f64; 3],
    /// Estimated gyro scale-factor error (dimensionless).
    pub sf_gyro: [f64; 3],
    /// One-sigma of the accelerometer scale-factor error.
    pub sigma_sf_acc: [f64; 3],
    /// One-sigma of the gyro scale-factor error.
    pub sigma_sf_gyro: [f64; 3],
    /// Degree of observability of each of the 21 error states over the last window (0..1,
    /// `NaN` when not measured or not estimated).
    pub observability: [f64; 21],
    /// Filter phase.
    pub phase: PhaseKind,
    /// A GNSS position was accepted within the last 2 s.
    pub aided: bool,
    /// Time since the last accepted GNSS position (s; infinite before the first).
    pub coasting_s: f64,
    /// The stationary detector reports rest.
    pub stationary: bool,
    /// The noise in use over the configured: gyro, accelerometer, GNSS position, GNSS
    /// velocity (`NaN` unknown: a version 1 file).
    pub noise: [f64; 4],
    /// What the alignment waits for ([`align_wait`] bits; 0 once aligned).
    pub align_waiting_for: u32,
    /// Which groups are known ([`known`] bits).
    pub align_known: u32,
    /// Total measurements rejected so far.
    pub rejected: u64,
}

/// Every [`align_wait`] bit.
const ALIGN_WAIT_MASK: u32 = align_wait::GNSS_FIX
    | align_wait::REST
    | align_wait::LEVEL_TIME
    | align_wait::SPEED
    | align_wait::HEADING
    | align_wait::RESET;

/// Standard deviation of a variance; `NaN` for a negative or `NaN` variance.
fn sigma_of(var: f64) -> f64 {
    if var >= 0.0 { var.sqrt() } else { f64::NAN }
}

/// Correlation coefficient of a covariance and the two sigmas (clamped to [-1, 1] against
/// round-off; 0 when a sigma is zero, `NaN` when anything is `NaN`).
fn corr_of(cov: f64, si: f64, sj: f64) -> f64 {
    if si > 0.0 && sj > 0.0 {
        (cov / (si * sj)).clamp(-1.0, 1.0)
    } else if si == 0.0 || sj == 0.0 {
        if cov.is_nan() { f64::NAN } else { 0.0 }
    } else {
        f64::NAN
    }
}

/// Sigmas and correlations of the 3x3 block of `p` starting at `at`.
fn block_sigmas(p: &SMatrix<f64, 9, 9>, at: usize) -> ([f64; 3], [f64; 3]) {
    let s: [f64; 3] = std::array::from_fn(|i| sigma_of(p[(at + i, at + i)]));
    let c = |i: usize, j: usize| {
        let cov = 0.5 * (p[(at + i, at + j)] + p[(at + j, at + i)]);
        corr_of(cov, s[i], s[j])
    };
    (s, [c(0, 1), c(0, 2), c(1, 2)])
}

/// The 3x3 covariance of three sigmas and the correlations (n, e), (n, d), (e, d).
fn block_from(s: [f64; 3], c: [f64; 3]) -> Matrix3<f64> {
    let (ne, nd, ed) = (c[0] * s[0] * s[1], c[1] * s[0] * s[2], c[2] * s[1] * s[2]);
    Matrix3::new(
        s[0] * s[0],
        ne,
        nd,
        ne,
        s[1] * s[1],
        ed,
        nd,
        ed,
        s[2] * s[2],
    )
}

fn split3(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

impl FilteredRow {
    /// The row of a filtered epoch: the state as in the nav CSV, `p_nav` as sigmas and
    /// correlations per block (attitude sigmas converted to degrees).
    pub fn from_epoch(e: &FilteredEpoch) -> Self {
        let (sigma_pos_m, corr_pos) = block_sigmas(&e.p_nav, 0);
        let (sigma_vel_mps, corr_vel) = block_sigmas(&e.p_nav, 3);
        let (sigma_att_rad, corr_att) = block_sigmas(&e.p_nav, 6);
        let ss = &e.sigma_sensors;
        Self {
            nav: NavRow::from_state(&e.state),
            sigma_pos_m,
            sigma_vel_mps,
            sigma_att_deg: sigma_att_rad.map(rad_to_deg),
            corr_pos,
            corr_vel,
            corr_att,
            bias_acc_mps2: e.sensors.b_a.into(),
            bias_gyro_rps: e.sensors.b_g.into(),
            sigma_bias_acc_mps2: split3(&ss[0..3]),
            sigma_bias_gyro_rps: split3(&ss[3..6]),
            sf_acc: e.sensors.s_a.into(),
            sf_gyro: e.sensors.s_g.into(),
            sigma_sf_acc: split3(&ss[6..9]),
            sigma_sf_gyro: split3(&ss[9..12]),
            observability: e.observability,
            phase: e.status.phase,
            aided: e.status.aided,
            coasting_s: e.status.coasting_s,
            stationary: e.status.stationary,
            noise: [
                e.status.noise.gyro,
                e.status.noise.accel,
                e.status.noise.gnss_pos,
                e.status.noise.gnss_vel,
            ],
            align_waiting_for: e.status.align.waiting_for,
            align_known: e.status.align.known,
            rejected: e.status.rejected_total,
        }
    }

    /// The covariance of one block rebuilt from its sigmas and correlations, in SI units
    /// (m^2, (m/s)^2, rad^2). `NaN` entries when the row has no covariance.
    pub fn block_covariance(&self, block: NavBlock) -> Matrix3<f64> {
        match block {
            NavBlock::Position => block_from(self.sigma_pos_m, self.corr_pos),
            NavBlock::Velocity => block_from(self.sigma_vel_mps, self.corr_vel),
            NavBlock::Attitude => block_from(self.sigma_att_deg.map(deg_to_rad), self.corr_att),
        }
    }

    /// The values of every column but the last (`rejected`, an integer: [`Self::rejected`]),
    /// in [`FILTERED_COLUMNS`] order, phase and flags as their codes.
    pub fn values(&self) -> [f64; FILTERED_NCOLS - 1] {
        let mut v = [0.0; FILTERED_NCOLS - 1];
        v[..10].copy_from_slice(&self.nav.values());
        let triples = [
            self.sigma_pos_m,
            self.sigma_vel_mps,
            self.sigma_att_deg,
            self.corr_pos,
            self.corr_vel,
            self.corr_att,
            self.bias_acc_mps2,
            self.bias_gyro_rps,
            self.sigma_bias_acc_mps2,
            self.sigma_bias_gyro_rps,
            self.sf_acc,
            self.sf_gyro,
            self.sigma_sf_acc,
            self.sigma_sf_gyro,
        ];
        for (k, t) in triples.iter().enumerate() {
            v[10 + 3 * k..13 + 3 * k].copy_from_slice(t);
        }
        v[col::OBS..col::PHASE].copy_from_slice(&self.observability);
        v[col::PHASE] = f64::from(phase_code(self.phase));
        v[col::AIDED] = f64::from(u8::from(self.aided));
        v[col::COASTING] = self.coasting_s;
        v[col::STATIONARY] = f64::from(u8::from(self.stationary));
        v[col::NOISE..col::ALIGN_WAIT].copy_from_slice(&self.noise);
        v[col::ALIGN_WAIT] = f64::from(self.align_waiting_for);
        v[col::ALIGN_KNOWN] = f64::from(self.align_known);
        v
    }

    /// The row of the values of [`Self::values`] and the `rejected` count, checked as the
    /// reader checks them; on failure the 0-based column and what it must hold.
    pub fn from_values(
        v: &[f64; FILTERED_NCOLS - 1],
        rejected: u64,
    ) -> Result<Self, (usize, &'static str)> {
        for (i, &x) in v.iter().enumerate() {
            if let Some(expected) = Check::of(i).violation(x) {
                return Err((i, expected));
            }
        }
        let mut nav = [0.0; 10];
        nav.copy_from_slice(&v[..10]);
        let t = |k: usize| split3(&v[10 + 3 * k..13 + 3 * k]);
        Ok(Self {
            nav: NavRow {
                t_s: nav[0],
                lat_deg: nav[1],
                lon_deg: nav[2],
                h_m: nav[3],
                v_n_mps: [nav[4], nav[5], nav[6]],
                roll_deg: nav[7],
                pitch_deg: nav[8],
                yaw_deg: nav[9],
            },
            sigma_pos_m: t(0),
            sigma_vel_mps: t(1),
            sigma_att_deg: t(2),
            corr_pos: t(3),
            corr_vel: t(4),
            corr_att: t(5),
            bias_acc_mps2: t(6),
            bias_gyro_rps: t(7),
            sigma_bias_acc_mps2: t(8),
            sigma_bias_gyro_rps: t(9),
            sf_acc: t(10),
            sf_gyro: t(11),
            sigma_sf_acc: t(12),
            sigma_sf_gyro: t(13),
            observability: std::array::from_fn(|k| v[col::OBS + k]),
            phase: phase_from_code(v[col::PHASE] as u8).expect("checked above"),
            aided: v[col::AIDED] == 1.0,
            coasting_s: v[col::COASTING],
            stationary: v[col::STATIONARY] == 1.0,
            noise: std::array::from_fn(|k| v[col::NOISE + k]),
            align_waiting_for: v[col::ALIGN_WAIT] as u32,
            align_known: v[col::ALIGN_KNOWN] as u32,
            rejected,
        })
    }

    /// The values of a version 1 row (every column but `rejected`) as the values of the
    /// current version: noise `NaN`, nothing waited for, every group known when running.
    pub fn values_from_v1(v1: &[f64; FILTERED_NCOLS_V1 - 1]) -> [f64; FILTERED_NCOLS - 1] {
        let mut v = [f64::NAN; FILTERED_NCOLS - 1];
        v[..col::NOISE].copy_from_slice(v1);
        v[col::ALIGN_WAIT] = 0.0;
        // A phase that is not a phase is refused later, by the checks of `from_values`.
        v[col::ALIGN_KNOWN] = if v1[col::PHASE] == 3.0 {
            f64::from(known::ALL)
        } else {
            0.0
        };
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::nav::NAV_CSV_COLUMNS;

    #[test]
    fn column_groups_match_the_names() {
        assert_eq!(FILTERED_COLUMNS[..10], NAV_CSV_COLUMNS);
        assert_eq!(FILTERED_COLUMNS[col::SIGMA], "sigma_pn_m");
        assert_eq!(FILTERED_COLUMNS[col::CORR], "corr_pn_pe");
        assert_eq!(FILTERED_COLUMNS[col::BIAS], "bias_acc_x_mps2");
        assert_eq!(FILTERED_COLUMNS[col::SIGMA_BIAS], "sigma_bias_acc_x_mps2");
        assert_eq!(FILTERED_COLUMNS[col::SF], "sf_acc_x");
        assert_eq!(FILTERED_COLUMNS[col::SIGMA_SF], "sigma_sf_acc_x");
        assert_eq!(FILTERED_COLUMNS[col::PHASE], "phase");
        assert_eq!(FILTERED_COLUMNS[col::REJECTED], "rejected");
        assert_eq!(FILTERED_COLUMNS[col::NOISE], "noise_gyro");
        assert_eq!(FILTERED_COLUMNS[col::ALIGN_WAIT], "align_waiting_for");
        assert_eq!(FILTERED_COLUMNS[col::ALIGN_KNOWN], "align_known");
        assert_eq!(FILTERED_COLUMNS_V1[FILTERED_NCOLS_V1 - 1], "rejected");
        assert_eq!(
            FILTERED_COLUMNS_V1[..col::NOISE],
            FILTERED_COLUMNS[..col::NOISE]
        );
        assert_eq!(FILTERED_COLUMNS[col::OBS], "obs_pos_n");
        for (i, name) in FILTERED_COLUMNS.iter().enumerate() {
            if name.starts_with("obs_") {
                assert_eq!(Check::of(i), Check::Degree, "{name}");
                assert_eq!(DECIMALS[i], 4, "{name}");
                continue;
            }
            let gyro = name.contains("gyro") && name.contains("bias");
            let expect = match Check::of(i) {
                Check::Corr => 12,
                Check::Phase | Check::Flag | Check::Bits(_) => 0,
                Check::Noise => 6,
                _ if i == col::REJECTED => 0,
                _ if gyro => 12,
                _ if i < 10 => NAV_DECIMALS[i],
                _ => 9,
            };
            assert_eq!(DECIMALS[i], expect, "{name}");
            let sigma = name.starts_with("sigma_");
            assert_eq!(Check::of(i) == Check::Sigma, sigma, "{name}");
            assert_eq!(
                Check::of(i) == Check::Corr,
                name.starts_with("corr_"),
                "{name}"
            );
        }
    }

    #[test]
    fn correlation_of_degenerate_blocks() {
        assert_eq!(corr_of(0.0, 0.0, 2.0), 0.0);
        assert!(corr_of(1.0, f64::NAN, 2.0).is_nan());
        assert_eq!(corr_of(2.0 + 1e-15, 1.0, 2.0), 1.0);
        assert!(sigma_of(-1e-30).is_nan());
    }
}

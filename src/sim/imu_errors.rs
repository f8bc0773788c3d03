//! Realisation of the instrument error model of [`crate::imu::error_model`] (Farrell section
//! 11.5): random constants drawn once, bias processes and white noise drawn per IMU epoch.
//!
//! For each triad (gyro, accelerometer) the output is `y = (I + S + M) x + b + w`:
//! - `S = diag(s)`, `s_i ~ N(0, scale^2)` and `M` (zero diagonal, six independent elements
//!   `~ N(0, misalignment^2)`), drawn once;
//! - `b = b_0 + b_gm + b_rw`: turn-on bias `b_0,i ~ N(0, bias^2)` drawn once; a first-order
//!   Gauss-Markov process started in its stationary distribution and updated exactly,
//!   `b_gm(k) = e^{-dt/tau} b_gm(k-1) + sigma sqrt(1 - e^{-2 dt/tau}) n_k`; a random walk
//!   `b_rw(k) = b_rw(k-1) + q sqrt(dt) n_k` from zero;
//! - `w`: white noise of density `N` (ARW or VRW). The same standard normal draw `z_k` gives the
//!   noise of the increment over `(t_{k-1}, t_k]`, `N sqrt(dt) z_k`, and of the rate sample at
//!   `t_k`, `N / sqrt(dt) z_k` (the rate an increment-averaging IMU would report).
//!
//! A scenario may give the turn-on bias exactly ([`ImuErrorGenerator::set_turn_on_bias`]): the
//! draw is still made, so every later draw is the same, and its value is replaced.
//!
//! The bias is held constant over each IMU interval: `b(k)` applies to the increment over
//! `(t_{k-1}, t_k]` (contributing `b(k) dt`) and to the rate sample at `t_k`. The draws use
//! `ChaCha8Rng` from a fixed seed in a fixed order, so a scenario is reproducible bit for bit.

use nalgebra::{Matrix3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::imu::{ImuErrors, SensorErrors};

/// The random constants of one triad, as drawn.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RealisedTriad {
    /// Scale-factor errors `s` (dimensionless).
    pub scale: Vector3<f64>,
    /// Misalignment matrix `M` (rad, zero diagonal).
    pub misalignment: Matrix3<f64>,
    /// Turn-on bias `b_0` (rad/s or m/s^2).
    pub turn_on_bias: Vector3<f64>,
}

impl RealisedTriad {
    /// `I + S + M`, the matrix applied to the true input.
    pub fn gain(&self) -> Matrix3<f64> {
        Matrix3::identity() + Matrix3::from_diagonal(&self.scale) + self.misalignment
    }
}

/// The random constants of both triads.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RealisedImuErrors {
    /// Gyro constants (rad/s for the bias).
    pub gyro: RealisedTriad,
    /// Accelerometer constants (m/s^2 for the bias).
    pub accel: RealisedTriad,
}

/// The total bias of both triads at one epoch.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuBias {
    /// Gyro bias (rad/s).
    pub gyro: Vector3<f64>,
    /// Accelerometer bias (m/s^2).
    pub accel: Vector3<f64>,
}

/// The time-varying part of one triad.
#[derive(Debug, Clone, Copy, Default)]
struct TriadState {
    gm: Vector3<f64>,
    rw: Vector3<f64>,
    /// Standard-normal white-noise draw of the current epoch.
    z: Vector3<f64>,
}

/// Discrete-time coefficients of one triad for the IMU interval.
#[derive(Debug, Clone, Copy, Default)]
struct TriadCoeffs {
    gm_phi: f64,
    gm_drive: f64,
    rw_drive: f64,
    white_inc: f64,
    white_rate: f64,
}

impl TriadCoeffs {
    fn new(e: &SensorErrors, dt: f64) -> Self {
        let (gm_phi, gm_drive) = if e.gm_sigma > 0.0 && e.gm_tau.is_finite() {
            let phi = (-dt / e.gm_tau).exp();
            (phi, e.gm_sigma * (1.0 - phi * phi).sqrt())
        } else {
            (0.0, 0.0)
        };
        Self {
            gm_phi,
            gm_drive,
            rw_drive: e.random_walk * dt.sqrt(),
            white_inc: e.white * dt.sqrt(),
            white_rate: e.white / dt.sqrt(),
        }
    }
}

fn normal3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::new(
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
    )
}

/// Generates the IMU errors epoch by epoch (see the module documentation).
#[derive(Debug, Clone)]
pub struct ImuErrorGenerator {
    enabled: bool,
    rng: ChaCha8Rng,
    dt: f64,
    realised: RealisedImuErrors,
    gain: [Matrix3<f64>; 2],
    coeffs: [TriadCoeffs; 2],
    state: [TriadState; 2],
}

impl ImuErrorGenerator {
    /// A generator for the error model `errors` at IMU interval `dt` (s), seeded with `seed`.
    /// Draws the random constants, the initial Gauss-Markov state and the noise of epoch 0.
    pub fn new(errors: &ImuErrors, seed: u64, dt: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut realised = RealisedImuErrors::default();
        let mut state = [TriadState::default(); 2];
        for (i, e) in [&errors.gyro, &errors.accel].into_iter().enumerate() {
            let r = RealisedTriad {
                scale: normal3(&mut rng) * e.scale,
                misalignment: {
                    let z = [normal3(&mut rng), normal3(&mut rng)];
                    Matrix3::new(
                        0.0, z[0].x, z[0].y, z[0].z, 0.0, z[1].x, z[1].y, z[1].z, 0.0,
                    ) * e.misalignment
                },
                turn_on_bias: normal3(&mut rng) * e.bias,
            };
            state[i].gm = if e.gm_tau.is_finite() {
                normal3(&mut rng) * e.gm_sigma
            } else {
                Vector3::zeros()
            };
            if i == 0 {
                realised.gyro = r;
            } else {
                realised.accel = r;
            }
        }
        let mut g = Self {
            enabled: true,
            rng,
            dt,
            realised,
            gain: [realised.gyro.gain(), realised.accel.gain()],
            coeffs: [
                TriadCoeffs::new(&errors.gyro, dt),
                TriadCoeffs::new(&errors.accel, dt),
            ],
            state,
        };
        g.draw_noise();
        g
    }

    /// A generator that adds no error at all (the IMU outputs the truth).
    pub fn disabled(dt: f64) -> Self {
        let mut g = Self::new(&ImuErrors::default(), 0, dt);
        g.enabled = false;
        g
    }

    /// Replaces the drawn turn-on bias of a triad by an exact value (rad/s, m/s^2) where one is
    /// given. Every other draw is unchanged. No effect on a disabled generator.
    pub fn set_turn_on_bias(&mut self, gyro: Option<Vector3<f64>>, accel: Option<Vector3<f64>>) {
        if !self.enabled {
            return;
        }
        if let Some(b) = gyro {
            self.realised.gyro.turn_on_bias = b;
        }
        if let Some(b) = accel {
            self.realised.accel.turn_on_bias = b;
        }
    }

    /// True unless built with [`ImuErrorGenerator::disabled`].
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// IMU interval the generator was built for (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The random constants drawn at construction.
    pub fn realised(&self) -> &RealisedImuErrors {
        &self.realised
    }

    /// Total bias applying at the current epoch.
    pub fn bias(&self) -> ImuBias {
        let b = |i: usize, b0: &Vector3<f64>| b0 + self.state[i].gm + self.state[i].rw;
        ImuBias {
            gyro: b(0, &self.realised.gyro.turn_on_bias),
            accel: b(1, &self.realised.accel.turn_on_bias),
        }
    }

    /// Gauss-Markov parts of the bias at the current epoch `(gyro, accel)`.
    pub fn gauss_markov(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.state[0].gm, self.state[1].gm)
    }

    /// Random-walk parts of the bias at the current epoch `(gyro, accel)`.
    pub fn random_walk(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.state[0].rw, self.state[1].rw)
    }

    /// Moves to the next epoch: one interval of the bias processes, and new white noise.
    pub fn advance(&mut self) {
        if !self.enabled {
            return;
        }
        for i in 0..2 {
            let c = self.coeffs[i];
            if c.gm_drive > 0.0 {
                let n = normal3(&mut self.rng);
                self.state[i].gm = c.gm_phi * self.state[i].gm + c.gm_drive * n;
            }
            if c.rw_drive > 0.0 {
                let n = normal3(&mut self.rng);
                self.state[i].rw += c.rw_drive * n;
            }
        }
        self.draw_noise();
    }

    fn draw_noise(&mut self) {
        for i in 0..2 {
            self.state[i].z = if self.coeffs[i].white_inc > 0.0 {
                normal3(&mut self.rng)
            } else {
                Vector3::zeros()
            };
        }
    }

    /// White noise of the current epoch's increment `(gyro rad, accel m/s)`.
    pub fn increment_noise(&self) -> (Vector3<f64>, Vector3<f64>) {
        (
            self.state[0].z * self.coeffs[0].white_inc,
            self.state[1].z * self.coeffs[1].white_inc,
        )
    }

    /// White noise of the current epoch's rate sample `(gyro rad/s, accel m/s^2)`.
    pub fn rate_noise(&self) -> (Vector3<f64>, Vector3<f64>) {
        (
            self.state[0].z * self.coeffs[0].white_rate,
            self.state[1].z * self.coeffs[1].white_rate,
        )
    }

    /// Measured rates at the current epoch from the true `w_ib_b` (rad/s) and `f_b` (m/s^2).
    pub fn apply_rates(
        &self,
        w_ib_b: &Vector3<f64>,
        f_b: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        if !self.enabled {
            return (*w_ib_b, *f_b);
        }
        let b = self.bias();
        let (nw, nf) = self.rate_noise();
        (
            self.gain[0] * w_ib_b + b.gyro + nw,
            self.gain[1] * f_b + b.accel + nf,
        )
    }

    /// Measured increments over the interval of length `dt` ending at the current epoch, from
    /// the true `dtheta_b` (rad) and `dv_b` (m/s). `dt` is the actual interval, which differs
    /// from the nominal one by the rounding of the epoch times; the white noise uses the nominal
    /// interval.
    pub fn apply_increments(
        &self,
        dtheta_b: &Vector3<f64>,
        dv_b: &Vector3<f64>,
        dt: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        if !self.enabled {
            return (*dtheta_b, *dv_b);
        }
        let b = self.bias();
        let (nw, nf) = self.increment_noise();
        (
            self.gain[0] * dtheta_b + b.gyro * dt + nw,
            self.gain[1] * dv_b + b.accel * dt + nf,
        )
    }
}

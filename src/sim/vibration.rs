//! Vehicle vibration seen by a strapdown IMU: a narrow-band engine line plus broadband road
//! noise, sampled (point rates) and integrated (increments) exactly as a real IMU would.
//!
//! **Engine line.** A four-stroke engine excites the car body mainly at its firing frequency,
//! cylinders / 2 per crank revolution ("second engine order" for four cylinders): 800 rpm at
//! idle is 26.7 Hz (Heywood, *Internal Combustion Engine Fundamentals*, 1988, ch. 1; Rahnejat,
//! *Multi-body Dynamics: Vehicles, Machines and Mechanisms*, 1998, ch. 8). The engine is one
//! source driving one rigid oscillation of the IMU mount, so all six channels share one phase
//! `Theta(t)`, with per-axis RMS amplitudes `a` (gyro rad/s, accelerometer m/s^2):
//! `x(t) = sqrt(2) a cos(Theta(t))`, `dTheta/dt = 2 pi (f_e + k_v V + df(t))`, where `df` is a
//! first-order Gauss-Markov wander of the engine speed (sigma `sigma_f`, correlation time
//! `tau_f`) and `k_v` an optional dependence on the vehicle speed `V`. Because the frequency is
//! a smooth random process, the phase is differentiable and the line has no Lorentzian wings:
//! for slow modulation (`2 pi sigma_f tau_f > 1`) the line is Gaussian of width `sigma_f`
//! (Kubo, "A stochastic theory of line shape", Adv. Chem. Phys. 15, 1969), and its power at
//! 0 Hz is nil for any practical purpose. A common phase for all axes is a rotation about a
//! fixed axis, which commutes with itself: no coning or sculling rectification arises from the
//! line.
//!
//! **Road noise.** Broadband, independent per axis: a first-order low-pass (Gauss-Markov)
//! process of corner frequency `f_c`, correlation time `tau = 1 / (2 pi f_c)`, unit variance,
//! scaled by `r V / V_ref` (per-axis RMS `r` at the reference speed `V_ref`; none at rest),
//! the gain held over each IMU interval at its value at the interval's end, as the bias is.
//!
//! **Sampling.** The IMU sample at `t_k` is the point value of the vibration (a rate output
//! aliases it: a 130 Hz line sampled at 100 Hz appears at 30 Hz); the increment over
//! `(t_{k-1}, t_k]` is its exact integral. Both are drawn from the exact discretisation of the
//! continuous processes, with no internal oversampling: for a Gauss-Markov process `u` with
//! `phi = e^{-h/tau}`, given `u_{k-1}` the pair `(u_k, J_k = integral of u over h)` is normal
//! with means `phi u_{k-1}`, `tau (1 - phi) u_{k-1}`, variances `1 - phi^2`,
//! `2 tau [h - 2 tau (1 - phi) + tau (1 - phi^2) / 2]` and covariance `tau (1 - phi)^2` (the
//! integrated Ornstein-Uhlenbeck process: Gillespie, "Exact numerical simulation of the
//! Ornstein-Uhlenbeck process and its integral", Phys. Rev. E 54, 1996). The phase is linear
//! inside an interval (its frequency changes by `sigma_f sqrt(2 h / tau_f)` over one), so the
//! increment of the line is `sqrt(2) a h cos(Theta_mid) sinc(dTheta / 2)`: an
//! increment-averaging IMU attenuates a line of frequency `f` by `sinc(pi f h)`.
//!
//! **Truth.** The vibration is a sensor-output disturbance: the truth trajectory is unchanged.
//! The motion it stands for is tiny and zero-mean (2.4 deg/s RMS at 27 Hz is 0.014 deg of
//! attitude; 0.6 m/s^2 is 3.5 mm/s and 21 um), below anything GNSS or a filter resolves, and
//! the in-phase line rectifies into no drift (above), so leaving it out of the truth only
//! shows up as a bounded oscillation of a perfect mechanization's error. The vibration enters
//! the sensor model as an input, `y = (I + S + M)(x + vibration) + b + w`.
//!
//! **Equivalent white noise** ([`VibrationConfig::increment_variance`],
//! [`VibrationConfig::low_frequency_psd`]): per axis, the variance added to one increment
//! (line `a^2 h^2 sinc^2(pi f h)`; road `2 s^2 tau [h - tau (1 - phi)]`, `s = r V / V_ref`)
//! and the two-sided power spectral density at 0 Hz (line 0, road `2 s^2 tau`). A white noise of
//! density `N` adds `N^2 h` to an increment and has PSD `N^2`, so the per-sample equivalent
//! density is `sqrt(N_sheet^2 + var / h)` and the random-walk (low-frequency) equivalent is
//! `sqrt(N_sheet^2 + PSD(0))`.

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use std::f64::consts::{PI, TAU};

/// The vibration of a scenario, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VibrationConfig {
    /// Engine-line frequency at rest, `f_e` (Hz).
    pub engine_freq_hz: f64,
    /// Change of the engine-line frequency with the vehicle speed, `k_v` (Hz per m/s).
    pub engine_freq_per_speed: f64,
    /// RMS of the engine-speed wander `sigma_f` (Hz); 0 = a pure sinusoid.
    pub engine_freq_wander_hz: f64,
    /// Correlation time of that wander `tau_f` (s).
    pub engine_freq_wander_time_s: f64,
    /// Per-axis RMS of the engine line on the gyros (rad/s).
    pub engine_gyro_rms: Vector3<f64>,
    /// Per-axis RMS of the engine line on the accelerometers (m/s^2).
    pub engine_accel_rms: Vector3<f64>,
    /// Per-axis RMS of the road noise on the gyros at the reference speed (rad/s).
    pub road_gyro_rms: Vector3<f64>,
    /// Per-axis RMS of the road noise on the accelerometers at the reference speed (m/s^2).
    pub road_accel_rms: Vector3<f64>,
    /// Speed at which the road noise has the RMS above (m/s); it scales with `V / V_ref`.
    pub road_ref_speed: f64,
    /// Corner frequency of the road noise's first-order spectrum, `f_c` (Hz).
    pub road_bandwidth_hz: f64,
    /// Seed of the vibration draws (a stream of its own).
    pub seed: u64,
}

/// Variances or PSDs per axis of both triads: `(gyro, accel)`.
pub type TriadPair = (Vector3<f64>, Vector3<f64>);

impl VibrationConfig {
    /// The engine-line frequency at speed `speed` (m/s), without the wander (Hz).
    pub fn engine_freq_at(&self, speed: f64) -> f64 {
        self.engine_freq_hz + self.engine_freq_per_speed * speed
    }

    /// Road-noise gain at speed `speed`: `V / V_ref`.
    pub fn road_gain(&self, speed: f64) -> f64 {
        speed.abs() / self.road_ref_speed
    }

    /// Correlation time of the road noise `1 / (2 pi f_c)` (s).
    pub fn road_tau(&self) -> f64 {
        1.0 / (TAU * self.road_bandwidth_hz)
    }

    /// Variance per axis the vibration adds to one increment over `h` seconds at a steady
    /// speed `speed` (rad^2, (m/s)^2), wander neglected.
    pub fn increment_variance(&self, h: f64, speed: f64) -> TriadPair {
        let att = sinc(PI * self.engine_freq_at(speed) * h);
        let line = (h * att).powi(2);
        let tau = self.road_tau();
        let road = 2.0 * tau * (h + tau * (-h / tau).exp_m1()) * self.road_gain(speed).powi(2);
        let v = |e: &Vector3<f64>, r: &Vector3<f64>| {
            e.component_mul(e) * line + r.component_mul(r) * road
        };
        (
            v(&self.engine_gyro_rms, &self.road_gyro_rms),
            v(&self.engine_accel_rms, &self.road_accel_rms),
        )
    }

    /// Variance per axis the vibration adds to one rate sample at speed `speed`.
    pub fn rate_variance(&self, speed: f64) -> TriadPair {
        let g2 = self.road_gain(speed).powi(2);
        let v = |e: &Vector3<f64>, r: &Vector3<f64>| e.component_mul(e) + r.component_mul(r) * g2;
        (
            v(&self.engine_gyro_rms, &self.road_gyro_rms),
            v(&self.engine_accel_rms, &self.road_accel_rms),
        )
    }

    /// Two-sided power spectral density at 0 Hz per axis at speed `speed` ((rad/s)^2/Hz,
    /// (m/s^2)^2/Hz): the road noise's `2 s^2 tau`; the engine line contributes none.
    pub fn low_frequency_psd(&self, speed: f64) -> TriadPair {
        let k = 2.0 * self.road_tau() * self.road_gain(speed).powi(2);
        (
            self.road_gyro_rms.component_mul(&self.road_gyro_rms) * k,
            self.road_accel_rms.component_mul(&self.road_accel_rms) * k,
        )
    }
}

/// White-noise densities equivalent to the datasheet noise plus the vibration, per axis, SI
/// (gyro rad/sqrt(s), accelerometer (m/s)/sqrt(s)); see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EquivalentNoise {
    /// IMU interval the per-sample densities are for (s).
    pub dt: f64,
    /// Per-sample equivalent: `sqrt(N^2 + var(vibration increment) / dt)`.
    pub per_sample: TriadPair,
    /// Random-walk (low-frequency) equivalent: `sqrt(N^2 + PSD_vibration(0))`.
    pub low_frequency: TriadPair,
    /// RMS of the rate samples' noise, white plus vibration (rad/s, m/s^2).
    pub rate_rms: TriadPair,
}

impl EquivalentNoise {
    /// The equivalent noise of the datasheet densities `white` (gyro, accel; SI) plus the
    /// vibration `cfg` at interval `dt`, with the vibration variances averaged over the
    /// vehicle speeds `speeds` (one per epoch; a single 0 for the vehicle at rest).
    pub fn new(
        cfg: &VibrationConfig,
        white: (f64, f64),
        dt: f64,
        speeds: impl IntoIterator<Item = f64>,
    ) -> Self {
        let z = Vector3::zeros();
        let (mut inc, mut psd, mut rate, mut n) = ((z, z), (z, z), (z, z), 0.0);
        for v in speeds {
            let add = |acc: &mut TriadPair, x: TriadPair| {
                acc.0 += x.0;
                acc.1 += x.1;
            };
            add(&mut inc, cfg.increment_variance(dt, v));
            add(&mut psd, cfg.low_frequency_psd(v));
            add(&mut rate, cfg.rate_variance(v));
            n += 1.0;
        }
        let n = if n > 0.0 { n } else { 1.0 };
        let dens = |x: &Vector3<f64>, w: f64, scale: f64| x.map(|x| (w * w + x / n * scale).sqrt());
        let (wg, wa) = white;
        Self {
            dt,
            per_sample: (dens(&inc.0, wg, 1.0 / dt), dens(&inc.1, wa, 1.0 / dt)),
            low_frequency: (dens(&psd.0, wg, 1.0), dens(&psd.1, wa, 1.0)),
            rate_rms: (
                dens(&rate.0, wg / dt.sqrt(), 1.0),
                dens(&rate.1, wa / dt.sqrt(), 1.0),
            ),
        }
    }
}

/// `sin(x) / x`, 1 at 0.
pub fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-8 { 1.0 } else { x.sin() / x }
}

/// Exact one-interval transition of a unit-variance Gauss-Markov process and its integral.
#[derive(Debug, Clone, Copy)]
struct GaussMarkovStep {
    phi: f64,
    mean_j: f64,
    a11: f64,
    a21: f64,
    a22: f64,
}

impl GaussMarkovStep {
    fn new(tau: f64, h: f64) -> Self {
        let one_m_phi = -(-h / tau).exp_m1();
        let phi = 1.0 - one_m_phi;
        let var_u = one_m_phi * (1.0 + phi);
        let var_j = 2.0 * tau * (h - 2.0 * tau * one_m_phi + 0.5 * tau * var_u);
        let cov = tau * one_m_phi * one_m_phi;
        let a11 = var_u.sqrt();
        let a21 = if a11 > 0.0 { cov / a11 } else { 0.0 };
        Self {
            phi,
            mean_j: tau * one_m_phi,
            a11,
            a21,
            a22: (var_j - a21 * a21).max(0.0).sqrt(),
        }
    }

    /// `(u_k, J_k)` from `u_{k-1}` and two standard normal draws.
    fn apply(&self, u: f64, z1: f64, z2: f64) -> (f64, f64) {
        (
            self.phi * u + self.a11 * z1,
            self.mean_j * u + self.a21 * z1 + self.a22 * z2,
        )
    }
}

/// The vibration at one epoch: the point value at `t_k` and the integral over the interval.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VibrationSample {
    /// Angular rate at `t_k` (rad/s).
    pub gyro_rate: Vector3<f64>,
    /// Specific force at `t_k` (m/s^2).
    pub accel_rate: Vector3<f64>,
    /// Integral of the angular rate over `(t_{k-1}, t_k]` (rad); zero at `t0`.
    pub dtheta: Vector3<f64>,
    /// Integral of the specific force over `(t_{k-1}, t_k]` (m/s); zero at `t0`.
    pub dv: Vector3<f64>,
}

/// Generates the vibration epoch by epoch (see the module documentation). The draws come from
/// a `ChaCha8Rng` of their own, in a fixed order (per interval: the wander and its integral,
/// then the road noise of gyro x, y, z and accelerometer x, y, z with their integrals), so that
/// the vibration leaves every other random process of the simulator untouched.
#[derive(Debug, Clone)]
pub struct VibrationGenerator {
    cfg: VibrationConfig,
    rng: ChaCha8Rng,
    wander_sigma: f64,
    wander_tau: f64,
    road_tau: f64,
    /// Transitions cached for the last interval length.
    cache: Option<(f64, GaussMarkovStep, GaussMarkovStep)>,
    /// Engine phase at the current epoch, in `[0, 2 pi)`.
    phase: f64,
    /// Unit-variance wander state.
    wander: f64,
    /// Unit-variance road states, gyro x, y, z then accelerometer x, y, z.
    road: [f64; 6],
    sample: VibrationSample,
}

impl VibrationGenerator {
    /// A generator at the first epoch, where the vehicle has speed `speed` (m/s): a uniform
    /// engine phase and every Gauss-Markov state in its stationary distribution.
    pub fn new(cfg: &VibrationConfig, speed: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let phase = rng.random::<f64>() * TAU;
        let wander = rng.sample(StandardNormal);
        let road = std::array::from_fn(|_| rng.sample(StandardNormal));
        let wander_tau = if cfg.engine_freq_wander_time_s > 0.0 {
            cfg.engine_freq_wander_time_s
        } else {
            1.0
        };
        let mut g = Self {
            cfg: *cfg,
            rng,
            wander_sigma: cfg.engine_freq_wander_hz,
            wander_tau,
            road_tau: cfg.road_tau(),
            cache: None,
            phase,
            wander,
            road,
            sample: VibrationSample::default(),
        };
        g.sample = g.point(speed, Vector3::zeros(), Vector3::zeros());
        g
    }

    /// The configuration.
    pub fn config(&self) -> &VibrationConfig {
        &self.cfg
    }

    /// The vibration at the current epoch.
    pub fn sample(&self) -> &VibrationSample {
        &self.sample
    }

    /// Moves over an interval of `h` seconds to the next epoch, where the vehicle has speed
    /// `speed` (held over the interval); returns the new epoch's vibration.
    pub fn step(&mut self, h: f64, speed: f64) -> VibrationSample {
        let (wander_step, road_step) = match self.cache {
            Some((hc, w, r)) if hc == h => (w, r),
            _ => {
                let w = GaussMarkovStep::new(self.wander_tau, h);
                let r = GaussMarkovStep::new(self.road_tau, h);
                self.cache = Some((h, w, r));
                (w, r)
            }
        };
        let mut z = || -> f64 { self.rng.sample(StandardNormal) };
        let (z1, z2) = (z(), z());
        let (wander, wander_int) = wander_step.apply(self.wander, z1, z2);
        let mut road_int = [0.0; 6];
        let mut road = self.road;
        for (u, j) in road.iter_mut().zip(road_int.iter_mut()) {
            let (z1, z2) = (z(), z());
            (*u, *j) = road_step.apply(*u, z1, z2);
        }
        self.wander = wander;
        self.road = road;
        let d_phase = TAU * (self.cfg.engine_freq_at(speed) * h + self.wander_sigma * wander_int);
        let mid = self.phase + 0.5 * d_phase;
        self.phase = (self.phase + d_phase).rem_euclid(TAU);
        let line = std::f64::consts::SQRT_2 * h * mid.cos() * sinc(0.5 * d_phase);
        let g = self.cfg.road_gain(speed);
        let dtheta = self.cfg.engine_gyro_rms * line
            + self.cfg.road_gyro_rms.component_mul(&Vector3::new(
                road_int[0],
                road_int[1],
                road_int[2],
            )) * g;
        let dv = self.cfg.engine_accel_rms * line
            + self.cfg.road_accel_rms.component_mul(&Vector3::new(
                road_int[3],
                road_int[4],
                road_int[5],
            )) * g;
        self.sample = self.point(speed, dtheta, dv);
        self.sample
    }

    /// The point values at the current state, with the given increments.
    fn point(&self, speed: f64, dtheta: Vector3<f64>, dv: Vector3<f64>) -> VibrationSample {
        let line = std::f64::consts::SQRT_2 * self.phase.cos();
        let g = self.cfg.road_gain(speed);
        let r = &self.road;
        VibrationSample {
            gyro_rate: self.cfg.engine_gyro_rms * line
                + self
                    .cfg
                    .road_gyro_rms
                    .component_mul(&Vector3::new(r[0], r[1], r[2]))
                    * g,
            accel_rate: self.cfg.engine_accel_rms * line
                + self
                    .cfg
                    .road_accel_rms
                    .component_mul(&Vector3::new(r[3], r[4], r[5]))
                    * g,
            dtheta,
            dv,
        }
    }
}

#[cfg(test)]
mod tests;

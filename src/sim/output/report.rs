//! The `[vibration]`, `[timestamps]` and `[equivalent_noise]` tables of `imu_errors.toml`,
//! written only when the scenario has a vibration or stamp jitter (so that the file of a
//! scenario without them is unchanged).

use nalgebra::Vector3;
use serde::Serialize;

use crate::sim::simulator::Simulator;
use crate::sim::stamps::StampConfig;
use crate::sim::vibration::{EquivalentNoise, VibrationConfig};
use crate::units::{deg_per_sqrt_h_to_rad_per_sqrt_s, m_per_s_per_sqrt_h_to_m_per_s_per_sqrt_s};

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x + 0.0, v.y + 0.0, v.z + 0.0]
}

/// `[vibration]`: the model used, SI.
#[derive(Serialize)]
pub(super) struct VibrationTable {
    engine_freq_hz: f64,
    engine_freq_per_speed_hz_per_mps: f64,
    engine_freq_wander_hz: f64,
    engine_freq_wander_time_s: f64,
    engine_gyro_rms_rps: [f64; 3],
    engine_accel_rms_mps2: [f64; 3],
    road_gyro_rms_rps: [f64; 3],
    road_accel_rms_mps2: [f64; 3],
    road_ref_speed_mps: f64,
    road_bandwidth_hz: f64,
    seed: u64,
}

impl VibrationTable {
    pub(super) fn new(v: &VibrationConfig) -> Self {
        Self {
            engine_freq_hz: v.engine_freq_hz,
            engine_freq_per_speed_hz_per_mps: v.engine_freq_per_speed,
            engine_freq_wander_hz: v.engine_freq_wander_hz,
            engine_freq_wander_time_s: v.engine_freq_wander_time_s,
            engine_gyro_rms_rps: arr(&v.engine_gyro_rms),
            engine_accel_rms_mps2: arr(&v.engine_accel_rms),
            road_gyro_rms_rps: arr(&v.road_gyro_rms),
            road_accel_rms_mps2: arr(&v.road_accel_rms),
            road_ref_speed_mps: v.road_ref_speed,
            road_bandwidth_hz: v.road_bandwidth_hz,
            seed: v.seed,
        }
    }
}

/// `[timestamps]`: the stamp jitter used, SI.
#[derive(Serialize)]
pub(super) struct StampTable {
    jitter_rms_s: f64,
    resolution_s: f64,
    clamp_s: f64,
    total_rms_s: f64,
    seed: u64,
}

impl StampTable {
    pub(super) fn new(s: &StampConfig, dt: f64) -> Self {
        Self {
            jitter_rms_s: s.jitter_rms,
            resolution_s: s.resolution,
            clamp_s: s.clamp(dt),
            total_rms_s: s.total_rms(),
            seed: s.seed,
        }
    }
}

/// One set of equivalent densities, datasheet units.
#[derive(Serialize)]
pub(super) struct NoiseSet {
    arw_deg_per_sqrt_h: [f64; 3],
    vrw_m_per_s_per_sqrt_h: [f64; 3],
    low_frequency_arw_deg_per_sqrt_h: [f64; 3],
    low_frequency_vrw_m_per_s_per_sqrt_h: [f64; 3],
    rate_rms_gyro_deg_s: [f64; 3],
    rate_rms_accel_mps2: [f64; 3],
}

impl NoiseSet {
    fn new(e: &EquivalentNoise) -> Self {
        let arw = |v: &Vector3<f64>| arr(&(v / deg_per_sqrt_h_to_rad_per_sqrt_s(1.0)));
        let vrw = |v: &Vector3<f64>| arr(&(v / m_per_s_per_sqrt_h_to_m_per_s_per_sqrt_s(1.0)));
        Self {
            arw_deg_per_sqrt_h: arw(&e.per_sample.0),
            vrw_m_per_s_per_sqrt_h: vrw(&e.per_sample.1),
            low_frequency_arw_deg_per_sqrt_h: arw(&e.low_frequency.0),
            low_frequency_vrw_m_per_s_per_sqrt_h: vrw(&e.low_frequency.1),
            rate_rms_gyro_deg_s: arr(&e.rate_rms.0.map(f64::to_degrees)),
            rate_rms_accel_mps2: arr(&e.rate_rms.1),
        }
    }
}

/// `[equivalent_noise]`: at rest and averaged over the run.
#[derive(Serialize)]
pub(super) struct EquivalentTable {
    dt_s: f64,
    rest: NoiseSet,
    run: NoiseSet,
}

impl EquivalentTable {
    pub(super) fn new(sim: &Simulator) -> Option<Self> {
        let rest = sim.equivalent_noise(false)?;
        let run = sim.equivalent_noise(true)?;
        Some(Self {
            dt_s: rest.dt,
            rest: NoiseSet::new(&rest),
            run: NoiseSet::new(&run),
        })
    }
}

/// The header comment of the vibration tables.
pub(super) const COMMENT: &str = "\
# [vibration]: engine line and road noise added to the sensor input (SI; navd::sim::vibration).\n\
# [timestamps]: stamp jitter (navd::sim::stamps); the truth and the data stay on the grid.\n\
# [equivalent_noise]: datasheet white noise plus vibration as white-noise densities per axis\n\
# (x, y, z), at rest and with the vibration variance averaged over the run's epochs:\n\
#   arw_*, vrw_*: per sample, sqrt(N^2 + var(vibration increment over dt_s) / dt_s);\n\
#   low_frequency_*: random-walk equivalent, sqrt(N^2 + two-sided PSD of the vibration at 0 Hz),\n\
#     the density for a filter whose updates are slow against the vibration (line: 0);\n\
#   rate_rms_*: RMS of the rate samples' noise (white + vibration), as a logger would see it.\n";

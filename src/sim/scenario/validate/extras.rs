//! Validation of the optional `[imu.turn_on_bias]`, `[imu.vibration]` and `[imu.timestamps]`
//! tables.

use std::ops::Range;

use nalgebra::Vector3;

use super::Ctx;
use crate::sim::scenario::ScenarioError;
use crate::sim::scenario::schema::{TimestampSpec, TurnOnBiasSpec, VibrationSpec};
use crate::sim::stamps::StampConfig;
use crate::sim::vibration::VibrationConfig;
use crate::units::{deg_per_h_to_rad_per_s, deg_to_rad, mg_to_m_per_s2};

/// A triple of values each within `[lo, hi]`, converted by `f`.
fn triple(
    cx: &Ctx,
    sp: &Range<usize>,
    key: &str,
    v: [f64; 3],
    lo: f64,
    hi: f64,
    f: fn(f64) -> f64,
) -> Result<Vector3<f64>, ScenarioError> {
    let mut out = Vector3::zeros();
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        out[i] = f(cx.range(sp, &format!("{key}.{axis}"), v[i], lo, hi)?);
    }
    Ok(out)
}

type BiasPair = (Option<Vector3<f64>>, Option<Vector3<f64>>);

pub(super) fn turn_on_bias(
    cx: &Ctx,
    sp: &Range<usize>,
    b: &TurnOnBiasSpec,
) -> Result<BiasPair, ScenarioError> {
    let gyro = b
        .gyro_deg_per_h
        .map(|v| {
            let key = "imu.turn_on_bias.gyro_deg_per_h";
            triple(cx, sp, key, v, -3.6e6, 3.6e6, deg_per_h_to_rad_per_s)
        })
        .transpose()?;
    let accel = b
        .accel_mg
        .map(|v| {
            triple(
                cx,
                sp,
                "imu.turn_on_bias.accel_mg",
                v,
                -1e4,
                1e4,
                mg_to_m_per_s2,
            )
        })
        .transpose()?;
    Ok((gyro, accel))
}

pub(super) fn vibration(
    cx: &Ctx,
    sp: &Range<usize>,
    v: &VibrationSpec,
) -> Result<VibrationConfig, ScenarioError> {
    let key = |k: &str| format!("imu.vibration.{k}");
    let wander = cx.range(
        sp,
        &key("engine_freq_wander_hz"),
        v.engine_freq_wander_hz,
        0.0,
        100.0,
    )?;
    let wander_time = v.engine_freq_wander_time_s;
    if wander > 0.0 {
        // A wander needs its correlation time.
        cx.range(
            sp,
            &key("engine_freq_wander_time_s"),
            wander_time,
            1e-3,
            1e4,
        )?;
    } else {
        cx.range(sp, &key("engine_freq_wander_time_s"), wander_time, 0.0, 1e4)?;
    }
    let id = |x: f64| x;
    Ok(VibrationConfig {
        engine_freq_hz: cx.range(sp, &key("engine_freq_hz"), v.engine_freq_hz, 0.1, 1e4)?,
        engine_freq_per_speed: cx.range(
            sp,
            &key("engine_freq_per_speed_hz_per_mps"),
            v.engine_freq_per_speed_hz_per_mps,
            -100.0,
            100.0,
        )?,
        engine_freq_wander_hz: wander,
        engine_freq_wander_time_s: wander_time,
        engine_gyro_rms: triple(
            cx,
            sp,
            &key("engine_gyro_rms_deg_s"),
            v.engine_gyro_rms_deg_s,
            0.0,
            1e3,
            deg_to_rad,
        )?,
        engine_accel_rms: triple(
            cx,
            sp,
            &key("engine_accel_rms_mps2"),
            v.engine_accel_rms_mps2,
            0.0,
            1e3,
            id,
        )?,
        road_gyro_rms: triple(
            cx,
            sp,
            &key("road_gyro_rms_deg_s"),
            v.road_gyro_rms_deg_s,
            0.0,
            1e3,
            deg_to_rad,
        )?,
        road_accel_rms: triple(
            cx,
            sp,
            &key("road_accel_rms_mps2"),
            v.road_accel_rms_mps2,
            0.0,
            1e3,
            id,
        )?,
        road_ref_speed: cx.positive(sp, &key("road_ref_speed_mps"), v.road_ref_speed_mps)?,
        road_bandwidth_hz: cx.range(
            sp,
            &key("road_bandwidth_hz"),
            v.road_bandwidth_hz,
            0.1,
            1e5,
        )?,
        seed: v.seed,
    })
}

pub(super) fn stamps(
    cx: &Ctx,
    sp: &Range<usize>,
    t: &TimestampSpec,
    rate_hz: f64,
) -> Result<StampConfig, ScenarioError> {
    let dt_us = 1e6 / rate_hz;
    let jitter = cx.range(
        sp,
        "imu.timestamps.jitter_rms_us",
        t.jitter_rms_us,
        0.0,
        dt_us / 10.0,
    )?;
    let res = cx.range(
        sp,
        "imu.timestamps.resolution_us",
        t.resolution_us,
        0.0,
        dt_us / 4.0,
    )?;
    Ok(StampConfig {
        jitter_rms: jitter * 1e-6,
        resolution: res * 1e-6,
        seed: t.seed,
    })
}

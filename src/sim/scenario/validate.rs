//! Validation of a parsed scenario file into a [`Scenario`]: every value is checked, and the
//! first problem is reported with the file, the line of the key (or of its table) and the key.

use std::ops::Range;

use nalgebra::Vector3;
use toml::Spanned;

mod extras;

use self::extras::{stamps, turn_on_bias, vibration};
use super::schema::{
    FileSpec, GnssSpec, ImuSpec, Kind, SegmentSpec, StartSpec, default_ramp, table_span,
};
use super::{GnssConfig, ImuConfig, Outage, Scenario, ScenarioError, StartState};
use crate::attitude::Euler;
use crate::earth::Geodetic;
use crate::imu::ImuErrorSpec;
use crate::imu::error_model::ErrorSpecError;
use crate::sim::profile::{MAX_ANGLE, MotionProfile, SegmentCommand};
use crate::units::deg_to_rad;

/// Error context: the file name and text, to turn byte spans into line numbers.
struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    /// 1-based line of the table starting at `span` (its header), or of the line in that table
    /// that assigns one of the components of `key` (tried from the last).
    fn line(&self, span: &Range<usize>, key: &str) -> usize {
        let start = span.start.min(self.text.len());
        let header = self.text.as_bytes()[..start]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        let table: Vec<&str> = self.text[start..]
            .lines()
            .enumerate()
            .take_while(|(i, l)| *i == 0 || !l.trim_start().starts_with('['))
            .map(|(_, l)| l)
            .collect();
        for leaf in key.rsplit('.') {
            for (i, l) in table.iter().enumerate().skip(1) {
                let assigns = l
                    .trim_start()
                    .strip_prefix(leaf)
                    .is_some_and(|rest| rest.trim_start().starts_with('='));
                if assigns {
                    return header + i;
                }
            }
        }
        header
    }

    fn err(
        &self,
        span: &Range<usize>,
        key: impl Into<String>,
        reason: impl Into<String>,
    ) -> ScenarioError {
        let key = key.into();
        ScenarioError::Invalid {
            file: self.file.to_string(),
            line: self.line(span, &key),
            key,
            reason: reason.into(),
        }
    }

    /// Checks `lo <= value <= hi` (and finiteness).
    fn range(
        &self,
        span: &Range<usize>,
        key: &str,
        value: f64,
        lo: f64,
        hi: f64,
    ) -> Result<f64, ScenarioError> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(value)
        } else {
            Err(self.err(span, key, format!("{value} is outside [{lo}, {hi}]")))
        }
    }

    /// Checks `value > 0` (and finiteness).
    fn positive(&self, span: &Range<usize>, key: &str, value: f64) -> Result<f64, ScenarioError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.err(span, key, format!("{value} must be a finite number > 0")))
        }
    }
}

/// Parses and validates a scenario (see the module documentation for the schema).
pub(super) fn parse(text: &str, file: &str, default_name: &str) -> Result<Scenario, ScenarioError> {
    let spec: FileSpec = toml::from_str(text).map_err(|e| ScenarioError::Toml {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    let cx = Ctx { file, text };
    let start = start(&cx, &spec.start)?;
    let (ramp, roll_gain) = match &spec.motion {
        Some(m) => {
            let s = m.span();
            let m = m.get_ref();
            let gain = m.roll_per_lateral_accel_deg_per_mps2;
            (
                cx.positive(&s, "motion.ramp_s", m.ramp_s)?,
                deg_to_rad(cx.range(
                    &s,
                    "motion.roll_per_lateral_accel_deg_per_mps2",
                    gain,
                    -10.0,
                    10.0,
                )?),
            )
        }
        None => (default_ramp(), 0.0),
    };
    if spec.segment.is_empty() {
        return Err(cx.err(
            &spec.start.span(),
            "segment",
            "the scenario needs at least one [[segment]]",
        ));
    }
    let segments = spec
        .segment
        .iter()
        .enumerate()
        .map(|(i, s)| segment(&cx, i, s, ramp))
        .collect::<Result<Vec<_>, _>>()?;
    let imu = imu(&cx, &spec.imu)?;
    let gnss = match &spec.gnss {
        Some(g) => Some(gnss(&cx, g, imu.rate_hz)?),
        None => None,
    };
    let scenario = Scenario {
        name: spec.name.unwrap_or_else(|| default_name.to_string()),
        start,
        roll_gain,
        segments,
        imu,
        gnss,
    };
    // Drivability: static segments at rest, slope and roll within range.
    MotionProfile::new(scenario.motion_start(), &scenario.segments).map_err(|e| {
        let s = spec.segment[e.index].span();
        cx.err(
            &s,
            format!("segment #{} ({})", e.index + 1, e.key),
            e.reason,
        )
    })?;
    Ok(scenario)
}

fn start(cx: &Ctx, s: &Spanned<StartSpec>) -> Result<StartState, ScenarioError> {
    let sp = s.span();
    let s = s.get_ref();
    let max_deg = MAX_ANGLE.to_degrees();
    let t0 = cx.range(&sp, "start.t_s", s.t_s, -1e9, 1e9)?;
    let lat = cx.range(&sp, "start.lat_deg", s.lat_deg, -89.0, 89.0)?;
    let lon = cx.range(&sp, "start.lon_deg", s.lon_deg, -180.0, 180.0)?;
    let h = cx.range(&sp, "start.h_m", s.h_m, -1.0e4, 1.0e5)?;
    let roll = cx.range(&sp, "start.roll_deg", s.roll_deg, -max_deg, max_deg)?;
    let pitch = cx.range(&sp, "start.pitch_deg", s.pitch_deg, -max_deg, max_deg)?;
    let yaw = cx.range(&sp, "start.yaw_deg", s.yaw_deg, -360.0, 360.0)?;
    let speed = cx.range(&sp, "start.speed_mps", s.speed_mps, 0.0, 1.0e4)?;
    Ok(StartState {
        t0,
        pos: Geodetic::from_degrees(lat, lon, h),
        euler: Euler::from_degrees(roll, pitch, yaw),
        speed,
    })
}

fn segment(
    cx: &Ctx,
    i: usize,
    s: &Spanned<SegmentSpec>,
    default_ramp: f64,
) -> Result<SegmentCommand, ScenarioError> {
    let sp = s.span();
    let s = s.get_ref();
    let key = |k: &str| format!("segment #{}.{k}", i + 1);
    let duration = cx.positive(&sp, &key("duration_s"), s.duration_s)?;
    // Keys that do not belong to this kind are rejected, so that a typo cannot be ignored.
    let allowed: &[&str] = match s.kind {
        Kind::Static | Kind::Hold => &[],
        Kind::Accelerate => &["speed_mps", "ramp_s"],
        Kind::Turn => &["angle_deg", "yaw_rate_deg_s", "ramp_s"],
        Kind::Climb => &["slope_deg", "ramp_s"],
    };
    let given = [
        ("speed_mps", s.speed_mps.is_some()),
        ("angle_deg", s.angle_deg.is_some()),
        ("yaw_rate_deg_s", s.yaw_rate_deg_s.is_some()),
        ("slope_deg", s.slope_deg.is_some()),
        ("ramp_s", s.ramp_s.is_some()),
    ];
    for (k, present) in given {
        if present && !allowed.contains(&k) {
            return Err(cx.err(
                &sp,
                key(k),
                format!("does not apply to a {:?} segment", s.kind).to_lowercase(),
            ));
        }
    }
    let ramp = match s.ramp_s {
        Some(r) => {
            let r = cx.positive(&sp, &key("ramp_s"), r)?;
            if 2.0 * r > duration {
                return Err(cx.err(
                    &sp,
                    key("ramp_s"),
                    format!("{r} s is more than half the duration {duration} s"),
                ));
            }
            r
        }
        None => default_ramp.min(0.5 * duration),
    };
    let need = |v: Option<f64>, k: &str| {
        v.ok_or_else(|| {
            cx.err(
                &sp,
                key(k),
                format!("is required for a {:?} segment", s.kind).to_lowercase(),
            )
        })
    };
    Ok(match s.kind {
        Kind::Static => SegmentCommand::Static { duration },
        Kind::Hold => SegmentCommand::Hold { duration },
        Kind::Accelerate => {
            let v = need(s.speed_mps, "speed_mps")?;
            let speed = cx.range(&sp, &key("speed_mps"), v, 0.0, 1.0e4)?;
            SegmentCommand::Accelerate {
                duration,
                ramp,
                speed,
            }
        }
        Kind::Turn => {
            let angle_deg = match (s.angle_deg, s.yaw_rate_deg_s) {
                (Some(a), None) => cx.range(&sp, &key("angle_deg"), a, -3600.0, 3600.0)?,
                (None, Some(r)) => {
                    cx.range(&sp, &key("yaw_rate_deg_s"), r, -360.0, 360.0)? * (duration - ramp)
                }
                _ => {
                    return Err(cx.err(
                        &sp,
                        key("angle_deg"),
                        "a turn needs exactly one of angle_deg and yaw_rate_deg_s",
                    ));
                }
            };
            SegmentCommand::Turn {
                duration,
                ramp,
                angle: deg_to_rad(angle_deg),
            }
        }
        Kind::Climb => {
            let max_deg = MAX_ANGLE.to_degrees();
            let v = need(s.slope_deg, "slope_deg")?;
            let slope = cx.range(&sp, &key("slope_deg"), v, -max_deg, max_deg)?;
            SegmentCommand::Climb {
                duration,
                ramp,
                slope: deg_to_rad(slope),
            }
        }
    })
}

fn imu(cx: &Ctx, s: &Spanned<ImuSpec>) -> Result<ImuConfig, ScenarioError> {
    let sp = s.span();
    let s = s.get_ref();
    let rate_hz = cx.range(&sp, "imu.rate_hz", s.rate_hz, 1.0, 1.0e4)?;
    if s.substeps < 2 || s.substeps > 64 || s.substeps % 2 != 0 {
        return Err(cx.err(
            &sp,
            "imu.substeps",
            format!("{} must be even and within 2..=64", s.substeps),
        ));
    }
    // Check each triad alone first, so that the error names the table holding the bad value.
    let gyro_only = ImuErrorSpec {
        gyro: s.errors.gyro,
        ..ImuErrorSpec::default()
    };
    let accel_only = ImuErrorSpec {
        accel: s.errors.accel,
        ..ImuErrorSpec::default()
    };
    for (triad, spec) in [("gyro", gyro_only), ("accel", accel_only)] {
        if let Err(e) = spec.to_si() {
            let span = s.errors_span(triad, &sp, cx.text);
            let leaf = match &e {
                ErrorSpecError::Invalid { key, .. } => key,
                ErrorSpecError::MissingCorrelationTime { .. } => "bias_correlation_time_s",
            };
            let reason = match &e {
                ErrorSpecError::Invalid { value, .. } => {
                    format!("{value} must be finite and not negative")
                }
                ErrorSpecError::MissingCorrelationTime { .. } => {
                    "a bias instability needs a correlation time > 0".to_string()
                }
            };
            return Err(cx.err(&span, format!("imu.errors.{triad}.{leaf}"), reason));
        }
    }
    let errors = s
        .errors
        .to_si()
        .map_err(|e| cx.err(&sp, "imu.errors", e.to_string()))?;
    let (turn_on_bias_gyro, turn_on_bias_accel) = match &s.turn_on_bias {
        Some(b) => turn_on_bias(cx, &table_span("turn_on_bias", &sp, cx.text), b)?,
        None => (None, None),
    };
    let vibration = match &s.vibration {
        Some(v) => Some(vibration(cx, &table_span("vibration", &sp, cx.text), v)?),
        None => None,
    };
    let stamps = match &s.timestamps {
        Some(t) => Some(stamps(
            cx,
            &table_span("timestamps", &sp, cx.text),
            t,
            rate_hz,
        )?),
        None => None,
    };
    Ok(ImuConfig {
        rate_hz,
        substeps: s.substeps,
        errors_enabled: s.errors_enabled,
        spec: s.errors,
        errors,
        seed: s.seed,
        turn_on_bias_gyro,
        turn_on_bias_accel,
        vibration,
        stamps,
    })
}

fn gnss(cx: &Ctx, s: &Spanned<GnssSpec>, imu_rate: f64) -> Result<GnssConfig, ScenarioError> {
    let sp = s.span();
    let s = s.get_ref();
    let rate_hz = cx.range(&sp, "gnss.rate_hz", s.rate_hz, 1e-3, imu_rate)?;
    let offset_s = cx.range(&sp, "gnss.offset_s", s.offset_s, 0.0, 1.0 / rate_hz)?;
    if offset_s >= 1.0 / rate_hz {
        return Err(cx.err(&sp, "gnss.offset_s", "must be less than one GNSS interval"));
    }
    let lever = s.lever_arm_b_m;
    for (axis, v) in ["x", "y", "z"].iter().zip(lever) {
        cx.range(&sp, &format!("gnss.lever_arm_b_m.{axis}"), v, -100.0, 100.0)?;
    }
    let outages = s
        .outage
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let osp = o.span();
            let o = o.get_ref();
            let key = |k: &str| format!("gnss.outage #{}.{k}", i + 1);
            let start = cx.range(&osp, &key("start_s"), o.start_s, -1e9, 1e9)?;
            let end = cx.range(&osp, &key("end_s"), o.end_s, -1e9, 1e9)?;
            if end <= start {
                return Err(cx.err(
                    &osp,
                    key("end_s"),
                    format!("{end} must be after start_s = {start}"),
                ));
            }
            Ok(Outage { start, end })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(GnssConfig {
        rate_hz,
        offset_s,
        sigma_h_m: cx.positive(&sp, "gnss.sigma_h_m", s.sigma_h_m)?,
        sigma_v_m: cx.positive(&sp, "gnss.sigma_v_m", s.sigma_v_m)?,
        sigma_vel_mps: cx.positive(&sp, "gnss.sigma_vel_mps", s.sigma_vel_mps)?,
        lever_arm_b: Vector3::from(lever),
        latency_s: cx.range(&sp, "gnss.latency_s", s.latency_s, 0.0, 10.0)?,
        noise_enabled: s.noise_enabled,
        seed: s.seed,
        outages,
    })
}

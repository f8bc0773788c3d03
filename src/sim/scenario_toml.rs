//! The scenario TOML schema and its validation into a [`Scenario`].
//!
//! ```toml
//! name = "drive"                  # optional label (default: the file stem)
//! [start]                         # initial state
//! t_s = 0.0                       # time of the first epoch (s), default 0
//! lat_deg = 30.5                  # latitude (deg), |lat| <= 89
//! lon_deg = 114.3                 # longitude (deg), [-180, 180]
//! h_m = 20.0                      # ellipsoidal height (m)
//! roll_deg = 0.0                  # roll offset (deg), default 0
//! pitch_deg = 0.0                 # initial slope (deg), default 0
//! yaw_deg = 45.0                  # initial heading (deg), default 0
//! speed_mps = 0.0                 # initial speed (m/s), default 0
//! [motion]                        # optional
//! ramp_s = 2.0                    # default ramp of every pulse (s), default 2
//! roll_per_lateral_accel_deg_per_mps2 = 0.0   # bank model gain, default 0 (no roll)
//! [[segment]]                     # one table per segment, in order
//! kind = "turn"                   # static | accelerate | turn | climb | hold
//! duration_s = 10.0               # (s) > 0
//! angle_deg = 90.0                # turn: heading change, or yaw_rate_deg_s = plateau rate
//! # speed_mps (accelerate), slope_deg (climb), ramp_s (any pulse) as applicable
//! [imu]
//! rate_hz = 200.0                 # output rate (Hz)
//! substeps = 8                    # quadrature substeps per interval (even, 2..=64), default 8
//! errors_enabled = true           # default true
//! seed = 1                        # default 1
//! [imu.errors.gyro]               # navd::imu::ImuErrorSpec (datasheet units)
//! [imu.errors.accel]
//! [gnss]                          # optional: no table, no GNSS
//! rate_hz = 1.0                   # (Hz) <= IMU rate
//! offset_s = 0.0                  # measurement times t0 + offset + j / rate, [0, 1/rate)
//! sigma_h_m = 1.5                 # north/east position sigma (m) > 0
//! sigma_v_m = 2.0                 # down position sigma (m) > 0
//! sigma_vel_mps = 0.05            # velocity sigma per axis (m/s) > 0
//! lever_arm_b_m = [0.0, 0.0, 0.0] # antenna in the body frame (m), default 0
//! latency_s = 0.0                 # delivery delay (s) >= 0, default 0
//! noise_enabled = true            # default true
//! seed = 2                        # default 2
//! [[gnss.outage]]                 # optional, any number
//! start_s = 300.0                 # no fix with start_s <= t <= end_s
//! end_s = 360.0
//! ```

use std::ops::Range;

use nalgebra::Vector3;
use serde::Deserialize;
use toml::Spanned;

use super::profile::{MAX_ANGLE, MotionProfile, SegmentCommand};
use super::scenario::{GnssConfig, ImuConfig, Outage, Scenario, ScenarioError, StartState};
use crate::attitude::Euler;
use crate::earth::Geodetic;
use crate::imu::ImuErrorSpec;
use crate::imu::error_model::ErrorSpecError;
use crate::units::deg_to_rad;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    name: Option<String>,
    start: Spanned<StartSpec>,
    motion: Option<Spanned<MotionSpec>>,
    segment: Vec<Spanned<SegmentSpec>>,
    imu: Spanned<ImuSpec>,
    gnss: Option<Spanned<GnssSpec>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartSpec {
    #[serde(default)]
    t_s: f64,
    lat_deg: f64,
    lon_deg: f64,
    h_m: f64,
    #[serde(default)]
    roll_deg: f64,
    #[serde(default)]
    pitch_deg: f64,
    #[serde(default)]
    yaw_deg: f64,
    #[serde(default)]
    speed_mps: f64,
}

fn default_ramp() -> f64 {
    2.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotionSpec {
    #[serde(default = "default_ramp")]
    ramp_s: f64,
    #[serde(default)]
    roll_per_lateral_accel_deg_per_mps2: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
enum Kind {
    Static,
    Accelerate,
    Turn,
    Climb,
    Hold,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentSpec {
    kind: Kind,
    duration_s: f64,
    speed_mps: Option<f64>,
    angle_deg: Option<f64>,
    yaw_rate_deg_s: Option<f64>,
    slope_deg: Option<f64>,
    ramp_s: Option<f64>,
}

fn default_substeps() -> usize {
    8
}
fn default_true() -> bool {
    true
}
fn default_imu_seed() -> u64 {
    1
}
fn default_gnss_seed() -> u64 {
    2
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ImuSpec {
    rate_hz: f64,
    #[serde(default = "default_substeps")]
    substeps: usize,
    #[serde(default = "default_true")]
    errors_enabled: bool,
    #[serde(default = "default_imu_seed")]
    seed: u64,
    #[serde(default)]
    errors: ImuErrorSpec,
}

impl ImuSpec {
    /// Span of the `[imu.errors.<triad>]` header when the file has one, else of `[imu]`.
    fn errors_span(&self, triad: &str, imu: &Range<usize>, text: &str) -> Range<usize> {
        let header = format!("[imu.errors.{triad}]");
        match text.find(&header) {
            Some(i) => i..i + header.len(),
            None => imu.clone(),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OutageSpec {
    start_s: f64,
    end_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GnssSpec {
    rate_hz: f64,
    #[serde(default)]
    offset_s: f64,
    sigma_h_m: f64,
    sigma_v_m: f64,
    sigma_vel_mps: f64,
    #[serde(default)]
    lever_arm_b_m: [f64; 3],
    #[serde(default)]
    latency_s: f64,
    #[serde(default = "default_true")]
    noise_enabled: bool,
    #[serde(default = "default_gnss_seed")]
    seed: u64,
    #[serde(default)]
    outage: Vec<Spanned<OutageSpec>>,
}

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
pub(crate) fn parse(text: &str, file: &str, default_name: &str) -> Result<Scenario, ScenarioError> {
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
    Ok(ImuConfig {
        rate_hz,
        substeps: s.substeps,
        errors_enabled: s.errors_enabled,
        spec: s.errors,
        errors,
        seed: s.seed,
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

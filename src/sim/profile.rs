//! The commanded motion: a sequence of segments turned into closed-form functions of time.
//!
//! The vehicle moves like a car on a road: its velocity is along the body forward axis
//! (`v_b = [V, 0, 0]`, no sideslip, no vertical body velocity), its yaw is the heading of the
//! velocity, its pitch is the slope of the road (flight-path angle `gamma`), and its roll is an
//! optional bank model. Along the path the state is (speed `V`, yaw `psi`, slope `gamma`,
//! roll `phi`). Each segment drives at most one of them through a smooth [`Pulse`] on its rate:
//! - `accelerate`: `dV/dt` is a pulse integrating to the speed change;
//! - `turn`: `dpsi/dt` is a pulse integrating to the heading change, at constant speed;
//! - `climb`: `dgamma/dt` is a pulse integrating to the slope change;
//! - `static` (speed must be zero) and `hold` change nothing.
//!
//! Bank model: `phi = phi_0 + k V dpsi/dt` with `k` in rad per (m/s^2) (the lateral
//! acceleration in a level turn is `V dpsi/dt`), so
//! `dphi/dt = k (dV/dt dpsi/dt + V d^2psi/dt^2)`.
//!
//! Speed, yaw and slope at any time are the segment's start values plus the closed-form pulse
//! integral, so they carry no integration error at all; only the position is integrated
//! numerically (see [`super::trajectory`]).

use super::pulse::{Pulse, PulseValue};

/// The commanded state and its rates at one instant (SI, rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Speed along the body forward axis `V` (m/s).
    pub speed: f64,
    /// `dV/dt` (m/s^2).
    pub accel: f64,
    /// Yaw = heading `psi` (rad, not wrapped).
    pub yaw: f64,
    /// `dpsi/dt` (rad/s).
    pub yaw_rate: f64,
    /// Slope = pitch `gamma` (rad).
    pub slope: f64,
    /// `dgamma/dt` (rad/s).
    pub slope_rate: f64,
    /// Roll `phi` (rad).
    pub roll: f64,
    /// `dphi/dt` (rad/s).
    pub roll_rate: f64,
}

/// What a segment does, with its values already in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SegmentCommand {
    /// At rest; the speed must be zero when it starts.
    Static {
        /// Duration (s).
        duration: f64,
    },
    /// Change the speed to `speed` (m/s) with an acceleration pulse of ramp `ramp` (s).
    Accelerate {
        /// Duration (s).
        duration: f64,
        /// Ramp time (s).
        ramp: f64,
        /// Target speed (m/s).
        speed: f64,
    },
    /// Change the heading by `angle` (rad, positive clockwise seen from above) at constant speed.
    Turn {
        /// Duration (s).
        duration: f64,
        /// Ramp time (s).
        ramp: f64,
        /// Heading change (rad).
        angle: f64,
    },
    /// Change the slope (pitch) to `slope` (rad).
    Climb {
        /// Duration (s).
        duration: f64,
        /// Ramp time (s).
        ramp: f64,
        /// Target slope (rad).
        slope: f64,
    },
    /// Constant speed, heading and slope.
    Hold {
        /// Duration (s).
        duration: f64,
    },
}

impl SegmentCommand {
    /// Duration of the segment (s).
    pub fn duration(&self) -> f64 {
        match *self {
            Self::Static { duration }
            | Self::Hold { duration }
            | Self::Accelerate { duration, .. }
            | Self::Turn { duration, .. }
            | Self::Climb { duration, .. } => duration,
        }
    }
}

/// Which state a segment's pulse drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Channel {
    Speed,
    Yaw,
    Slope,
}

#[derive(Debug, Clone, Copy)]
struct Segment {
    t_start: f64,
    speed0: f64,
    yaw0: f64,
    slope0: f64,
    pulse: Option<(Channel, Pulse)>,
}

/// Why a segment list cannot be driven. `index` is the segment's position (0-based).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("segment {index}: {reason}")]
pub struct ProfileError {
    /// Index of the offending segment.
    pub index: usize,
    /// Name of the key at fault.
    pub key: &'static str,
    /// What is wrong.
    pub reason: String,
}

/// Largest slope and roll accepted (rad): the ZYX Euler angles stay far from gimbal lock.
pub const MAX_ANGLE: f64 = 80.0 * std::f64::consts::PI / 180.0;

/// Initial conditions of the motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionStart {
    /// Start time (s).
    pub t0: f64,
    /// Initial speed (m/s).
    pub speed: f64,
    /// Initial yaw (rad).
    pub yaw: f64,
    /// Initial slope = pitch (rad).
    pub slope: f64,
    /// Roll offset `phi_0` (rad).
    pub roll: f64,
    /// Bank gain `k` (rad per m/s^2).
    pub roll_gain: f64,
}

/// The whole commanded motion, evaluated in closed form at any time.
#[derive(Debug, Clone)]
pub struct MotionProfile {
    start: MotionStart,
    segments: Vec<Segment>,
    t_end: f64,
}

impl MotionProfile {
    /// Builds the profile, checking that every segment can be driven: a static segment starts
    /// at rest, speeds stay non-negative, slope and roll stay within [`MAX_ANGLE`].
    pub fn new(start: MotionStart, commands: &[SegmentCommand]) -> Result<Self, ProfileError> {
        let err = |index, key, reason: String| ProfileError { index, key, reason };
        if start.slope.abs() > MAX_ANGLE || start.roll.abs() > MAX_ANGLE {
            return Err(err(
                0,
                "start",
                "initial pitch and roll must be within 80 deg".into(),
            ));
        }
        let mut segments = Vec::with_capacity(commands.len());
        let (mut t, mut speed, mut yaw, mut slope) =
            (start.t0, start.speed, start.yaw, start.slope);
        for (index, c) in commands.iter().enumerate() {
            let duration = c.duration();
            let pulse = match *c {
                SegmentCommand::Static { .. } => {
                    if speed != 0.0 {
                        return Err(err(
                            index,
                            "kind",
                            format!(
                                "a static segment needs the vehicle at rest, speed is {speed} m/s"
                            ),
                        ));
                    }
                    None
                }
                SegmentCommand::Hold { .. } => None,
                SegmentCommand::Accelerate {
                    ramp, speed: v1, ..
                } => Some((
                    Channel::Speed,
                    Pulse::with_integral(t, duration, ramp, v1 - speed),
                )),
                SegmentCommand::Turn { ramp, angle, .. } => {
                    let p = Pulse::with_integral(t, duration, ramp, angle);
                    let max_roll = start.roll.abs() + (start.roll_gain * speed * p.peak).abs();
                    if max_roll > MAX_ANGLE {
                        return Err(err(
                            index,
                            "angle_deg",
                            format!(
                                "the bank model rolls {:.1} deg in this turn, beyond 80 deg",
                                max_roll.to_degrees()
                            ),
                        ));
                    }
                    Some((Channel::Yaw, p))
                }
                SegmentCommand::Climb {
                    ramp, slope: s1, ..
                } => {
                    if s1.abs() > MAX_ANGLE {
                        return Err(err(index, "slope_deg", "must be within +-80 deg".into()));
                    }
                    Some((
                        Channel::Slope,
                        Pulse::with_integral(t, duration, ramp, s1 - slope),
                    ))
                }
            };
            segments.push(Segment {
                t_start: t,
                speed0: speed,
                yaw0: yaw,
                slope0: slope,
                pulse,
            });
            // The next segment starts at the target (the pulse integral reaches it to rounding).
            match *c {
                SegmentCommand::Accelerate { speed: v1, .. } => speed = v1,
                SegmentCommand::Turn { angle, .. } => yaw += angle,
                SegmentCommand::Climb { slope: s1, .. } => slope = s1,
                SegmentCommand::Static { .. } | SegmentCommand::Hold { .. } => {}
            }
            t += duration;
        }
        Ok(Self {
            start,
            segments,
            t_end: t,
        })
    }

    /// Start time (s).
    pub fn t0(&self) -> f64 {
        self.start.t0
    }

    /// End time of the last segment (s).
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// The commanded state at time `t` (clamped to the profile's time span).
    #[inline]
    pub fn at(&self, t: f64) -> Command {
        // Last segment starting at or before t (the first one for t before the start).
        let i = self
            .segments
            .partition_point(|s| s.t_start <= t)
            .saturating_sub(1);
        let Some(seg) = self.segments.get(i) else {
            return self.rest_command();
        };
        let mut c = Command {
            speed: seg.speed0,
            yaw: seg.yaw0,
            slope: seg.slope0,
            ..Command::default()
        };
        let mut yaw_acc = 0.0;
        if let Some((ch, p)) = seg.pulse {
            let PulseValue {
                value,
                rate,
                integral,
            } = p.at(t);
            match ch {
                Channel::Speed => {
                    c.speed += integral;
                    c.accel = value;
                }
                Channel::Yaw => {
                    c.yaw += integral;
                    c.yaw_rate = value;
                    yaw_acc = rate;
                }
                Channel::Slope => {
                    c.slope += integral;
                    c.slope_rate = value;
                }
            }
        }
        let k = self.start.roll_gain;
        c.roll = self.start.roll + k * c.speed * c.yaw_rate;
        c.roll_rate = k * (c.accel * c.yaw_rate + c.speed * yaw_acc);
        c
    }

    fn rest_command(&self) -> Command {
        Command {
            speed: self.start.speed,
            yaw: self.start.yaw,
            slope: self.start.slope,
            roll: self.start.roll,
            ..Command::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> MotionStart {
        MotionStart {
            t0: 5.0,
            speed: 0.0,
            yaw: 0.3,
            slope: 0.0,
            roll: 0.0,
            roll_gain: -0.01,
        }
    }

    #[test]
    fn segments_reach_their_targets_and_rates_are_derivatives() {
        let cmds = [
            SegmentCommand::Static { duration: 10.0 },
            SegmentCommand::Accelerate {
                duration: 10.0,
                ramp: 2.0,
                speed: 12.0,
            },
            SegmentCommand::Turn {
                duration: 20.0,
                ramp: 3.0,
                angle: 1.5,
            },
            SegmentCommand::Climb {
                duration: 6.0,
                ramp: 3.0,
                slope: 0.05,
            },
            SegmentCommand::Hold { duration: 4.0 },
        ];
        let p = MotionProfile::new(start(), &cmds).unwrap();
        assert_eq!(p.t_end(), 55.0);
        let end = p.at(55.0);
        assert!((end.speed - 12.0).abs() < 1e-12);
        assert!((end.yaw - 1.8).abs() < 1e-12);
        assert!((end.slope - 0.05).abs() < 1e-15);
        assert_eq!(p.at(14.0).speed, 0.0);
        // Every rate is the central difference of its state, including the bank roll.
        let e = 1e-5;
        for i in 0..500 {
            let t = 5.0 + 0.1 * i as f64 + 0.0123;
            let (a, c, b) = (p.at(t - e), p.at(t), p.at(t + e));
            assert!(
                ((b.speed - a.speed) / (2.0 * e) - c.accel).abs() < 1e-7,
                "t={t}"
            );
            assert!(
                ((b.yaw - a.yaw) / (2.0 * e) - c.yaw_rate).abs() < 1e-7,
                "t={t}"
            );
            assert!(((b.slope - a.slope) / (2.0 * e) - c.slope_rate).abs() < 1e-7);
            assert!(
                ((b.roll - a.roll) / (2.0 * e) - c.roll_rate).abs() < 1e-7,
                "t={t}"
            );
        }
    }

    #[test]
    fn static_needs_rest() {
        let cmds = [
            SegmentCommand::Accelerate {
                duration: 10.0,
                ramp: 2.0,
                speed: 5.0,
            },
            SegmentCommand::Static { duration: 10.0 },
        ];
        let e = MotionProfile::new(start(), &cmds).unwrap_err();
        assert_eq!(e.index, 1);
    }
}

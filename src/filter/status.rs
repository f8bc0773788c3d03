//! What the aiding filter reports about itself at each epoch: its phase, what the alignment
//! waits for, which groups of the estimate are known, and the noise scale it uses.
//!
//! These are plain values (no filter internals), so the daemon's threads, the replay and the
//! IPC layer can carry them without depending on the filter's workings.

use crate::earth::Geodetic;

/// Where the filter is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhaseKind {
    /// Collecting stationary IMU data (or waiting for a position) to start.
    Levelling,
    /// Levelled and moving, waiting for the GNSS course to give the heading.
    AwaitingHeading,
    /// A reset was issued; waiting for the nominal to apply it.
    Resetting,
    /// The Kalman filter is running.
    Running,
}

/// Bits of [`AlignStatus::waiting_for`]: what the alignment still needs. Zero once the filter
/// runs.
pub mod align_wait {
    /// A GNSS fix (or a given position): nothing is known of where the vehicle is.
    pub const GNSS_FIX: u32 = 1 << 0;
    /// Rest: the vehicle is not (or not yet seen to be) stationary, so levelling cannot
    /// collect data, and it has not moved fast enough for a moving start either.
    pub const REST: u32 = 1 << 1;
    /// More stationary time for levelling (`alignment.level_time_s`).
    pub const LEVEL_TIME: u32 = 1 << 2;
    /// Motion: the GNSS course needs a horizontal speed above
    /// `alignment.min_course_speed_mps` (from velocities or from successive positions).
    pub const SPEED: u32 = 1 << 3;
    /// A heading: the course, a heading measurement, or gyrocompassing.
    pub const HEADING: u32 = 1 << 4;
    /// The nominal navigator has not yet applied the start (a correction in flight).
    pub const RESET: u32 = 1 << 5;

    /// The names of the bits of `w`, for logs and status lines ("gnss_fix+rest").
    pub fn describe(w: u32) -> String {
        const NAMES: [(u32, &str); 6] = [
            (GNSS_FIX, "gnss_fix"),
            (REST, "rest_or_motion"),
            (LEVEL_TIME, "level_time"),
            (SPEED, "course_speed"),
            (HEADING, "heading"),
            (RESET, "reset_applied"),
        ];
        let v: Vec<&str> = NAMES
            .iter()
            .filter(|(b, _)| w & b != 0)
            .map(|(_, n)| *n)
            .collect();
        if v.is_empty() {
            "nothing".to_string()
        } else {
            v.join("+")
        }
    }
}

/// Bits of [`AlignStatus::known`]: which groups of the estimate hold real values.
pub mod known {
    /// Position (latitude, longitude, height) and its sigma.
    pub const POSITION: u32 = 1 << 0;
    /// Velocity (NED) and its sigma.
    pub const VELOCITY: u32 = 1 << 1;
    /// Roll and pitch.
    pub const ATTITUDE: u32 = 1 << 2;
    /// Heading (yaw).
    pub const HEADING: u32 = 1 << 3;
    /// Every group.
    pub const ALL: u32 = POSITION | VELOCITY | ATTITUDE | HEADING;
}

/// The alignment's state at an epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AlignStatus {
    /// [`align_wait`] bits (0: aligned).
    pub waiting_for: u32,
    /// [`known`] bits.
    pub known: u32,
}

/// The noise the filter uses, as one-sigma ratios to the configured (datasheet) values: 1 is
/// the datasheet, above 1 the filter found the sensors noisier (vibration, unmodelled errors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseScale {
    /// Gyro white noise (angle random walk) in use / configured.
    pub gyro: f64,
    /// Accelerometer white noise (velocity random walk) in use / configured.
    pub accel: f64,
    /// GNSS position sigma in use / reported (after the configured scale and floor), the
    /// robust weight of the latest fix included.
    pub gnss_pos: f64,
    /// GNSS velocity sigma in use / reported.
    pub gnss_vel: f64,
}

impl NoiseScale {
    /// Everything at the configured values.
    pub const ONE: NoiseScale = NoiseScale {
        gyro: 1.0,
        accel: 1.0,
        gnss_pos: 1.0,
        gnss_vel: 1.0,
    };
}

impl Default for NoiseScale {
    fn default() -> Self {
        Self::ONE
    }
}

/// What is known while the filter aligns (before it runs), for a useful solution from the
/// first fix: the position of the latest fix (antenna position: the lever arm cannot be applied
/// while the heading is unknown, so its sigma includes the lever arm's horizontal length), its
/// velocity, and the levelled roll and pitch. Unknown values are `NaN`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AligningEstimate {
    /// Time of the latest fix (s; `NaN` without one).
    pub t_fix: f64,
    /// Position (`NaN` fields without a fix).
    pub pos: Geodetic,
    /// One-sigma position NED (m).
    pub sigma_pos_n_m: [f64; 3],
    /// Velocity NED (m/s).
    pub v_n_mps: [f64; 3],
    /// One-sigma velocity NED (m/s).
    pub sigma_v_n_mps: [f64; 3],
    /// Levelled roll and pitch (rad).
    pub roll_pitch_rad: [f64; 2],
    /// Their one-sigma (rad).
    pub sigma_roll_pitch_rad: [f64; 2],
}

impl AligningEstimate {
    /// Nothing known.
    pub const NONE: AligningEstimate = AligningEstimate {
        t_fix: f64::NAN,
        pos: Geodetic {
            lat: f64::NAN,
            lon: f64::NAN,
            h: f64::NAN,
        },
        sigma_pos_n_m: [f64::NAN; 3],
        v_n_mps: [f64::NAN; 3],
        sigma_v_n_mps: [f64::NAN; 3],
        roll_pitch_rad: [f64::NAN; 2],
        sigma_roll_pitch_rad: [f64::NAN; 2],
    };
}

/// Status of the solution at an epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    /// Phase.
    pub phase: PhaseKind,
    /// A GNSS position was accepted within the last 2 s.
    pub aided: bool,
    /// Time since the last accepted GNSS position (s; infinite before the first).
    pub coasting_s: f64,
    /// The stationary detector reports rest.
    pub stationary: bool,
    /// Total rejected measurements so far.
    pub rejected_total: u64,
    /// The alignment: what it waits for, what is known.
    pub align: AlignStatus,
    /// The noise in use against the configured.
    pub noise: NoiseScale,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wait_bits_are_distinct_and_named() {
        let all = [
            align_wait::GNSS_FIX,
            align_wait::REST,
            align_wait::LEVEL_TIME,
            align_wait::SPEED,
            align_wait::HEADING,
            align_wait::RESET,
        ];
        let mut or = 0;
        for b in all {
            assert_eq!(b.count_ones(), 1);
            assert_eq!(or & b, 0);
            or |= b;
        }
        assert_eq!(align_wait::describe(0), "nothing");
        assert_eq!(
            align_wait::describe(align_wait::GNSS_FIX | align_wait::SPEED),
            "gnss_fix+course_speed"
        );
        assert_eq!(known::ALL.count_ones(), 4);
    }
}

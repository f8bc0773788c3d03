//! Words for the bit fields and codes of the messages, for people reading `navd-echo`, logs
//! and status lines.

use std::fmt;

use super::abi::{LatencyPercentiles, health_flags, solution_flags, solution_valid};

/// The names of the [`solution_flags`] bits, in bit order.
pub const SOLUTION_FLAG_NAMES: [(u32, &str); 7] = [
    (solution_flags::ALIGNING, "aligning"),
    (solution_flags::ALIGNED, "aligned"),
    (solution_flags::GNSS_AIDED, "gnss_aided"),
    (solution_flags::COASTING, "coasting"),
    (solution_flags::STATIONARY, "stationary"),
    (solution_flags::IMU_LOST, "imu_lost"),
    (solution_flags::INVALID, "invalid"),
];

/// The names of the [`solution_valid`] bits (also those of `NavStatus::align_known`), in bit
/// order.
pub const SOLUTION_VALID_NAMES: [(u32, &str); 4] = [
    (solution_valid::POSITION, "position"),
    (solution_valid::VELOCITY, "velocity"),
    (solution_valid::ATTITUDE, "attitude"),
    (solution_valid::HEADING, "heading"),
];

/// The names of the [`health_flags`] bits, in bit order.
pub const HEALTH_FLAG_NAMES: [(u32, &str); 5] = [
    (health_flags::IMU_OK, "imu_ok"),
    (health_flags::GNSS_OK, "gnss_ok"),
    (health_flags::ALIGNED, "aligned"),
    (health_flags::IMU_LOST, "imu_lost"),
    (health_flags::DEGRADED, "degraded"),
];

/// A flag word shown as the names of its set bits separated by `|` (`-` when none is set);
/// bits without a name are shown as one hexadecimal number at the end.
#[derive(Debug, Clone, Copy)]
pub struct FlagWords {
    bits: u32,
    names: &'static [(u32, &'static str)],
}

impl FlagWords {
    /// [`NavSolution::flags`](super::abi::NavSolution::flags) in words.
    pub fn solution(bits: u32) -> Self {
        Self {
            bits,
            names: &SOLUTION_FLAG_NAMES,
        }
    }

    /// [`NavSolution::valid`](super::abi::NavSolution::valid) (or
    /// [`NavStatus::align_known`](super::abi::NavStatus::align_known)) in words.
    pub fn valid(bits: u32) -> Self {
        Self {
            bits,
            names: &SOLUTION_VALID_NAMES,
        }
    }

    /// [`NavStatus::health`](super::abi::NavStatus::health) in words.
    pub fn health(bits: u32) -> Self {
        Self {
            bits,
            names: &HEALTH_FLAG_NAMES,
        }
    }
}

impl fmt::Display for FlagWords {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut rest = self.bits;
        let mut first = true;
        for &(bit, name) in self.names {
            if self.bits & bit != 0 {
                if !first {
                    f.write_str("|")?;
                }
                f.write_str(name)?;
                first = false;
                rest &= !bit;
            }
        }
        if rest != 0 {
            if !first {
                f.write_str("|")?;
            }
            write!(f, "{rest:#x}")?;
            first = false;
        }
        if first {
            f.write_str("-")?;
        }
        Ok(())
    }
}

/// The filter phase ([`NavSolution::phase`](super::abi::NavSolution::phase)) in words:
/// `levelling`, `awaiting_heading`, `resetting`, `running`, or `phase<n>` for another code.
pub fn phase_name(phase: u32) -> std::borrow::Cow<'static, str> {
    match phase {
        0 => "levelling".into(),
        1 => "awaiting_heading".into(),
        2 => "resetting".into(),
        3 => "running".into(),
        p => format!("phase{p}").into(),
    }
}

/// Latency percentiles in microseconds, one line:
/// `p50 2.3 p90 3.6 p99 6.4 p99.9 14.7 max 27.9 us (n 1001)`.
pub fn percentiles_us(l: &LatencyPercentiles) -> String {
    let us = |ns: u64| ns as f64 * 1e-3;
    format!(
        "p50 {:.1} p90 {:.1} p99 {:.1} p99.9 {:.1} max {:.1} us (n {})",
        us(l.p50_ns),
        us(l.p90_ns),
        us(l.p99_ns),
        us(l.p999_ns),
        us(l.max_ns),
        l.count
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bit_has_its_own_name_and_unknown_bits_show() {
        // The tables cover distinct single bits from bit 0 up.
        for (i, (bit, _)) in SOLUTION_FLAG_NAMES.iter().enumerate() {
            assert_eq!(*bit, 1 << i);
        }
        for (i, (bit, _)) in HEALTH_FLAG_NAMES.iter().enumerate() {
            assert_eq!(*bit, 1 << i);
        }
        assert_eq!(FlagWords::solution(0).to_string(), "-");
        let f = solution_flags::ALIGNED | solution_flags::GNSS_AIDED | solution_flags::STATIONARY;
        assert_eq!(
            FlagWords::solution(f).to_string(),
            "aligned|gnss_aided|stationary"
        );
        assert_eq!(
            FlagWords::solution(solution_flags::INVALID | 1 << 9 | 1 << 31).to_string(),
            "invalid|0x80000200"
        );
        assert_eq!(FlagWords::health(1 << 8).to_string(), "0x100");
        assert_eq!(
            FlagWords::health(health_flags::IMU_OK | health_flags::DEGRADED).to_string(),
            "imu_ok|degraded"
        );
        assert_eq!(phase_name(3), "running");
        assert_eq!(phase_name(9), "phase9");
    }
}

//! GNSS measurements as the navigation filter consumes them.
//!
//! A [`GnssFix`] is one receiver solution: the position of the *antenna* (not of the IMU), its
//! one-sigma uncertainty resolved in the local north-east-down frame, and optionally the
//! antenna velocity relative to the Earth with its uncertainty. It is produced by the truth
//! simulator ([`crate::sim`]) and, later, by the file readers and the live receiver source, so
//! that the filter sees one type whatever the origin.
//!
//! Two times are carried: `t`, the instant the receiver measured (the epoch the solution
//! refers to, in the IMU clock), and `t_arrival`, when the solution became available to the
//! navigation system (`t + latency`). A filter must apply the fix at `t` (by buffering the IMU or
//! by propagating the measurement), while a real-time driver can only see it from `t_arrival`.

use nalgebra::Vector3;

use crate::earth::Geodetic;

/// Antenna velocity relative to the Earth, resolved in NED, with its one-sigma uncertainty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssVelocity {
    /// Antenna velocity `[v_N, v_E, v_D]` (m/s).
    pub v_n: Vector3<f64>,
    /// One-sigma uncertainty of each component (m/s).
    pub sigma_v_n: Vector3<f64>,
}

/// One GNSS position (and optionally velocity) solution of the antenna.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssFix {
    /// Measurement time (s): the instant the solution refers to.
    pub t: f64,
    /// Time the solution was delivered (s), `t` plus the receiver latency.
    pub t_arrival: f64,
    /// Antenna position (geodetic, WGS-84).
    pub pos: Geodetic,
    /// One-sigma position uncertainty along north, east and down (m).
    pub sigma_pos_n: Vector3<f64>,
    /// Antenna velocity, when the receiver reports one.
    pub vel: Option<GnssVelocity>,
}

impl GnssFix {
    /// True when every number in the fix is finite, the latitude is within +-90 deg, the sigmas
    /// are positive and the arrival is not before the measurement. A fix that fails this check
    /// must be rejected before it reaches a filter.
    pub fn is_valid(&self) -> bool {
        let pos_ok =
            self.pos.is_valid() && self.sigma_pos_n.iter().all(|s| s.is_finite() && *s > 0.0);
        let vel_ok = self.vel.is_none_or(|v| {
            v.v_n.iter().all(|x| x.is_finite())
                && v.sigma_v_n.iter().all(|s| s.is_finite() && *s > 0.0)
        });
        pos_ok && vel_ok && self.t.is_finite() && self.t_arrival >= self.t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix() -> GnssFix {
        GnssFix {
            t: 1.0,
            t_arrival: 1.05,
            pos: Geodetic::from_degrees(30.0, 114.0, 20.0),
            sigma_pos_n: Vector3::new(1.5, 1.5, 2.0),
            vel: Some(GnssVelocity {
                v_n: Vector3::new(1.0, 2.0, 0.0),
                sigma_v_n: Vector3::repeat(0.05),
            }),
        }
    }

    #[test]
    fn validity_rejects_bad_numbers() {
        assert!(fix().is_valid());
        let mut f = fix();
        f.sigma_pos_n.z = 0.0;
        assert!(!f.is_valid());
        let mut f = fix();
        f.t_arrival = 0.9;
        assert!(!f.is_valid());
        let mut f = fix();
        f.vel.as_mut().unwrap().v_n.x = f64::NAN;
        assert!(!f.is_valid());
        let mut f = fix();
        f.vel = None;
        assert!(f.is_valid());
    }
}

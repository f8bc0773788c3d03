//! Smooth trapezoidal pulses: the time shape of every commanded rate in the simulator.
//!
//! A pulse of peak `P`, duration `T` and ramp time `R` (`0 < 2R <= T`) rises from 0 to `P` over
//! `R`, holds `P`, and falls back to 0 over the last `R`. The ramps are *cycloidal*:
//!
//! `s(u) = u - sin(2 pi u) / (2 pi)`, `u in [0, 1]`,
//!
//! whose first and second derivatives `s'(u) = 1 - cos(2 pi u)` and
//! `s''(u) = 2 pi sin(2 pi u)` vanish at both ends. The pulse is therefore C2 everywhere (its
//! third derivative jumps at the ramp ends), so a quantity defined from it and its first
//! derivative (the roll of the bank model uses the yaw acceleration) is still C1, and the
//! quadrature of the IMU increments converges at its design order.
//!
//! Everything is closed form: the value, its derivative and its integral from the pulse start.
//! `integral_{0}^{u} s = u^2 / 2 + (cos(2 pi u) - 1) / (4 pi^2)`, so each ramp contributes
//! `P R / 2` and the whole pulse integrates to `P (T - R)`.

use std::f64::consts::PI;

/// One smooth trapezoidal pulse (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// Start time (s).
    pub t0: f64,
    /// Duration `T` (s), > 0.
    pub duration: f64,
    /// Ramp time `R` (s), `0 < 2R <= T`.
    pub ramp: f64,
    /// Plateau value `P` (any unit per second: m/s^2, rad/s).
    pub peak: f64,
}

/// Value, time derivative and integral of a pulse at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PulseValue {
    /// Pulse value.
    pub value: f64,
    /// Its time derivative.
    pub rate: f64,
    /// Its integral from the pulse start.
    pub integral: f64,
}

/// Ramp shape `s(u)`.
#[inline]
fn s(u: f64) -> f64 {
    u - (2.0 * PI * u).sin() / (2.0 * PI)
}

/// `ds/du`.
#[inline]
fn ds(u: f64) -> f64 {
    1.0 - (2.0 * PI * u).cos()
}

/// `integral_0^u s`.
#[inline]
fn int_s(u: f64) -> f64 {
    0.5 * u * u + ((2.0 * PI * u).cos() - 1.0) / (4.0 * PI * PI)
}

impl Pulse {
    /// The pulse with the given timing that integrates to `total` over its duration:
    /// `P = total / (T - R)`.
    pub fn with_integral(t0: f64, duration: f64, ramp: f64, total: f64) -> Self {
        Self {
            t0,
            duration,
            ramp,
            peak: total / (duration - ramp),
        }
    }

    /// Integral of the whole pulse, `P (T - R)`.
    pub fn total(&self) -> f64 {
        self.peak * (self.duration - self.ramp)
    }

    /// Value, derivative and integral at time `t` (zero before the start; after the end the
    /// value and derivative are zero and the integral is [`Pulse::total`]).
    #[inline]
    pub fn at(&self, t: f64) -> PulseValue {
        let (p, big_t, r) = (self.peak, self.duration, self.ramp);
        let tau = t - self.t0;
        if tau <= 0.0 {
            PulseValue::default()
        } else if tau < r {
            let u = tau / r;
            PulseValue {
                value: p * s(u),
                rate: p * ds(u) / r,
                integral: p * r * int_s(u),
            }
        } else if tau <= big_t - r {
            PulseValue {
                value: p,
                rate: 0.0,
                integral: p * (0.5 * r + (tau - r)),
            }
        } else if tau < big_t {
            let u = (big_t - tau) / r;
            PulseValue {
                value: p * s(u),
                rate: -p * ds(u) / r,
                integral: p * (big_t - r) - p * r * int_s(u),
            }
        } else {
            PulseValue {
                value: 0.0,
                rate: 0.0,
                integral: self.total(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pulse() -> Pulse {
        Pulse::with_integral(10.0, 8.0, 2.0, 3.0)
    }

    #[test]
    fn integral_matches_numerical_quadrature() {
        // Fine midpoint sums of the value against the closed-form integral, at several times.
        let p = pulse();
        let n = 200_000;
        for &t_end in &[10.5, 12.0, 14.0, 16.7, 18.0, 20.0] {
            let h = (t_end - 9.0) / n as f64;
            let sum: f64 = (0..n)
                .map(|i| p.at(9.0 + (i as f64 + 0.5) * h).value * h)
                .sum();
            assert!((sum - p.at(t_end).integral).abs() < 1e-9, "t={t_end}");
        }
        assert!((p.at(30.0).integral - 3.0).abs() < 1e-15);
    }

    #[test]
    fn derivative_matches_finite_difference_and_is_continuous() {
        let p = pulse();
        let e = 1e-6;
        for &t in &[10.3, 11.0, 11.99, 13.0, 16.5, 17.9] {
            let fd = (p.at(t + e).value - p.at(t - e).value) / (2.0 * e);
            assert!((fd - p.at(t).rate).abs() < 1e-6, "t={t}");
        }
        // C2 at the joins: value continuous, first and second derivatives vanish on both sides.
        for &t in &[10.0, 12.0, 16.0, 18.0] {
            let (a, b) = (p.at(t - 1e-7), p.at(t + 1e-7));
            assert!((a.value - b.value).abs() < 1e-9);
            assert!(a.rate.abs() < 1e-5 && b.rate.abs() < 1e-5, "t={t}");
        }
    }

    #[test]
    fn plateau_holds_the_peak() {
        let p = pulse();
        assert!((p.peak - 0.5).abs() < 1e-15);
        assert_eq!(p.at(14.0).value, 0.5);
        assert_eq!(p.at(9.0).value, 0.0);
        assert_eq!(p.at(19.0).value, 0.0);
    }
}

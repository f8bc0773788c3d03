//! The IMU's millisecond counter against the time-tag's clock: a straight line fitted by least
//! squares, `t = offset_s + seconds_per_tick * (t_ms - t0_ms)`, `t` in seconds since the log
//! was opened.
//!
//! The points are the tag's records: at `tick_ms` after the opening the log held
//! `file_position` bytes, so the last whole line before that position had been received; its
//! `t_ms` is paired with `tick_ms / 1000`. When several records find the same line, the first
//! (earliest) is used: the later ones only say that no newer line had arrived. The residuals
//! are the logging computer's write schedule and the transport delay (a few ms); the line
//! through them gives every sample a time with no millisecond quantisation of its own beyond
//! the counter's, and every interval `seconds_per_tick * (difference of ticks)`.
//!
//! The fitted times carry the mean delay between sampling and writing, a constant of a few ms
//! that no tag can reveal.

/// A least-squares line through (counter, time) points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickFit {
    /// Counter value at the origin of the line (the first sample's) (ms).
    pub t0_ms: u32,
    /// Time at `t0_ms` (s since the log was opened).
    pub offset_s: f64,
    /// Seconds per counter millisecond (1e-3 for a perfect counter).
    pub seconds_per_tick: f64,
    /// Number of points fitted.
    pub points: usize,
    /// Root mean square of the residuals (s).
    pub rms_residual_s: f64,
    /// Largest residual magnitude (s).
    pub max_residual_s: f64,
}

impl TickFit {
    /// Fits `(t_ms, t_s)` points with the line's origin at `t0_ms`; `None` with fewer than two
    /// distinct counter values.
    pub fn fit(t0_ms: u32, points: &[(u32, f64)]) -> Option<Self> {
        let n = points.len() as f64;
        let x = |t: u32| f64::from(t) - f64::from(t0_ms);
        let mx = points.iter().map(|p| x(p.0)).sum::<f64>() / n;
        let my = points.iter().map(|p| p.1).sum::<f64>() / n;
        let sxx: f64 = points.iter().map(|p| (x(p.0) - mx).powi(2)).sum();
        let sxy: f64 = points.iter().map(|p| (x(p.0) - mx) * (p.1 - my)).sum();
        if points.len() < 2 || sxx <= 0.0 {
            return None;
        }
        let b = sxy / sxx;
        let a = my - b * mx;
        let mut fit = Self {
            t0_ms,
            offset_s: a,
            seconds_per_tick: b,
            points: points.len(),
            rms_residual_s: 0.0,
            max_residual_s: 0.0,
        };
        let mut ss = 0.0;
        for &(t, y) in points {
            let r = y - fit.time_s(t);
            ss += r * r;
            fit.max_residual_s = fit.max_residual_s.max(r.abs());
        }
        fit.rms_residual_s = (ss / n).sqrt();
        Some(fit)
    }

    /// Time of counter value `t_ms` (s since the log was opened).
    #[inline]
    pub fn time_s(&self, t_ms: u32) -> f64 {
        self.offset_s + self.seconds_per_tick * (f64::from(t_ms) - f64::from(self.t0_ms))
    }

    /// Rate of the counter against the tag's clock, in parts per million: positive when a
    /// counter millisecond lasts longer than a millisecond of the tag's clock.
    pub fn drift_ppm(&self) -> f64 {
        crate::units::ratio_to_ppm(self.seconds_per_tick / 1e-3 - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_line() {
        // A counter 20 ppm slow, 12 ms behind.
        let pts: Vec<(u32, f64)> = (0..50)
            .map(|k| {
                let t = 1000 + 37 * k;
                (t, 0.012 + 1.00002e-3 * f64::from(t - 1000))
            })
            .collect();
        let f = TickFit::fit(1000, &pts).unwrap();
        assert!((f.offset_s - 0.012).abs() < 1e-12);
        assert!((f.drift_ppm() - 20.0).abs() < 1e-6, "{}", f.drift_ppm());
        assert!(f.rms_residual_s < 1e-12 && f.max_residual_s < 1e-12);
        assert!((f.time_s(1100) - (0.012 + 0.100002)).abs() < 1e-12);
    }

    #[test]
    fn needs_two_distinct_ticks() {
        assert!(TickFit::fit(0, &[(5, 1.0)]).is_none());
        assert!(TickFit::fit(0, &[(5, 1.0), (5, 1.1)]).is_none());
        assert!(TickFit::fit(0, &[]).is_none());
    }
}

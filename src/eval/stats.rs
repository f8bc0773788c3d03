//! Statistics of the errors over a time window: RMS, maximum and mean of each component, and
//! the NEES consistency figures.

use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

use super::epoch::EpochError;
use crate::units::rad_to_deg;

/// Statistics of one error component over a window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ComponentStats {
    /// Root mean square, `sqrt(sum(x^2) / n)`.
    pub rms: f64,
    /// Largest absolute value.
    pub max_abs: f64,
    /// Time of the largest absolute value (s).
    pub t_max_s: f64,
    /// Mean (signed; for the norms, the mean norm).
    pub mean: f64,
}

/// Running sums of one component.
#[derive(Debug, Clone, Copy)]
struct Acc {
    n: u64,
    sum: f64,
    sum_sq: f64,
    max_abs: f64,
    t_max: f64,
}

impl Default for Acc {
    fn default() -> Self {
        Self {
            n: 0,
            sum: 0.0,
            sum_sq: 0.0,
            max_abs: f64::NEG_INFINITY,
            t_max: f64::NAN,
        }
    }
}

impl Acc {
    fn add(&mut self, t: f64, x: f64) {
        self.n += 1;
        self.sum += x;
        self.sum_sq += x * x;
        if x.abs() > self.max_abs {
            self.max_abs = x.abs();
            self.t_max = t;
        }
    }

    fn stats(&self) -> ComponentStats {
        let n = self.n as f64;
        ComponentStats {
            rms: (self.sum_sq / n).sqrt(),
            max_abs: if self.n == 0 { f64::NAN } else { self.max_abs },
            t_max_s: self.t_max,
            mean: self.sum / n,
        }
    }
}

/// Names of the error components, in [`ErrorStats`] field order (units in the suffix).
pub const COMPONENTS: [&str; 17] = [
    "pos_n_m",
    "pos_e_m",
    "pos_d_m",
    "pos_hor_m",
    "pos_3d_m",
    "vel_n_mps",
    "vel_e_mps",
    "vel_d_mps",
    "vel_hor_mps",
    "vel_3d_mps",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "att_n_deg",
    "att_e_deg",
    "att_d_deg",
    "att_3d_deg",
];

/// Error statistics of a window, one entry per component (truth minus estimate). `hor` is
/// the horizontal norm `sqrt(n^2 + e^2)`, `3d` the norm of all three; `roll`/`pitch`/`yaw` are
/// the Euler-angle differences, `att_*` the components of the rotation vector `phi_n`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Position error, north (m).
    pub pos_n_m: ComponentStats,
    /// Position error, east (m).
    pub pos_e_m: ComponentStats,
    /// Position error, down (m).
    pub pos_d_m: ComponentStats,
    /// Horizontal position error `sqrt(n^2 + e^2)` (m).
    pub pos_hor_m: ComponentStats,
    /// 3D position error (m).
    pub pos_3d_m: ComponentStats,
    /// Velocity error, north (m/s).
    pub vel_n_mps: ComponentStats,
    /// Velocity error, east (m/s).
    pub vel_e_mps: ComponentStats,
    /// Velocity error, down (m/s).
    pub vel_d_mps: ComponentStats,
    /// Horizontal velocity error (m/s).
    pub vel_hor_mps: ComponentStats,
    /// 3D velocity error (m/s).
    pub vel_3d_mps: ComponentStats,
    /// Roll difference (deg).
    pub roll_deg: ComponentStats,
    /// Pitch difference (deg).
    pub pitch_deg: ComponentStats,
    /// Yaw difference, wrapped (deg).
    pub yaw_deg: ComponentStats,
    /// Attitude error `phi_n` about north (deg).
    pub att_n_deg: ComponentStats,
    /// Attitude error `phi_n` about east (deg).
    pub att_e_deg: ComponentStats,
    /// Attitude error `phi_n` about down (deg).
    pub att_d_deg: ComponentStats,
    /// Attitude error angle `|phi_n|` (deg).
    pub att_3d_deg: ComponentStats,
}

impl ErrorStats {
    /// The components with their names, in [`COMPONENTS`] order.
    pub fn rows(&self) -> [(&'static str, &ComponentStats); 17] {
        let s = [
            &self.pos_n_m,
            &self.pos_e_m,
            &self.pos_d_m,
            &self.pos_hor_m,
            &self.pos_3d_m,
            &self.vel_n_mps,
            &self.vel_e_mps,
            &self.vel_d_mps,
            &self.vel_hor_mps,
            &self.vel_3d_mps,
            &self.roll_deg,
            &self.pitch_deg,
            &self.yaw_deg,
            &self.att_n_deg,
            &self.att_e_deg,
            &self.att_d_deg,
            &self.att_3d_deg,
        ];
        std::array::from_fn(|i| (COMPONENTS[i], s[i]))
    }

    fn from_array(a: [ComponentStats; 17]) -> Self {
        let [
            pos_n_m,
            pos_e_m,
            pos_d_m,
            pos_hor_m,
            pos_3d_m,
            vel_n_mps,
            vel_e_mps,
            vel_d_mps,
            vel_hor_mps,
            vel_3d_mps,
            roll_deg,
            pitch_deg,
            yaw_deg,
            att_n_deg,
            att_e_deg,
            att_d_deg,
            att_3d_deg,
        ] = a;
        Self {
            pos_n_m,
            pos_e_m,
            pos_d_m,
            pos_hor_m,
            pos_3d_m,
            vel_n_mps,
            vel_e_mps,
            vel_d_mps,
            vel_hor_mps,
            vel_3d_mps,
            roll_deg,
            pitch_deg,
            yaw_deg,
            att_n_deg,
            att_e_deg,
            att_d_deg,
            att_3d_deg,
        }
    }
}

/// The two-sided chi-square interval that holds a consistent filter's NEES with probability
/// `confidence`: `[Q(alpha/2), Q(1 - alpha/2)]`, `alpha = 1 - confidence`, `Q` the chi-square
/// quantile with `dof` degrees of freedom.
pub fn chi2_interval(dof: u32, confidence: f64) -> (f64, f64) {
    let d = ChiSquared::new(f64::from(dof)).expect("dof > 0");
    let alpha = 1.0 - confidence;
    (d.inverse_cdf(0.5 * alpha), d.inverse_cdf(1.0 - 0.5 * alpha))
}

/// Confidence of the NEES interval.
pub const NEES_CONFIDENCE: f64 = 0.95;

/// NEES consistency of one block over a window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NeesStats {
    /// Degrees of freedom (3 per block, 9 for all).
    pub dof: u32,
    /// Epochs with a usable covariance (the others are left out).
    pub epochs: u64,
    /// Time-average NEES (a consistent filter: about `dof`).
    pub mean: f64,
    /// Lower end of the two-sided 95 % chi-square interval.
    pub lower: f64,
    /// Upper end of the two-sided 95 % chi-square interval.
    pub upper: f64,
    /// Fraction of epochs with `lower <= NEES <= upper` (a consistent filter: about 0.95).
    pub frac_inside: f64,
    /// Fraction below `lower` (too pessimistic a covariance shows here).
    pub frac_below: f64,
    /// Fraction above `upper` (too optimistic a covariance shows here).
    pub frac_above: f64,
}

#[derive(Debug, Clone, Copy)]
struct NeesAcc {
    dof: u32,
    lower: f64,
    upper: f64,
    n: u64,
    sum: f64,
    below: u64,
    above: u64,
}

impl NeesAcc {
    fn new(dof: u32) -> Self {
        let (lower, upper) = chi2_interval(dof, NEES_CONFIDENCE);
        Self {
            dof,
            lower,
            upper,
            n: 0,
            sum: 0.0,
            below: 0,
            above: 0,
        }
    }

    fn add(&mut self, x: f64) {
        if x.is_nan() {
            return;
        }
        self.n += 1;
        self.sum += x;
        self.below += u64::from(x < self.lower);
        self.above += u64::from(x > self.upper);
    }

    fn stats(&self) -> NeesStats {
        let n = self.n as f64;
        NeesStats {
            dof: self.dof,
            epochs: self.n,
            mean: self.sum / n,
            lower: self.lower,
            upper: self.upper,
            frac_inside: (self.n - self.below - self.above) as f64 / n,
            frac_below: self.below as f64 / n,
            frac_above: self.above as f64 / n,
        }
    }
}

/// NEES consistency of a window: per block and all nine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NeesReport {
    /// Position (3 dof).
    pub pos: NeesStats,
    /// Velocity (3 dof).
    pub vel: NeesStats,
    /// Attitude `phi_n` (3 dof).
    pub att: NeesStats,
    /// All nine, block-diagonal covariance (9 dof).
    pub all: NeesStats,
}

/// Accumulates the statistics of one window.
#[derive(Debug, Clone)]
pub struct WindowAcc {
    /// Window start (s).
    pub t0: f64,
    /// Window end (s).
    pub t1: f64,
    comps: [Acc; 17],
    nees: [NeesAcc; 4],
    interpolated: u64,
    first: f64,
    last: f64,
}

impl WindowAcc {
    /// An empty window `[t0, t1]`.
    pub fn new(t0: f64, t1: f64) -> Self {
        Self {
            t0,
            t1,
            comps: [Acc::default(); 17],
            nees: [
                NeesAcc::new(3),
                NeesAcc::new(3),
                NeesAcc::new(3),
                NeesAcc::new(9),
            ],
            interpolated: 0,
            first: f64::NAN,
            last: f64::NAN,
        }
    }

    /// True when `t` is in the window (ends included).
    pub fn contains(&self, t: f64) -> bool {
        self.t0 <= t && t <= self.t1
    }

    /// Number of epochs added.
    pub fn epochs(&self) -> u64 {
        self.comps[0].n
    }

    /// Adds one epoch.
    pub fn add(&mut self, e: &EpochError) {
        let t = e.t;
        if self.epochs() == 0 {
            self.first = t;
        }
        self.last = t;
        self.interpolated += u64::from(e.interpolated);
        let (p, v, a) = (e.err.dr_n, e.err.dv_n, e.err.phi_n);
        let a_deg = a.map(rad_to_deg);
        let values = [
            p.x,
            p.y,
            p.z,
            p.x.hypot(p.y),
            p.norm(),
            v.x,
            v.y,
            v.z,
            v.x.hypot(v.y),
            v.norm(),
            rad_to_deg(e.d_euler[0]),
            rad_to_deg(e.d_euler[1]),
            rad_to_deg(e.d_euler[2]),
            a_deg.x,
            a_deg.y,
            a_deg.z,
            a_deg.norm(),
        ];
        for (acc, x) in self.comps.iter_mut().zip(values) {
            acc.add(t, x);
        }
        for (acc, x) in self.nees.iter_mut().zip(e.nees) {
            acc.add(x);
        }
    }

    /// The window's report; `with_nees` false when the nav file has no covariance.
    pub fn report(&self, with_nees: bool) -> WindowReport {
        WindowReport {
            t0_s: self.t0,
            t1_s: self.t1,
            epochs: self.epochs(),
            interpolated: self.interpolated,
            first_t_s: self.first,
            last_t_s: self.last,
            errors: ErrorStats::from_array(self.comps.map(|c| c.stats())),
            nees: with_nees.then(|| NeesReport {
                pos: self.nees[0].stats(),
                vel: self.nees[1].stats(),
                att: self.nees[2].stats(),
                all: self.nees[3].stats(),
            }),
        }
    }
}

/// The statistics of one window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowReport {
    /// Requested start (s; the first evaluated epoch for the default window).
    pub t0_s: f64,
    /// Requested end (s; the last evaluated epoch for the default window).
    pub t1_s: f64,
    /// Epochs evaluated in the window.
    pub epochs: u64,
    /// Of them, epochs where the truth was interpolated.
    pub interpolated: u64,
    /// First epoch in the window (s).
    pub first_t_s: f64,
    /// Last epoch in the window (s).
    pub last_t_s: f64,
    /// Error statistics.
    pub errors: ErrorStats,
    /// NEES consistency (`None` when the nav file has no covariance).
    pub nees: Option<NeesReport>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi_square_interval_matches_published_quantiles() {
        // Tables (e.g. NIST/SEMATECH e-Handbook, 1.3.6.7.4): chi2(3) 0.025 = 0.216, 0.975 =
        // 9.348; chi2(9) 0.025 = 2.700, 0.975 = 19.023.
        let (l3, u3) = chi2_interval(3, 0.95);
        assert!(
            (l3 - 0.216).abs() < 5e-4 && (u3 - 9.348).abs() < 5e-4,
            "{l3} {u3}"
        );
        let (l9, u9) = chi2_interval(9, 0.95);
        assert!(
            (l9 - 2.700).abs() < 5e-4 && (u9 - 19.023).abs() < 5e-4,
            "{l9} {u9}"
        );
    }
}

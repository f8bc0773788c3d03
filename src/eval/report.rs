//! The evaluation report: every number, serialisable to JSON with stable keys, and a text
//! table.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use serde::Serialize;

use super::error::EvalError;
use super::stats::{NeesStats, WindowReport};

/// How the nav rows were matched to the truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MatchingReport {
    /// Time tolerance for taking a truth sample as it is (s).
    pub time_tolerance_s: f64,
    /// Longest truth gap interpolated across (s; `None`: exact matching only).
    pub max_gap_s: Option<f64>,
    /// Data rows in the nav file.
    pub nav_rows: u64,
    /// Nav rows before the first truth sample (not evaluated).
    pub before_truth: u64,
    /// Nav rows after the last truth sample (not evaluated).
    pub after_truth: u64,
    /// Nav rows matched to the truth.
    pub matched: u64,
    /// Of them, matched to a truth sample within the tolerance.
    pub exact: u64,
    /// Of them, matched to interpolated truth.
    pub interpolated: u64,
    /// Matched rows skipped because the filter was not running (`--skip-phase-before-running`).
    pub skipped_phase: u64,
    /// Matched rows evaluated.
    pub evaluated: u64,
    /// First truth time (s).
    pub truth_t0_s: f64,
    /// Last truth time (s).
    pub truth_t1_s: f64,
    /// First nav time (s).
    pub nav_t0_s: f64,
    /// Last nav time (s).
    pub nav_t1_s: f64,
}

/// The chi-square intervals the NEES is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NeesIntervals {
    /// Probability of the interval (0.95).
    pub confidence: f64,
    /// `"two_sided"`: `[Q(0.025), Q(0.975)]` of the chi-square distribution.
    pub kind: &'static str,
    /// Interval for one block (3 degrees of freedom).
    pub dof3: [f64; 2],
    /// Interval for all nine (9 degrees of freedom).
    pub dof9: [f64; 2],
}

/// Everything `navd-eval` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Truth file as given.
    pub truth_file: String,
    /// Its format (`filtered`, `nav_csv`, `kfgins`).
    pub truth_format: &'static str,
    /// Nav file as given.
    pub nav_file: String,
    /// Its format.
    pub nav_format: &'static str,
    /// The error convention: `"truth_minus_estimate"`.
    pub convention: &'static str,
    /// Time matching.
    pub matching: MatchingReport,
    /// NEES intervals (also in every window's NEES figures).
    pub nees_interval: NeesIntervals,
    /// One entry per window, in the order given (the whole overlap when none was given).
    pub windows: Vec<WindowReport>,
}

/// A number in about 7 significant digits, fixed-point unless very small or very large.
fn num(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "-".to_owned()
        } else {
            format!("{x}")
        };
    }
    let a = x.abs();
    if a == 0.0 {
        "0".to_owned()
    } else if !(1e-4..1e7).contains(&a) {
        format!("{x:.4e}")
    } else {
        let decimals = (6 - a.log10().floor() as i32).clamp(0, 9) as usize;
        format!("{x:.decimals$}")
    }
}

/// A time in milliseconds (IMU epochs are a few milliseconds apart).
fn ts(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "-".to_owned()
    }
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1} %", 100.0 * x)
    } else {
        "-".to_owned()
    }
}

impl Report {
    /// The report as text tables (what `navd-eval` prints).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let m = &self.matching;
        let _ = writeln!(
            s,
            "truth: {} ({}), {} .. {} s",
            self.truth_file,
            self.truth_format,
            ts(m.truth_t0_s),
            ts(m.truth_t1_s)
        );
        let _ = writeln!(
            s,
            "nav:   {} ({}), {} .. {} s, {} rows",
            self.nav_file,
            self.nav_format,
            ts(m.nav_t0_s),
            ts(m.nav_t1_s),
            m.nav_rows
        );
        let _ = writeln!(
            s,
            "matched {} rows ({} at a truth sample within {} s, {} interpolated); {} before and {} \
             after the truth; {} skipped before the filter ran; {} evaluated",
            m.matched,
            m.exact,
            m.time_tolerance_s,
            m.interpolated,
            m.before_truth,
            m.after_truth,
            m.skipped_phase,
            m.evaluated
        );
        let _ = writeln!(
            s,
            "errors are truth minus estimate: position NED at the estimate, attitude phi_n with \
             C_true = exp([phi_n x]) C_est; roll/pitch/yaw are Euler-angle differences"
        );
        for w in &self.windows {
            let _ = writeln!(
                s,
                "\nwindow {} .. {} s: {} epochs ({} .. {} s, {} interpolated)",
                ts(w.t0_s),
                ts(w.t1_s),
                w.epochs,
                ts(w.first_t_s),
                ts(w.last_t_s),
                w.interpolated
            );
            let _ = writeln!(
                s,
                "{:<12} {:>14} {:>14} {:>14} {:>14}",
                "component", "rms", "max_abs", "t_max_s", "mean"
            );
            for (name, c) in w.errors.rows() {
                let _ = writeln!(
                    s,
                    "{:<12} {:>14} {:>14} {:>14} {:>14}",
                    name,
                    num(c.rms),
                    num(c.max_abs),
                    ts(c.t_max_s),
                    num(c.mean)
                );
            }
            match &w.nees {
                None => {
                    let _ = writeln!(s, "NEES: not available (the nav file has no covariance)");
                }
                Some(n) => {
                    let _ = writeln!(
                        s,
                        "NEES (block-diagonal; inside = within the two-sided {} % chi-square \
                         interval)",
                        100.0 * self.nees_interval.confidence
                    );
                    let _ = writeln!(
                        s,
                        "{:<6} {:>4} {:>9} {:>10} {:>8} {:>8} {:>8} {:>8} {:>8}",
                        "block",
                        "dof",
                        "epochs",
                        "mean",
                        "lower",
                        "upper",
                        "inside",
                        "below",
                        "above"
                    );
                    let rows: [(&str, &NeesStats); 4] = [
                        ("pos", &n.pos),
                        ("vel", &n.vel),
                        ("att", &n.att),
                        ("all", &n.all),
                    ];
                    for (name, x) in rows {
                        let _ = writeln!(
                            s,
                            "{:<6} {:>4} {:>9} {:>10} {:>8.3} {:>8.3} {:>8} {:>8} {:>8}",
                            name,
                            x.dof,
                            x.epochs,
                            num(x.mean),
                            x.lower,
                            x.upper,
                            pct(x.frac_inside),
                            pct(x.frac_below),
                            pct(x.frac_above)
                        );
                    }
                }
            }
        }
        s
    }

    /// The report as pretty-printed JSON (non-finite numbers and missing parts are `null`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the report serialises")
    }

    /// Writes [`Self::to_json`] to `path`.
    pub fn write_json(&self, path: &Path) -> Result<(), EvalError> {
        let err = |source| EvalError::Write {
            file: path.display().to_string(),
            source,
        };
        let mut f = std::fs::File::create(path).map_err(err)?;
        f.write_all(self.to_json().as_bytes()).map_err(err)?;
        f.write_all(b"\n").map_err(err)
    }
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_keep_seven_significant_digits() {
        assert_eq!(num(1.0), "1.000000");
        assert_eq!(num(-123.456789), "-123.4568");
        assert_eq!(num(0.00123456789), "0.001234568");
        assert_eq!(num(1e-7), "1.0000e-7");
        assert_eq!(num(f64::NAN), "-");
        assert_eq!(num(0.0), "0");
    }
}

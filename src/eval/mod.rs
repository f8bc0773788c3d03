//! Evaluation of a navigation solution against the truth, behind `navd-eval`: errors per
//! component, their RMS and maxima over time windows, and the consistency of the filter's
//! covariance (NEES).
//!
//! The nav file (a filtered CSV, a nav CSV or KF-GINS nav text) is read row by row and each row
//! is matched to the truth at the same time ([`matching`]: a truth sample within a tolerance,
//! else linear/slerp interpolation across short truth gaps). Both files stream: memory does not
//! grow with their length (except for the series kept for a plot).
//!
//! Errors are **truth minus estimate** (the crate's convention, see [`epoch`]); NEES uses the
//! filtered file's covariance blocks rebuilt from sigmas and correlations.
//!
//! ```no_run
//! use navd::eval::{EvalOptions, evaluate_files};
//! let ev = evaluate_files("truth.csv".as_ref(), "nav.csv".as_ref(), &EvalOptions::default())?;
//! println!("{}", ev.report.to_text());
//! # Ok::<(), navd::eval::EvalError>(())
//! ```

pub mod epoch;
pub mod error;
pub mod matching;
pub mod plot;
pub mod report;
pub mod source;
pub mod stats;

use std::io::BufRead;
use std::path::Path;

pub use epoch::EpochError;
pub use error::EvalError;
pub use plot::ErrorSeries;
pub use report::{MatchingReport, NeesIntervals, Report};
pub use source::{Sample, TrajectoryFormat, TrajectoryReader};
pub use stats::{ComponentStats, ErrorStats, NeesReport, NeesStats, WindowReport};

use crate::filter::aiding::PhaseKind;
use matching::{TruthAt, TruthCursor};
use stats::{NEES_CONFIDENCE, WindowAcc, chi2_interval};

/// Default time tolerance for matching a nav row to a truth sample (s).
pub const DEFAULT_TIME_TOLERANCE_S: f64 = 1e-6;
/// Default longest truth gap to interpolate across (s).
pub const DEFAULT_MAX_GAP_S: f64 = 0.1;

/// How to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// Windows `[t0, t1]` (s, ends included, in the files' clock); empty: one window over
    /// every evaluated epoch.
    pub windows: Vec<(f64, f64)>,
    /// A truth sample within this of a nav row's time is used as it is (s).
    pub time_tolerance_s: f64,
    /// Longest truth gap interpolated across (s); `None`: every nav row inside the truth's
    /// span needs a truth sample within the tolerance.
    pub max_gap_s: Option<f64>,
    /// Leave out every epoch whose filter phase is not "running" (filtered files only).
    pub skip_phase_before_running: bool,
    /// Keep the per-epoch errors for a plot ([`Evaluation::series`]).
    pub keep_series: bool,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            windows: Vec::new(),
            time_tolerance_s: DEFAULT_TIME_TOLERANCE_S,
            max_gap_s: Some(DEFAULT_MAX_GAP_S),
            skip_phase_before_running: false,
            keep_series: false,
        }
    }
}

impl EvalOptions {
    fn check(&self) -> Result<(), EvalError> {
        for &(t0, t1) in &self.windows {
            let reason = if !(t0.is_finite() && t1.is_finite()) {
                Some("the ends must be finite")
            } else if t0 >= t1 {
                Some("the start must be before the end")
            } else {
                None
            };
            if let Some(reason) = reason {
                return Err(EvalError::BadWindow {
                    t0_s: t0,
                    t1_s: t1,
                    reason,
                });
            }
        }
        if !(self.time_tolerance_s >= 0.0 && self.time_tolerance_s.is_finite()) {
            return Err(EvalError::Options(
                "the time tolerance must be a finite number >= 0",
            ));
        }
        if let Some(g) = self.max_gap_s {
            if g.is_nan() || g <= 0.0 {
                return Err(EvalError::Options("the interpolation limit must be > 0"));
            }
        }
        Ok(())
    }
}

/// The result of an evaluation.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Every number.
    pub report: Report,
    /// The per-epoch errors, when [`EvalOptions::keep_series`] was set.
    pub series: Option<ErrorSeries>,
}

/// Evaluates the nav file `nav` against the truth file `truth`.
pub fn evaluate_files(
    truth: &Path,
    nav: &Path,
    opts: &EvalOptions,
) -> Result<Evaluation, EvalError> {
    let t = TrajectoryReader::open(truth)?;
    let n = TrajectoryReader::open(nav)?;
    evaluate(
        t,
        &truth.display().to_string(),
        n,
        &nav.display().to_string(),
        opts,
    )
}

/// Evaluates the trajectory `nav` (named `nav_file` in errors and the report) against `truth`.
pub fn evaluate<R1: BufRead, R2: BufRead>(
    truth: TrajectoryReader<R1>,
    truth_file: &str,
    nav: TrajectoryReader<R2>,
    nav_file: &str,
    opts: &EvalOptions,
) -> Result<Evaluation, EvalError> {
    opts.check()?;
    let truth_format = truth.format();
    let nav_format = nav.format();
    let has_cov = nav_format == TrajectoryFormat::Filtered;
    if opts.skip_phase_before_running && !has_cov {
        return Err(EvalError::NoPhase {
            file: nav_file.to_owned(),
            format: nav_format.name(),
        });
    }
    let mut cursor = TruthCursor::new(truth, truth_file, opts.time_tolerance_s, opts.max_gap_s);
    let mut windows: Vec<WindowAcc> = if opts.windows.is_empty() {
        vec![WindowAcc::new(f64::NEG_INFINITY, f64::INFINITY)]
    } else {
        opts.windows
            .iter()
            .map(|&(t0, t1)| WindowAcc::new(t0, t1))
            .collect()
    };
    let mut series = opts.keep_series.then(ErrorSeries::default);
    let mut m = MatchingReport {
        time_tolerance_s: opts.time_tolerance_s,
        max_gap_s: opts.max_gap_s,
        nav_rows: 0,
        before_truth: 0,
        after_truth: 0,
        matched: 0,
        exact: 0,
        interpolated: 0,
        skipped_phase: 0,
        evaluated: 0,
        truth_t0_s: f64::NAN,
        truth_t1_s: f64::NAN,
        nav_t0_s: f64::NAN,
        nav_t1_s: f64::NAN,
    };
    let (mut first, mut last) = (f64::NAN, f64::NAN);
    for sample in nav {
        let s = sample?;
        let t = s.state.t;
        if m.nav_rows > 0 && t <= m.nav_t1_s {
            return Err(EvalError::NotIncreasing {
                file: nav_file.to_owned(),
                line: s.line,
                t_s: t,
                prev_s: m.nav_t1_s,
            });
        }
        if m.nav_rows == 0 {
            m.nav_t0_s = t;
        }
        m.nav_rows += 1;
        m.nav_t1_s = t;
        let (truth_state, interpolated) = match cursor.at(t, nav_file, s.line)? {
            TruthAt::Before => {
                m.before_truth += 1;
                continue;
            }
            TruthAt::After => {
                m.after_truth += 1;
                continue;
            }
            TruthAt::Sample(x) => (x, false),
            TruthAt::Interpolated(x) => (x, true),
        };
        m.matched += 1;
        if interpolated {
            m.interpolated += 1;
        } else {
            m.exact += 1;
        }
        if opts.skip_phase_before_running && s.phase != Some(PhaseKind::Running) {
            m.skipped_phase += 1;
            continue;
        }
        m.evaluated += 1;
        if m.evaluated == 1 {
            first = t;
        }
        last = t;
        let e = EpochError::new(&truth_state, &s, interpolated);
        for w in windows.iter_mut().filter(|w| w.contains(t)) {
            w.add(&e);
        }
        if let Some(series) = series.as_mut() {
            series.push(&e);
        }
    }
    cursor.drain()?;
    if m.nav_rows == 0 {
        return Err(EvalError::NoRows {
            file: nav_file.to_owned(),
        });
    }
    let Some((t0, t1)) = cursor.span() else {
        return Err(EvalError::NoRows {
            file: truth_file.to_owned(),
        });
    };
    (m.truth_t0_s, m.truth_t1_s) = (t0, t1);
    if m.matched == 0 {
        return Err(EvalError::NoOverlap {
            truth_file: truth_file.to_owned(),
            truth_t0_s: t0,
            truth_t1_s: t1,
            nav_file: nav_file.to_owned(),
            nav_t0_s: m.nav_t0_s,
            nav_t1_s: m.nav_t1_s,
        });
    }
    if m.evaluated == 0 {
        return Err(EvalError::NothingLeft {
            matched: m.matched,
            skipped: m.skipped_phase,
        });
    }
    let mut reports = Vec::with_capacity(windows.len());
    for w in &windows {
        if w.epochs() == 0 {
            return Err(EvalError::EmptyWindow {
                t0_s: w.t0,
                t1_s: w.t1,
                first_s: first,
                last_s: last,
            });
        }
        let mut r = w.report(has_cov);
        if opts.windows.is_empty() {
            (r.t0_s, r.t1_s) = (first, last);
        }
        reports.push(r);
    }
    let (l3, u3) = chi2_interval(3, NEES_CONFIDENCE);
    let (l9, u9) = chi2_interval(9, NEES_CONFIDENCE);
    let report = Report {
        truth_file: truth_file.to_owned(),
        truth_format: truth_format.name(),
        nav_file: nav_file.to_owned(),
        nav_format: nav_format.name(),
        convention: "truth_minus_estimate",
        matching: m,
        nees_interval: NeesIntervals {
            confidence: NEES_CONFIDENCE,
            kind: "two_sided",
            dof3: [l3, u3],
            dof9: [l9, u9],
        },
        windows: reports,
    };
    Ok(Evaluation { report, series })
}

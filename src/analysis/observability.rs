//! Observability over a run (`navd-analyze observability --run FILE`): reads the degrees of
//! observability the filter wrote into its filtered CSV (`obs_*` columns, one value per
//! window, see [`crate::filter::config::AidingConfig::observability_window_s`]) and summarises
//! them per error state.

use std::path::Path;

use super::plot::{Panel, PlotError, Series, plot_panels};
use crate::errstate::layout::state_name;
use crate::filter::aiding::PhaseKind;
use crate::formats::{FilteredReader, ReadError};

/// Degrees of observability at the end of each window of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservabilityRun {
    /// Number of error states in the run (15 or 21).
    pub states: usize,
    /// End time of each window (s).
    pub t: Vec<f64>,
    /// `degree[k][i]`: degree of state `i` over window `k`.
    pub degree: Vec<[f64; 21]>,
}

/// Summary of one state over the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSummary {
    /// Mean degree.
    pub mean: f64,
    /// Largest degree.
    pub max: f64,
    /// Share of the windows with a degree at or above the threshold.
    pub observable_share: f64,
}

/// Why the run could not be analysed.
#[derive(Debug, thiserror::Error)]
pub enum ObservabilityError {
    /// The file could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The file has no window with degrees (the filter never ran, or observability was off).
    #[error(
        "{0}: no degree of observability in the file (did the filter run with observability_window_s > 0?)"
    )]
    Empty(String),
    /// Plotting failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl ObservabilityRun {
    /// Reads the windows of a filtered CSV: one sample each time the degrees change while the
    /// filter runs.
    pub fn from_file(path: &Path) -> Result<Self, ObservabilityError> {
        let mut out = Self {
            states: 0,
            t: Vec::new(),
            degree: Vec::new(),
        };
        let mut last = [f64::NAN; 21];
        for rec in FilteredReader::open(path)? {
            let row = rec?.row;
            if row.phase != PhaseKind::Running {
                continue;
            }
            let o = row.observability;
            let n = o.iter().take_while(|x| x.is_finite()).count();
            if n < 15 {
                continue;
            }
            if o[..n] != last[..n] {
                out.states = out.states.max(n);
                out.t.push(row.nav.t_s);
                out.degree.push(o);
                last = o;
            }
        }
        if out.t.is_empty() {
            return Err(ObservabilityError::Empty(path.display().to_string()));
        }
        Ok(out)
    }

    /// Mean, maximum and share of windows at or above `threshold` for each state.
    pub fn summary(&self, threshold: f64) -> Vec<StateSummary> {
        (0..self.states)
            .map(|i| {
                let v: Vec<f64> = self.degree.iter().map(|d| d[i]).collect();
                let n = v.len() as f64;
                StateSummary {
                    mean: v.iter().sum::<f64>() / n,
                    max: v.iter().copied().fold(0.0, f64::max),
                    observable_share: v.iter().filter(|x| **x >= threshold).count() as f64 / n,
                }
            })
            .collect()
    }

    /// A text table of [`Self::summary`].
    pub fn report(&self, threshold: f64) -> String {
        let mut s = format!(
            "{} windows, {:.1} .. {:.1} s; observable = degree >= {threshold}\nstate              mean     max   observable\n",
            self.t.len(),
            self.t.first().copied().unwrap_or(0.0),
            self.t.last().copied().unwrap_or(0.0),
        );
        for (i, r) in self.summary(threshold).iter().enumerate() {
            s.push_str(&format!(
                "{:<16} {:>6.3}  {:>6.3}   {:>6.1} %\n",
                state_name(i),
                r.mean,
                r.max,
                100.0 * r.observable_share
            ));
        }
        s
    }

    /// Plots the degrees over time, one panel per state slot.
    pub fn plot(&self, path: &Path, title: &str) -> Result<(), ObservabilityError> {
        let slots = [
            "position",
            "velocity",
            "attitude",
            "accelerometer bias",
            "gyro bias",
            "accelerometer scale factor",
            "gyro scale factor",
        ];
        let panels: Vec<Panel> = (0..self.states / 3)
            .map(|slot| Panel {
                title: format!("{} observability", slots[slot]),
                y_label: "degree".into(),
                series: (0..3)
                    .map(|a| {
                        let i = 3 * slot + a;
                        Series {
                            label: state_name(i),
                            points: self
                                .t
                                .iter()
                                .zip(&self.degree)
                                .map(|(t, d)| (*t, d[i]))
                                .collect(),
                            light: false,
                        }
                    })
                    .collect(),
            })
            .collect();
        plot_panels(path, title, "time (s)", &panels)?;
        Ok(())
    }
}

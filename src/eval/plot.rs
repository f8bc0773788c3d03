//! The error plot: position, velocity and attitude errors per NED component with their
//! +-3-sigma bounds, a 3 x 3 grid of panels.

use std::path::Path;

use super::epoch::EpochError;
use crate::analysis::plot::{
    Band, BandedPanel, Panel, PlotError, Series, decimate_band, decimate_min_max, plot_grid,
};
use crate::units::rad_to_deg;

/// Points per panel after decimation (min/max per run of epochs).
const BUCKETS: usize = 1500;

/// The per-epoch errors and sigmas kept for plotting (single precision, which is plenty for
/// a picture and halves the memory: 80 bytes per epoch).
#[derive(Debug, Clone, Default)]
pub struct ErrorSeries {
    t: Vec<f64>,
    err: Vec<[f32; 9]>,
    sigma: Vec<[f32; 9]>,
}

impl ErrorSeries {
    /// Appends one epoch.
    pub fn push(&mut self, e: &EpochError) {
        self.t.push(e.t);
        self.err.push(e.errors9().map(|x| x as f32));
        self.sigma.push(e.sigma.map(|x| x as f32));
    }

    /// Number of epochs.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when no epoch was kept.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Draws the 3 x 3 grid (rows: position (m), velocity (m/s), attitude `phi_n` (deg);
    /// columns: north, east, down) into a PNG at `path`. Errors are truth minus estimate; the
    /// shaded band is +-3 sigma of the nav file's covariance (absent without one).
    pub fn plot(&self, path: &Path, title: &str) -> Result<(), PlotError> {
        let blocks = [
            ("position", "m", 1.0),
            ("velocity", "m/s", 1.0),
            ("attitude", "deg", rad_to_deg(1.0)),
        ];
        let axes = ["north", "east", "down"];
        let mut panels = Vec::with_capacity(9);
        for (k, (block, unit, scale)) in blocks.iter().enumerate() {
            for (a, axis) in axes.iter().enumerate() {
                let i = 3 * k + a;
                let points: Vec<(f64, f64)> = self
                    .t
                    .iter()
                    .zip(&self.err)
                    .map(|(t, e)| (*t, f64::from(e[i]) * scale))
                    .collect();
                let bounds: Vec<(f64, f64, f64)> = self
                    .t
                    .iter()
                    .zip(&self.sigma)
                    .map(|(t, s)| {
                        let b = 3.0 * f64::from(s[i]) * scale;
                        (*t, -b, b)
                    })
                    .collect();
                let has_bounds = bounds.iter().any(|b| b.2.is_finite());
                panels.push(BandedPanel {
                    panel: Panel {
                        title: format!("{block} error, {axis}"),
                        y_label: (*unit).to_owned(),
                        series: vec![Series {
                            label: "truth - estimate".to_owned(),
                            points: decimate_min_max(&points, BUCKETS),
                            light: false,
                        }],
                    },
                    bands: if has_bounds {
                        vec![Band {
                            label: "+-3 sigma".to_owned(),
                            points: decimate_band(&bounds, BUCKETS),
                        }]
                    } else {
                        Vec::new()
                    },
                });
            }
        }
        plot_grid(path, title, "time (s)", 3, &panels)
    }
}

//! PNG line plots of time series, in stacked panels, with plotters.
//!
//! Text needs a TrueType font: the first of `$NAVD_FONT` and the usual DejaVu/Liberation paths
//! that exists is loaded once (Debian package `fonts-dejavu-core`).

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

/// A failure to draw a plot.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// No TrueType font could be found for the labels.
    #[error(
        "no TrueType font found for plot labels: install fonts-dejavu-core or set NAVD_FONT to a .ttf file"
    )]
    NoFont,
    /// The drawing backend failed (for example the file could not be written).
    #[error("drawing {path}: {msg}")]
    Draw {
        /// Output file.
        path: String,
        /// The backend's message.
        msg: String,
    },
}

const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Registers the labels' font (`sans-serif`) with plotters, once per process; every plot of
/// the crate calls it before drawing text.
pub fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<bool> = OnceLock::new();
    let ok = *FONT.get_or_init(|| {
        let candidates = std::env::var("NAVD_FONT")
            .ok()
            .into_iter()
            .chain(FONT_PATHS.iter().map(|s| s.to_string()));
        for path in candidates {
            if let Ok(bytes) = std::fs::read(&path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    });
    if ok { Ok(()) } else { Err(PlotError::NoFont) }
}

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed-looking (thin, lighter) when true, e.g. for sigma bounds.
    pub light: bool,
}

/// One panel: a title, a y-axis label and its lines.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// Y-axis label (with unit).
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn range_of(points: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = points
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-300 {
        let pad = lo.abs().max(1e-12) * 0.1;
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// A shaded band between a lower and an upper curve, drawn beneath a panel's lines (for
/// example the +-3-sigma bounds of an error). Points whose bounds are not finite break it.
#[derive(Debug, Clone)]
pub struct Band {
    /// Legend label.
    pub label: String,
    /// (x, lower, upper) points, in increasing x.
    pub points: Vec<(f64, f64, f64)>,
}

/// A panel with bands beneath its lines.
#[derive(Debug, Clone)]
pub struct BandedPanel {
    /// The panel (title, y label, lines).
    pub panel: Panel,
    /// Bands, drawn first, in the panel's colours from the last one backwards.
    pub bands: Vec<Band>,
}

/// Reduces `points` to at most about `2 * buckets` points that keep the shape of the curve:
/// the points are cut into `buckets` runs of equal count and each run is replaced by its
/// minimum and its maximum, in their order (non-finite values are left out; a run without
/// finite values leaves a gap). Fewer than `2 * buckets` points are returned as they are.
pub fn decimate_min_max(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets || buckets == 0 {
        return points.to_vec();
    }
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for run in points.chunks(per) {
        let finite = run.iter().filter(|p| p.1.is_finite());
        let lo = finite.clone().min_by(|a, b| a.1.total_cmp(&b.1));
        let hi = finite.max_by(|a, b| a.1.total_cmp(&b.1));
        match (lo, hi) {
            (Some(lo), Some(hi)) if lo.0 <= hi.0 => out.extend([*lo, *hi]),
            (Some(lo), Some(hi)) => out.extend([*hi, *lo]),
            _ => out.push((run[0].0, f64::NAN)),
        }
    }
    out
}

/// Reduces a band to at most about `buckets` points: each run of equal count becomes its first
/// x with the least lower and the greatest upper bound of the run (the envelope); a run
/// without finite bounds leaves a gap.
pub fn decimate_band(points: &[(f64, f64, f64)], buckets: usize) -> Vec<(f64, f64, f64)> {
    if points.len() <= buckets || buckets == 0 {
        return points.to_vec();
    }
    let per = points.len().div_ceil(buckets);
    points
        .chunks(per)
        .map(|run| {
            let finite = run.iter().filter(|p| p.1.is_finite() && p.2.is_finite());
            let lo = finite.clone().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = finite.map(|p| p.2).fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() {
                (run[0].0, lo, hi)
            } else {
                (run[0].0, f64::NAN, f64::NAN)
            }
        })
        .collect()
}

/// Draws `panels` stacked vertically into a PNG at `path`, sharing the x label.
pub fn plot_panels(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel],
) -> Result<(), PlotError> {
    let banded: Vec<BandedPanel> = panels
        .iter()
        .map(|p| BandedPanel {
            panel: p.clone(),
            bands: Vec::new(),
        })
        .collect();
    draw(path, title, x_label, 1, (1200, 330), &banded, true)
}

/// Draws `panels` in a grid of `columns` columns (filled row by row) into a PNG at `path`;
/// each panel is 600 x 330 pixels. Only the first panel has a legend (the panels of a grid
/// are expected to share their lines' meaning), so that the legend hides as little as possible.
pub fn plot_grid(
    path: &Path,
    title: &str,
    x_label: &str,
    columns: usize,
    panels: &[BandedPanel],
) -> Result<(), PlotError> {
    draw(
        path,
        title,
        x_label,
        columns.max(1),
        (600, 330),
        panels,
        false,
    )
}

fn draw(
    path: &Path,
    title: &str,
    x_label: &str,
    columns: usize,
    cell: (u32, u32),
    panels: &[BandedPanel],
    legend_everywhere: bool,
) -> Result<(), PlotError> {
    ensure_font()?;
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        msg: e.to_string(),
    };
    let rows = panels.len().div_ceil(columns).max(1);
    let size = (cell.0 * columns as u32, 60 + cell.1 * rows as u32);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 26))
        .map_err(|e| err(&e))?;
    let areas = root.split_evenly((rows, columns));
    for (index, (bp, area)) in panels.iter().zip(areas.iter()).enumerate() {
        let panel = &bp.panel;
        let xs = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .chain(bp.bands.iter().flat_map(|b| b.points.iter().map(|p| p.0)));
        let (x0, x1) = range_of(xs);
        let ys = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .chain(
                bp.bands
                    .iter()
                    .flat_map(|b| b.points.iter().flat_map(|p| [p.1, p.2])),
            );
        let (y0, y1) = range_of(ys);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(&panel.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, band) in bp.bands.iter().enumerate() {
            let color = COLORS[(COLORS.len() - 1 - i % COLORS.len()) % COLORS.len()];
            let runs = band
                .points
                .split(|p| !(p.1.is_finite() && p.2.is_finite()))
                .filter(|r| !r.is_empty());
            let polygons = runs.map(|run| {
                let outline: Vec<(f64, f64)> = run
                    .iter()
                    .map(|p| (p.0, p.2))
                    .chain(run.iter().rev().map(|p| (p.0, p.1)))
                    .collect();
                Polygon::new(outline, color.mix(0.25).filled())
            });
            chart
                .draw_series(polygons)
                .map_err(|e| err(&e))?
                .label(band.label.clone())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.25).filled())
                });
        }
        for (i, s) in panel.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let style = if s.light {
                color.mix(0.45).stroke_width(1)
            } else {
                color.stroke_width(2)
            };
            // A non-finite value breaks the line.
            let runs: Vec<&[(f64, f64)]> = s
                .points
                .split(|p| !p.1.is_finite())
                .filter(|r| !r.is_empty())
                .collect();
            for (k, run) in runs.iter().enumerate() {
                let drawn = chart
                    .draw_series(LineSeries::new(run.iter().copied(), style))
                    .map_err(|e| err(&e))?;
                if k == 0 {
                    drawn
                        .label(s.label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
                }
            }
        }
        if legend_everywhere || index == 0 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|e| err(&e))?;
        }
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_max_decimation_keeps_the_extremes_in_order() {
        let pts: Vec<(f64, f64)> = (0..1000)
            .map(|i| (i as f64, (i as f64 * 0.1).sin()))
            .collect();
        let d = decimate_min_max(&pts, 50);
        assert!(d.len() <= 100);
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
        let max = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max(&d), max(&pts));
        assert_eq!(min(&d), min(&pts));
        assert_eq!(decimate_min_max(&pts[..10], 50), pts[..10].to_vec());
    }

    #[test]
    fn band_decimation_keeps_the_envelope_and_gaps() {
        let mut pts: Vec<(f64, f64, f64)> = (0..1000)
            .map(|i| (i as f64, -(i as f64), i as f64))
            .collect();
        for p in &mut pts[100..300] {
            p.1 = f64::NAN;
        }
        let d = decimate_band(&pts, 100);
        assert_eq!(d.len(), 100);
        assert_eq!(d[99].2, 999.0);
        assert_eq!(d[99].1, -999.0);
        assert!(d[15].1.is_nan());
        assert_eq!(d[5].1, -59.0);
    }
}

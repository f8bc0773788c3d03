//! The latency distributions of the chains as cumulative distribution functions in one PNG:
//! x the latency (us, logarithmic axis), y the fraction of solutions received within it.

use std::path::Path;

use hdrhistogram::Histogram;
use plotters::prelude::*;

use crate::analysis::plot::{PlotError, ensure_font};

/// The CDF of `h`: for each recorded value (us, the top of its bucket), the fraction of
/// samples at or below it; empty for an empty histogram.
pub fn cdf_points(h: &Histogram<u64>) -> Vec<(f64, f64)> {
    if h.is_empty() {
        return Vec::new();
    }
    let n = h.len() as f64;
    let mut below = 0u64;
    h.iter_recorded()
        .map(|v| {
            below += v.count_at_value();
            (v.value_iterated_to() as f64 * 1e-3, below as f64 / n)
        })
        .collect()
}

/// Draws the CDFs of `chains` (label, histogram) into `path`.
pub fn plot_cdf(
    path: &Path,
    title: &str,
    chains: &[(&str, &Histogram<u64>)],
) -> Result<(), PlotError> {
    ensure_font()?;
    let err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        msg: e.to_string(),
    };
    let curves: Vec<(&str, Vec<(f64, f64)>)> = chains
        .iter()
        .map(|(label, h)| (*label, cdf_points(h)))
        .collect();
    let xs = curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.0));
    let lo = xs.clone().fold(f64::INFINITY, f64::min);
    let hi = xs.fold(0.0f64, f64::max);
    let (x0, x1) = if lo.is_finite() && hi > 0.0 {
        ((lo / 1.5).max(1e-3), hi * 1.5)
    } else {
        (1.0, 1e3)
    };
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), 0.0..1.0)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("latency IMU send -> solution received (us, log scale)")
        .y_desc("fraction of solutions")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| err(&e))?;
    let colors = [RGBColor(214, 39, 40), RGBColor(31, 119, 180)];
    for (i, (label, pts)) in curves.iter().enumerate() {
        let color = colors[i % colors.len()];
        // A step function: each value holds until the next one.
        let mut steps = Vec::with_capacity(2 * pts.len());
        let mut prev = 0.0;
        for &(x, y) in pts {
            steps.push((x, prev));
            steps.push((x, y));
            prev = y;
        }
        chart
            .draw_series(LineSeries::new(steps, color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(label.to_string())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::latency_bench::record::new_histogram;

    #[test]
    fn the_cdf_rises_to_one_at_the_largest_value() {
        let mut h = new_histogram();
        h.record_n(1_000, 3).unwrap();
        h.record_n(2_000, 1).unwrap();
        let c = cdf_points(&h);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].1, 0.75);
        assert_eq!(c[1].1, 1.0);
        assert!(c[0].0 >= 1.0 && c[1].0 >= 2.0);
        assert!(cdf_points(&new_histogram()).is_empty());
    }
}

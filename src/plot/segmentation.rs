//! One panel per sequence: the chosen signals over time with the state sequence
//! drawn as coloured bands behind them.

use super::{PlotError, PALETTE};
use crate::signal::TimeSeries;
use plotters::prelude::*;
use std::path::Path;

/// What one panel shows.
pub struct SegmentationPanel<'a> {
    /// Panel title (file stem).
    pub title: String,
    /// Signals.
    pub series: &'a TimeSeries,
    /// State per row.
    pub states: &'a [usize],
    /// Optional ground-truth label per row, drawn as a thin strip on top.
    pub truth: Option<&'a [i64]>,
}

/// At most this many points per line are drawn (a regular stride), to keep files small.
const MAX_POINTS: usize = 1500;

/// Draw all panels into one SVG file.
pub fn plot_segmentation(path: &Path, panels: &[SegmentationPanel<'_>]) -> Result<(), PlotError> {
    let err = |e: String| PlotError {
        path: path.to_path_buf(),
        reason: e,
    };
    let h = 180 * panels.len().max(1) as u32;
    let root = SVGBackend::new(path, (1100, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(areas) {
        let s = panel.series;
        if s.is_empty() {
            continue;
        }
        let (t0, t1) = (s.time[0], *s.time.last().unwrap_or(&s.time[0]));
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in &s.data {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        if hi <= lo {
            hi = lo + 1.0;
        }
        let pad = 0.05 * (hi - lo);
        let mut chart = ChartBuilder::on(&area)
            .caption(&panel.title, ("sans-serif", 14))
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(50)
            .build_cartesian_2d(t0..t1.max(t0 + 1e-9), (lo - pad)..(hi + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("time (s)")
            .label_style(("sans-serif", 10))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        // State bands.
        let mut start = 0;
        for i in 1..=s.len() {
            if i == s.len() || panel.states[i] != panel.states[start] {
                let (r, g, b) = PALETTE[panel.states[start] % PALETTE.len()];
                let x1 = if i == s.len() { t1 } else { s.time[i] };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(s.time[start], lo - pad), (x1, hi + pad)],
                        RGBColor(r, g, b).mix(0.25).filled(),
                    )))
                    .map_err(|e| err(e.to_string()))?;
                start = i;
            }
        }
        if let Some(truth) = panel.truth {
            let strip = 0.04 * (hi - lo + 2.0 * pad);
            let mut start = 0;
            for i in 1..=s.len() {
                if i == s.len() || truth[i] != truth[start] {
                    let (r, g, b) = PALETTE[(truth[start].rem_euclid(10)) as usize];
                    let x1 = if i == s.len() { t1 } else { s.time[i] };
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(s.time[start], hi + pad - strip), (x1, hi + pad)],
                            RGBColor(r, g, b).filled(),
                        )))
                        .map_err(|e| err(e.to_string()))?;
                    start = i;
                }
            }
        }
        let stride = s.len().div_ceil(MAX_POINTS).max(1);
        for c in 0..s.dim() {
            let color = Palette99::pick(c + 3).stroke_width(1);
            chart
                .draw_series(LineSeries::new(
                    (0..s.len())
                        .step_by(stride)
                        .map(|t| (s.time[t], s.row(t)[c])),
                    color,
                ))
                .map_err(|e| err(e.to_string()))?
                .label(s.columns[c].clone());
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

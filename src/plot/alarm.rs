//! Log-likelihood against threshold around an alarm (IMP book Fig. 6.11 style):
//! one panel per alarm, `L_t` and `θ(t)` over the skill's execution, with the
//! injection and the alarm marked.

use super::PlotError;
use plotters::prelude::*;
use std::path::Path;

/// One alarm panel.
#[derive(Debug, Clone)]
pub struct AlarmPanel {
    /// Title (anomaly type, diagnosis, outcome).
    pub title: String,
    /// Times, s.
    pub t: Vec<f64>,
    /// Cumulative log-likelihood.
    pub loglik: Vec<f64>,
    /// Threshold.
    pub threshold: Vec<f64>,
    /// Injection time, s (none for a false alarm).
    pub injected: Option<f64>,
    /// Alarm time, s.
    pub alarm: f64,
}

/// Draw the panels (two per row) into one SVG.
pub fn plot_alarms(path: &Path, panels: &[AlarmPanel]) -> Result<(), PlotError> {
    let err = |e: String| PlotError {
        path: path.to_path_buf(),
        reason: e,
    };
    let rows = panels.len().div_ceil(2).max(1);
    let root = SVGBackend::new(path, (1000, 240 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    for (p, area) in panels.iter().zip(root.split_evenly((rows, 2))) {
        let finite = |v: &&f64| v.is_finite();
        let lo = p
            .loglik
            .iter()
            .chain(&p.threshold)
            .filter(finite)
            .copied()
            .fold(f64::INFINITY, f64::min);
        let hi = p
            .loglik
            .iter()
            .chain(&p.threshold)
            .filter(finite)
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let (t0, t1) = match (p.t.first(), p.t.last()) {
            (Some(a), Some(b)) if b > a => (*a, *b),
            _ => continue,
        };
        if !(lo.is_finite() && hi.is_finite()) {
            continue;
        }
        let pad = 0.05 * (hi - lo).max(1.0);
        let mut chart = ChartBuilder::on(&area)
            .caption(&p.title, ("sans-serif", 13))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(52)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("log-likelihood")
            .light_line_style(WHITE)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let pts = |v: &[f64]| -> Vec<(f64, f64)> {
            p.t.iter()
                .zip(v)
                .filter(|(_, y)| y.is_finite())
                .map(|(x, y)| (*x, *y))
                .collect()
        };
        chart
            .draw_series(LineSeries::new(pts(&p.loglik), BLUE.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label("L_t");
        chart
            .draw_series(LineSeries::new(pts(&p.threshold), RED.stroke_width(1)))
            .map_err(|e| err(e.to_string()))?
            .label("μ − cσ");
        let vline = |x: f64, c: RGBColor| {
            PathElement::new(vec![(x, lo - pad), (x, hi + pad)], c.stroke_width(1))
        };
        if let Some(x) = p.injected {
            chart
                .draw_series(std::iter::once(vline(x, RGBColor(120, 120, 120))))
                .map_err(|e| err(e.to_string()))?;
        }
        chart
            .draw_series(std::iter::once(vline(p.alarm, RGBColor(214, 39, 40))))
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

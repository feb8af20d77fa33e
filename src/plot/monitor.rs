//! Cumulative log-likelihood `L_t` of nominal and anomalous executions against the
//! monitor's threshold band `μ(t) − c·σ(t)`, one panel per skill.

use super::PlotError;
use plotters::prelude::*;
use std::path::Path;

/// One skill's panel.
pub struct MonitorPanel {
    /// Skill label.
    pub skill: String,
    /// Seconds per modelled step.
    pub dt: f64,
    /// μ(t) over the plotted range.
    pub mean: Vec<f64>,
    /// θ(t) = μ − cσ.
    pub threshold: Vec<f64>,
    /// Curves of nominal executions.
    pub nominal: Vec<Vec<f64>>,
    /// Curves of anomalous executions.
    pub anomalous: Vec<Vec<f64>>,
}

/// Draw the panels into one SVG.
pub fn plot_monitor(path: &Path, panels: &[MonitorPanel]) -> Result<(), PlotError> {
    let err = |e: String| PlotError {
        path: path.to_path_buf(),
        reason: e,
    };
    let root = SVGBackend::new(path, (900, 260 * panels.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    for (p, area) in panels
        .iter()
        .zip(root.split_evenly((panels.len().max(1), 1)))
    {
        let all = p
            .nominal
            .iter()
            .chain(&p.anomalous)
            .chain([&p.mean, &p.threshold])
            .flat_map(|c| c.iter().copied())
            .filter(|v| v.is_finite());
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in all {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !(lo.is_finite() && hi > lo) {
            continue;
        }
        let steps = p
            .nominal
            .iter()
            .chain(&p.anomalous)
            .map(Vec::len)
            .max()
            .unwrap_or(1)
            .max(p.mean.len());
        let t_max = steps as f64 * p.dt;
        let mut chart = ChartBuilder::on(&area)
            .caption(format!("skill {}", p.skill), ("sans-serif", 14))
            .margin(8)
            .x_label_area_size(24)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_max, lo..hi)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("time since skill start (s)")
            .y_desc("cumulative log-likelihood")
            .label_style(("sans-serif", 10))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let line = |c: &[f64]| -> Vec<(f64, f64)> {
            c.iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(i, v)| (i as f64 * p.dt, *v))
                .collect()
        };
        for c in &p.nominal {
            chart
                .draw_series(LineSeries::new(line(c), RGBColor(31, 119, 180).mix(0.5)))
                .map_err(|e| err(e.to_string()))?;
        }
        for c in &p.anomalous {
            chart
                .draw_series(LineSeries::new(line(c), RGBColor(214, 39, 40).mix(0.8)))
                .map_err(|e| err(e.to_string()))?;
        }
        chart
            .draw_series(LineSeries::new(line(&p.mean), BLACK.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label("μ");
        chart
            .draw_series(LineSeries::new(line(&p.threshold), BLACK.stroke_width(1)))
            .map_err(|e| err(e.to_string()))?
            .label("μ − cσ");
    }
    root.present().map_err(|e| err(e.to_string()))
}

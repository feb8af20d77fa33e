//! Cumulative log-likelihood `L_t` of nominal and anomalous executions against the
//! monitor's threshold band `μ(t) − c·σ(t)`, one panel per skill.

use super::{DrawResult, PlotError};
use plotters::coord::Shift;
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
    let root = SVGBackend::new(path, (900, 260 * panels.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(PlotError::drawing(path))?;
    for (p, area) in panels
        .iter()
        .zip(root.split_evenly((panels.len().max(1), 1)))
    {
        if let Some((lo, hi)) = p.value_range() {
            p.draw(&area, lo..hi).map_err(PlotError::drawing(path))?;
        }
    }
    root.present().map_err(PlotError::drawing(path))
}

impl MonitorPanel {
    /// The range of every finite value drawn, if it is not a single value.
    fn value_range(&self) -> Option<(f64, f64)> {
        let all = self
            .nominal
            .iter()
            .chain(&self.anomalous)
            .chain([&self.mean, &self.threshold])
            .flat_map(|c| c.iter().copied())
            .filter(|v| v.is_finite());
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in all {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        (lo.is_finite() && hi > lo).then_some((lo, hi))
    }

    /// A curve's finite points against time since the skill started.
    fn line(&self, c: &[f64]) -> Vec<(f64, f64)> {
        c.iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(i, v)| (i as f64 * self.dt, *v))
            .collect()
    }

    fn draw(
        &self,
        area: &DrawingArea<SVGBackend<'_>, Shift>,
        y: std::ops::Range<f64>,
    ) -> DrawResult {
        let steps = self
            .nominal
            .iter()
            .chain(&self.anomalous)
            .map(Vec::len)
            .max()
            .unwrap_or(1)
            .max(self.mean.len());
        let t_max = steps as f64 * self.dt;
        let mut chart = ChartBuilder::on(area)
            .caption(format!("skill {}", self.skill), ("sans-serif", 14))
            .margin(8)
            .x_label_area_size(24)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_max, y)?;
        chart
            .configure_mesh()
            .x_desc("time since skill start (s)")
            .y_desc("cumulative log-likelihood")
            .label_style(("sans-serif", 10))
            .draw()?;
        for c in &self.nominal {
            chart.draw_series(LineSeries::new(
                self.line(c),
                RGBColor(31, 119, 180).mix(0.5),
            ))?;
        }
        for c in &self.anomalous {
            chart.draw_series(LineSeries::new(
                self.line(c),
                RGBColor(214, 39, 40).mix(0.8),
            ))?;
        }
        chart
            .draw_series(LineSeries::new(
                self.line(&self.mean),
                BLACK.stroke_width(2),
            ))?
            .label("μ");
        chart
            .draw_series(LineSeries::new(
                self.line(&self.threshold),
                BLACK.stroke_width(1),
            ))?
            .label("μ − cσ");
        Ok(())
    }
}

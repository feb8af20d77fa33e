//! SVG figures of an MS2L report: the distributions of the recorded linear and
//! angular velocities per iteration (the paper's Fig. 10), and the path of the
//! first test run of each policy on the training world's map.

use super::report::{Histogram, IterationReport, PathReport};
use crate::plot::{PlotError, PALETTE};
use crate::sim::ms2l::WorldMaps;
use plotters::prelude::*;
use std::path::Path;

fn perr(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |reason| PlotError {
        path: path.to_path_buf(),
        reason,
    }
}

/// Histograms of the recorded v (left) and ω (right), one outline per
/// iteration, normalised to fractions of that iteration's recordings.
pub fn plot_histograms(path: &Path, its: &[IterationReport]) -> Result<(), PlotError> {
    let err = perr(path);
    let root = SVGBackend::new(path, (1000, 380)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((1, 2));
    for (area, velocity) in areas.iter().zip([Velocity::Linear, Velocity::Angular]) {
        histogram_panel(area, its, velocity, path)?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

/// Which recorded velocity a histogram panel shows.
#[derive(Clone, Copy, PartialEq)]
enum Velocity {
    Linear,
    Angular,
}

impl Velocity {
    fn histogram(self, r: &IterationReport) -> Histogram {
        match self {
            Velocity::Linear => r.v_hist.clone(),
            Velocity::Angular => r.w_hist.clone(),
        }
    }

    fn caption(self) -> &'static str {
        match self {
            Velocity::Linear => "recorded linear velocity",
            Velocity::Angular => "recorded angular velocity",
        }
    }

    fn axis(self) -> &'static str {
        match self {
            Velocity::Linear => "v (m/s)",
            Velocity::Angular => "ω (rad/s)",
        }
    }
}

/// One panel of [`plot_histograms`]: the outline of `velocity`'s histogram
/// of every iteration (nothing without iterations).
fn histogram_panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    its: &[IterationReport],
    velocity: Velocity,
    path: &Path,
) -> Result<(), PlotError> {
    let err = perr(path);
    let hist = |r: &IterationReport| velocity.histogram(r);
    let Some(first) = its.first().map(hist) else {
        return Ok(());
    };
    let (lo, hi) = (first.lo, first.hi);
    let ymax = its
        .iter()
        .filter_map(|r| outline(&hist(r)))
        .flat_map(|(pts, _)| pts.into_iter().map(|p| p.1))
        .fold(0.05, f64::max);
    let mut chart = ChartBuilder::on(area)
        .caption(velocity.caption(), ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(45)
        .build_cartesian_2d(lo..hi, 0.0..ymax * 1.05)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(velocity.axis())
        .y_desc("fraction of recorded")
        .label_style(("sans-serif", 10))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (i, r) in its.iter().enumerate() {
        let Some((pts, n)) = outline(&hist(r)) else {
            continue;
        };
        let (cr, cg, cb) = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(pts, RGBColor(cr, cg, cb).stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label(format!("iteration {} ({} recorded)", r.iteration, n))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 14, y)], RGBColor(cr, cg, cb))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 10))
        .draw()
        .map_err(|e| err(e.to_string()))
}

/// The map (obstacles black, untextured surfaces orange) with each test path.
pub fn plot_paths(path: &Path, maps: &WorldMaps, paths: &[PathReport]) -> Result<(), PlotError> {
    let err = perr(path);
    let g = &maps.grid.geometry;
    let (w_m, h_m) = (
        g.width as f64 * g.resolution,
        g.height as f64 * g.resolution,
    );
    let px = 900u32;
    let py = ((px as f64) * h_m / w_m).round() as u32 + 40;
    let root = SVGBackend::new(path, (px, py)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption("test runs until the first collision", ("sans-serif", 15))
        .margin(6)
        .build_cartesian_2d(0.0..w_m, 0.0..h_m)
        .map_err(|e| err(e.to_string()))?;
    let blocks = obstacle_blocks(maps);
    chart.draw_series(blocks).map_err(|e| err(e.to_string()))?;
    for (i, p) in paths.iter().enumerate() {
        let (cr, cg, cb) = PALETTE[i % PALETTE.len()];
        let pts: Vec<(f64, f64)> = p.points.iter().map(|q| (q[0], q[1])).collect();
        chart
            .draw_series(LineSeries::new(pts, RGBColor(cr, cg, cb).stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label(format!("{} ({:?})", p.policy, p.end))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 14, y)], RGBColor(cr, cg, cb))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))
}

/// A histogram's outline as fractions of its total (steps over each bin), and
/// the total; `None` for an empty histogram.
fn outline(h: &Histogram) -> Option<(Vec<(f64, f64)>, usize)> {
    let n: usize = h.counts.iter().sum();
    if n == 0 {
        return None;
    }
    let bw = (h.hi - h.lo) / h.counts.len() as f64;
    let mut pts = Vec::new();
    for (b, &c) in h.counts.iter().enumerate() {
        let y = c as f64 / n as f64;
        pts.push((h.lo + b as f64 * bw, y));
        pts.push((h.lo + (b + 1) as f64 * bw, y));
    }
    Some((pts, n))
}

/// The obstacles, in 0.1 m blocks (2 × 2 cells) to keep the SVG small:
/// untextured surfaces orange, the others dark grey.
fn obstacle_blocks(maps: &WorldMaps) -> Vec<Rectangle<(f64, f64)>> {
    let g = &maps.grid.geometry;
    let step = 2usize;
    let r = g.resolution;
    let mut blocks = Vec::new();
    for iy in (0..g.height).step_by(step) {
        for ix in (0..g.width).step_by(step) {
            let mut occ = false;
            let mut plain = false;
            for dy in 0..step {
                for dx in 0..step {
                    if maps.grid.cell(ix + dx, iy + dy) == crate::nav::Cell::Occupied {
                        occ = true;
                        plain |=
                            maps.untextured.cell(ix + dx, iy + dy) == crate::nav::Cell::Occupied;
                    }
                }
            }
            if occ {
                let (x0, y0) = (ix as f64 * r, iy as f64 * r);
                let (x1, y1) = (x0 + step as f64 * r, y0 + step as f64 * r);
                let color = if plain {
                    RGBColor(255, 160, 60).filled()
                } else {
                    RGBColor(60, 60, 60).filled()
                };
                blocks.push(Rectangle::new([(x0, y0), (x1, y1)], color));
            }
        }
    }
    blocks
}

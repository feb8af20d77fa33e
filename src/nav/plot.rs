//! SVG figures of the navigation experiments: curves (sensitivity, precision,
//! success against training size) and trajectories on the map (demonstrated and
//! recovered paths, like Fig. 10 of Del Duchetto et al., RA-L 2018).

use super::map::{Cell, OccupancyGrid};
use crate::plot::{Chart, DrawResult, PlotError, PALETTE};
use plotters::prelude::*;
use std::path::Path;

/// A named curve.
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
}

/// Curves with values in [0, 1] against a training size.
pub fn plot_curves(
    path: &Path,
    title: &str,
    x_label: &str,
    curves: &[Curve],
) -> Result<(), PlotError> {
    plot_curves_on(path, title, (x_label, "rate"), 1.0, curves)
}

/// Curves against `x`, on a y axis from 0 to `y_max` (at least the largest
/// value), axis labels `(x, y)`.
pub fn plot_curves_on(
    path: &Path,
    title: &str,
    (x_label, y_label): (&str, &str),
    y_max: f64,
    curves: &[Curve],
) -> Result<(), PlotError> {
    let err = PlotError::drawing(path);
    let root = SVGBackend::new(path, (720, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let xmax = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.0))
        .fold(1.0f64, f64::max);
    let ymax = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .fold(y_max, f64::max);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..xmax * 1.05, 0.0..ymax * 1.05)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(&err)?;
    for (i, c) in curves.iter().enumerate() {
        let (r, g, b) = PALETTE[i % PALETTE.len()];
        let col = RGBColor(r, g, b);
        chart
            .draw_series(LineSeries::new(
                c.points.iter().copied(),
                col.stroke_width(2),
            ))
            .map_err(&err)?
            .label(c.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
        chart
            .draw_series(c.points.iter().map(|&p| Circle::new(p, 3, col.filled())))
            .map_err(&err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(&err)?;
    root.present().map_err(&err)
}

/// A set of paths drawn in one colour.
pub struct PathLayer {
    /// Legend label.
    pub label: String,
    /// Palette index.
    pub colour: usize,
    /// Paths (world points).
    pub paths: Vec<Vec<(f64, f64)>>,
}

/// Paths over the occupied cells of `grid` within `region = [x0, x1, y0, y1]`,
/// with named waypoints.
pub fn plot_trajectories(
    path: &Path,
    title: &str,
    grid: &OccupancyGrid,
    region: [f64; 4],
    layers: &[PathLayer],
    waypoints: &[(String, f64, f64)],
) -> Result<(), PlotError> {
    let err = PlotError::drawing(path);
    let [x0, x1, y0, y1] = region;
    let w = 700u32;
    let h = ((w as f64) * (y1 - y0) / (x1 - x0)).clamp(200.0, 1400.0) as u32 + 40;
    let root = SVGBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()
        .map_err(&err)?;
    chart
        .draw_series(occupied_cells(grid, region))
        .map_err(&err)?;
    draw_layers(&mut chart, layers).map_err(&err)?;
    chart
        .draw_series(waypoints.iter().map(|(n, x, y)| {
            EmptyElement::at((*x, *y))
                + Circle::new((0, 0), 4, BLACK.filled())
                + Text::new(n.clone(), (6, -6), ("sans-serif", 13))
        }))
        .map_err(&err)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(&err)?;
    root.present().map_err(&err)
}

/// A dark square per occupied cell of `grid` whose centre lies in `region`.
fn occupied_cells(grid: &OccupancyGrid, region: [f64; 4]) -> Vec<Rectangle<(f64, f64)>> {
    let [x0, x1, y0, y1] = region;
    let g = grid.geometry;
    let half = g.resolution / 2.0;
    let mut cells = Vec::new();
    for iy in 0..g.height {
        for ix in 0..g.width {
            let (cx, cy) = g.cell_to_world(ix, iy);
            if cx < x0 || cx > x1 || cy < y0 || cy > y1 || grid.cell(ix, iy) != Cell::Occupied {
                continue;
            }
            cells.push(Rectangle::new(
                [(cx - half, cy - half), (cx + half, cy + half)],
                RGBColor(60, 60, 60).filled(),
            ));
        }
    }
    cells
}

/// Each layer's paths in its palette colour, its label in the legend once.
fn draw_layers(chart: &mut Chart<'_, '_>, layers: &[PathLayer]) -> DrawResult {
    for layer in layers {
        let (r, gg, b) = PALETTE[layer.colour % PALETTE.len()];
        let col = RGBColor(r, gg, b);
        let mut first = true;
        for p in layer.paths.iter().filter(|p| p.len() >= 2) {
            let s = chart.draw_series(LineSeries::new(
                p.iter().copied(),
                col.mix(0.7).stroke_width(1),
            ))?;
            if first {
                s.label(layer.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2))
                });
                first = false;
            }
        }
    }
    Ok(())
}

//! 3-D end-effector trajectories in two projections side by side — top view
//! (x–y) and side view (x–z) — with one metre the same length on every axis of
//! both panels, like the recovery-branch figures of the IMP book (Figs. 6.9 and
//! 6.10: nominal execution, the anomaly point, and the recovery branch).
//!
//! The API takes plain data so that any caller (a recorded CSV, a live
//! supervisor run) can draw: [`TrajectorySeries`] (a named polyline with a
//! [`SeriesKind`] that sets its style) and [`Marker`] (a labelled point, e.g.
//! where an anomaly was detected).

use super::{Chart, DrawResult, PlotError, PALETTE};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesKind {
    /// A nominal execution: thin solid blue.
    Nominal,
    /// The part of an execution during an anomaly: thick solid red.
    Anomaly,
    /// A recovery branch (reverse execution, a human-taught branch): dashed green.
    Recovery,
    /// A skill segment: solid, coloured by the skill's index in [`PALETTE`].
    Skill(usize),
}

/// One named polyline of end-effector positions (m, base frame).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectorySeries {
    /// Legend entry (series with the same name share one entry).
    pub name: String,
    /// Positions `[x, y, z]`.
    pub points: Vec<[f64; 3]>,
    /// Style.
    pub kind: SeriesKind,
}

/// A labelled point drawn in both projections.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Position `[x, y, z]` (m).
    pub at: [f64; 3],
    /// Text next to it.
    pub label: String,
}

const PANEL: (u32, u32) = (560, 520);
const MARGIN: u32 = 12;
const X_LABELS: u32 = 36;
const Y_LABELS: u32 = 56;
const TITLE: u32 = 28;

fn style(kind: SeriesKind) -> (RGBColor, u32, bool) {
    match kind {
        SeriesKind::Nominal => (RGBColor(31, 119, 180), 1, false),
        SeriesKind::Anomaly => (RGBColor(214, 39, 40), 3, false),
        SeriesKind::Recovery => (RGBColor(44, 160, 44), 2, true),
        SeriesKind::Skill(i) => {
            let (r, g, b) = PALETTE[i % PALETTE.len()];
            (RGBColor(r, g, b), 2, false)
        }
    }
}

/// Axis ranges for the two panels with one common scale (metres per pixel):
/// returns `(x, y, z)` ranges for plotting areas of `w × h` pixels, each centred
/// on the data, so that top (x–y) and side (x–z) views are undistorted and
/// directly comparable. The data span gets a 5 % pad; a degenerate span gets 1 cm.
pub fn equal_ranges(points: &[[f64; 3]], w: u32, h: u32) -> [(f64, f64); 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            if p[k].is_finite() {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let mut centre = [0.0; 3];
    let mut span = [0.01; 3];
    for k in 0..3 {
        if lo[k].is_finite() {
            centre[k] = 0.5 * (lo[k] + hi[k]);
            span[k] = ((hi[k] - lo[k]) * 1.05).max(0.01);
        }
    }
    let (w, h) = (w.max(1) as f64, h.max(1) as f64);
    let m = (span[0] / w).max(span[1] / h).max(span[2] / h);
    let half = [0.5 * m * w, 0.5 * m * h, 0.5 * m * h];
    [0, 1, 2].map(|k| (centre[k] - half[k], centre[k] + half[k]))
}

/// Draw `series` and `markers` as top (x–y) and side (x–z) views side by side
/// into an SVG at `path`.
pub fn plot_trajectories(
    path: &Path,
    title: &str,
    series: &[TrajectorySeries],
    markers: &[Marker],
) -> Result<(), PlotError> {
    let err = |e: String| PlotError {
        path: path.to_path_buf(),
        reason: e,
    };
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(err("no trajectory points to draw".into()));
    }
    let root = SVGBackend::new(path, (2 * PANEL.0, PANEL.1 + TITLE)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 16))
        .map_err(|e| err(e.to_string()))?;
    let all: Vec<[f64; 3]> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(markers.iter().map(|m| m.at))
        .collect();
    let (pw, _) = root.dim_in_pixel();
    let (left, right) = root.split_horizontally(pw / 2);
    let left = left
        .titled("top view (x–y)", ("sans-serif", 13))
        .map_err(|e| err(e.to_string()))?;
    let right = right
        .titled("side view (x–z)", ("sans-serif", 13))
        .map_err(|e| err(e.to_string()))?;
    // The chart's plotting area is the panel minus the margins and label areas,
    // so the scale can be fixed before the charts are built.
    let (w, h) = left.dim_in_pixel();
    let ranges = equal_ranges(
        &all,
        w.saturating_sub(2 * MARGIN + Y_LABELS),
        h.saturating_sub(2 * MARGIN + X_LABELS),
    );
    panel(&left, 1, "y (m)", ranges, series, markers, true).map_err(PlotError::drawing(path))?;
    panel(&right, 2, "z (m)", ranges, series, markers, false).map_err(PlotError::drawing(path))?;
    root.present().map_err(|e| err(e.to_string()))
}

fn panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    axis: usize,
    y_desc: &str,
    ranges: [(f64, f64); 3],
    series: &[TrajectorySeries],
    markers: &[Marker],
    legend: bool,
) -> DrawResult {
    let (xr, yr) = (ranges[0], ranges[axis]);
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc(y_desc)
        .label_style(("sans-serif", 10))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let named = draw_lines(&mut chart, series, axis, legend)?;
    draw_markers(&mut chart, markers, axis)?;
    if legend && named > 0 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 10))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

/// The series' finite points on (x, `axis`), each name labelled once when
/// `legend`; returns how many names were labelled.
fn draw_lines(
    chart: &mut Chart<'_, '_>,
    series: &[TrajectorySeries],
    axis: usize,
    legend: bool,
) -> Result<usize, DrawingAreaErrorKind<std::io::Error>> {
    let mut named: Vec<&str> = Vec::new();
    for s in series {
        let (color, width, dashed) = style(s.kind);
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p[0].is_finite() && p[axis].is_finite())
            .map(|p| (p[0], p[axis]))
            .collect();
        let st = color.stroke_width(width);
        let anno = if dashed {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, st))?
        } else {
            chart.draw_series(LineSeries::new(pts, st))?
        };
        if legend && !named.contains(&s.name.as_str()) {
            named.push(&s.name);
            anno.label(s.name.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(width))
            });
        }
    }
    Ok(named.len())
}

/// A labelled cross at every marker.
fn draw_markers(chart: &mut Chart<'_, '_>, markers: &[Marker], axis: usize) -> DrawResult {
    for m in markers {
        let p = (m.at[0], m.at[axis]);
        chart.draw_series(std::iter::once(Cross::new(p, 6, BLACK.stroke_width(2))))?;
        let font = ("sans-serif", 11).into_font().color(&BLACK);
        chart.draw_series(std::iter::once(Text::new(m.label.clone(), p, font)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_share_one_scale_and_contain_the_data() {
        let pts = [[0.2, -0.1, 0.9], [0.8, 0.3, 1.0], [0.5, 0.0, 0.95]];
        let (w, h) = (400, 300);
        let r = equal_ranges(&pts, w, h);
        let mpp = |k: usize, px: u32| (r[k].1 - r[k].0) / px as f64;
        assert!((mpp(0, w) - mpp(1, h)).abs() < 1e-12);
        assert!((mpp(0, w) - mpp(2, h)).abs() < 1e-12);
        for p in pts {
            for k in 0..3 {
                assert!(
                    r[k].0 <= p[k] && p[k] <= r[k].1,
                    "axis {k}: {:?} vs {p:?}",
                    r[k]
                );
            }
        }
        // The widest span (x, 0.6 m × 1.05) sets the scale.
        assert!((r[0].1 - r[0].0 - 0.63).abs() < 1e-9);
    }

    #[test]
    fn draws_series_markers_and_legend() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.svg");
        let line = |dz: f64| {
            (0..20)
                .map(|i| [i as f64 * 0.02, 0.1, 0.9 + dz * i as f64])
                .collect()
        };
        let series = vec![
            TrajectorySeries {
                name: "nominal".into(),
                points: line(0.0),
                kind: SeriesKind::Nominal,
            },
            TrajectorySeries {
                name: "anomaly".into(),
                points: line(0.001),
                kind: SeriesKind::Anomaly,
            },
            TrajectorySeries {
                name: "recovery".into(),
                points: line(-0.002),
                kind: SeriesKind::Recovery,
            },
        ];
        let markers = [Marker {
            at: [0.2, 0.1, 0.91],
            label: "slip detected".into(),
        }];
        plot_trajectories(&path, "test", &series, &markers).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        for s in [
            "nominal",
            "anomaly",
            "recovery",
            "slip detected",
            "top view",
            "side view",
        ] {
            assert!(svg.contains(s), "{s} missing");
        }
        assert!(svg.contains("stroke-dasharray") || svg.matches("<polyline").count() > 3);
        let empty: Vec<TrajectorySeries> = vec![];
        assert!(plot_trajectories(&path, "x", &empty, &[]).is_err());
    }
}

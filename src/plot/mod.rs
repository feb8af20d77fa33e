//! SVG figures (plotters): segmentations as coloured state bands under the signals
//! (like Fig. 6.7 of the IMP book), and monitor log-likelihoods against their
//! threshold band; 3-D end-effector trajectories in two projections (IMP Figs. 6.9/6.10).

mod alarm;
mod monitor;
mod segmentation;
mod trajectory;

pub use alarm::{plot_alarms, AlarmPanel};
pub use monitor::{plot_monitor, MonitorPanel};
pub use segmentation::{plot_segmentation, SegmentationPanel};
pub use trajectory::{equal_ranges, plot_trajectories, Marker, SeriesKind, TrajectorySeries};

/// Errors while drawing a figure.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot draw figure: {reason}")]
pub struct PlotError {
    /// Output file.
    pub path: std::path::PathBuf,
    /// What went wrong.
    pub reason: String,
}

impl PlotError {
    /// The error of drawing into `path`, for `map_err` on a plotters result.
    pub(crate) fn drawing<E: std::fmt::Display>(path: &std::path::Path) -> impl Fn(E) -> Self + '_ {
        move |e| Self {
            path: path.to_path_buf(),
            reason: e.to_string(),
        }
    }
}

/// The result of drawing into a chart or area of an SVG figure.
pub(crate) type DrawResult = Result<(), plotters::drawing::DrawingAreaErrorKind<std::io::Error>>;

/// A panel's chart: f64 axes on an SVG backend.
pub(crate) type Chart<'a, 'b> = plotters::chart::ChartContext<
    'a,
    plotters::backend::SVGBackend<'b>,
    plotters::coord::cartesian::Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// Contiguous runs `(first, end)` (end exclusive) of equal values in `v`.
pub(crate) fn runs<T: PartialEq>(v: &[T]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=v.len() {
        if i == v.len() || v[i] != v[start] {
            out.push((start, i));
            start = i;
        }
    }
    out
}

/// A qualitative palette (Tableau 10) for state colours.
pub const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

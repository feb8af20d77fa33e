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

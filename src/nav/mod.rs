//! Navigation foundations for the learned navigation recovery of Del Duchetto,
//! Kucukyilmaz, Iocchi & Hanheide (RA-L 2018) on a simulated Scitos G5:
//!
//! * [`map`] — occupancy grids in the ROS `map_server` format (YAML + PGM), read
//!   and written;
//! * [`costmap`] — a `costmap_2d`-style costmap with obstacle inflation;
//! * [`raycast`] — grid ray casting (Amanatides–Woo) and the paper's virtual 360°
//!   laser scan with its window of stacked scans, the GP's input features;
//! * [`topo`] — topological maps (waypoints and edges) and shortest routes;
//! * [`lab_map`] — the generator of the laboratory map shipped in `demos/maps/`.

pub mod costmap;
pub mod lab_map;
pub mod map;
#[cfg(feature = "plot")]
pub mod plot;
pub mod raycast;
pub mod topo;

pub use costmap::{Costmap, InflationParams};
pub use map::{Cell, GridGeometry, MapMeta, MapMode, OccupancyGrid};
pub use raycast::{cast_ray, Blocking, CostThreshold, RayHit, ScanWindow, VirtualLaser};
pub use topo::{TopoEdge, TopoMap, TopoNode};

use std::path::PathBuf;

/// Errors of the navigation module. Every file error names the file and, where one
/// can be found, the line (1-based) or the field.
#[derive(Debug, thiserror::Error)]
pub enum NavError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The YAML is not well-formed or a value has the wrong type.
    #[error("{path}: {message}")]
    Yaml {
        /// File concerned.
        path: PathBuf,
        /// Parser message (with line and column).
        message: String,
    },
    /// A required key is absent.
    #[error("{path}: missing required key `{key}`")]
    MissingKey {
        /// File concerned.
        path: PathBuf,
        /// The key.
        key: &'static str,
    },
    /// A field has an invalid value.
    #[error("{path}{}: field `{field}`: {problem}", line.map(|l| format!(": line {l}")).unwrap_or_default())]
    BadField {
        /// File concerned.
        path: PathBuf,
        /// 1-based line of the field, if found.
        line: Option<usize>,
        /// The field.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// A PGM image is malformed.
    #[error("{path}{}: {problem}", line.map(|l| format!(": line {l}")).unwrap_or_default())]
    Pgm {
        /// File concerned.
        path: PathBuf,
        /// 1-based line of the problem (header, or ASCII data), if known.
        line: Option<usize>,
        /// What is wrong.
        problem: String,
    },
    /// The topological map is inconsistent.
    #[error("{path}: {problem}")]
    Topo {
        /// File concerned.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// No route joins two nodes of a topological map.
    #[error("no route from `{from}` to `{to}` in the topological map")]
    NoRoute {
        /// Start node.
        from: String,
        /// Goal node.
        to: String,
    },
    /// A node name is not in the topological map.
    #[error("no node `{0}` in the topological map")]
    UnknownNode(String),
    /// Invalid parameters (inflation radii, laser settings, ...).
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParam {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// Valid range.
        reason: &'static str,
    },
}

/// 1-based line of the first `key:` in a YAML text (for error messages).
pub(crate) fn line_of_key(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let t = l.trim_start().trim_start_matches("- ");
            t.strip_prefix(key)
                .map(|r| r.trim_start().starts_with(':'))
                .unwrap_or(false)
        })
        .map(|i| i + 1)
}

/// Write bytes atomically, mapping the error into [`NavError`].
pub(crate) fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<(), NavError> {
    crate::model_file::write_atomic(path, bytes).map_err(|e| match e {
        crate::model_file::ModelFileError::Io { path, error } => NavError::Io {
            path,
            source: error,
        },
        other => NavError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(other.to_string()),
        },
    })
}

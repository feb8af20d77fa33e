//! The one loader of recordings: a CSV file, or a ROS 1 `.bag` or ROS 2 `.mcap`
//! through topic mappings (exported as `spair bag export` does, then read by the
//! same strict CSV reader), so that a bag works wherever a CSV file does.

use super::bag::export::{export, Interp, TopicSelection};
use super::bag::{Bag, BagError};
use super::ros2::{is_mcap, McapRecording, Ros2Error};
use super::{read_csv, read_csv_from, CsvSpec, Recording, SignalError};
use std::path::{Path, PathBuf};

/// Errors of [`read_input`] and [`bag_to_csv`].
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// A bag was given without topic mappings.
    #[error("{}: a bag needs --topic TOPIC[:FIELD,...] (see `spair bag info {}`)", path.display(), path.display())]
    NoTopics {
        /// The bag.
        path: PathBuf,
    },
    /// Reading or exporting the bag failed.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// Reading or exporting the MCAP file failed.
    #[error(transparent)]
    Mcap(#[from] Ros2Error),
    /// Writing the exported table as CSV failed.
    #[error("{}: writing CSV: {reason}", path.display())]
    Csv {
        /// The bag.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// The CSV file (or the exported table) is not a valid recording.
    #[error(transparent)]
    Signal(#[from] SignalError),
}

/// How a `.bag` or `.mcap` input becomes a table (ignored for CSV files).
#[derive(Debug, Clone, Default)]
pub struct BagOptions {
    /// TOPIC[:FIELD[=NAME],...] selections; the columns are named as given.
    pub topics: Vec<TopicSelection>,
    /// Resample at this rate (Hz); `None`: at the stamps of the first topic.
    pub rate: Option<f64>,
    /// Resampling of numeric fields.
    pub interp: Interp,
}

/// Whether `path` names a recording read through topic mappings, a ROS 1 bag
/// (`.bag`) or an MCAP file (`.mcap`), by its extension.
pub fn is_bag(path: &Path) -> bool {
    is_mcap(path)
        || path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("bag"))
}

/// A bag's (or MCAP file's) selected topics as CSV text (`time` first). Each
/// problem met reading the file that does not stop the export is passed to
/// `warn` as it is found, prefixed by the file's path.
pub fn bag_to_csv(
    path: &Path,
    options: &BagOptions,
    warn: &mut dyn FnMut(&str),
) -> Result<Vec<u8>, LoadError> {
    if options.topics.is_empty() {
        return Err(LoadError::NoTopics {
            path: path.to_path_buf(),
        });
    }
    let (topics, rate, interp) = (&options.topics, options.rate, options.interp);
    let table = if is_mcap(path) {
        let rec = McapRecording::open(path)?;
        rec.problems
            .iter()
            .for_each(|p| warn(&format!("{}: {p}", path.display())));
        export(&rec, topics, rate, interp)?
    } else {
        let bag = Bag::open(path)?;
        bag.problems
            .iter()
            .for_each(|p| warn(&format!("{}: {p}", path.display())));
        export(&bag, topics, rate, interp)?
    };
    table.to_csv().map_err(|e| LoadError::Csv {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Read one recording: a CSV file, or a `.bag`/`.mcap` through `bag`'s topic mappings
/// (line numbers in the errors of a bag are those of the exported table); `warn`
/// as in [`bag_to_csv`].
pub fn read_input(
    path: &Path,
    spec: &CsvSpec,
    bag: &BagOptions,
    warn: &mut dyn FnMut(&str),
) -> Result<Recording, LoadError> {
    if !is_bag(path) {
        return Ok(read_csv(path, spec)?);
    }
    let csv = bag_to_csv(path, bag, warn)?;
    Ok(read_csv_from(path, &csv[..], spec)?)
}

//! Signals: multivariate time series, their strict CSV reader, the IMP feature map
//! per-column standardisation, and the loader of recordings (CSV or ROS 1 bag).
//!
//! A [`TimeSeries`] is the unit every later stage consumes: one demonstration or one
//! live run, a strictly increasing time axis and named columns stored row-major.

pub mod bag;
mod csv_reader;
mod features;
pub mod load;
mod standardize;
mod stream;

pub use csv_reader::{read_csv, read_csv_from, CsvSpec, Recording};
pub use features::{imp_features, imp_features_row, ImpFeatureInput, IMP_FEATURE_NAMES};
pub use standardize::Standardizer;
pub use stream::{StreamParser, StreamRow};

use std::path::PathBuf;

/// The time column's name when none is given (in seconds, strictly increasing).
pub const DEFAULT_TIME_COLUMN: &str = "time";

/// Errors from reading or validating signals. Every variant names the file and,
/// where there is one, the 1-based line of the CSV file (the header is line 1).
#[derive(Debug, thiserror::Error)]
pub enum SignalError {
    /// The file could not be opened or read.
    #[error("{path}: {error}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error (displayed in the message, so not chained as a source).
        error: std::io::Error,
    },
    /// The file has no header or no data row.
    #[error("{path}: empty file ({what})")]
    Empty {
        /// File concerned.
        path: PathBuf,
        /// What is missing.
        what: &'static str,
    },
    /// A requested column is not in the header.
    #[error("{path}: line 1: no column `{column}` in the header (columns: {available})")]
    MissingColumn {
        /// File concerned.
        path: PathBuf,
        /// The column asked for.
        column: String,
        /// The header's columns, comma separated.
        available: String,
    },
    /// A row could not be parsed (wrong field count, bad number, NaN/inf, ...).
    #[error("{path}: line {line}: {problem}")]
    BadRow {
        /// File concerned.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong with it.
        problem: String,
    },
    /// Inputs that should agree do not (columns of several files, model vs data).
    #[error("{path}: {problem}")]
    Mismatch {
        /// File concerned.
        path: PathBuf,
        /// What does not match.
        problem: String,
    },
}

/// Errors of building, standardising and parsing series (no file involved; the
/// readers add the file and line).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeriesError {
    /// A series without columns.
    #[error("a time series needs at least one column")]
    NoColumns,
    /// The data do not fill `samples x columns`.
    #[error("data has {values} values, expected {samples} samples x {columns} columns")]
    Shape {
        /// Values given.
        values: usize,
        /// Samples (time stamps).
        samples: usize,
        /// Columns.
        columns: usize,
    },
    /// A NaN or infinite value.
    #[error("non-finite value in sample {sample} column `{column}`")]
    NonFinite {
        /// 0-based sample.
        sample: usize,
        /// Its column.
        column: String,
    },
    /// The time axis does not strictly increase.
    #[error("time stamps not strictly increasing: {prev} then {next}")]
    TimeOrder {
        /// The earlier stamp.
        prev: f64,
        /// The stamp that does not exceed it.
        next: f64,
    },
    /// Nothing to fit a standardiser on.
    #[error("no training series")]
    NoSeries,
    /// Training series with different columns.
    #[error("columns differ between training series: {first:?} vs {other:?}")]
    ColumnsDiffer {
        /// The first series' columns.
        first: Vec<String>,
        /// Another series' columns.
        other: Vec<String>,
    },
    /// Training series without samples.
    #[error("no training sample")]
    NoSample,
    /// A series' columns differ from a standardiser's.
    #[error("columns {found:?} do not match the model's {expected:?}")]
    Columns {
        /// The series' columns.
        found: Vec<String>,
        /// The standardiser's columns.
        expected: Vec<String>,
    },
    /// A field is not a number.
    #[error("`{0}` is not a number")]
    NotANumber(String),
    /// A field is NaN or infinite.
    #[error("`{0}` is not finite")]
    NotFinite(String),
    /// A stream header lacks a column.
    #[error("header has no column `{column}` (columns: {available})")]
    MissingColumn {
        /// The column asked for.
        column: String,
        /// The header's columns, comma separated.
        available: String,
    },
    /// A stream row has a quoted field.
    #[error("quoted fields are not supported in streams")]
    Quoted,
    /// A stream row has the wrong number of fields.
    #[error("{found} fields, the header has {expected}")]
    FieldCount {
        /// Fields in the row.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A field of a stream row does not parse.
    #[error("{field}: {source}")]
    Field {
        /// `time` or ``column `NAME` ``.
        field: String,
        /// Why.
        source: Box<SeriesError>,
    },
    /// A stream's time stamp does not increase.
    #[error("time stamp {time} does not increase (previous {prev})")]
    TimeNotIncreasing {
        /// This row's stamp.
        time: f64,
        /// The previous row's.
        prev: f64,
    },
}

// Lets `?` pass a series error on in code whose errors are still strings.

/// A multivariate time series: `n` samples of `d` named channels.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    /// Sample times in seconds, strictly increasing.
    pub time: Vec<f64>,
    /// Channel names, `d` of them.
    pub columns: Vec<String>,
    /// Row-major samples: `data[t * d + i]` is channel `i` at time `time[t]`.
    pub data: Vec<f64>,
}

impl TimeSeries {
    /// Build a series, checking shapes, finiteness and the time axis.
    pub fn new(time: Vec<f64>, columns: Vec<String>, data: Vec<f64>) -> Result<Self, SeriesError> {
        let d = columns.len();
        if d == 0 {
            return Err(SeriesError::NoColumns);
        }
        if data.len() != time.len() * d {
            return Err(SeriesError::Shape {
                values: data.len(),
                samples: time.len(),
                columns: d,
            });
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(SeriesError::NonFinite {
                sample: i / d,
                column: columns[i % d].clone(),
            });
        }
        for w in time.windows(2) {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(SeriesError::TimeOrder {
                    prev: w[0],
                    next: w[1],
                });
            }
        }
        Ok(Self {
            time,
            columns,
            data,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Number of channels.
    pub fn dim(&self) -> usize {
        self.columns.len()
    }

    /// Sample `t` as a slice of `d` values.
    pub fn row(&self, t: usize) -> &[f64] {
        let d = self.dim();
        &self.data[t * d..(t + 1) * d]
    }

    /// Channel `i` as a new vector.
    pub fn column(&self, i: usize) -> Vec<f64> {
        (0..self.len()).map(|t| self.row(t)[i]).collect()
    }

    /// Median sampling period in seconds (0 for fewer than two samples).
    pub fn sample_period(&self) -> f64 {
        if self.len() < 2 {
            return 0.0;
        }
        let mut dt: Vec<f64> = self.time.windows(2).map(|w| w[1] - w[0]).collect();
        dt.sort_by(f64::total_cmp);
        dt[dt.len() / 2]
    }
}

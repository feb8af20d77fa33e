//! Versioned, atomically written model files.
//!
//! Every model spair writes (segmentation models, monitors, diagnosers, primitive
//! libraries, GP models) is wrapped in an [`Envelope`]: a `format` tag naming the
//! kind of model, a schema `version`, the spair version that wrote it, and the
//! payload. Reading checks the tag and the version and refuses anything else with a
//! clear error, so that a model written by another release is never silently
//! misread.
//!
//! Older schema versions are read through [`ModelFormat::migrate`], one version
//! step at a time, when the model type provides a migration; otherwise, and for
//! files from a newer spair, loading refuses with an error saying which version
//! was found and what to do.
//!
//! Writes are atomic: the JSON goes to a temporary file in the destination
//! directory, is flushed and `fsync`ed, and is then renamed over the destination.
//! A writer killed half-way leaves the previous file intact.

use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Errors when reading or writing a model file.
#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    /// The file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error (displayed in the message, so not chained as a source).
        error: std::io::Error,
    },
    /// The file is not valid JSON or does not match the schema.
    #[error("{path}: corrupted or not a spair model file: {reason}")]
    Corrupt {
        /// File concerned.
        path: PathBuf,
        /// What the parser said (with line and column).
        reason: String,
    },
    /// The file holds another kind of model.
    #[error("{path}: holds a `{found}` model, expected `{expected}`")]
    WrongFormat {
        /// File concerned.
        path: PathBuf,
        /// Format tag that was expected.
        expected: String,
        /// Format tag found in the file.
        found: String,
    },
    /// An older schema version that this build cannot migrate.
    #[error("{path}: `{format}` schema version {found} is not supported (this spair reads version {supported}); retrain or convert the model with the spair release that wrote it")]
    Version {
        /// File concerned.
        path: PathBuf,
        /// Format tag.
        format: String,
        /// Version found.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// A schema version newer than this build knows.
    #[error("{path}: `{format}` schema version {found} was written by a newer spair (this spair reads versions up to {supported}); upgrade spair to read it")]
    Newer {
        /// File concerned.
        path: PathBuf,
        /// Format tag.
        format: String,
        /// Version found.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// Migrating an older version failed, or the loaded model is inconsistent.
    #[error("{path}: `{format}` {problem}")]
    Invalid {
        /// File concerned.
        path: PathBuf,
        /// Format tag.
        format: String,
        /// What is wrong.
        problem: String,
    },
}

/// The header-plus-payload layout of every spair model file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Envelope<T> {
    /// Kind of model (e.g. `"spair.segmentation"`).
    pub format: String,
    /// Schema version of the payload.
    pub version: u32,
    /// Version of spair that wrote the file.
    pub spair_version: String,
    /// The model itself.
    pub model: T,
}

#[derive(Deserialize)]
struct Header {
    format: String,
    version: u32,
}

/// Why a stored model is refused: what is inconsistent in it, or why a
/// migration of its schema failed (in the model type's own words).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ModelProblem(pub String);

impl From<String> for ModelProblem {
    fn from(s: String) -> Self {
        Self(s)
    }
}

impl From<&str> for ModelProblem {
    fn from(s: &str) -> Self {
        Self(s.to_string())
    }
}

/// A model type that can be stored in a versioned file.
pub trait ModelFormat: Serialize + DeserializeOwned {
    /// Format tag written into the file.
    const FORMAT: &'static str;
    /// Current schema version.
    const VERSION: u32;

    /// Turn the payload of schema version `from` into that of version `from + 1`
    /// (the JSON of the `model` field). The default has no migration: older files
    /// are refused with [`ModelFileError::Version`].
    fn migrate(
        from: u32,
        payload: serde_json::Value,
    ) -> Option<Result<serde_json::Value, ModelProblem>> {
        let _ = (from, payload);
        None
    }

    /// Check a loaded model's internal consistency (dimensions, parameter ranges)
    /// so that a hand-edited or corrupt file is refused at load time rather than
    /// failing later. Default: no check.
    fn validate(&self) -> Result<(), ModelProblem> {
        Ok(())
    }
}

/// Write `bytes` to `path` atomically (temp file in the same directory, fsync, rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ModelFileError> {
    let io_err = |error| ModelFileError::Io {
        path: path.to_path_buf(),
        error,
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let file = File::create(&tmp)?;
        let mut w = BufWriter::new(file);
        w.write_all(bytes)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)?;
        if let Ok(d) = File::open(&dir) {
            // Persist the rename itself; not all platforms allow fsync on a directory.
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io_err)
}

/// Serialise `model` in its [`Envelope`] and write it atomically to `path`.
pub fn save<T: ModelFormat>(path: &Path, model: &T) -> Result<(), ModelFileError> {
    let env = Envelope {
        format: T::FORMAT.to_string(),
        version: T::VERSION,
        spair_version: env!("CARGO_PKG_VERSION").to_string(),
        model,
    };
    let bytes = serde_json::to_vec_pretty(&env).map_err(|e| ModelFileError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    write_atomic(path, &bytes)
}

/// Read a model of type `T` from `path`, checking its format tag and version.
pub fn load<T: ModelFormat>(path: &Path) -> Result<T, ModelFileError> {
    let bytes = std::fs::read(path).map_err(|error| ModelFileError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    from_slice(path, &bytes)
}

/// Parse a model of type `T` from bytes (the `path` is only used in errors).
pub fn from_slice<T: ModelFormat>(path: &Path, bytes: &[u8]) -> Result<T, ModelFileError> {
    let corrupt = |e: serde_json::Error| ModelFileError::Corrupt {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let header: Header = serde_json::from_slice(bytes).map_err(corrupt)?;
    if header.format != T::FORMAT {
        return Err(ModelFileError::WrongFormat {
            path: path.to_path_buf(),
            expected: T::FORMAT.to_string(),
            found: header.format,
        });
    }
    let invalid = |problem: String| ModelFileError::Invalid {
        path: path.to_path_buf(),
        format: T::FORMAT.to_string(),
        problem,
    };
    let model: T = match header.version.cmp(&T::VERSION) {
        std::cmp::Ordering::Greater => {
            return Err(ModelFileError::Newer {
                path: path.to_path_buf(),
                format: header.format,
                found: header.version,
                supported: T::VERSION,
            })
        }
        std::cmp::Ordering::Equal => {
            let env: Envelope<T> = serde_json::from_slice(bytes).map_err(corrupt)?;
            env.model
        }
        std::cmp::Ordering::Less => {
            let env: Envelope<serde_json::Value> =
                serde_json::from_slice(bytes).map_err(corrupt)?;
            let mut payload = env.model;
            for v in header.version..T::VERSION {
                payload = match T::migrate(v, payload) {
                    None => {
                        return Err(ModelFileError::Version {
                            path: path.to_path_buf(),
                            format: header.format,
                            found: header.version,
                            supported: T::VERSION,
                        })
                    }
                    Some(r) => r.map_err(|e| {
                        invalid(format!(
                            "migration from schema version {v} to {} failed: {e}",
                            v + 1
                        ))
                    })?,
                };
            }
            serde_json::from_value(payload).map_err(|e| {
                invalid(format!(
                    "model migrated from schema version {} does not match version {}: {e}",
                    header.version,
                    T::VERSION
                ))
            })?
        }
    };
    model
        .validate()
        .map_err(|e| invalid(format!("model is inconsistent: {e}")))?;
    Ok(model)
}

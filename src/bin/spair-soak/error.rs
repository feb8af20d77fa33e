//! The soak tool's one error type: a bad option, an I/O failure (what was being done
//! and the OS error), or a run that did not go as a soak needs (the server did not
//! start, a thread panicked).

/// Why the soak could not be run or judged (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum SoakError {
    /// A command-line option is missing, unknown or out of range.
    #[error("{0}")]
    Usage(String),
    /// An I/O operation failed: `what` names the operation and its file or peer.
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// The report could not be written.
    #[error("writing the report: {0}")]
    Report(#[from] spair::model_file::ModelFileError),
    /// The JSON report could not be encoded.
    #[error("encoding the report: {0}")]
    Json(#[from] serde_json::Error),
    /// The run itself failed (the server, a client thread or `spair monitor train`).
    #[error("{0}")]
    Run(String),
}

/// Maps an I/O error to [`SoakError::Io`] naming `what` was being done.
pub fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> SoakError {
    let what = what.into();
    move |source| SoakError::Io { what, source }
}

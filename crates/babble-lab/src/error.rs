//! The one error type of `babble-lab`.

use std::path::PathBuf;

/// Everything that can go wrong in `babble-lab`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A config file or value is invalid (a usage error: exit code 2 at the CLI).
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A data file has the wrong content (missing array, wrong shape, bad values).
    #[error("{path}: {reason}")]
    Data {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the array or field and the numbers.
        reason: String,
    },
    /// Drawing a figure failed.
    #[error("plot {path}: {reason}")]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The arm simulator failed.
    #[error(transparent)]
    Sim(#[from] babble_sim::SimError),
    /// The tabletop simulator failed.
    #[error(transparent)]
    Table(#[from] babble_table::TableError),
    /// The learning code failed.
    #[error(transparent)]
    Nn(#[from] babble_nn::Error),
}

impl Error {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    /// A data error for `path`.
    pub fn data(path: impl Into<PathBuf>, reason: impl Into<String>) -> Self {
        Error::Data { path: path.into(), reason: reason.into() }
    }
}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

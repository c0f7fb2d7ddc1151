//! Errors of the benchmarks.

use std::path::PathBuf;

/// Errors of a benchmark run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An error of a dataset or of training.
    #[error(transparent)]
    Train(#[from] cnmp_train::Error),
    /// An error of the network.
    #[error(transparent)]
    Core(#[from] cnmp_core::Error),
    /// An error of the ProMP baseline.
    #[error("ProMP: {0}")]
    Promp(#[from] promp::Error),
    /// A folder of shapes could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The folder.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The data does not suit the benchmark (too few demos, task
    /// parameters, a fold that is not there).
    #[error("dataset: {0}")]
    Dataset(String),
    /// A benchmark setting is out of range.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Why.
        reason: String,
    },
}

cnmp_core::impl_setting_error!(Error {
    InvalidSetting,
    Train,
    Core
});

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

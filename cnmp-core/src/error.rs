use std::path::PathBuf;

/// Errors of the CNMP core.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A vector or matrix had the wrong number of entries.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// What was being checked (for example `observation values`).
        what: &'static str,
        /// The size the model needs.
        expected: usize,
        /// The size it was given.
        found: usize,
    },
    /// A setting of the network is out of range.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidConfig {
        /// The setting's name.
        name: &'static str,
        /// Why it is not accepted.
        reason: String,
    },
    /// A condition set has no observation.
    #[error("condition set {set} has no observation: a CNMP needs at least one")]
    EmptyConditions {
        /// Index of the set in its batch.
        set: usize,
    },
    /// A value is NaN or infinite.
    #[error("non-finite value in {what} (index {index})")]
    NonFinite {
        /// Where it was found.
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// A value beyond [`MAX_MAGNITUDE`](crate::MAX_MAGNITUDE).
    #[error("value {} in {what} (index {index}) is beyond +-1e100", crate::short_number(*value))]
    Magnitude {
        /// Where it was found.
        what: &'static str,
        /// Its index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A phase outside [0, 1] ([`check_phase`](crate::check_phase)).
    #[error("phase t={t} is outside [0, 1]")]
    PhaseOutOfRange {
        /// The phase given.
        t: f64,
    },
    /// A training batch lacks target values.
    #[error("query {index} has no target value: training needs targets for every query")]
    MissingTargets {
        /// Index of the first query without targets.
        index: usize,
    },
    /// A model file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// An output path cannot be written as a file (a folder, a missing
    /// folder, a path with no file name): bad input.
    #[error("{path}: cannot write here: {reason}")]
    NotWritable {
        /// The output path as given.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Writing an output failed while running (full disk, read-only file
    /// system, permission).
    #[error("{path}: write failed: {source}")]
    Write {
        /// The output path as given.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A model file is malformed.
    #[error("{path}: not a valid CNMP model file: {reason}")]
    Format {
        /// The file (empty when reading from memory).
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A text value (a number list, a skill) could not be read; the message
    /// names the input and what is wrong.
    #[error("{0}")]
    Parse(String),
    /// Four numbers are not a unit quaternion, or an average cannot be taken.
    #[error("{0}")]
    Rotation(#[from] crate::rotation::RotationError),
    /// A model file was written by an incompatible version.
    #[error("{path}: model format version {found} is not supported (this build reads version {supported})")]
    Version {
        /// The file.
        path: PathBuf,
        /// The version found in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
}

crate::impl_setting_error!(Error { InvalidConfig });

/// Result alias of the core.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `Ok` when `found` is `expected`, else [`Error::DimensionMismatch`].
pub(crate) fn same_len(what: &'static str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            what,
            expected,
            found,
        })
    }
}

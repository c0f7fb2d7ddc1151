use std::path::PathBuf;

csv_table::with_file_errors! {
    /// Errors of datasets and training.
    #[derive(Debug, thiserror::Error)]
    #[non_exhaustive]
    pub enum Error {
        /// An error of the network or of a model file.
        #[error(transparent)]
        Core(#[from] cnmp_core::Error),
        /// A dataset manifest is malformed or names something that is not there.
        #[error("{path}: {reason}")]
        Manifest {
            /// The manifest file.
            path: PathBuf,
            /// What is wrong.
            reason: String,
        },
        /// A dataset is unusable as a whole (no demos, inconsistent dimensions, ...).
        #[error("dataset: {0}")]
        Dataset(String),
        /// A built-in dataset name is unknown.
        #[error("unknown built-in dataset `{name}` (available: {available})")]
        UnknownDataset {
            /// The name asked for.
            name: String,
            /// The names that exist, comma-separated.
            available: String,
        },
        /// A setting name that is none of the training settings
        /// ([`TrainOverrides::NAMES`](crate::TrainOverrides::NAMES)).
        #[error("unknown training setting `{name}` (known: {known})")]
        UnknownSetting {
            /// The name given.
            name: String,
            /// The known names, comma separated.
            known: String,
        },
        /// A training setting is out of range.
        #[error("invalid setting `{name}`: {reason}")]
        InvalidSetting {
            /// The setting.
            name: &'static str,
            /// Why.
            reason: String,
        },
        /// The loss became NaN or infinite; the last good checkpoint is kept.
        #[error("training diverged at step {step}: loss is {loss}{}", checkpoint.as_ref().map(|p| format!(" (last good checkpoint: {})", p.display())).unwrap_or_default())]
        Diverged {
            /// The step whose loss was not finite.
            step: u64,
            /// That loss.
            loss: f64,
            /// The checkpoint still on disk, if any.
            checkpoint: Option<PathBuf>,
        },
        /// A checkpoint could not be written while training (a full disk):
        /// training stopped, and the best model so far went to `rescued`
        /// (beside the checkpoint, else in the temporary folder).
        #[error("{}: checkpoint write failed at step {step}: {reason}{}", path.display(), crate::rescued_words(rescued.as_deref(), "the best model so far"))]
        Checkpoint {
            /// The checkpoint path.
            path: PathBuf,
            /// Step at which it failed.
            step: u64,
            /// What the write said.
            reason: String,
            /// Where the best model went, if anywhere.
            rescued: Option<PathBuf>,
        },
        /// A checkpoint does not belong to this dataset or setting.
        #[error("{path}: cannot resume: {reason}")]
        Resume {
            /// The checkpoint.
            path: PathBuf,
            /// Why it does not fit.
            reason: String,
        },
    }
    other => |e: csv_table::Error| Error::Dataset(e.to_string())
}

cnmp_core::impl_setting_error!(Error {
    InvalidSetting,
    Core
});

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

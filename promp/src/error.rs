//! Errors of promp.

/// Errors of fitting, conditioning and evaluating a ProMP.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A slice whose length does not fit the primitive's dimensions.
    #[error("{what}: expected {expected} numbers, found {found}")]
    DimensionMismatch {
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
        /// What the slice holds.
        what: &'static str,
    },
    /// A setting out of range.
    #[error("invalid {name}: {reason}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Why it is refused.
        reason: String,
    },
    /// Input that cannot be used (no demos, times that do not increase,
    /// values that are not finite).
    #[error("{0}")]
    InvalidInput(String),
    /// A decomposition failed or gave values that are not finite (a
    /// singular via-point covariance, a degenerate fit).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Result alias of promp.
pub type Result<T, E = Error> = std::result::Result<T, E>;

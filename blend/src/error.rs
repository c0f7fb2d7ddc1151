//! The errors of blending.

/// Errors of the blend crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A vector had the wrong number of entries.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// What was being checked (for example `condition 2 values`).
        what: String,
        /// The size the model needs.
        expected: usize,
        /// The size it was given.
        found: usize,
    },
    /// A blend needs at least one condition.
    #[error("no condition given: a blend needs at least one")]
    NoConditions,
    /// A phase lies outside [0, 1].
    #[error("{what}: phase t={t} is outside [0, 1]")]
    PhaseOutOfRange {
        /// Which phase (for example `condition 2`).
        what: String,
        /// The phase given.
        t: f64,
    },
    /// Two conditions share a time, so no transition fits between them.
    #[error("conditions {first} and {second} are both at t={t}: give each condition its own time")]
    SameTime {
        /// Index of the first, as given.
        first: usize,
        /// Index of the second, as given.
        second: usize,
        /// Their time.
        t: f64,
    },
    /// A value is NaN or infinite.
    #[error("non-finite value in {what} (index {index})")]
    NonFinite {
        /// Where it was found.
        what: String,
        /// Its index.
        index: usize,
    },
    /// A schedule name that is not one of the built-in ones.
    #[error("unknown schedule `{name}` (expected linear, sigmoid:K, step:S, log or minjerk)")]
    UnknownSchedule {
        /// The name given.
        name: String,
    },
    /// A schedule's setting is out of range.
    #[error("invalid schedule: {reason}")]
    InvalidSchedule {
        /// Why it is not accepted.
        reason: String,
    },
    /// A blend setting is out of range.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidSetting {
        /// The setting's name.
        name: &'static str,
        /// Why it is not accepted.
        reason: String,
    },
    /// A trajectory with no points.
    #[error("{what} has no points")]
    Empty {
        /// Which trajectory or list.
        what: &'static str,
    },
    /// The model failed to predict.
    #[error(transparent)]
    Model(#[from] cnmp_core::Error),
}

cnmp_core::impl_setting_error!(Error {
    InvalidSetting,
    Model
});

/// Result alias of the blend crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn same_len(what: impl Into<String>, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            what: what.into(),
            expected,
            found,
        })
    }
}

pub(crate) fn finite(what: impl Fn() -> String, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            what: what(),
            index,
        }),
    }
}

pub(crate) fn phase(what: impl Fn() -> String, t: f64) -> Result<()> {
    if !t.is_finite() {
        return Err(Error::NonFinite {
            what: what(),
            index: 0,
        });
    }
    // The core's one rule, with the blend's word for what broke it.
    cnmp_core::check_phase(t).map_err(|_| Error::PhaseOutOfRange { what: what(), t })
}

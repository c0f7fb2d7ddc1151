//! Errors of env-state.

/// Errors of world dimensions, goals and constraints.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The planner refused a setting or failed.
    #[error(transparent)]
    Planner(#[from] concat_planner::Error),
    /// A dimension name that the world does not have.
    #[error("unknown dimension `{name}` (known: {known})")]
    UnknownDimension {
        /// The name asked for.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
    /// Two dimensions share a name.
    #[error("dimension `{name}` is given twice")]
    DuplicateDimension {
        /// The repeated name.
        name: String,
    },
    /// A value that is not one of a discrete dimension's levels.
    #[error("{value} is not a level of the discrete dimension `{name}` (levels: {levels})")]
    NotALevel {
        /// The dimension.
        name: String,
        /// The value given.
        value: f64,
        /// Its levels, comma separated.
        levels: String,
    },
    /// A discrete dimension declared with no level, or with non-finite ones.
    #[error("discrete dimension `{name}`: {reason}")]
    BadLevels {
        /// The dimension.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A constraint or goal that cannot be parsed.
    #[error("malformed {what} `{text}`: {reason}")]
    Malformed {
        /// `constraint` or `goal`.
        what: &'static str,
        /// The text given.
        text: String,
        /// What is wrong, and the expected form.
        reason: String,
    },
    /// A tolerance or threshold out of range.
    #[error("invalid {name}: {reason}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Why it is refused.
        reason: String,
    },
}

cnmp_core::impl_setting_error!(Error {
    InvalidSetting,
    Planner
});

/// Result alias of env-state.
pub type Result<T, E = Error> = std::result::Result<T, E>;

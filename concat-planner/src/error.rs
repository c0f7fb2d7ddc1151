/// Errors of the planner.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The model failed to predict.
    #[error(transparent)]
    Core(#[from] cnmp_core::Error),
    /// A vector had the wrong number of entries.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// What was being checked (for example `start state`).
        what: String,
        /// The size the model needs.
        expected: usize,
        /// The size it was given.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("non-finite value in {what} (index {index})")]
    NonFinite {
        /// Where it was found.
        what: &'static str,
        /// Its index.
        index: usize,
    },
    /// There is no skill to plan with.
    #[error("no skills to plan with: the model stores none, so name them (NAME=TP)")]
    NoSkills,
    /// Two skills share a name.
    #[error("skill `{name}` is given twice")]
    DuplicateSkill {
        /// The repeated name.
        name: String,
    },
    /// A skill name that the planner does not know.
    #[error("unknown skill `{name}` (known: {known})")]
    UnknownSkill {
        /// The name asked for.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
    /// A state dimension name that the planner does not know.
    #[error("unknown dimension `{name}` (known: {known})")]
    UnknownDimension {
        /// The name asked for.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
    /// A setting is out of range or cannot be parsed.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidSetting {
        /// The setting's name (for example `depth`).
        name: &'static str,
        /// Why it is not accepted.
        reason: String,
    },
    /// The strategy needs a goal and none was given.
    #[error("strategy `{strategy}` needs a goal")]
    GoalRequired {
        /// The strategy's name.
        strategy: &'static str,
    },
    /// The search tree could grow past the node budget; refused before any work.
    #[error(
        "the search could build up to {bound} nodes ({skills} skills to depth {depth}), \
         over the node budget of {budget}: lower the depth, use beam:K, or raise the budget"
    )]
    NodeBudget {
        /// Upper bound of the number of nodes (saturating).
        bound: u64,
        /// The budget.
        budget: u64,
        /// Number of skills (the branching factor).
        skills: usize,
        /// The depth asked for.
        depth: usize,
    },
    /// The search tree could need more memory than the machine has
    /// available; refused before any work.
    #[error(
        "the search could build up to {bound} nodes of about {node_bytes} bytes each \
         ({need_mb} MB), more than the {available_mb} MB of memory available: \
         lower the depth or --max-nodes, or use beam:K"
    )]
    Memory {
        /// Upper bound of the number of nodes (saturating).
        bound: u64,
        /// Estimated bytes per node (its states, the tree's links).
        node_bytes: u64,
        /// The bound times the bytes per node, in MB.
        need_mb: u64,
        /// The memory available (`MemAvailable`), in MB.
        available_mb: u64,
    },
}

cnmp_core::impl_setting_error!(Error {
    InvalidSetting,
    Core
});

/// Result alias of the planner.
pub type Result<T, E = Error> = std::result::Result<T, E>;

//! The planner's settings: the search strategy and [`PlanConfig`].

use std::fmt;

use cnmp_core::{PassThroughSetting, Settings};

use crate::error::{Error, Result};

/// How the tree is searched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Strategy {
    /// Depth-first to the full depth (the thesis's `n_a^d` sequences), with
    /// an early stop at the first goal reached.
    #[default]
    Exhaustive,
    /// Breadth-first, stopping at the first depth where a goal is reached:
    /// a plan with the fewest skills.
    Bfs,
    /// A* with a [`Heuristic`](crate::Heuristic); needs a goal.
    AStar,
    /// Breadth-first keeping the `k` best nodes of each depth (by cost plus
    /// heuristic, then smoothness).
    Beam(usize),
}

impl Strategy {
    /// The name used on the command line (`beam` for any width).
    pub fn name(&self) -> &'static str {
        match self {
            Strategy::Exhaustive => "exhaustive",
            Strategy::Bfs => "bfs",
            Strategy::AStar => "astar",
            Strategy::Beam(_) => "beam",
        }
    }
}

impl fmt::Display for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Strategy::Beam(k) => write!(f, "beam:{k}"),
            s => f.write_str(s.name()),
        }
    }
}

impl std::str::FromStr for Strategy {
    type Err = Error;

    /// `exhaustive`, `bfs`, `astar` or `beam:K`.
    fn from_str(s: &str) -> Result<Self> {
        let bad = |reason: String| Error::InvalidSetting {
            name: "strategy",
            reason,
        };
        match s.trim() {
            "exhaustive" | "dfs" => Ok(Strategy::Exhaustive),
            "bfs" => Ok(Strategy::Bfs),
            "astar" | "a*" => Ok(Strategy::AStar),
            other => match other.strip_prefix("beam:") {
                Some(k) => match k.trim().parse::<usize>() {
                    Ok(k) if k >= 1 => Ok(Strategy::Beam(k)),
                    _ => Err(bad(format!(
                        "`{other}`: the beam width must be a whole number of at least 1"
                    ))),
                },
                None => Err(bad(format!(
                    "unknown strategy `{other}` (expected exhaustive, bfs, astar or beam:K)"
                ))),
            },
        }
    }
}

/// Settings of a search, checked once per plan ([`Settings::check`];
/// [`Planner::plan`](crate::Planner::plan) checks them). `Default` gives
/// the thesis example's values.
///
/// | setting | default | range |
/// |---|---|---|
/// | `depth` | 3 | 1..=1024 (skills in a row) |
/// | `strategy` | `exhaustive` | `exhaustive`, `bfs`, `astar`, `beam:K` with K >= 1 |
/// | `max_nodes` | 10,000,000 | any (a tree that could outgrow it, or the memory available, is refused) |
/// | `steps` | 200 | 2..=100000 (trajectory points per skill) |
/// | `batch` | 8192 | >= 1 (condition sets per prediction call) |
/// | `stop_at_goal` | true | true, false |
/// | `trajectory` | true | true, false |
/// | `junctions` | `auto` | `auto`, `off`, a kernel length > 0 ([`PassThroughSetting`]) |
#[derive(Clone, Debug, PartialEq)]
pub struct PlanConfig {
    /// Largest number of skills in a sequence (thesis: 3, its `max_depth=2`
    /// counting from 0).
    pub depth: usize,
    /// How the tree is searched.
    pub strategy: Strategy,
    /// Largest number of nodes a search may build; a search whose tree could
    /// grow past it is refused before any work.
    pub max_nodes: u64,
    /// Points per skill of the whole trajectories (the plan's, and those of
    /// pruners that ask for them).
    pub steps: usize,
    /// Largest number of condition sets in one prediction call; the children
    /// of a frontier are predicted in as few calls as this allows.
    pub batch: usize,
    /// Whether the search ends at the first goal reached.
    pub stop_at_goal: bool,
    /// Whether to predict the plan's stitched trajectory ([`Plan::trajectory`](crate::Plan::trajectory)
    /// stays empty without it; [`Planner::trajectory_of`](crate::Planner::trajectory_of) gives it later).
    pub trajectory: bool,
    /// How the plan's trajectory meets each skill's start
    /// ([`Planner::stitch`](crate::Planner::stitch)): `auto` (the default)
    /// bends every skill's prediction through the state it starts from with
    /// the model's own pass-through length
    /// ([`cnmp_core::ModelInfo::pass_through_length`]; a predictor without
    /// model info is left as it is), a length uses that one, `off` gives
    /// the skills as the search predicted them (each junction jumps by its
    /// gap). The search itself, its pruners and its goal test read the
    /// predictions as they are.
    pub junctions: PassThroughSetting,
}

impl Default for PlanConfig {
    fn default() -> Self {
        PlanConfig {
            depth: 3,
            strategy: Strategy::Exhaustive,
            max_nodes: 10_000_000,
            steps: 200,
            batch: 8192,
            stop_at_goal: true,
            trajectory: true,
            junctions: PassThroughSetting::Auto,
        }
    }
}

/// Largest search depth (skills in a row).
pub const MAX_DEPTH: usize = 1024;
/// Largest number of trajectory points per skill.
pub const MAX_STEPS: usize = 100_000;

impl PlanConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: &str| {
            Err(Error::InvalidSetting {
                name,
                reason: reason.to_string(),
            })
        };
        if self.depth == 0 {
            return bad(
                "depth",
                "must be at least 1 (the number of skills in a row)",
            );
        }
        if self.depth > MAX_DEPTH {
            return Err(Error::InvalidSetting {
                name: "depth",
                reason: format!(
                    "{} is outside 1..={MAX_DEPTH} (the number of skills in a row)",
                    self.depth
                ),
            });
        }
        if !(2..=MAX_STEPS).contains(&self.steps) {
            return Err(Error::InvalidSetting {
                name: "steps",
                reason: format!(
                    "{} is outside 2..={MAX_STEPS} (points per skill in the trajectory)",
                    self.steps
                ),
            });
        }
        if self.batch == 0 {
            return bad("batch", "must be at least 1");
        }
        if self.strategy == Strategy::Beam(0) {
            return bad("strategy", "the beam width must be at least 1");
        }
        // The pass-through's own check, under this setting's name.
        if let Err(e) = self.junctions.validate() {
            let reason = match e {
                cnmp_core::Error::InvalidConfig { reason, .. } => reason,
                other => other.to_string(),
            };
            return Err(Error::InvalidSetting {
                name: "junctions",
                reason,
            });
        }
        Ok(())
    }

    /// Upper bound of the number of nodes (root included) a search with
    /// `n_skills` skills can build, saturating at `u64::MAX`.
    pub fn node_bound(&self, n_skills: usize) -> u64 {
        let n = n_skills as u64;
        let mut total: u64 = 1;
        let mut level: u64 = 1;
        for d in 0..self.depth {
            let parents = match self.strategy {
                Strategy::Beam(k) if level > 1 => level.min(k as u64),
                _ => level,
            };
            let next = parents.saturating_mul(n);
            if next == level || total == u64::MAX {
                // Every remaining level has `level` nodes (a beam, one
                // skill, none) or the count is saturated: no need to loop
                // through a depth of up to usize::MAX.
                let rest = (self.depth - d) as u64;
                return total.saturating_add(next.saturating_mul(rest));
            }
            level = next;
            total = total.saturating_add(level);
        }
        total
    }
}

impl Settings for PlanConfig {
    type Error = Error;

    fn validate(&self) -> Result<()> {
        PlanConfig::validate(self)
    }
}

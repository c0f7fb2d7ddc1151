//! The planner's settings, strategies and results.

use std::collections::BTreeMap;
use std::fmt;

use crate::error::{Error, Result};
use crate::trajectory::Trajectory;
use crate::tree::{NodeId, SearchTree};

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

/// Settings of a search. `Default` gives the thesis example's values.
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
    /// Whether to predict the plan's stitched trajectory ([`Plan::trajectory`]
    /// stays empty without it; [`Planner::trajectory_of`](crate::Planner::trajectory_of) gives it later).
    pub trajectory: bool,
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

/// Counts of a search.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    /// Skill applications predicted: children generated, pruned ones
    /// included (3 skills to depth 8 unpruned: 9,840).
    pub expanded: u64,
    /// Children removed by a pruner.
    pub pruned: u64,
    /// Sequences ruled on: kept nodes at the full depth, goal nodes, and for
    /// each pruned node the full-depth sequences it stands for. With no goal
    /// and no stop this is `n_skills^depth`.
    pub leaves: u64,
    /// Sequences kept: goal nodes with a goal, unpruned full-depth nodes
    /// without.
    pub sequences_kept: u64,
    /// Children kept by the pruners but cut by a beam.
    pub out_of_beam: u64,
    /// Prediction calls made.
    pub batches: u64,
    /// Whether a pruner stopped the search.
    pub stopped: bool,
    /// Number of prunes per pruner name.
    pub prune_counts: BTreeMap<String, u64>,
}

/// The result of a search.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Whether a plan was found (a goal reached, or with no goal a kept
    /// full-depth sequence).
    pub found: bool,
    /// The skills of the plan, in order (empty when none was found, or when
    /// the start already reaches the goal).
    pub skills: Vec<String>,
    /// Their indices in [`Planner::skills`](crate::Planner::skills).
    pub skill_indices: Vec<usize>,
    /// The plan's cost.
    pub cost: f64,
    /// The plan's last node.
    pub best: Option<NodeId>,
    /// Every kept sequence's last node (goal nodes with a goal, kept
    /// full-depth nodes without), in the order found.
    pub kept: Vec<NodeId>,
    /// The plan's stitched trajectory, `steps` rows per skill.
    pub trajectory: Trajectory,
    /// The tree built, pruned nodes included.
    pub tree: SearchTree,
    /// Counts.
    pub stats: Stats,
}

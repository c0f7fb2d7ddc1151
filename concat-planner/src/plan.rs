//! The result of a search: the [`Plan`] and its [`Stats`].

use std::collections::BTreeMap;

use crate::trajectory::Trajectory;
use crate::tree::{NodeId, SearchTree};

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
    /// The plan's stitched trajectory, `steps` rows per skill (its
    /// junctions closed unless [`PlanConfig::junctions`](crate::PlanConfig::junctions) is `off`).
    pub trajectory: Trajectory,
    /// With a goal and a trajectory: whether the trajectory's last row
    /// reaches the goal. The search tests the goal on its chain of
    /// predictions; the trajectory with its junctions closed ends where
    /// that chain run from each skill's true start ends, which can differ
    /// (by what the pass-through carries of each junction's gap to the
    /// skill's end).
    pub trajectory_reaches_goal: Option<bool>,
    /// The tree built, pruned nodes included.
    pub tree: SearchTree,
    /// Counts.
    pub stats: Stats,
}

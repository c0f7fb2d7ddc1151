//! The candidate child a pruner and a heuristic judge.

use cnmp_core::Skill;

use crate::goal::max_abs;
use crate::tree::{NodeId, SearchTree};

/// A child the search is about to add: a skill applied from a parent state,
/// with the predictions at the skill's start and end.
#[derive(Clone, Copy, Debug)]
pub struct Candidate<'a> {
    /// The tree so far (to walk the parent's ancestors).
    pub tree: &'a SearchTree,
    /// The parent node.
    pub parent: NodeId,
    /// Index of the skill applied.
    pub skill_index: usize,
    /// The skill applied.
    pub skill: &'a Skill,
    /// Depth the child would have.
    pub depth: usize,
    /// The state the skill is conditioned on (the parent's state).
    pub from: &'a [f64],
    /// Predicted mean at t = 0.
    pub start_mean: &'a [f64],
    /// Predicted std at t = 0.
    pub start_std: &'a [f64],
    /// Predicted mean at t = 1: the child's state.
    pub end_mean: &'a [f64],
    /// Predicted std at t = 1.
    pub end_std: &'a [f64],
    /// The skill's whole predicted trajectory (means, `steps x d_y`,
    /// row-major, t from 0 to 1), present only when some pruner asked for it
    /// with [`Pruner::needs_trajectory`](crate::Pruner::needs_trajectory).
    pub segment: Option<&'a [f64]>,
    /// Names of the state dimensions.
    pub names: &'a [String],
}

impl Candidate<'_> {
    /// Number of state dimensions.
    pub fn d_y(&self) -> usize {
        self.from.len()
    }

    /// Largest absolute difference between the predicted start and the
    /// state the skill was conditioned on.
    pub fn junction_gap(&self) -> f64 {
        max_abs(self.start_mean, self.from)
    }

    /// The last point of the concatenated trajectory before this skill: the
    /// parent's predicted end, or `None` when the parent is the root (the
    /// start state is not part of the predicted trajectory).
    pub fn previous_end(&self) -> Option<&[f64]> {
        (self.depth > 1).then_some(self.from)
    }

    /// Largest absolute consecutive difference of the concatenated
    /// trajectory over this skill's segment, the junction with the previous
    /// skill included; `None` without a segment.
    pub fn max_sequence_step(&self) -> Option<f64> {
        let seg = self.segment?;
        let d = self.d_y();
        let mut worst: f64 = 0.0;
        let mut prev = self.previous_end();
        for row in seg.chunks_exact(d) {
            if let Some(p) = prev {
                worst = worst.max(max_abs(row, p));
            }
            prev = Some(row);
        }
        Some(worst)
    }

    pub(crate) fn dim_name(&self, d: usize) -> &str {
        self.names.get(d).map_or("?", String::as_str)
    }
}

//! A* heuristics and step costs.

use crate::candidate::Candidate;
use crate::goal::Goal;

/// Estimates the cost left from a state to the goal, for A*.
///
/// One required method; any `Fn(&[f64], &dyn Goal, f64) -> f64 + Send + Sync`
/// is a heuristic. It must not overestimate for A* to return a cheapest plan.
pub trait Heuristic: Send + Sync {
    /// The estimate for `state`. `max_step` is the largest single-skill
    /// displacement seen so far, in the goal's metric ([`Goal::step_length`]).
    fn estimate(&self, state: &[f64], goal: &dyn Goal, max_step: f64) -> f64;
}

impl<F> Heuristic for F
where
    F: Fn(&[f64], &dyn Goal, f64) -> f64 + Send + Sync,
{
    fn estimate(&self, state: &[f64], goal: &dyn Goal, max_step: f64) -> f64 {
        self(state, goal, max_step)
    }
}

/// The default: the goal's distance divided by the largest single-skill
/// displacement seen so far, a lower bound of the number of skills left
/// when every skill moves at most that far (and costs at least 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepsToGoal;

impl Heuristic for StepsToGoal {
    fn estimate(&self, state: &[f64], goal: &dyn Goal, max_step: f64) -> f64 {
        let d = goal.distance(state);
        if d <= 0.0 {
            0.0
        } else if max_step > 0.0 {
            d / max_step
        } else {
            // Nothing has moved yet: no information, stay admissible.
            0.0
        }
    }
}

/// No estimate at all: A* becomes uniform-cost search.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoHeuristic;

impl Heuristic for NoHeuristic {
    fn estimate(&self, _: &[f64], _: &dyn Goal, _: f64) -> f64 {
        0.0
    }
}

/// The cost of applying a skill. One required method; any
/// `Fn(&Candidate) -> f64 + Send + Sync` is one. Costs must be at least 0.
pub trait StepCost: Send + Sync {
    /// The cost of adding candidate `c`.
    fn cost(&self, c: &Candidate<'_>) -> f64;
}

impl<F> StepCost for F
where
    F: Fn(&Candidate<'_>) -> f64 + Send + Sync,
{
    fn cost(&self, c: &Candidate<'_>) -> f64 {
        self(c)
    }
}

/// Every skill costs 1: the cost of a plan is its number of skills (the
/// default). Ties between plans of equal cost go to the smoother one (the
/// smaller largest junction gap).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UnitCost;

impl StepCost for UnitCost {
    fn cost(&self, _: &Candidate<'_>) -> f64 {
        1.0
    }
}

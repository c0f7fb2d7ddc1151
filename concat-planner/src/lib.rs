//! # concat-planner
//!
//! Chains learned skills one after the other, from a start state to a goal,
//! with no jumps between them (thesis 4.2.1, 5.2). Applying a skill from a
//! state conditions the model on that state at t = 0 with the skill's task
//! parameters; its end state is the prediction at t = 1. The sequences form
//! a search tree (on petgraph) that pruners cut and strategies walk. All the
//! children of a frontier are predicted in one batched call of the core's
//! many-condition-sets prediction, with two queries per set (t = 0 and
//! t = 1); whole trajectories are predicted only for the plan returned and
//! for pruners that ask for them.
//!
//! Main types:
//! - [`Planner`]: the model (any [`cnmp_core::Predictor`]), the skills (by
//!   default the model's stored ones, [`Planner::for_model`]), the pruners,
//!   the goal and the [`PlanConfig`] (depth, [`Strategy`], node budget).
//! - [`Pruner`]: a decision [`Decision::Keep`] / [`Decision::Prune`] /
//!   [`Decision::Stop`] per [`Candidate`]; built in: [`Junction`]
//!   (`junction:THETA`), [`Sequence`] (`sequence:THETA`, needs whole
//!   trajectories), [`StdLimit`] (`std:S`), [`Bounds`]; composed with
//!   [`any_of`] / [`all_of`]; any closure is one.
//! - [`Goal`] ([`StateGoal`] with a [`Tolerance`], or any predicate) and
//!   [`Heuristic`] for A* (default [`StepsToGoal`]).
//! - [`Plan`]: the skills in order, the stitched [`Trajectory`] with its
//!   junction times, the [`SearchTree`] with every pruned node and its
//!   [`PruneReason`], and the [`Stats`].
//!
//! States are plain `f64` vectors with named dimensions
//! ([`Planner::names`], [`Planner::dim`]), so world dimensions can be
//! appended to the sensorimotor ones and planned on alike.
//!
//! ```
//! use cnmp_core::Skill;
//! use concat_planner::{Junction, Planner, ShiftModel, StateGoal, Strategy};
//!
//! // An analytic model: each skill moves the state by its task parameter;
//! // from outside [-1, 1] the predicted start jumps back into it.
//! let model = ShiftModel::new(1).with_box(vec![-1.0], vec![1.0]);
//! let skills = vec![
//!     Skill { name: "up".into(), tp: vec![0.5] },
//!     Skill { name: "down".into(), tp: vec![-0.5] },
//! ];
//! let planner = Planner::new(&model, skills)?
//!     .prune(Junction::new(0.1)?)
//!     .goal(StateGoal::euclidean(vec![1.5], 0.01)?)
//!     .strategy(Strategy::AStar)
//!     .depth(5);
//! let plan = planner.plan(&[0.0])?;
//! assert_eq!(plan.skills, ["up", "up", "up"]);
//! assert!(plan.trajectory.junction_jumps().iter().all(|j| *j <= 0.1));
//! assert_eq!(plan.trajectory.junctions, [1.0, 2.0]);
//! # Ok::<(), concat_planner::Error>(())
//! ```
//!
//! Example program: `cargo run -p concat-planner --example updown`.

mod candidate;
mod error;
mod fake;
mod goal;
mod heuristic;
mod plan;
mod planner;
mod pruner;
mod search;
mod settings;
mod specs;
mod start_region;
mod trajectory;
mod tree;

pub use candidate::Candidate;
pub use error::{Error, Result};
pub use fake::ShiftModel;
pub use goal::{Goal, StateGoal, Tolerance};
pub use heuristic::{Heuristic, NoHeuristic, StepCost, StepsToGoal, UnitCost};
pub use plan::{Plan, Stats};
pub use planner::Planner;
pub use pruner::{
    all_of, any_of, parse_pruner, AllOf, AnyOf, Bounds, Decision, Junction, Pruner, Sequence,
    StdLimit, DEFAULT_JUNCTION_FRACTION,
};
pub use settings::{PlanConfig, Strategy, MAX_DEPTH, MAX_STEPS};
pub use specs::{pruners_from_specs, JunctionSource};
pub use trajectory::Trajectory;
pub use tree::{Edge, Node, NodeId, NodeStatus, PruneReason, SearchTree};

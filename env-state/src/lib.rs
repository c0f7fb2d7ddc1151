//! # env-state
//!
//! World-state dimensions learned with the motion (thesis 4.2.2, table
//! 4.4): the model learns how each action changes a representation of the
//! environment, appended to the sensorimotor values, and the planner of
//! `concat-planner` reasons on it.
//!
//! Main types:
//! - [`World`]: the named dimensions of a state, each [`Kind::Continuous`]
//!   or [`Kind::Discrete`] with its levels; the world dimensions come after
//!   the sensorimotor ones ([`World::append`]), or are marked on existing
//!   value columns as a manifest does ([`World::mark`]).
//! - [`DimGoal`]: a goal on some dimensions ("the object at 2"), with a
//!   tolerance per dimension; a discrete dimension is read at its nearest
//!   level.
//! - Pruners for actions that are possible but meaningless: [`WorldJump`]
//!   (an abrupt change of a world dimension at an action's start: the action
//!   expects a world that is not there) and [`Constraint`] (forbidden
//!   states, parsed from `"left_arm=1 & right_arm=1"` or any predicate).
//! - [`TransitionModel`]: an analytic model of symbolic transitions, for
//!   tests and examples.
//!
//! The thesis example, on the analytic model of the `two-arms` skills (a
//! model trained with `cnmp train --dataset two-arms` plans the same way):
//!
//! ```
//! use concat_planner::{Junction, Planner, Strategy};
//! use env_state::{Constraint, DimGoal, TransitionModel, World, WorldJump};
//!
//! let world = World::two_arms();
//! let model = TransitionModel::new(&cnmp_train::TWO_ARMS_SKILLS);
//! let planner = Planner::new(&model, model.skills())?
//!     .with_names(world.names())?
//!     .prune(Junction::new(0.2)?)
//!     .prune(WorldJump::new(&world, 0.2)?)
//!     .prune(Constraint::parse(&world, "left_arm=1 & right_arm=1")?)
//!     .goal(DimGoal::parse(&world, "object=2", 0.1)?)
//!     .strategy(Strategy::Bfs)
//!     .depth(5);
//! let plan = planner.plan(&[0.0, 0.0, 2.0])?;
//! assert_eq!(
//!     plan.skills,
//!     [
//!         "left-pick-place-to-centre",
//!         "left-move-to-side",
//!         "right-move-to-centre",
//!         "right-pick-place-to-side",
//!     ]
//! );
//! # Ok::<(), env_state::Error>(())
//! ```
//!
//! Example program: `cargo run -p env-state --example two_arms`.

mod error;
mod fake;
mod goal;
mod levels;
mod pruner;
mod world;

pub use error::{Error, Result};
pub use fake::TransitionModel;
pub use goal::DimGoal;
pub use levels::Levels;
pub use pruner::{Constraint, WorldJump};
pub use world::{Dimension, Kind, World};

//! # blend
//!
//! Partial skill combination for Conditional Neural Movement Primitives
//! (thesis 4.1.4, 4.1.5): move from one skill to another in the middle of a
//! motion, smoothly, through the conditions a user gives, by shifting the
//! task parameters in time.
//!
//! Main types:
//! - [`Schedule`]: phase in [0, 1] to mix in [0, 1], 0 at 0 and 1 at 1.
//!   [`Linear`], [`Sigmoid`], [`Step`], [`Logarithmic`] and [`MinimumJerk`]
//!   implement it, so does any `Fn(f64) -> f64`; [`ScheduleKind`] parses
//!   the command line's names (`linear`, `sigmoid:K`, `step:S`, `log`,
//!   `minjerk`). [`mix_tp`] mixes scalar or one-hot task parameters.
//! - [`closest_all_pairs`] and [`closest_same_time`] ([`Search`]): the
//!   closest pair of points between two trajectories, with optional
//!   per-dimension weights.
//! - [`Blender`]: runs a blend against any [`cnmp_core::Predictor`] (a
//!   trained [`cnmp_core::Cnmp`] of any variant, or an analytic stand-in)
//!   and returns a [`Blend`]: the blended [`Trajectory`], the conditioning
//!   path, the [`Transition`]s and the [`Metrics`] of the blend and of the
//!   plain CNMP conditioned on all conditions at once.
//!
//! ## The method
//! Conditions are observations `(t, tp, y)`, sorted by time. Each one's
//! trajectory is predicted over [0, 1] (conditioned on it, queried with its
//! task parameters) and, for each pair of consecutive conditions, the
//! closest pair of points between their trajectories is found. Every query
//! time `t` is then answered by the CNMP conditioned on a single
//! observation, the point of the *conditioning path* at `t`:
//! - before the first condition, the first condition itself; after the
//!   last, the last;
//! - between conditions `a` and `b`, with `s = (t - t_a) / (t_b - t_a)` and
//!   `m = schedule(s)`, the point moves from the closest point on `a`'s
//!   trajectory to the closest point on `b`'s: its time, values and task
//!   parameters are `(1 - m) start + m end`; where the trajectories
//!   intersect only the task parameters change. The query carries the same
//!   mixed task parameters. Where the mix is still 0 (at `t_a`) condition
//!   `a` itself holds, where it is already 1 (at `t_b`) condition `b`: they
//!   lie on the same trajectories as the path's ends.
//!
//! By default ([`Window::Span`]) the transition runs over the whole span
//! `[t_a, t_b]`; [`Window::Closest`] runs it in a window around the closest
//! points' times instead, so the task parameters change where the two
//! trajectories are close (on crossing skills such as `updown`, a blend
//! whose transition spans the whole interval moves faster than either
//! skill: its speed picks up `schedule' x (y_b - y_a)`).
//!
//! At `t_a` the observation is `a` with `a`'s task parameters, so the
//! blend passes `a` as well as the model reproduces its own observation;
//! at `t_b` likewise `b`. The whole
//! blend costs two predictor calls, however many query times.
//! [`Blender::single_point`] is the simpler single-conditioning-point blend
//! of thesis fig. 4.11 and [`tp_surface`] the task-parameter interpolation
//! surface.
//!
//! ```
//! use blend::{BlendSettings, Blender, ScheduleKind};
//! use cnmp_core::{Cnmp, CnmpConfig, Observation, Variant};
//!
//! // An untrained network stands in for a model trained on `updown`.
//! let config = CnmpConfig { variant: Variant::ConditionOnly, d_tp: 1, d_y: 1, ..Default::default() };
//! let model = Cnmp::new(config, 1)?;
//! let blender = Blender::new("sigmoid:10".parse::<ScheduleKind>()?, BlendSettings::default())?;
//! let conditions = [
//!     Observation::new(0.0, [1.0], [-0.05]), // on an ascending demo
//!     Observation::new(1.0, [2.0], [0.05]),  // on a descending demo
//! ];
//! let result = blender.blend(&model, &conditions, &blend::phases(200)?)?;
//! assert_eq!(result.trajectory.len(), 200);
//! assert_eq!(result.path.len(), 200);
//! assert_eq!(result.transitions.len(), 1);
//! assert_eq!(result.metrics.blend.condition_errors.len(), 2);
//! // The path starts on the first skill and ends on the second.
//! assert_eq!(result.path[0].tp, [1.0]);
//! assert_eq!(result.path[199].tp, [2.0]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Example program: `cargo run -p blend --example blend_updown [-- MODEL]`.

mod blender;
mod closest;
mod error;
mod schedule;
mod trajectory;

pub use blender::{phases, tp_surface, Blend, BlendSettings, Blender, Surface, Transition, Window};
pub use closest::{closest_all_pairs, closest_same_time, ClosestPair, Search};
pub use error::{Error, Result};
pub use schedule::{
    mix_tp, Linear, Logarithmic, MinimumJerk, Schedule, ScheduleKind, Sigmoid, Step,
};
pub use trajectory::{max_step, Metrics, Quality, Trajectory};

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
//! - between conditions `a` and `b`, with `s` the phase of `t` in the
//!   transition's window ([`Window`]: by default the whole span
//!   `[t_a, t_b]`) and `m = schedule(s)`, the task parameters are
//!   `(1 - m) tp_a + m tp_b`, in the observation and in the query. Where
//!   the mix is still 0 condition `a` itself holds, where it is already 1
//!   condition `b`.
//!
//! How the point moves within the window is the [`PathKind`]:
//! - [`PathKind::Follow`] (the default) keeps it at the query time and
//!   moves its values with the two trajectories' velocities mixed,
//!   `(1 - m) A' + m B'`, plus the share `m' G` of what that leaves between
//!   it and `B` at the window's end (`G = integral of (B - A) dm`), so it
//!   starts on `A` and ends on `B`. Where that would move faster than the
//!   speed limit ([`BlendConfig::speed_limit`]: the skills' demo speed
//!   that training records in a model, see [`speed_limit_of`], else the
//!   fastest of the conditions' predicted trajectories), the share is
//!   reshaped so the dimension moves at most that fast (velocities
//!   `clamp(v + lambda m', -limit, limit)`), as long as the window leaves
//!   the time to; before the first condition and after the last, the
//!   skill's own prediction is held to it too (5 % slack): the blend then
//!   moves no faster than the skills it blends. A model with orientation
//!   groups also has each group's turn held to the fastest turn training
//!   recorded for the conditions' skills
//!   ([`cnmp_core::ModelInfo::turn_speeds`]; for a model without the
//!   record, the fastest turn of the conditions' predicted trajectories):
//!   a group's four components, each within its own limit, can together
//!   turn faster, so their limits are lowered together until the
//!   quaternion turns no faster (as long as the window leaves the time
//!   to).
//! - [`PathKind::Thesis`] moves it from the closest point on `a`'s
//!   trajectory to the closest point on `b`'s, time, values and task
//!   parameters `(1 - m) start + m end`; where the trajectories intersect
//!   only the task parameters change (thesis figs. 4.13-4.15). The
//!   trajectory then turns about the closest points and picks up speed with
//!   the distance from them, `m' (t - t_x)` times the skills' difference in
//!   slope, well above the demonstrations' fastest step (measured per
//!   schedule in docs/RESULTS.md).
//!
//! By default the blend's own predictions pass through their observations
//! ([`BlendConfig::pass_through`], [`cnmp_core::PassThrough`]): the
//! conditions' trajectories start exactly on their conditions, and a path
//! point at its own query time is met exactly (a trained CNMP conditioned
//! on task parameters between its skills' meets its observation only
//! roughly). The baseline, the plain CNMP conditioned on all conditions at
//! once, never passes through. A blend costs three predictor calls,
//! however many query times.
//! [`Blender::single_point`] is the simpler single-conditioning-point blend
//! of thesis fig. 4.11 and [`tp_surface`] the task-parameter interpolation
//! surface.
//!
//! ```
//! use blend::{BlendConfig, Blender, ScheduleKind};
//! use cnmp_core::{Cnmp, CnmpConfig, Observation, Variant};
//!
//! // An untrained network stands in for a model trained on `updown`.
//! let config = CnmpConfig { variant: Variant::ConditionOnly, d_tp: 1, d_y: 1, ..Default::default() };
//! let model = Cnmp::new(config, 1)?;
//! let blender = Blender::new("sigmoid:10".parse::<ScheduleKind>()?, BlendConfig::default())?;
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
mod follow;
mod outcome;
mod parse;
mod path;
mod schedule;
mod settings;
mod surface;
mod trajectory;

pub use blender::Blender;
pub use closest::{closest_all_pairs, closest_pose, closest_same_time, ClosestPair, Search};
/// Evenly spaced query phases (the one grid of the workspace, from the core).
pub use cnmp_core::phases;
pub use error::{Error, Result};
pub use outcome::{Blend, Transition};
pub use schedule::{
    mix_tp, Linear, Logarithmic, MinimumJerk, Schedule, ScheduleKind, Sigmoid, Step,
};
pub use settings::{speed_limit_of, BlendConfig, PathKind, Window, DEFAULT_PASS_THROUGH};
pub use surface::{tp_surface, Surface};
pub use trajectory::{max_step, Metrics, Quality, Trajectory};
